"""A behaviour fingerprint: a fixed set of episodes, one line each with a hash of the whole trajectory.

``python -m experiments.fingerprint [--quick] > before.txt``, change the code, run it again and ``diff``: a
refactor that changes no behaviour gives identical lines (every registered scenario with iaco-dwa, carton_room
and u_trap with the other built-in planners, the moving scenes at 0.2 and 0.5 m/s, the faults of the robustness
bench, BARN worlds with three planners; 85 episodes, 53 with ``--quick``). Each line: kind, scenario, planner or
speed, seed, outcome, time, driven length, and the first 16 hex digits of SHA-1 over the trajectory, commands,
weights and plan. Two worker processes.
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import sys
from typing import Any

import numpy as np

__all__ = ["fingerprint_jobs", "fingerprint_line", "main"]

Job = tuple[str, Any, Any, int]


def fingerprint_jobs(quick: bool = False) -> list[Job]:
    """The episodes of the fingerprint, as ``(kind, name, planner or speed, seed)``."""
    from sim.scenarios import scenario_names

    seeds = (0,) if quick else (0, 1)
    jobs: list[Job] = [("scn", n, "iaco-dwa", 0) for n in scenario_names()]
    jobs += [
        ("scn", n, p, 0)
        for n in ("carton_room", "u_trap")
        for p in ("astar-dwa", "iaco-pid", "dwa", "dwa-fixed")
    ]
    moving = ("carton_crossing", "corridor_crossing", "carton_headon", "corridor_headon", "carton_overtaking",
              "corridor_overtaking", "corridor_squeeze")  # fmt: skip
    jobs += [("mov", n, sp, sd) for n in moving for sp in (0.2, 0.5) for sd in seeds]
    faults = ("range noise + dropout", "dead sector", "wheel slip", "torque cut", "push", "stalled wheel")
    jobs += [("fault", f, 0, k) for f in faults for k in seeds]
    barn = (0, 30, 138, 192) if quick else (0, 30, 78, 138, 192, 228, 258, 294)
    jobs += [("barn", w, p, 0) for w in barn for p in ("iaco-dwa", "astar-dwa", "dwa-fixed")]
    return jobs


def _scenario(job: Job) -> tuple[Any, str | None]:
    from sim.scenarios import barn_scenario, get_scenario, moving_scenario

    kind, a, b, seed = job
    if kind == "scn":
        return get_scenario(a), b
    if kind == "mov":
        s = moving_scenario(a, b)
        obs = [[*o[:6], o[6] + 0.5 * seed] for o in s.params.get("moving.obstacles", ())]
        return s.with_(params={**s.params, "moving.obstacles": obs}), None
    if kind == "fault":
        from experiments.bench import bench_robust as br

        return get_scenario("carton_room").with_(params=br.FAULTS[a](seed), time_limit=br.FAULT_LIMIT), None
    from iaco_dwa.benchmarks import load_barn

    (world,) = [x for x in load_barn() if x.id == a]
    return barn_scenario(world, planner=b), b


def fingerprint_line(job: Job) -> str:
    """Run one episode of the fingerprint and return its line."""
    from sim.episode import run_episode

    kind, a, b, seed = job
    scenario, planner = _scenario(job)
    r = run_episode(scenario, planner=planner, seed=seed)
    h = hashlib.sha1()
    for arr in (r.trajectory, r.commands, r.weights, r.plan):
        h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
    return (f"{kind:5s} {a!s:22s} {b!s:10s} {seed} {r.outcome:9s} t={r.time:.2f} L={r.path_length:.4f} "
            f"{h.hexdigest()[:16]}")  # fmt: skip


def main(argv: list[str]) -> int:
    with mp.get_context("spawn").Pool(2) as pool:
        for line in pool.imap(fingerprint_line, fingerprint_jobs("--quick" in argv)):
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
