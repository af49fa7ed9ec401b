"""DynaBARN benchmark: closed-loop episodes in MuJoCo among moving cylinders, by the benchmark's trial rules.

Each world (:func:`iaco_dwa.benchmarks.load_dynabarn`) becomes a scenario (:func:`sim.dynabarn.dynabarn_scenario`):
an open 20 x 20 m arena, 5-18 cylinders (radius 0.5 m) on keyframed looping paths (Catmull-Rom), the QBot 2e
starting 1 m outside the open side facing in, the goal 19 m across. Rules of a trial (the benchmark's trial
runner, ``shared/benchmarks/README.md``):

- the clock starts when the robot has moved 0.1 m from its start;
- success = within 1.0 m of the goal, no contact, within 100 s of the clock;
- any contact with a wall or a cylinder is a collision (``hit_at_start`` before the clock starts);
- ``score = success * T_opt / clip(T, 2 T_opt, 8 T_opt)`` with ``T_opt = 20 m / 2 m/s = 10 s`` (at most 0.5),
  as published (the Jackal's 2 m/s; the QBot's 0.7 m/s cannot reach 0.5).

An episode that ends ``stuck`` early counts as ``timeout`` (the benchmark would run on to its limit). Agent: the
default robot profile (:data:`sim.profiles.DEFAULT_PROFILE`; before issue 14 the ``moving`` profile, i.e.
:data:`sim.scenarios.MOVING_PARAMS`) plus :data:`sim.dynabarn.DYNABARN_PARAMS` (the QBot's real limits,
0.7 m/s; the profile tracks clusters up to 1.2 m wide). ``time_scale`` F slows every obstacle to F times its
speed (waypoint times divided by F): 0.7 puts the QBot's 0.7 m/s against obstacles as the Jackal's 1.0 m/s
met them. Collisions are split into those where the robot was closing in and those where a cylinder ran into
a robot that was not (:func:`sim.moving.moving_contact`), and those with a wall.

Nav2's published results (DWB and MPPI on a Jackal at 1.0 m/s, 3 trials a world, ``nav2_results.csv``) stand
beside ours per world; they are at the published obstacle speeds (time scale 1).
"""

from __future__ import annotations

import argparse
import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.bench.progress import episode_progress
from experiments.io import check_writable, write_figure, write_text
from experiments.tables import Column, to_csv, to_markdown, to_terminal
from iaco_dwa.benchmarks import DynaBarnWorld, benchmarks_dir, load_dynabarn
from iaco_dwa.errors import ParameterError

__all__ = [
    "T_OPT_S",
    "DynaBarnRun",
    "check_time_scales",
    "dynabarn_score",
    "nav2_results",
    "parse_time_scales",
    "run_dynabarn",
    "scales_summary",
    "summarise",
    "trial_status",
]

#: The benchmark's optimal time: 20 m at 2 m/s [s].
T_OPT_S = 10.0
#: The clock starts at this much motion from the start [m].
CLOCK_START_M = 0.1
DEFAULT_PLANNERS: tuple[str, ...] = ("iaco-dwa", "astar-dwa")
FILES = ("dynabarn.csv", "dynabarn_summary.csv", "dynabarn.md", "dynabarn_worst.png")


def dynabarn_score(success: bool, t: float, t_opt: float = T_OPT_S) -> float:
    """``success * T_opt / clip(T, 2 T_opt, 8 T_opt)`` (0 for a failure), times in seconds."""
    return t_opt / float(np.clip(t, 2.0 * t_opt, 8.0 * t_opt)) if success else 0.0


def trial_status(outcome: str, trajectory: np.ndarray, timeout_s: float) -> tuple[str, float]:
    """The benchmark's status (``succeeded``, ``collided``, ``hit_at_start``, ``timeout``) and the trial time
    [s] from the clock's start (0.1 m of motion) of an episode with ``outcome`` and ``trajectory`` ``(N, 6)``."""
    tr = np.asarray(trajectory, dtype=float)
    moved = np.hypot(tr[:, 1] - tr[0, 1], tr[:, 2] - tr[0, 2]) >= CLOCK_START_M
    t_end = float(tr[-1, 0])
    t0 = float(tr[int(np.argmax(moved)), 0]) if moved.any() else math.inf
    t = max(0.0, t_end - t0) if math.isfinite(t0) else 0.0
    if outcome == "collision":
        return ("collided" if math.isfinite(t0) and t_end >= t0 else "hit_at_start"), t
    if outcome == "reached" and t <= timeout_s:
        return "succeeded", t
    return "timeout", min(t, timeout_s) if math.isfinite(t0) else timeout_s


@dataclass(frozen=True, eq=False)
class DynaBarnRun:
    """One planner on one DynaBARN world.

    Attributes:
        world: World id.
        planner: Agent name.
        time_scale: Obstacle speed factor (1: as published).
        outcome: Our episode outcome (``reached``, ``collision``, ``timeout``, ``stuck``, ``no_path``).
        status: The benchmark's status (:func:`trial_status`).
        contact: ``robot_closing``, ``robot_not_closing`` (a cylinder ran into it), ``wall`` or ``""``.
        time_s: Trial time from the clock's start [s].
        score: The benchmark's score [-].
        final_xy: Where the robot ended [m].
        min_clearance_m: Smallest robot-obstacle distance [m] (walls and cylinders).
        wall_s: Wall-clock time of the episode [s].
        trajectory: ``(N, 3)`` t [s], x, y [m] of the driven path.
    """

    world: int
    planner: str
    time_scale: float
    outcome: str
    status: str
    contact: str
    time_s: float
    score: float
    final_xy: tuple[float, float]
    min_clearance_m: float
    wall_s: float
    trajectory: np.ndarray

    @property
    def success(self) -> bool:
        return self.status == "succeeded"

    def as_dict(self) -> dict[str, object]:
        return {
            "world": self.world, "planner": self.planner, "time_scale": self.time_scale, "outcome": self.outcome,
            "status": self.status, "contact": self.contact, "time_s": round(self.time_s, 2),
            "score": round(self.score, 4), "final_x": round(self.final_xy[0], 3),
            "final_y": round(self.final_xy[1], 3), "min_clearance_m": round(self.min_clearance_m, 3),
            "wall_s": round(self.wall_s, 1),
        }  # fmt: skip


_WORLDS: dict[str, dict[int, DynaBarnWorld]] = {}


def _world(folder: str, wid: int) -> DynaBarnWorld:
    if folder not in _WORLDS:
        _WORLDS[folder] = {w.id: w for w in load_dynabarn(folder)}
    return _WORLDS[folder][wid]


def _contact_kind(r: Any) -> str:
    if r.outcome != "collision":
        return ""
    if r.contact is None:
        return "wall"
    return "robot_not_closing" if r.contact.robot_not_closing else "robot_closing"


def _job(job: tuple[str, int, str, int, float, tuple[tuple[str, Any], ...]]) -> DynaBarnRun:
    """Run one episode (a top-level function, so a spawned worker can import it)."""
    from sim.dynabarn import dynabarn_scenario
    from sim.episode import run_episode

    folder, wid, planner, seed, scale, params = job
    world = _world(folder, wid)
    sc = dynabarn_scenario(world, time_scale=scale, planner=planner)
    if params:
        sc = sc.with_(params={**dict(sc.params), **dict(params)})
    r = run_episode(sc, seed=seed)
    status, t = trial_status(r.outcome, r.trajectory, world.timeout_s)
    ok = status == "succeeded"
    end = (float(r.trajectory[-1, 1]), float(r.trajectory[-1, 2]))
    return DynaBarnRun(wid, planner, scale, r.outcome, status, _contact_kind(r), t, dynabarn_score(ok, t), end,
                       r.min_clearance, r.wall_time, r.trajectory[:, :3].copy())  # fmt: skip


def run_dynabarn(
    folder: str | Path | None = None,
    planners: Sequence[str] = DEFAULT_PLANNERS,
    limit: int | None = None,
    workers: int = 1,
    seed: int = 0,
    time_scale: float | Sequence[float] = 1.0,
    params: dict[str, Any] | None = None,
    on_result: Callable[[DynaBarnRun], None] | None = None,
) -> list[DynaBarnRun]:
    """Every (time scale, world, planner) episode, on ``workers`` spawned processes (one pool for all of them);
    results sorted by time scale (in the order given), world, planner.

    Raises:
        ParameterError: for a bad ``workers``, ``limit`` or ``time_scale``; ScenarioError for an unknown planner.
    """
    from experiments.bench.runner import check_run, run_jobs

    check_run(planners, params, workers, limit)
    scales = check_time_scales((time_scale,) if isinstance(time_scale, int | float) else tuple(time_scale))
    base = str(Path(folder) if folder is not None else benchmarks_dir() / "dynabarn")
    worlds = load_dynabarn(base)[:limit]
    pt = tuple(sorted((params or {}).items()))
    jobs = [(base, w.id, p, seed, s, pt) for s in scales for w in worlds for p in planners]
    runs: list[DynaBarnRun] = run_jobs(_job, jobs, workers, None, on_result)
    order = {p: k for k, p in enumerate(planners)}
    at = {s: k for k, s in enumerate(scales)}
    return sorted(runs, key=lambda r: (at[r.time_scale], r.world, order[r.planner]))


#: At most this many time scales in one run (each is a whole benchmark).
MAX_TIME_SCALES = 8
#: The largest time scale [-]: obstacles 10 x their published speeds (up to 19 m/s) are no longer the benchmark.
MAX_TIME_SCALE = 10.0


def check_time_scales(scales: Sequence[float]) -> tuple[float, ...]:
    """``scales`` as floats, each in (0, :data:`MAX_TIME_SCALE`], none twice, at most :data:`MAX_TIME_SCALES`.

    Raises:
        ParameterError: naming ``--time-scale`` and the bad value.
    """
    out = tuple(float(s) for s in scales)
    if not out or len(out) > MAX_TIME_SCALES:
        raise ParameterError(f"--time-scale takes 1 to {MAX_TIME_SCALES} factors, got {len(out)}")
    for s in out:
        if not (math.isfinite(s) and 0.0 < s <= MAX_TIME_SCALE):
            raise ParameterError(
                f"--time-scale must be a positive factor of at most {MAX_TIME_SCALE:g}, got {s:g}"
            )
    if len(set(out)) < len(out):
        raise ParameterError(f"--time-scale lists a factor twice: {','.join(f'{s:g}' for s in out)}")
    return out


def parse_time_scales(text: str) -> tuple[float, ...]:
    """``--time-scale`` as given on the command line: one factor or a comma-separated list (``0.65,0.7,0.75``)."""
    try:
        values = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise ParameterError(
            f"--time-scale must be a number or a comma-separated list of numbers, got {text!r}"
        ) from None
    return check_time_scales(values)


def nav2_results(folder: str | Path | None = None) -> dict[tuple[int, str], list[dict[str, str]]]:
    """``nav2_results.csv``: the published trials by ``(world id, planner)`` (empty when the file is missing)."""
    base = Path(folder) if folder is not None else benchmarks_dir() / "dynabarn"
    path = base / "nav2_results.csv"
    out: dict[tuple[int, str], list[dict[str, str]]] = {}
    if not path.is_file():
        return out
    with path.open(encoding="utf-8", newline="") as f:
        for row in csv.DictReader(f):
            wid = int(row["world"].rsplit("_", 1)[1])
            out.setdefault((wid, row["planner"]), []).append(row)
    return out


SUMMARY_COLUMNS = [
    Column("planner"),
    Column("time_scale", "time scale"),
    Column("runs"),
    Column("success", "success", ".3f"),
    Column("collided", "collided", ".3f"),
    Column("robot_closing", "collided, robot closing in", "d"),
    Column("robot_not_closing", "collided, cylinder ran into robot", "d"),
    Column("wall", "collided with a wall", "d"),
    Column("timeout", "timeout", ".3f"),
    Column("mean_time_s", "mean time [s] (successes)", ".1f"),
    Column("mean_score", "mean score", ".4f"),
]
ROW_COLUMNS = [Column(k) for k in ("world", "planner", "time_scale", "outcome", "status", "contact", "time_s",
                                   "score", "final_x", "final_y", "min_clearance_m", "wall_s", "nav2_dwb",
                                   "nav2_mppi", "nav2_dwb_score", "nav2_mppi_score")]  # fmt: skip


def summarise(runs: Sequence[DynaBarnRun], nav2: dict[tuple[int, str], list[dict[str, str]]] | None = None
              ) -> list[dict[str, object]]:  # fmt: skip
    """Per planner: the status rates, the collisions by kind, mean time of the successes, mean score; then
    Nav2's published DWB and MPPI on the same worlds (time scale 1)."""
    out: list[dict[str, object]] = []
    for p in dict.fromkeys(r.planner for r in runs):
        sel = [r for r in runs if r.planner == p]
        n = len(sel)
        ok = [r.time_s for r in sel if r.success]
        out.append({
            "planner": p, "time_scale": sel[0].time_scale, "runs": n, "success": sum(r.success for r in sel) / n,
            "collided": sum(r.status in ("collided", "hit_at_start") for r in sel) / n,
            **{k: sum(r.contact == k for r in sel) for k in ("robot_closing", "robot_not_closing", "wall")},
            "timeout": sum(r.status == "timeout" for r in sel) / n,
            "mean_time_s": float(np.mean(ok)) if ok else math.nan,
            "mean_score": float(np.mean([r.score for r in sel])),
        })  # fmt: skip
    ids = {r.world for r in runs}
    for p in ("dwb", "mppi"):
        rows = [row for (w, q), rs in (nav2 or {}).items() if q == p and w in ids for row in rs]
        if rows:
            ok = [float(r["time_s"]) for r in rows if r["status"] == "succeeded"]
            out.append({
                "planner": f"nav2 {p} (published)", "time_scale": 1.0, "runs": len(rows),
                "success": len(ok) / len(rows),
                "collided": sum(r["status"] in ("collided", "hit_at_start") for r in rows) / len(rows),
                "robot_closing": "", "robot_not_closing": "", "wall": "",
                "timeout": sum(r["status"] == "timeout" for r in rows) / len(rows),
                "mean_time_s": float(np.mean(ok)) if ok else math.nan,
                "mean_score": float(np.mean([float(r["score"]) for r in rows])),
            })  # fmt: skip
    return out


def per_world_rows(runs: Sequence[DynaBarnRun], nav2: dict[tuple[int, str], list[dict[str, str]]]
                   ) -> list[dict[str, object]]:  # fmt: skip
    """Our runs with Nav2's published DWB and MPPI beside each (``successes/trials`` and mean score)."""
    out: list[dict[str, object]] = []
    for r in runs:
        row = r.as_dict()
        for p in ("dwb", "mppi"):
            trials = nav2.get((r.world, p), [])
            wins = sum(t["status"] == "succeeded" for t in trials)
            row[f"nav2_{p}"] = f"{wins}/{len(trials)}" if trials else ""
            score = np.mean([float(t["score"]) for t in trials]) if trials else math.nan
            row[f"nav2_{p}_score"] = round(float(score), 4)
        out.append(row)
    return out


def worst_worlds(runs: Sequence[DynaBarnRun], n: int) -> list[int]:
    """The ``n`` worlds with the lowest score of the first planner, ties by the shortest trial, then by id."""
    first = runs[0].planner if runs else ""
    sel = sorted(
        (r for r in runs if r.planner == first), key=lambda r: (r.score, r.success, r.time_s, r.world)
    )
    return [r.world for r in sel[:n]]


def _draw_traces(ax: Any, world: DynaBarnWorld, scale: float, t_end: float) -> None:
    """Each cylinder's trace over ``[0, t_end]`` (thin, purple) and its disc at ``t_end``."""
    from matplotlib.patches import Circle

    from sim.dynabarn import keyframed_tables
    from sim.keyframes import parse_keyframed

    ts = np.arange(0.0, t_end + 1e-9, 0.1)
    for mv in parse_keyframed(keyframed_tables(world, scale)):
        xy = np.array([mv.position(float(t)) for t in ts])
        jumps = np.flatnonzero(np.hypot(*np.diff(xy, axis=0).T) > 1.0) + 1  # the loop's jump back: no line
        xy = np.insert(xy, jumps, np.nan, axis=0)
        ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:purple", lw=0.5, alpha=0.4, zorder=3)
        ax.add_patch(Circle(mv.position(t_end), mv.radius, color="tab:purple", alpha=0.5, zorder=4))


def worst_figure(runs: Sequence[DynaBarnRun], folder: str | Path | None, n: int) -> Any:
    """A grid of the ``n`` worst worlds: walls, every planner's driven path, the cylinders' traces up to the
    first planner's end and their discs there."""
    from experiments.figures import episode_figure
    from experiments.plots import new_axes

    worlds = {w.id: w for w in load_dynabarn(folder)}
    ids = worst_worlds(runs, n)
    cols = min(len(ids), 3) or 1
    rows = max(1, math.ceil(len(ids) / cols))
    fig, axes = new_axes(cols, rows, size=5.0)
    planners = list(dict.fromkeys(r.planner for r in runs))
    for k, ax in enumerate(axes.flat):
        if k >= len(ids):
            ax.set_axis_off()
            continue
        w = worlds[ids[k]]
        sel = {r.planner: r for r in runs if r.world == w.id}
        labels = [(f"{p}: {sel[p].status}", sel[p].trajectory[:, 1:3]) for p in planners if p in sel]
        first = sel[planners[0]]
        title = f"DynaBARN {w.id} (obstacles x{first.time_scale:g})"
        episode_figure(w.grid(0.25), labels, start=w.start[:2], goal=w.goal, title=title, robot_radius=0.175,
                       ax=ax)  # fmt: skip
        _draw_traces(ax, w, first.time_scale, float(first.trajectory[-1, 0]))
    return fig


def variant_text(scale: float) -> str:
    """Which variant a result is, in words."""
    if scale == 1.0:
        return "obstacles at their published speeds (time scale 1)"
    return f"obstacles slowed to {scale:g} x their published speeds (time scale {scale:g})"


def write_outputs(runs: Sequence[DynaBarnRun], out: Path, folder: str | Path | None, worst: int,
                  params: dict[str, Any], force: bool = False) -> dict[str, Path]:  # fmt: skip
    """``dynabarn.csv`` (per world and planner, Nav2 beside), ``dynabarn_summary.csv``, ``dynabarn.md`` and
    ``dynabarn_worst.png``."""
    paths = {k: out / f for k, f in zip(("csv", "summary", "md", "png"), FILES, strict=True)}
    for p in paths.values():
        check_writable(p, force)
    from sim.profiles import DEFAULT_PROFILE

    nav2 = nav2_results(folder)
    summary = summarise(runs, nav2)
    rows = per_world_rows(runs, nav2)
    scale = runs[0].time_scale if runs else 1.0
    write_text(paths["csv"], to_csv(rows, ROW_COLUMNS))
    write_text(paths["summary"], to_csv(summary, SUMMARY_COLUMNS))
    extra = ", ".join(f"`{k} = {v!r}`" for k, v in sorted(params.items())) or "none"
    md = [
        f"# DynaBARN benchmark (closed loop in MuJoCo, QBot 2e): {variant_text(scale)}\n",
        f"{len({r.world for r in runs})} DynaBARN worlds, {variant_text(scale)}. The benchmark's rules: clock "
        f"from {CLOCK_START_M} m of motion, success within 1 m of the goal without contact within 100 s, any "
        f"contact a collision; score = success x T_opt / clip(T, 2 T_opt, 8 T_opt), T_opt = {T_OPT_S:g} s "
        "(at most 0.5; at the QBot's 0.7 m/s the 20 m take at least 28.6 s, a score of at most 0.35).\n",
        f"Agent: the default robot profile `{DEFAULT_PROFILE}` + `DYNABARN_PARAMS` (sim/dynabarn.py: the QBot's real limits "
        f"0.7 m/s, 0.5 m/s^2, 180 deg/s, 3.5 rad/s^2); --set overrides: {extra}.\n",
        "Nav2's rows are the published trials (Jackal at 1.0 m/s, 3 trials a world, obstacles at their "
        "published speeds), not re-run here.\n",
        to_markdown(summary, SUMMARY_COLUMNS),
        f"\nWorst worlds (lowest score of {runs[0].planner if runs else '-'}): "
        f"{', '.join(str(w) for w in worst_worlds(runs, worst))}; see `dynabarn_worst.png`.\n",
        "## Per world\n",
        to_markdown(rows, ROW_COLUMNS),
    ]
    write_text(paths["md"], "\n".join(md))
    if runs and worst > 0:
        write_figure(paths["png"], worst_figure(runs, folder, worst))
    else:
        paths.pop("png")
    return paths


SCALES_FILES = ("dynabarn_scales.csv", "dynabarn_scales.md")


def scale_folder(out: Path, scale: float) -> Path:
    """Where one time scale's outputs go in a run of several: ``OUT/x0.7``."""
    return out / f"x{scale:g}"


def scales_summary(runs: Sequence[DynaBarnRun], scales: Sequence[float],
                   nav2: dict[tuple[int, str], list[dict[str, str]]] | None = None) -> list[dict[str, object]]:  # fmt: skip
    """Per planner: a summary row per time scale, then one over all the scales' runs together (time scale
    ``all``: success and timeout rates of all runs, collisions summed); then Nav2's published rows."""
    out: list[dict[str, object]] = []
    for p in dict.fromkeys(r.planner for r in runs):
        mine = [r for r in runs if r.planner == p]
        for sc in scales:
            out += summarise([r for r in mine if r.time_scale == sc])
        both = summarise(mine)[0]
        both["time_scale"] = "all"
        out.append(both)
    return out + summarise(runs, nav2)[len(dict.fromkeys(r.planner for r in runs)) :]


def _several_scales(args: argparse.Namespace, planners: list[str], scales: tuple[float, ...],
                    params: dict[str, Any]) -> int:  # fmt: skip
    """``iaco-dwa bench dynabarn --time-scale A,B,...``: every scale's outputs in ``OUT/xA``, ..., and the
    scales side by side in ``OUT/dynabarn_scales.{csv,md}``."""
    for sc in scales:
        for f in FILES:
            check_writable(scale_folder(args.out, sc) / f, args.force)
    for f in SCALES_FILES:
        check_writable(args.out / f, args.force)
    n_worlds = len(load_dynabarn(args.maps))
    total = min(n_worlds, args.limit or n_worlds) * len(planners) * len(scales)
    label = ",".join(f"{sc:g}" for sc in scales)
    with episode_progress(total, f"DynaBARN x{label}", args.quiet) as done:
        runs = run_dynabarn(args.maps, planners, limit=args.limit, workers=args.workers, seed=args.seed,
                            time_scale=scales, params=params, on_result=done)  # fmt: skip
    nav2 = nav2_results(args.maps)
    table = scales_summary(runs, scales, nav2)
    title = f"DynaBARN (closed loop, MuJoCo): obstacles at time scales {label} (1: as published), and all together"
    print(to_terminal(table, SUMMARY_COLUMNS, title=title))
    written: list[Path] = []
    for sc in scales:
        sel = [r for r in runs if r.time_scale == sc]
        written += write_outputs(
            sel, scale_folder(args.out, sc), args.maps, args.worst, params, force=True
        ).values()
    csv_path, md_path = (args.out / f for f in SCALES_FILES)
    write_text(csv_path, to_csv(table, SUMMARY_COLUMNS))
    md = [
        f"# DynaBARN benchmark at several obstacle speeds: time scales {label}\n",
        f"{len({r.world for r in runs})} DynaBARN worlds at each of the time scales {label} (obstacles slowed "
        "to that factor of their published speeds; 1 = as published), with the rules, agent and files of a "
        "single-scale run in each `x<scale>/` folder. The `all` row counts every run of all the scales.\n",
        "Why several: DynaBARN's cylinders move the same way on every seed, so a run is one draw of its "
        "worlds, and small differences in how the robot meets the cylinders decide whole worlds; neighbouring "
        "scales are other draws of the same difficulty. Judge a change by them together (the `all` row), not "
        "by one figure.\n",
        "Nav2's rows are the published trials (Jackal at 1.0 m/s, 3 trials a world, obstacles at their "
        "published speeds), not re-run here.\n",
        to_markdown(table, SUMMARY_COLUMNS),
    ]
    write_text(md_path, "\n".join(md))
    for path in [*written, csv_path, md_path]:
        print(f"wrote {path}")
    return 0


def run_dynabarn_command(args: argparse.Namespace, planners: list[str]) -> int:
    """``iaco-dwa bench dynabarn``; ``--time-scale A,B,...`` runs every scale (:func:`_several_scales`)."""
    from experiments.bench.barn import parse_sets

    scales = parse_time_scales(args.time_scale)
    params = parse_sets(args.set)
    if len(scales) > 1:
        return _several_scales(args, planners, scales, params)
    scale = scales[0]
    for f in FILES:
        check_writable(args.out / f, args.force)
    n_worlds = len(load_dynabarn(args.maps))
    total = min(n_worlds, args.limit or n_worlds) * len(planners)
    with episode_progress(total, f"DynaBARN x{scale:g}", args.quiet) as done:
        runs = run_dynabarn(args.maps, planners, limit=args.limit, workers=args.workers, seed=args.seed,
                            time_scale=scale, params=params, on_result=done)  # fmt: skip
    title = f"DynaBARN (closed loop, MuJoCo): {variant_text(scale)}"
    print(to_terminal(summarise(runs, nav2_results(args.maps)), SUMMARY_COLUMNS, title=title))
    for path in write_outputs(runs, args.out, args.maps, args.worst, params, force=True).values():
        print(f"wrote {path}")
    return 0
