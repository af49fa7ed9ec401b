"""Closed-loop episodes: real-time factor, and where the time of one control tick goes.

* Real-time factor (simulated / wall-clock seconds) of whole episodes without video, for the carton room and
  the other registered scenarios, with and without the MCAP log; the median of three runs each.
* Video: frames per second of an episode recorded at 20 fps from the top camera (640x480, EGL).
* A per-tick breakdown on the carton room: physics (50 MuJoCo steps with the wheel PID), range scan, fuzzy
  weights, DWA step, the agent's other work (sub-goals, obstacle memory), logging. Measured by wrapping the
  real functions with timers for one run (the wrappers add about 1 us a call).
"""

from __future__ import annotations

import statistics
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal
from sim.scenarios import get_scenario

SCENARIOS = ("carton_room", "u_trap", "table4_field", "table5")


def _rtf(name: str, log_dir: Path | None, repeats: int = 3) -> dict[str, Any]:
    from sim.episode import run_episode

    s = get_scenario(name)
    rtfs, walls = [], []
    r = None
    for k in range(repeats):
        log = None if log_dir is None else log_dir / f"{name}_{k}.mcap"
        r = run_episode(s, log=log)
        rtfs.append(r.real_time_factor)
        walls.append(r.wall_time)
    assert r is not None
    return {
        "scenario": name,
        "log": "yes" if log_dir is not None else "no",
        "outcome": r.outcome,
        "sim_s": r.time,
        "wall_s": statistics.median(walls),
        "rtf": statistics.median(rtfs),
    }


@contextmanager
def _timed(
    owner: Any, attr: str, bucket: str, acc: dict[str, float], calls: dict[str, int]
) -> Iterator[None]:
    original = getattr(owner, attr)

    def wrapper(*a: Any, **kw: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return original(*a, **kw)
        finally:
            acc[bucket] += time.perf_counter() - t0
            calls[bucket] += 1

    setattr(owner, attr, wrapper)
    try:
        yield
    finally:
        setattr(owner, attr, original)


def _breakdown(log_dir: Path) -> tuple[list[dict[str, Any]], int, float]:
    from experiments.cli.cmd_run import run_and_report  # noqa: F401  (same import cost as the CLI)
    from iaco_dwa.dwa import DWAPlanner
    from iaco_dwa.fuzzy import FuzzyWeights
    from sim import agents, episode, log, sensors

    acc: dict[str, float] = defaultdict(float)
    calls: dict[str, int] = defaultdict(int)
    wraps: list[tuple[Any, str, str]] = [
        (episode.NavigationPhysics, "step", "physics (50 steps + PID)"),
        (sensors.RangeScanner, "scan", "range scan (180 rays)"),
        (FuzzyWeights, "evaluate", "fuzzy weights (F1-F3)"),
        (DWAPlanner, "plan", "DWA step (window, rollout, critics)"),
        (agents.IdwaAgent, "act", "agent total"),
        (log.EpisodeLog, "pose", "logging"),
        (log.EpisodeLog, "scan", "logging"),
        (log.EpisodeLog, "trajectories", "logging"),
        (log.EpisodeLog, "weights", "logging"),
        (log.EpisodeLog, "event", "logging"),
    ]
    s = get_scenario("carton_room")
    stack = [_timed(o, a, b, acc, calls) for o, a, b in wraps]
    for cm in stack:
        cm.__enter__()
    try:
        t0 = time.perf_counter()
        r = episode.run_episode(s, log=log_dir / "breakdown.mcap")
        wall = time.perf_counter() - t0
    finally:
        for cm in reversed(stack):
            cm.__exit__(None, None, None)
    ticks = r.trajectory.shape[0] - 1
    agent_other = (
        acc["agent total"] - acc["fuzzy weights (F1-F3)"] - acc["DWA step (window, rollout, critics)"]
    )
    rows = []
    for bucket in (
        "physics (50 steps + PID)",
        "range scan (180 rays)",
        "fuzzy weights (F1-F3)",
        "DWA step (window, rollout, critics)",
    ):
        rows.append({"part": bucket, "ms_per_tick": 1e3 * acc[bucket] / ticks})
    rows.append({"part": "agent: sub-goals, memory, look-ahead", "ms_per_tick": 1e3 * agent_other / ticks})
    rows.append({"part": "logging (MCAP)", "ms_per_tick": 1e3 * acc["logging"] / ticks})
    known = sum(x["ms_per_tick"] for x in rows)
    rows.append({"part": "the rest (dm_control, metrics, loop)", "ms_per_tick": 1e3 * wall / ticks - known})
    rows.append({"part": "total", "ms_per_tick": 1e3 * wall / ticks})
    return rows, ticks, r.time / wall


def _video_fps(out: Path) -> dict[str, Any]:
    from sim.episode import run_episode

    s = get_scenario("carton_room")
    r = run_episode(s, video=out / "bench.mp4")
    frames = round(r.time * 20.0)
    return {
        "frames": frames,
        "wall_s": r.wall_time,
        "fps": frames / r.wall_time,
        "video": r.video_path or r.video_error,
        "rendered": r.video_path is not None,
    }


def main(out: Path, runner: Callable[..., Any] | None = None) -> None:
    logs = out / "episode_logs"
    logs.mkdir(parents=True, exist_ok=True)
    from sim.episode import run_episode

    run_episode(get_scenario("u_trap"))  # warm up imports and numba caches
    rows = [_rtf(n, None) for n in SCENARIOS] + [_rtf("carton_room", logs)]
    cols = [
        Column("scenario"),
        Column("log"),
        Column("outcome"),
        Column("sim_s", "simulated [s]", ".1f"),
        Column("wall_s", "wall [s]", ".2f"),
        Column("rtf", "real-time factor", ".1f"),
    ]
    print(to_terminal(rows, cols, title="Real-time factor (median of 3, no video)"))
    br, ticks, rtf = _breakdown(logs)
    bcols = [Column("part"), Column("ms_per_tick", "ms per tick", ".3f")]
    print(
        to_terminal(
            br, bcols, title=f"\nPer-tick breakdown, carton room with MCAP log ({ticks} ticks, RTF {rtf:.1f})"
        )
    )
    v = _video_fps(out)
    if v["rendered"]:
        video = f"{v['frames']} frames (640x480, 20 fps, EGL on the CPU) in {v['wall_s']:.2f} s: {v['fps']:.1f} frames/s."
    else:  # no frame was rendered: there is no rate to report
        video = f"not measured: {v['video']}"
    print(f"\nvideo: {video}")
    md = [
        "# Closed-loop episodes\n",
        "Command: `python -m experiments.bench episode`.\n",
        "## Real-time factor (median of 3, no video)\n",
        to_markdown(rows, cols),
        f"## Per-tick breakdown, carton room with MCAP log ({ticks} ticks, RTF {rtf:.1f})\n",
        to_markdown(br, bcols),
        "## Video\n",
        video + "\n",
    ]
    write_text(out / "episode.md", "\n".join(md))
