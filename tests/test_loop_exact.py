"""Issue 17's speed-ups of the closed loop give the same numbers as the code they replace, bit for bit: the
on-the-map test of the moving-obstacle tracker (one compiled loop against the numpy cells), the wheel
set-points from a body velocity (plain floats against numpy)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from iaco_dwa._map_kernels import _on_map_py
from iaco_dwa._map_kernels import on_map as on_map_kernel
from iaco_dwa.grid import GridMap
from sim.agents.perception import _on_map_numpy, mapped_occupancy, on_map
from sim.control import WheelPID, diff_drive_inverse


def _grids(rng: np.random.Generator) -> list[GridMap]:
    out = []
    for res, origin in ((0.05, (-1.3, 0.7)), (1.0, (0.0, 0.0)), (0.1, (2.05, -3.15)), (0.25, (-0.1, -0.1))):
        occ = rng.random((int(rng.integers(3, 40)), int(rng.integers(3, 40)))) < 0.2
        out.append(GridMap(occ, res, origin))
    return out


def _points(rng: np.random.Generator, g: GridMap) -> np.ndarray:
    """Points over and around the grid, a third of them on cell edges (where floor's rounding decides)."""
    (x0, x1), (y0, y1) = (
        (g.origin[0], g.origin[0] + g.width * g.resolution),
        (g.origin[1], g.origin[1] + g.height * g.resolution),
    )
    n = 600
    pts = np.column_stack([rng.uniform(x0 - 1, x1 + 1, n), rng.uniform(y0 - 1, y1 + 1, n)])
    edge = rng.random(n) < 0.35
    pts[edge, 0] = g.origin[0] + rng.integers(-2, g.width + 2, int(edge.sum())) * g.resolution
    pts[edge, 1] = g.origin[1] + rng.integers(-2, g.height + 2, int(edge.sum())) * g.resolution
    return pts


def test_on_map_kernel_equals_the_numpy_cells() -> None:
    rng = np.random.default_rng(7)
    for g in _grids(rng):
        for margin in (0.0, 0.1, 0.3):
            mapped = mapped_occupancy(g, margin)
            pts = _points(rng, g)
            want = _on_map_numpy(g, mapped, pts)
            assert np.array_equal(on_map(g, mapped, pts), want)
            out = np.empty(len(pts), dtype=bool)
            _on_map_py(
                pts, float(g.origin[0]), float(g.origin[1]), float(g.resolution), g.height, mapped, out
            )
            assert np.array_equal(out, want)  # the plain loop (what numba compiles) too
            assert np.array_equal(on_map(g, mapped, pts[::2]), _on_map_numpy(g, mapped, pts[::2]))  # a view
    assert on_map(g, mapped, np.zeros((0, 2))).shape == (0,)


def test_compiled_on_map_equals_the_jit(compiled_kernels: Any) -> None:
    rng = np.random.default_rng(8)
    for g in _grids(rng):
        mapped, pts = mapped_occupancy(g, 0.1), _points(rng, g)
        a, b = np.empty(len(pts), dtype=bool), np.empty(len(pts), dtype=bool)
        args = (pts, float(g.origin[0]), float(g.origin[1]), float(g.resolution), g.height, mapped)
        compiled_kernels.on_map(*args, a)
        on_map_kernel.jit()(*args, b)
        assert np.array_equal(a, b)


def _numpy_set_target(pid: WheelPID, v: float, w: float) -> list[float]:
    """The set-points as :meth:`WheelPID.set_target` computed them in numpy (before issue 17's change)."""
    wheels = np.array(diff_drive_inverse(v, w, pid.params))
    peak = float(np.max(np.abs(wheels)))
    lim = pid.params.max_wheel_speed
    if peak > lim:
        wheels *= lim / peak
    return [float(wheels[0]), float(wheels[1])]


@pytest.mark.parametrize("scale", [0.1, 1.0, 10.0])
def test_set_target_equals_the_numpy_set_points(scale: float) -> None:
    from sim.episode import _setup
    from sim.scenarios import get_scenario

    sc = get_scenario("carton_room")
    s = _setup(sc, sc.planner, 0, None)
    s.env.reset()
    pid = s.task.wheels
    rng = np.random.default_rng(9)
    for v, w in [(0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), *rng.normal(0, scale, (500, 2)).tolist()]:
        pid.set_target(v, w)
        got = pid.native_state()[0]
        want = _numpy_set_target(pid, v, w)
        assert np.array(got).tobytes() == np.array(want).tobytes()


def test_rtf_report_says_whether_each_target_is_met() -> None:
    from experiments.bench.bench_rtf import verdict

    split = [{"part": "tick_total", "native": 1.5, "native_log": 2.0}, {"part": "agent", "native": 0.6, "native_log": 0.6},
             {"part": "log", "native": 0.0, "native_log": 0.3}]  # fmt: skip
    lines = verdict({"cpu": 0.61, "cpu_log": 0.42}, {"cpu": 0.72, "tick_ms": 0.55}, split)
    assert "0.610, target 0.6: met" in lines[0] and "0.420, target 0.5: not met" in lines[1]
    assert "0.720" in lines[2] and "above 0.6" in lines[2]
    assert "agent takes 0.600 ms" in lines[3] and "logging 0.300 ms" in lines[3]
    low = verdict({"cpu": 0.2, "cpu_log": 0.1}, {"cpu": 0.55, "tick_ms": 0.7}, split)
    assert "not met" in low[0] and "below 0.6" in low[2]
