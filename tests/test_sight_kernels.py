"""The compiled line of sight (:class:`iaco_dwa.sight.Sight`) and look-ahead (``SubgoalTracker.target`` given a
:class:`~iaco_dwa.sight.Sight`) answer what the Python they replace answers, bit for bit, on random maps, ends,
clearances and sub-goal paths; compiled ahead of time and by the JIT alike."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from iaco_dwa._sight_kernels import look_ahead, sight
from iaco_dwa.grid import GridMap
from iaco_dwa.hybrid import SubgoalParams, SubgoalTracker
from iaco_dwa.sight import Sight


def _grid(rng: np.random.Generator) -> GridMap:
    h, w = (int(v) for v in rng.integers(5, 40, 2))
    occ = rng.random((h, w)) < float(rng.choice([0.0, 0.03, 0.1, 0.3]))
    return GridMap(occ, resolution=float(rng.choice([0.05, 0.2, 1.0])), origin=tuple(rng.uniform(-3, 3, 2)))


def _ends(rng: np.random.Generator, g: GridMap) -> tuple[np.ndarray, np.ndarray]:
    x0, x1, y0, y1 = g.extent
    lo, hi = np.array([x0 - 0.3, y0 - 0.3]), np.array([x1 + 0.3, y1 + 0.3])
    p = rng.uniform(lo, hi)
    # short segments too, and a point to itself, and ends on cell edges (rounded to the grid)
    q = p + rng.normal(0, 0.3, 2) if rng.random() < 0.3 else rng.uniform(lo, hi)
    if rng.random() < 0.1:
        q = p.copy()
    if rng.random() < 0.2:
        p = np.round(p / g.resolution) * g.resolution
    return p, q


@pytest.mark.parametrize("jit", [False, True])
def test_sight_equals_line_of_sight(
    compiled_kernels: Any, jit: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    if jit:
        monkeypatch.setattr(sight, "_direct", sight.jit())
    rng = np.random.default_rng(3)
    seen = set()
    for k in range(150):
        g = _grid(rng)
        clearance = float(rng.choice([0.0, -0.1, 0.05, 0.175, 0.225, 0.6]))
        s = Sight(g, clearance)
        assert s.kernel is (sight.jit() if jit else compiled_kernels.sight)
        for _ in range(20):
            p, q = _ends(rng, g)
            want = g.line_of_sight(p, q, clearance=clearance)
            assert s(p, q) is want, (k, p, q, clearance)
            assert s(tuple(p), list(q)) is want
            seen.add(want)
    assert seen == {True, False}  # both answers were tested


def _see(g: GridMap, clearance: float) -> Any:
    return lambda p, q: g.line_of_sight(p, q, clearance=clearance)


@pytest.mark.parametrize("reacquire", [False, True])
@pytest.mark.parametrize("jit", [False, True])
def test_compiled_look_ahead_equals_the_python_bisection(
    compiled_kernels: Any, reacquire: bool, jit: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    if jit:
        monkeypatch.setattr(look_ahead, "_direct", look_ahead.jit())
        monkeypatch.setattr(sight, "_direct", sight.jit())
    rng = np.random.default_rng(29 + reacquire)
    bisected = 0  # targets for which the Python asked 3 lines of sight or more (a bisection ran)
    for k in range(60):
        occ = rng.random((30, 30)) < float(rng.choice([0.03, 0.08, 0.15]))
        g = GridMap(occ, resolution=0.2, origin=tuple(np.round(rng.uniform(-1, 1, 2), 1)))
        clearance = float(rng.choice([0.0, 0.2, 0.225]))
        n = int(rng.integers(1, 7))
        wp = rng.uniform(-0.8, 6.8, (n, 2))
        if rng.random() < 0.3:
            wp = np.round(wp, 1)  # points on cell edges
        if n > 2 and rng.random() < 0.2:
            wp[2] = wp[1]  # a leg of length 0
        params = SubgoalParams(lookahead=float(rng.choice([0.5, 1.5, 4.0])), reacquire=reacquire)
        step = float(rng.choice([0.1, 0.03]))
        a, b = SubgoalTracker(wp, params), SubgoalTracker(wp, params)
        s, see = Sight(g, clearance), _see(g, clearance)
        calls = [0]

        def py(p: Any, q: Any, see: Any = see, calls: list[int] = calls) -> bool:
            calls[0] += 1
            return bool(see(p, q))

        for _ in range(30):
            a.index = b.index = int(rng.integers(0, len(a.subgoals)))
            p = (
                rng.uniform(-0.8, 6.8, 2)
                if rng.random() < 0.7
                else a.subgoals[a.index] + rng.normal(0, 0.3, 2)
            )
            got = a.target(p, can_see=s, step=step)
            calls[0] = 0
            want = b.target(p, can_see=py, step=step)
            assert got == want, (k, p, a.index)
            assert all(type(v) is float for v in got)
            bisected += calls[0] >= 3
    assert bisected > 100
