"""Rooms benchmark: closed-loop episodes in MuJoCo on indoor floor plans with doors (:mod:`sim.rooms`).

Each world of ``rooms.jsonl`` (3 x 3 rooms, 0.6 m doors, 0.1 m cells) becomes a scenario
(:func:`sim.rooms.rooms_scenario`): the QBot 2e starts at the file's pose and heading and must come within
0.3 m of the goal, without collision, within ``max(60 s, 8 x optimum / 0.5 m/s)`` simulated seconds; the
optimum is the file's shortest 8-connected grid path. Reported per planner: the success rate, collisions,
stuck (``stuck`` and ``no_path``), timeouts, the mean time and the mean driven length / optimum of the
successes; per world a CSV and Markdown row, and a PNG of the worst worlds.

``iaco-dwa bench rooms`` (experiments/cli/cmd_bench.py) runs it.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.bench.barn import parse_sets
from experiments.bench.progress import episode_progress
from experiments.io import check_writable, write_figure, write_text
from experiments.tables import Column, to_csv, to_markdown, to_terminal
from iaco_dwa.benchmarks import benchmarks_dir

__all__ = ["RoomsRun", "run_rooms", "run_rooms_command", "summarise", "write_outputs"]

DEFAULT_PLANNERS: tuple[str, ...] = ("iaco-dwa", "astar-dwa")
FILES = ("rooms.csv", "rooms_summary.csv", "rooms.md", "rooms_worst.png")


@dataclass(frozen=True, eq=False)
class RoomsRun:
    """One planner on one floor plan.

    Attributes:
        world: World id.
        planner: Agent name.
        profile: Robot profile.
        outcome: Episode outcome.
        success: Reached within 0.3 m, no collision, within the time limit.
        time_s: Simulated time at the end [s].
        time_limit_s: The world's limit [s].
        optimum_m: Shortest grid path [m].
        path_length_m: Driven length [m].
        collisions: Control ticks in contact.
        min_clearance_m: Smallest robot-obstacle distance [m].
        wall_s: Wall-clock time [s].
        trajectory: ``(N, 2)`` driven world path [m].
        plan: ``(M, 2)`` global plan [m].
    """

    world: int
    planner: str
    profile: str
    outcome: str
    success: bool
    time_s: float
    time_limit_s: float
    optimum_m: float
    path_length_m: float
    collisions: int
    min_clearance_m: float
    wall_s: float
    trajectory: np.ndarray
    plan: np.ndarray

    @property
    def ratio(self) -> float:
        """Driven length / optimum [-]."""
        return self.path_length_m / self.optimum_m

    def as_dict(self) -> dict[str, object]:
        return {"world": self.world, "planner": self.planner, "profile": self.profile, "outcome": self.outcome,
                "success": self.success, "time_s": round(self.time_s, 3), "time_limit_s": round(self.time_limit_s, 1),
                "optimum_m": round(self.optimum_m, 4), "path_length_m": round(self.path_length_m, 4),
                "driven_per_optimum": round(self.ratio, 4), "collisions": self.collisions,
                "min_clearance_m": round(self.min_clearance_m, 4), "wall_s": round(self.wall_s, 2)}  # fmt: skip


def _job(job: tuple[str, int, str, int, tuple[tuple[str, Any], ...], str | None]) -> RoomsRun:
    """Run one episode (top level, so a spawned worker can import it)."""
    from sim.episode import run_episode
    from sim.rooms import load_rooms, rooms_scenario

    folder, wid, planner, seed, params, profile = job
    world = {w.id: w for w in load_rooms(folder)}[wid]
    sc = rooms_scenario(world, planner=planner, profile=profile)
    if params:
        sc = sc.with_(params={**dict(sc.params), **dict(params)})
    r = run_episode(sc, seed=seed)
    ok = r.outcome == "reached" and r.collisions == 0 and r.time <= sc.time_limit
    return RoomsRun(wid, planner, r.profile, r.outcome, ok, r.time, sc.time_limit, world.optimum_m, r.path_length,
                    r.collisions, r.min_clearance, r.wall_time, r.trajectory[:, 1:3].copy(), r.plan.copy())  # fmt: skip


def run_rooms(
    folder: str | Path | None = None,
    planners: Sequence[str] = DEFAULT_PLANNERS,
    limit: int | None = None,
    workers: int = 1,
    seed: int = 0,
    params: dict[str, Any] | None = None,
    profile: str | None = None,
    on_result: Callable[[RoomsRun], None] | None = None,
    ray_address: str | None = None,
) -> list[RoomsRun]:
    """Every (world, planner) episode on ``workers`` spawned processes (or, with ``ray_address``, Ray actors:
    :func:`experiments.sweep.make_pool`); sorted by world, planner.

    Raises:
        ParameterError: for a bad ``workers`` or ``limit``; ScenarioError for an unknown planner or profile.
    """
    from experiments.bench.runner import check_run, run_jobs
    from sim.profiles import get_profile
    from sim.rooms import load_rooms

    check_run(planners, params, workers, limit)
    get_profile(profile)
    base = str(Path(folder) if folder is not None else benchmarks_dir() / "rooms")
    worlds = load_rooms(base)[:limit]
    pt = tuple(sorted((params or {}).items()))
    jobs = [(base, w.id, p, seed, pt, profile) for w in worlds for p in planners]
    runs: list[RoomsRun] = run_jobs(_job, jobs, workers, ray_address, on_result)
    order = {p: k for k, p in enumerate(planners)}
    return sorted(runs, key=lambda r: (r.world, order[r.planner]))


SUMMARY_COLUMNS = [
    Column("planner"),
    Column("profile"),
    Column("runs"),
    Column("success", "success", ".3f"),
    Column("collisions", "collision runs"),
    Column("stuck", "stuck", ".3f"),
    Column("timeout", "timeout", ".3f"),
    Column("mean_time_s", "mean time [s] (successes)", ".1f"),
    Column("mean_ratio", "mean driven / optimum (successes)", ".3f"),
    Column("max_ratio", "max driven / optimum (successes)", ".3f"),
]
ROW_COLUMNS = [Column(k) for k in ("world", "planner", "profile", "outcome", "success", "time_s", "time_limit_s",
                                   "optimum_m", "path_length_m", "driven_per_optimum", "collisions",
                                   "min_clearance_m", "wall_s")]  # fmt: skip


def summarise(runs: Sequence[RoomsRun]) -> list[dict[str, object]]:
    """Per planner: success rate, collision runs, stuck and timeout rates, mean time and driven / optimum."""
    out: list[dict[str, object]] = []
    for p in dict.fromkeys(r.planner for r in runs):
        sel = [r for r in runs if r.planner == p]
        ok = [r for r in sel if r.success]
        n = len(sel)
        out.append({"planner": p, "profile": ",".join(dict.fromkeys(r.profile for r in sel)), "runs": n,
                    "success": len(ok) / n, "collisions": sum(r.outcome == "collision" or r.collisions > 0 for r in sel),
                    "stuck": sum(r.outcome in ("stuck", "no_path") for r in sel) / n,
                    "timeout": sum(r.outcome == "timeout" for r in sel) / n,
                    "mean_time_s": float(np.mean([r.time_s for r in ok])) if ok else math.nan,
                    "mean_ratio": float(np.mean([r.ratio for r in ok])) if ok else math.nan,
                    "max_ratio": float(np.max([r.ratio for r in ok])) if ok else math.nan})  # fmt: skip
    return out


def worst_worlds(runs: Sequence[RoomsRun], n: int) -> list[int]:
    """The ``n`` worst worlds: most failures over the planners, then the largest driven / optimum, then id."""
    ids = sorted({r.world for r in runs})
    fails = {w: sum(not r.success for r in runs if r.world == w) for w in ids}
    ratio = {w: max(r.ratio for r in runs if r.world == w) for w in ids}
    return sorted(ids, key=lambda w: (-fails[w], -ratio[w], w))[:n]


def worst_figure(runs: Sequence[RoomsRun], folder: str | Path | None, n: int) -> Any:
    """A grid of the ``n`` worst worlds: map, the first planner's plan, every planner's driven path."""
    from experiments.figures import episode_figure
    from experiments.plots import new_axes
    from sim.rooms import load_rooms

    worlds = {w.id: w for w in load_rooms(folder)}
    ids = worst_worlds(runs, n)
    cols = min(len(ids), 3) or 1
    fig, axes = new_axes(cols, max(1, math.ceil(len(ids) / cols)), size=4.0)
    planners = list(dict.fromkeys(r.planner for r in runs))
    for k, ax in enumerate(axes.flat):
        if k >= len(ids):
            ax.set_axis_off()
            continue
        w = worlds[ids[k]]
        sel = {r.planner: r for r in runs if r.world == w.id}
        labels = [(f"{p}: {sel[p].outcome}", sel[p].trajectory) for p in planners if p in sel]
        first = sel.get(planners[0])
        episode_figure(w.grid, labels, plan=first.plan if first is not None else None, start=w.start,
                       goal=w.goal, title=f"rooms {w.id}", robot_radius=0.175, ax=ax)  # fmt: skip
    return fig


def write_outputs(
    runs: Sequence[RoomsRun], out: Path, folder: str | Path | None, worst: int, force: bool = False
) -> dict[str, Path]:
    """``rooms.csv`` (per world and planner), ``rooms_summary.csv``, ``rooms.md``, ``rooms_worst.png``."""
    paths = {k: out / f for k, f in zip(("csv", "summary", "md", "png"), FILES, strict=True)}
    for p in paths.values():
        check_writable(p, force)
    summary = summarise(runs)
    write_text(paths["csv"], to_csv([r.as_dict() for r in runs], ROW_COLUMNS))
    write_text(paths["summary"], to_csv(summary, SUMMARY_COLUMNS))
    md = [
        "# Rooms benchmark (closed loop in MuJoCo, QBot 2e)\n",
        f"{len({r.world for r in runs})} floor plans (3 x 3 rooms, 0.6 m doors). Success = within 0.3 m of the "
        "goal, no collision, within max(60 s, 8 x optimum / 0.5 m/s); optimum = the shortest 8-connected grid "
        "path. Driven / optimum over the successes.\n",
        to_markdown(summary, SUMMARY_COLUMNS),
        f"\nWorst worlds: {', '.join(str(w) for w in worst_worlds(runs, worst))}; see `rooms_worst.png`.\n",
        "## Per world\n",
        to_markdown([r.as_dict() for r in runs], ROW_COLUMNS),
    ]
    write_text(paths["md"], "\n".join(md))
    if runs and worst > 0:
        write_figure(paths["png"], worst_figure(runs, folder, worst))
    else:
        paths.pop("png")
    return paths


def run_rooms_command(args: argparse.Namespace, planners: list[str]) -> int:
    """``iaco-dwa bench rooms``."""
    from experiments.sweep import ray_address_from
    from sim.rooms import load_rooms

    for f in FILES:
        check_writable(args.out / f, args.force)
    params = parse_sets(args.set)
    n_worlds = len(load_rooms(args.maps))
    total = min(n_worlds, args.limit or n_worlds) * len(planners)
    with episode_progress(total, "rooms", args.quiet) as done:
        runs = run_rooms(args.maps, planners, limit=args.limit, workers=args.workers, seed=args.seed,
                         params=params, profile=args.profile, on_result=done,
                         ray_address=ray_address_from(args.ray))  # fmt: skip
    print(to_terminal(summarise(runs), SUMMARY_COLUMNS, title="rooms (closed loop, MuJoCo)"))
    for path in write_outputs(runs, args.out, args.maps, args.worst, force=True).values():
        print(f"wrote {path}")
    return 0
