"""Benchmark of one DWA control step and one fuzzy weight update (``python -m experiments.bench dwa``).

Scene: the robot at the origin heading +x at 0.3 m/s, turning at 3 deg/s, in a 2 m wide corridor (walls at
y = +/-1 m, x in [-1, 5]) with a 0.6 m box ahead and to the left, centred at (1.2, 0.45) m, 200 obstacle points in all (a range scan's worth),
goal (4, 0). Every candidate set holds admissible and rejected candidates.

Measured: ``DWAPlanner.plan`` (window, candidates, exact arc clearance, critics, choice) at the paper's
resolution (Table 3: 55 candidates) and at 400 candidates (5 speeds x 80 turn rates, PythonRobotics' default
size), each with and without Eq (10); building :class:`Obstacles` from the 200 points; one
:meth:`FuzzyWeights.evaluate` (F1, F2, F3 and the combination); the same three controllers through
``skfuzzy.control``. Medians of repeated timings (``time.perf_counter``); the machine is shared, so the median
of several blocks is reported.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal
from iaco_dwa.dwa import IDWA, DWAParams, DWAPlanner, DWAWeights, Obstacles, RobotState
from iaco_dwa.fuzzy import FuzzyWeights, build_skfuzzy_controllers

TARGETS_US = {"paper": 300.0, "400": 1000.0, "fuzzy": 50.0}


def scene_points() -> np.ndarray:
    """``(200, 2)`` obstacle points of the benchmark corridor [m]."""
    xs = np.linspace(-1.0, 5.0, 75)
    walls = np.concatenate([np.stack([xs, np.full(75, 1.0)], 1), np.stack([xs, np.full(75, -1.0)], 1)])
    side = np.linspace(-0.3, 0.3, 13)
    box = np.concatenate(
        [
            np.stack([np.full(13, 0.9), side + 0.45], 1),
            np.stack([np.full(13, 1.5), side + 0.45], 1),
            np.stack([side + 1.2, np.full(13, 0.15)], 1),
            np.stack([side + 1.2, np.full(13, 0.75)], 1),
        ]
    )
    return np.concatenate([walls, box[:50]])


def _time_us(fn: Callable[[], object], number: int, repeat: int = 7) -> tuple[float, float]:
    """Median and minimum over ``repeat`` blocks of the mean time of one call [us]."""
    fn()
    blocks = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        blocks.append((time.perf_counter() - t0) / number * 1e6)
    return statistics.median(blocks), min(blocks)


def _us(t: tuple[float, float]) -> dict[str, object]:
    return {"us": t[0], "min_us": t[1]}


def main(out: Path) -> None:
    pts = scene_points()
    assert pts.shape == (200, 2)
    obs = Obstacles.from_points(pts)
    state = RobotState(0.0, 0.0, 0.0, 0.3, math.radians(3.0))
    goal = (4.0, 0.0)
    weights = DWAWeights(0.2, 0.1, 0.1)
    paper = DWAParams()
    wide = DWAParams(w_resolution=2 * paper.accel_w * paper.dt / 79)  # 80 turn rates x 5 speeds
    rows: list[dict[str, object]] = []

    for label, params, key in (("paper resolution", paper, "paper"), ("400 candidates", wide, "400")):
        planner = DWAPlanner(params)
        for corr in (False, True):
            d = planner.plan(state, goal, obs, weights, corr)
            n, n_ok = d.candidates.shape[0], int(d.admissible_mask.sum())

            def step(planner: DWAPlanner = planner, corr: bool = corr) -> object:
                return planner.plan(state, goal, obs, weights, corr)

            med, best = _time_us(step, 300)
            rows.append(
                {
                    "what": f"DWA step, {label}, Eq (10) {'on' if corr else 'off'}",
                    "size": f"{n} cand. ({n_ok} admissible), 200 pts",
                    "us": med,
                    "min_us": best,
                    "target_us": TARGETS_US[key],
                }
            )
    idwa = IDWA(paper)
    rows.append(
        {
            "what": "IDWA.command (fuzzy + DWA step), paper resolution",
            "size": "55 cand., 200 pts",
            **_us(_time_us(lambda: idwa.command(state, goal, obs), 300)),
            "target_us": None,
        }
    )
    rows.append(
        {
            "what": "Obstacles.from_points (KD-tree build)",
            "size": "200 pts",
            **_us(_time_us(lambda: Obstacles.from_points(pts), 1000)),
            "target_us": None,
        }
    )
    fw = FuzzyWeights()
    rows.append(
        {
            "what": "fuzzy update F1+F2+F3+combination" + (" (compiled)" if fw._kernel_args else " (numpy)"),
            "size": "3 x 9 rules",
            **_us(_time_us(lambda: fw.evaluate(5.0, 0.6, 0.7), 3000)),
            "target_us": TARGETS_US["fuzzy"],
        }
    )
    sims = build_skfuzzy_controllers(fw)

    calls = iter(range(10**9))

    def skf() -> None:
        gd = 5.0 + 1e-3 * (next(calls) % 1000)  # new inputs every call: skfuzzy caches repeated ones
        f1, f2, f3 = sims["F1"], sims["F2"], sims["F3"]
        f1.input["gd"], f1.input["hd"] = gd, math.degrees(0.6)
        f2.input["gd"], f2.input["od"] = gd, 0.7
        f3.input["hd"], f3.input["od"] = math.degrees(0.6), 0.7
        for s in (f1, f2, f3):
            s.compute()

    rows.append(
        {
            "what": "fuzzy update through skfuzzy.control (3 compute calls)",
            "size": "3 x 9 rules",
            **_us(_time_us(skf, 20, repeat=5)),
            "target_us": None,
        }
    )
    cols = [
        Column("what"),
        Column("size"),
        Column("us", "median [us]", ".1f"),
        Column("min_us", "best block [us]", ".1f"),
        Column("target_us", "target [us]", ".0f"),
    ]
    print(to_terminal(rows, cols, title="bench dwa"))
    write_text(out / "dwa.md", "# bench dwa\n\n" + (__doc__ or "") + "\n" + to_markdown(rows, cols))
