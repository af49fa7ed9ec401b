"""Benchmark of robustness: faults during a run, and moving obstacles.

1. Faults (sim/faults.py) in the carton room, time limit 40 s, 20 seeded runs each: range noise 5 cm with
   30 % dropout; a dead 90 deg sector ahead from t = 2 s; wheel slip (friction 0.05) on a 0.9 x 2 m patch
   across the way; torque limit cut to 20 % at t = 3 s; a 15 N push for 0.3 s at t = 5 s in direction
   ``2 pi seed / 20``; a stalled wheel (left on even seeds, right on odd) at t = 5 s. Rate reached,
   collisions, other outcomes, mean time, and the longest episode against the limit.
2. Moving obstacles (sim/moving.py): the crossing and overtaking scenarios of the carton room and the
   corridor with the obstacle at 0.2, 0.35 and 0.5 m/s, 5 seeds each (seed k also starts every obstacle
   0.5 k s later): collision rate and rate reached; the
   head-on scenarios the same way, and again with the walker setting off 2.5 s and 5 s later
   (``moving.start_delay``: the robot meets it further down the corridor, where it stood in the walker's line
   before :class:`sim.agents.passing.KeepSide`); the squeeze scenario (no way out) once. A collision where
   the robot was not closing in (stood still, backed away or moved across) while the (scripted, never
   yielding) obstacle ran into it is counted as a collision all the same, and also in the column "of them
   robot not closing in" (:func:`sim.moving.moving_contact`).
   ``IACO_DWA_ROBUST_SEED0=5`` runs the moving rows on seeds 5..9 instead of 0..4.

Run: ``python -m experiments.bench robust`` (part of ``make bench``); writes ``runs/bench/robust.md``. Two
worker processes.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import time
from pathlib import Path
from typing import Any

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal

RUNS = 20
FAULT_LIMIT = 40.0  # [s]
SPEEDS = (0.2, 0.35, 0.5)  # [m/s]
MOVING_SEEDS = 5
#: Head-on walkers also set off this much later [s] (``moving.start_delay``, on top of the seeds' 0.5 s steps).
HEADON_DELAYS = (2.5, 5.0)

FAULTS: dict[str, Any] = {
    "none": lambda k: {},
    "range noise + dropout": lambda k: {"fault.range_noise": 0.05, "fault.range_dropout": 0.3},
    "dead sector": lambda k: {"fault.dead_width": math.radians(90.0), "fault.dead_from": 2.0},
    "wheel slip": lambda k: {"fault.slip_patches": [[0.3, -0.5, 1.2, 1.5]], "fault.slip_friction": 0.05},
    "torque cut": lambda k: {"fault.torque_cut_at": 3.0, "fault.torque_cut_factor": 0.2},
    "push": lambda k: {
        "fault.push_at": 5.0,
        "fault.push_force": 15.0,
        "fault.push_direction": 2 * math.pi * k / RUNS,
    },
    "stalled wheel": lambda k: {
        "fault.stall_wheel": "left" if k % 2 == 0 else "right",
        "fault.stall_at": 5.0,
    },
}


def _fault_run(job: tuple[str, int]) -> dict[str, Any]:
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    name, seed = job
    s = get_scenario("carton_room")
    s = s.with_(params=FAULTS[name](seed), time_limit=FAULT_LIMIT)
    r = run_episode(s, seed=seed)
    return {"fault": name, "seed": seed, "outcome": r.outcome, "time": r.time, "wall": r.wall_time}


def _moving_run(job: tuple[str, float, int] | tuple[str, float, int, float]) -> dict[str, Any]:
    from sim.episode import run_episode
    from sim.scenarios import moving_scenario

    name, speed, seed = job[:3]
    delay = float(job[3]) if len(job) > 3 else 0.0
    s = moving_scenario(name, speed)
    # the obstacles are scripted, the planner nearly deterministic: seeds shift the obstacles' start times
    obs = [[*o[:6], o[6] + 0.5 * seed] for o in s.params.get("moving.obstacles", ())]
    extra = {"moving.start_delay": delay} if delay else {}
    s = s.with_(params={**s.params, "moving.obstacles": obs, **extra})
    r = run_episode(s, seed=seed)
    still = r.contact is not None and r.contact.robot_not_closing  # who moved into whom, from the episode
    return {"scenario": name, "speed": speed, "delay": delay, "seed": seed, "outcome": r.outcome,
            "time": r.time, "limit": s.time_limit, "wall": r.wall_time, "still_hit": still}  # fmt: skip


def _summarise(rows: list[dict[str, Any]], key: tuple[str, ...], limit: float | None) -> list[dict[str, Any]]:
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in key), []).append(r)
    out = []
    for k, rs in groups.items():
        n = len(rs)
        reached = [r for r in rs if r["outcome"] == "reached"]
        others = sorted({r["outcome"] for r in rs} - {"reached", "collision"})
        lim = limit if limit is not None else rs[0]["limit"]
        out.append({
            **dict(zip(key, k, strict=True)),
            "runs": n,
            "reached": f"{len(reached)}/{n}",
            "collisions": f"{sum(r['outcome'] == 'collision' for r in rs)}/{n}",
            "still_hit": sum(bool(r.get("still_hit")) for r in rs),
            "other": ", ".join(f"{o} {sum(r['outcome'] == o for r in rs)}" for o in others) or "-",
            "mean_time": sum(r["time"] for r in reached) / len(reached) if reached else None,
            "max_time": max(r["time"] for r in rs),
            "limit": lim,
            "within": all(r["time"] <= lim + 1e-6 for r in rs),
        })  # fmt: skip
    return out


def main(out: Path) -> None:
    t0 = time.perf_counter()
    ctx = mp.get_context("spawn")
    fault_jobs = [(name, k) for name in FAULTS for k in range(RUNS)]
    moving_names = ["carton_crossing", "carton_overtaking", "corridor_crossing", "corridor_overtaking",
                    "carton_headon", "corridor_headon"]  # fmt: skip
    seed0 = int(os.environ.get("IACO_DWA_ROBUST_SEED0", "0"))
    moving_jobs: list[tuple[str, float, int] | tuple[str, float, int, float]] = [
        (n, v, k) for n in moving_names for v in SPEEDS for k in range(seed0, seed0 + MOVING_SEEDS)
    ]
    moving_jobs += [
        (n, v, k, d) for n in ("carton_headon", "corridor_headon") for d in HEADON_DELAYS for v in SPEEDS
        for k in range(seed0, seed0 + MOVING_SEEDS)
    ]  # fmt: skip
    moving_jobs += [("corridor_squeeze", 0.5, 0)]
    with ctx.Pool(2) as pool:
        fault_rows = pool.map(_fault_run, fault_jobs, chunksize=4)
        moving_rows = pool.map(_moving_run, moving_jobs, chunksize=3)
    wall = time.perf_counter() - t0

    fcols = [
        Column("fault"), Column("runs"), Column("reached"), Column("collisions"), Column("other"),
        Column("mean_time", "mean time reached [s]", ".1f"), Column("max_time", "longest [s]", ".1f"),
        Column("limit", "limit [s]", ".0f"), Column("within", "all within limit"),
    ]  # fmt: skip
    mcols = [
        Column("scenario"), Column("speed", "obstacle [m/s]", ".2f"), Column("delay", "start delay [s]", ".1f"),
        Column("runs"), Column("reached"),
        Column("collisions"), Column("still_hit", "of them robot not closing in"), Column("other"),
        Column("mean_time", "mean time reached [s]", ".1f"),
        Column("max_time", "longest [s]", ".1f"), Column("limit", "limit [s]", ".0f"),
        Column("within", "all within limit"),
    ]  # fmt: skip
    ftab = _summarise(fault_rows, ("fault",), FAULT_LIMIT)
    mtab = _summarise(moving_rows, ("scenario", "delay", "speed"), None)
    target = [r for r in mtab if r["scenario"].endswith(("crossing", "overtaking"))]
    n_target = sum(r["runs"] for r in target)
    n_coll = sum(int(r["collisions"].split("/")[0]) for r in target)
    title_f = f"Faults in the carton room ({RUNS} seeds each, time limit {FAULT_LIMIT:g} s)"
    title_m = f"Moving obstacles ({MOVING_SEEDS} seeds per speed: {seed0}..{seed0 + MOVING_SEEDS - 1})"
    note = (f"Crossing and overtaking, all speeds up to 0.5 m/s: {n_coll} collisions in {n_target} runs. "
            f"Wall time {wall:.0f} s with 2 worker processes.")  # fmt: skip
    print(to_terminal(ftab, fcols, title=title_f))
    print(to_terminal(mtab, mcols, title="\n" + title_m))
    print("\n" + note)
    text = "\n\n".join([
        "# Robustness benchmark (`python -m experiments.bench robust`)", f"## {title_f}", to_markdown(ftab, fcols),
        f"## {title_m}", to_markdown(mtab, mcols), note,
    ]) + "\n"  # fmt: skip
    write_text(out / "robust.md", text)
