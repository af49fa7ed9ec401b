"""BARN benchmark: closed-loop episodes in MuJoCo on the BARN worlds, scored by the BARN challenge's rules.

Each world (:func:`iaco_dwa.benchmarks.load_barn`) becomes a scenario (:func:`sim.scenarios.barn_scenario`):
the QBot 2e starts at the challenge's start pose facing north and must come within 1 m of the goal, without
collision, within 100 simulated seconds. Per run (Perille et al. 2020; the challenge's ``run.py``)::

    score = success * T_opt / clip(T, 2 T_opt, 8 T_opt),   T_opt = L_ref / v_top

with ``L_ref`` the length of the polyline start -> BARN reference path (cell centres) -> goal, as ``run.py``
builds it, and ``T`` the simulated time at the end. The challenge takes ``v_top`` = 2 m/s (its Jackal's top
speed); here it is a parameter defaulting to the QBot 2e's top speed, 0.7 m/s (``FACTS.md``), so the best
possible score of 0.5 is reached at twice the QBot's optimal time. Scores are therefore not comparable with
the challenge's tables, nor is success: the challenge's published DWA baseline (move_base DWA on a Jackal in
Gazebo) reaches 0.88 success; quote it as context only.

Outcomes: ``reached`` (success), ``collision`` (any contact: the episode ends at once), ``timeout`` (100 s), and
``stuck`` (15 s within 0.1 m, or 30 s within 0.3 m, of one place, which ends the episode early; in the challenge it would run on to a
timeout) and ``no_path``. A failure is never a success, whatever its category.

Planners: any the registry resolves (:mod:`sim.planners`: a built-in name, an entry point, ``module:Name`` or
``file.py:Name``); by default ``iaco-dwa`` (the paper's), ``astar-dwa`` (A* key nodes, the same IDWA),
``dwa-fixed`` (classic DWA with Table 2's Case3 weights, no global path, no Eq (10)). Rows and tables carry the
agent's own name.

Besides our tables, ``barn_challenge.csv`` has one line per world and planner in the columns the challenge's
``run.py`` appends to its output file per trial (``world_idx success collided timeout time nav_metric``, as
``%d %d %d %d %.4f %.4f``), then ``planner``. Where ours differ: ``timeout`` is 1 for every failure that is not a
collision (``timeout``, and ``stuck`` or ``no_path``, which end our episode early where the challenge would run
on to its 100 s), ``time`` is the simulated time at the end of our episode [s], and ``nav_metric`` is our
``score`` (``T_opt`` from ``v_top``, as above).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.bench.progress import episode_progress
from experiments.io import check_writable, write_figure, write_text
from experiments.overrides import parse_sets
from experiments.tables import Column, to_csv, to_markdown, to_terminal
from iaco_dwa.benchmarks import BarnWorld, benchmarks_dir, load_barn
from iaco_dwa.errors import ParameterError, ScenarioError

__all__ = [
    "BARN_DWA_BASELINE_SUCCESS",
    "JACKAL_TOP_SPEED",
    "QBOT_TOP_SPEED",
    "BarnRun",
    "barn_score",
    "reference_length",
    "run_barn",
    "summarise",
]

#: The QBot 2e's top speed [m/s] (Quanser datasheet; Kobuki 0.70 m/s).
QBOT_TOP_SPEED = 0.7
#: The BARN challenge's top speed for T_opt [m/s] (its Jackal's), for the challenge's own score.
JACKAL_TOP_SPEED = 2.0
#: The BARN challenge's published DWA baseline success rate (Jackal, Gazebo): context, not like-for-like.
BARN_DWA_BASELINE_SUCCESS = 0.88
DEFAULT_PLANNERS: tuple[str, ...] = ("iaco-dwa", "astar-dwa", "dwa-fixed")


def reference_length(world: BarnWorld) -> float:
    """Length [m] of start -> reference path cell centres -> goal (the challenge's ``run.py`` path length)."""
    cells = world.grid.cell_to_world(world.reference_path)
    pts = np.vstack([world.start_xy, cells, world.goal_xy])
    return float(np.hypot(*np.diff(pts, axis=0).T).sum())


def barn_score(success: bool, t: float, t_opt: float) -> float:
    """``success * T_opt / clip(T, 2 T_opt, 8 T_opt)`` (0 for a failure), times in seconds."""
    if not success:
        return 0.0
    return t_opt / float(np.clip(t, 2.0 * t_opt, 8.0 * t_opt))


@dataclass(frozen=True, eq=False)
class BarnRun:
    """One planner on one BARN world.

    Attributes:
        world: BARN world id.
        planner: Agent name.
        outcome: Episode outcome (``reached``, ``collision``, ``timeout``, ``stuck``, ``no_path``).
        success: Reached within 1 m, no collision, under the time limit.
        time_s: Simulated time at the end [s].
        t_opt_s: ``L_ref / v_top`` [s].
        score: The challenge's per-run score [-].
        path_length_m: Driven length [m].
        min_clearance_m: Smallest robot-obstacle distance [m].
        wall_s: Wall-clock time of the episode [s].
        trajectory: ``(N, 2)`` driven world path [m].
        plan: ``(M, 2)`` global plan waypoints [m] (empty without one).
        spec: The planner as it was asked for (a registry name or a ``module:Name``/``file.py:Name`` spec);
            ``planner`` is the agent's own name.
        score_jackal: The challenge's score with its own ``T_opt = L_ref / 2 m/s`` (:data:`JACKAL_TOP_SPEED`)
            [-]: a QBot at 0.7 m/s cannot reach 2 T_opt, so successes differ by their time.
        profile: The robot profile the episode ran with.
    """

    world: int
    planner: str
    outcome: str
    success: bool
    time_s: float
    t_opt_s: float
    score: float
    path_length_m: float
    min_clearance_m: float
    wall_s: float
    trajectory: np.ndarray
    plan: np.ndarray
    spec: str = ""
    score_jackal: float = 0.0
    profile: str = ""

    @property
    def t_ratio(self) -> float:
        """``T / T_opt`` (``T_opt`` at ``v_top``) [-]."""
        return self.time_s / self.t_opt_s

    def as_dict(self) -> dict[str, object]:
        return {
            "world": self.world,
            "planner": self.planner,
            "profile": self.profile,
            "outcome": self.outcome,
            "success": self.success,
            "time_s": round(self.time_s, 3),
            "t_opt_s": round(self.t_opt_s, 4),
            "score": round(self.score, 5),
            "score_jackal": round(self.score_jackal, 5),
            "t_ratio": round(self.t_ratio, 4),
            "path_length_m": round(self.path_length_m, 4),
            "min_clearance_m": round(self.min_clearance_m, 4),
            "wall_s": round(self.wall_s, 2),
        }


_WORLDS: dict[str, dict[int, BarnWorld]] = {}


def _world(folder: str, wid: int) -> BarnWorld:
    if folder not in _WORLDS:
        _WORLDS[folder] = {w.id: w for w in load_barn(folder)}
    return _WORLDS[folder][wid]


def _job(job: tuple[str, int, str, int, float, float, tuple[tuple[str, Any], ...], str | None]) -> BarnRun:
    """Run one episode (a top-level function, so a spawned worker can import it)."""
    from sim.episode import run_episode
    from sim.scenarios import barn_scenario

    folder, wid, planner, seed, v_top, time_limit, params, profile = job
    world = _world(folder, wid)
    sc = barn_scenario(world, time_limit=time_limit, planner=planner)
    if profile is not None:
        sc = sc.with_(profile=profile)
    if params:
        sc = sc.with_(params={**dict(sc.params), **dict(params)})
    r = run_episode(sc, seed=seed)
    t_opt = reference_length(world) / v_top
    t_jackal = reference_length(world) / JACKAL_TOP_SPEED
    ok = r.outcome == "reached" and r.collisions == 0 and r.time <= time_limit
    return BarnRun(wid, r.planner, r.outcome, ok, r.time, t_opt, barn_score(ok, r.time, t_opt), r.path_length,
                   r.min_clearance, r.wall_time, r.trajectory[:, 1:3].copy(), r.plan.copy(), spec=planner,
                   score_jackal=barn_score(ok, r.time, t_jackal), profile=r.profile)  # fmt: skip


def run_barn(
    folder: str | Path | None = None,
    planners: Sequence[str] = DEFAULT_PLANNERS,
    limit: int | None = None,
    workers: int = 1,
    seed: int = 0,
    v_top: float = QBOT_TOP_SPEED,
    time_limit: float = 100.0,
    params: dict[str, Any] | None = None,
    on_result: Callable[[BarnRun], None] | None = None,
    profile: str | None = None,
    ray_address: str | None = None,
) -> list[BarnRun]:
    """Every (world, planner) episode, on ``workers`` spawned processes; results sorted by world, planner.

    Args:
        folder: BARN folder (default ``<benchmarks>/barn``).
        planners: Planners the registry resolves (:func:`sim.planners.resolve_planner`).
        limit: Only the first ``limit`` worlds.
        workers: Processes (1: in this process).
        seed: Episode seed.
        v_top: Top speed for ``T_opt`` [m/s].
        time_limit: Simulated seconds per episode (the challenge: 100).
        params: Scenario overrides ``{"group.field": value}`` for every episode, on top of the profile and
            :data:`sim.scenarios.BARN_WORLD`.
        on_result: Called with each run as it finishes.
        profile: Robot profile (:mod:`sim.profiles`; None: :data:`sim.profiles.DEFAULT_PROFILE`).
        ray_address: Run on Ray at this address (``local``, ``auto``, ``ray://host:port``; as for ``sweep
            --ray``, :func:`experiments.sweep.make_pool`) with ``workers`` actors; None: local processes.

    Raises:
        ParameterError: for a bad ``workers``, ``limit`` or ``v_top``, or a ``planner.*`` override the planner
            does not declare; ScenarioError for a planner that resolves to nothing (before any episode runs).
    """
    from experiments.bench.runner import check_run, run_jobs

    check_run(planners, params, workers, limit)
    if not (math.isfinite(v_top) and v_top > 0):
        raise ParameterError(f"--v-top must be a positive speed [m/s], got {v_top}")
    base = str(Path(folder) if folder is not None else benchmarks_dir() / "barn")
    worlds = load_barn(base)[:limit]
    pt = tuple(sorted((params or {}).items()))
    if profile is not None:
        from sim.profiles import get_profile

        get_profile(profile)  # an unknown profile fails before anything runs
    jobs = [(base, w.id, p, seed, v_top, time_limit, pt, profile) for w in worlds for p in planners]
    runs: list[BarnRun] = run_jobs(_job, jobs, workers, ray_address, on_result)
    order = {p: k for k, p in enumerate(planners)}
    return sorted(runs, key=lambda r: (r.world, order[r.spec]))


def check_planners(planners: Sequence[str], params: dict[str, Any]) -> None:
    """Resolve every planner and check the ``planner.*`` overrides against its ``Params``.

    Raises:
        ScenarioError: for a planner that resolves to nothing; ParameterError for a bad ``planner.*`` override.
    """
    from iaco_dwa.params import split_overrides
    from sim.planners import resolve_planner

    if not planners:
        raise ScenarioError("no planner to run")
    own = split_overrides({k: v for k, v in params.items() if k.startswith("planner.")}, {"planner"})[
        "planner"
    ]
    for p in planners:
        resolve_planner(p).params(own, "--set")


SUMMARY_COLUMNS = [
    Column("planner"),
    Column("profile"),
    Column("runs"),
    Column("success", "success", ".3f"),
    Column("collision", "collision", ".3f"),
    Column("timeout", "timeout", ".3f"),
    Column("stuck", "stuck", ".3f"),
    Column("mean_time_s", "mean time [s] (successes)", ".1f"),
    Column("mean_score", "mean score", ".4f"),
    Column("mean_score_jackal", "mean score (Jackal T_opt)", ".4f"),
    Column("mean_t_ratio", "mean T / T_opt (successes)", ".3f"),
]
#: The columns of the BARN challenge's ``run.py`` output line, in its order, then the planner (module docstring).
CHALLENGE_COLUMNS = [Column(k) for k in ("world_idx", "success", "collided", "timeout", "time", "nav_metric",
                                         "planner")]  # fmt: skip
ROW_COLUMNS = [Column(k) for k in ("world", "planner", "profile", "outcome", "success", "time_s", "t_opt_s",
                                   "score", "score_jackal", "t_ratio", "path_length_m", "min_clearance_m",
                                   "wall_s")]  # fmt: skip


def challenge_row(r: BarnRun) -> dict[str, object]:
    """One run in the BARN challenge's own columns (:data:`CHALLENGE_COLUMNS`)."""
    return {"world_idx": r.world, "success": int(r.success), "collided": int(r.outcome == "collision"),
            "timeout": int(not r.success and r.outcome != "collision"), "time": f"{r.time_s:.4f}",
            "nav_metric": f"{r.score:.4f}",
            "planner": r.planner}  # fmt: skip


def summarise(runs: Sequence[BarnRun]) -> list[dict[str, object]]:
    """Per planner: rates of each outcome, mean time of the successes, mean scores (QBot and Jackal T_opt), mean
    ``T / T_opt`` of the successes."""
    out: list[dict[str, object]] = []
    for p in dict.fromkeys(r.planner for r in runs):
        sel = [r for r in runs if r.planner == p]
        n = len(sel)
        ok = [r.time_s for r in sel if r.success]
        out.append(
            {
                "planner": p,
                "profile": ",".join(dict.fromkeys(r.profile for r in sel)),
                "runs": n,
                "success": sum(r.success for r in sel) / n,
                "collision": sum(r.outcome == "collision" for r in sel) / n,
                "timeout": sum(r.outcome == "timeout" for r in sel) / n,
                "stuck": sum(r.outcome in ("stuck", "no_path") for r in sel) / n,
                "mean_time_s": float(np.mean(ok)) if ok else math.nan,
                "mean_score": float(np.mean([r.score for r in sel])),
                "mean_score_jackal": float(np.mean([r.score_jackal for r in sel])),
                "mean_t_ratio": float(np.mean([r.t_ratio for r in sel if r.success])) if ok else math.nan,
            }
        )
    return out


def worst_worlds(runs: Sequence[BarnRun], n: int, planner: str | None = None) -> list[int]:
    """The ``n`` worlds with the lowest Jackal-T_opt score (:attr:`BarnRun.score_jackal`, which tells successes
    apart by their time) of ``planner`` (default: the first planner), ties broken by the lowest total score
    over all planners, then by id."""
    planners = list(dict.fromkeys(r.planner for r in runs))
    key_p = planner or (planners[0] if planners else "")
    ids = sorted({r.world for r in runs})
    main = {r.world: r.score_jackal for r in runs if r.planner == key_p}
    total = {w: sum(r.score_jackal for r in runs if r.world == w) for w in ids}
    return sorted(ids, key=lambda w: (main.get(w, 0.0), total[w], w))[:n]


def worst_figure(runs: Sequence[BarnRun], folder: str | Path | None, n: int) -> Any:
    """A grid of the ``n`` worst worlds: the map, the first planner's plan and every planner's driven path."""
    from experiments.figures import episode_figure
    from experiments.plots import new_axes

    base = Path(folder) if folder is not None else benchmarks_dir() / "barn"
    worlds = {w.id: w for w in load_barn(base)}
    ids = worst_worlds(runs, n)
    cols = min(len(ids), 3) or 1
    rows = max(1, math.ceil(len(ids) / cols))
    fig, axes = new_axes(cols, rows, size=4.0)
    fig.set_size_inches(3.2 * cols, 8.0 * rows)
    planners = list(dict.fromkeys(r.planner for r in runs))
    for k, ax in enumerate(axes.flat):
        if k >= len(ids):
            ax.set_axis_off()
            continue
        w = worlds[ids[k]]
        sel = {r.planner: r for r in runs if r.world == w.id}
        labels = [(f"{p}: {sel[p].outcome}", sel[p].trajectory) for p in planners if p in sel]
        first = sel.get(planners[0])
        episode_figure(w.grid, labels, plan=first.plan if first is not None else None,
                       start=w.start_xy, goal=w.goal_xy, title=f"BARN {w.id}", robot_radius=0.175, ax=ax)  # fmt: skip
    return fig


def write_outputs(runs: Sequence[BarnRun], out: Path, folder: str | Path | None, worst: int, v_top: float,
                  force: bool = False) -> dict[str, Path]:  # fmt: skip
    """``barn.csv`` (per world and planner), ``barn_challenge.csv`` (the same runs in the challenge's columns),
    ``barn_summary.csv``, ``barn.md`` and ``barn_worst.png``."""
    paths = {k: out / f for k, f in (("csv", "barn.csv"), ("challenge", "barn_challenge.csv"),
                                     ("summary", "barn_summary.csv"), ("md", "barn.md"), ("png", "barn_worst.png"))}  # fmt: skip
    for p in paths.values():
        check_writable(p, force)
    summary = summarise(runs)
    write_text(paths["csv"], to_csv([r.as_dict() for r in runs], ROW_COLUMNS))
    write_text(paths["challenge"], to_csv([challenge_row(r) for r in runs], CHALLENGE_COLUMNS))
    write_text(paths["summary"], to_csv(summary, SUMMARY_COLUMNS))
    md = [
        "# BARN benchmark (closed loop in MuJoCo, QBot 2e)\n",
        f"{len({r.world for r in runs})} BARN worlds. Success = within 1 m of the goal, no collision, under "
        f"100 s. Score = success x T_opt / clip(T, 2 T_opt, 8 T_opt) with T_opt = reference path length / "
        f"{v_top:g} m/s (the QBot 2e's top speed, not the Jackal's 2 m/s of the challenge): a success at "
        f"T <= 2 T_opt scores the 0.5 cap, so QBot scores rarely tell successes apart. The challenge's own "
        f"score (T_opt = reference path length / {JACKAL_TOP_SPEED:g} m/s, the Jackal's top speed) and the mean "
        f"T / T_opt do.\n",
        to_markdown(summary, SUMMARY_COLUMNS),
        f"\nContext, not like-for-like: the BARN challenge's published DWA baseline (Jackal, Gazebo) reaches "
        f"{BARN_DWA_BASELINE_SUCCESS} success.\n",
        f"Worst worlds (lowest Jackal-T_opt score of {runs[0].planner if runs else '-'}): "
        f"{', '.join(str(w) for w in worst_worlds(runs, worst))}; see `barn_worst.png`.\n",
        "## Per world\n",
        to_markdown([r.as_dict() for r in runs], ROW_COLUMNS),
    ]
    write_text(paths["md"], "\n".join(md))
    if runs and worst > 0:
        write_figure(paths["png"], worst_figure(runs, folder, worst))
    else:
        paths.pop("png")
    return paths


def run_barn_command(args: argparse.Namespace, planners: list[str]) -> int:
    """``iaco-dwa bench barn``."""
    from experiments.sweep import ray_address_from

    sets = parse_sets(args.set)
    check_planners(planners, sets)  # an unknown planner ends here, before any output is checked
    for f in ("barn.csv", "barn_challenge.csv", "barn_summary.csv", "barn.md", "barn_worst.png"):
        check_writable(args.out / f, args.force)
    v_top = QBOT_TOP_SPEED if args.v_top is None else args.v_top
    n_worlds = len(load_barn(args.maps))
    total = min(n_worlds, args.limit or n_worlds) * len(planners)
    with episode_progress(total, "BARN", args.quiet) as done:
        runs = run_barn(args.maps, planners, limit=args.limit, workers=args.workers, seed=args.seed,
                        v_top=v_top, params=sets, on_result=done, profile=args.profile,
                        ray_address=ray_address_from(args.ray))  # fmt: skip
    print(to_terminal(summarise(runs), SUMMARY_COLUMNS, title="BARN (closed loop, MuJoCo)"))
    print(
        f"context: the BARN challenge's DWA baseline (Jackal, Gazebo) has {BARN_DWA_BASELINE_SUCCESS} success"
    )
    for path in write_outputs(runs, args.out, args.maps, args.worst, v_top, force=True).values():
        print(f"wrote {path}")
    return 0
