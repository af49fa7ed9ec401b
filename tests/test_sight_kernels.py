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


class _KeepOut(GridMap):
    """A user's map with a virtual wall: no line of sight crosses x in [1.9, 2.1] (not in the occupancy)."""

    def line_of_sight(self, p: Any, q: Any, clearance: float = 0.0) -> bool:
        if min(p[0], q[0]) <= 2.1 and max(p[0], q[0]) >= 1.9:
            return False
        return super().line_of_sight(p, q, clearance=clearance)


def test_a_gridmap_subclass_and_a_sight_subclass_are_asked() -> None:
    """Review s10 F1/F2: the compiled answer is only for a plain GridMap and for Sight itself; a subclass of
    either answers by its own method, in ``update`` and in ``target`` alike."""
    occ = np.zeros((20, 40), dtype=bool)
    keep_out = _KeepOut(occ, resolution=0.1)
    assert not keep_out.line_of_sight((1.0, 1.0), (3.0, 1.0))
    assert Sight(keep_out, 0.0).kernel is None
    assert not Sight(keep_out, 0.0)((1.0, 1.0), (3.0, 1.0))  # the subclass's rule, not the occupancy's
    assert Sight(GridMap(occ, resolution=0.1), 0.0)((1.0, 1.0), (3.0, 1.0))

    class Strict(Sight):
        def __call__(self, p: Any, q: Any) -> bool:
            return bool(max(p[0], q[0]) < 1.5)

    plain = GridMap(occ, resolution=0.1)
    params = SubgoalParams(lookahead=1.5, reacquire=False)
    strict = Strict(plain, 0.0)
    as_lambda = lambda p, q: bool(max(p[0], q[0]) < 1.5)  # noqa: E731
    wp = np.array([[0.5, 0.5], [1.2, 0.5], [3.5, 0.5]])
    got = SubgoalTracker(wp, params).target((1.0, 0.5), can_see=strict)
    want = SubgoalTracker(wp, params).target((1.0, 0.5), can_see=as_lambda)
    assert got == want and got[0] < 1.5


def test_non_finite_ends_take_line_of_sights_answer() -> None:
    """Review s10 F5: a NaN end is line_of_sight's to decide (it raises for a NaN y), not numba's undefined cast."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[10:30, 10:30] = True
    g = GridMap(occ, resolution=0.1)
    see = Sight(g, 0.05)
    nan = float("nan")
    for p, q in (((2.0, nan), (1.0, 1.0)), ((0.5, nan), (3.5, 3.5)), ((1.0, 1.0), (2.0, nan))):
        try:
            want: object = g.line_of_sight(p, q, clearance=0.05)
        except ValueError as e:
            want = type(e)
        try:
            got: object = see(p, q)
        except ValueError as e:
            got = type(e)
        assert got == want
    assert see((0.2, float("inf")), (0.5, 0.5)) == g.line_of_sight(
        (0.2, float("inf")), (0.5, 0.5), clearance=0.05
    )


def test_the_tracker_keeps_its_own_copy_of_the_waypoints() -> None:
    """Review s10 F6: the caches are keyed on the sub-goals' identity, so the caller's array changed in place
    must not change the tracker's answers (before, a new position mixed the changed first leg with the cached
    tail)."""
    wp = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    tracker = SubgoalTracker(wp)
    fresh = SubgoalTracker(wp.copy())
    assert tracker.remaining((0.0, 0.0)) == fresh.remaining((0.0, 0.0))
    wp[1] = (0.0, 5.0)
    assert tracker.remaining((0.0, 0.0)) == fresh.remaining((0.0, 0.0))
    assert tracker.remaining((0.5, 0.0)) == fresh.remaining((0.5, 0.0))
