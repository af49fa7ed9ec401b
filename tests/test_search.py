"""A* and the any-angle optimum: known optima, corner rule, and their order."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iaco_dwa.benchmarks import CLASSIC_GOAL, CLASSIC_START, classic_20x20
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.search import AnyAngleParams, AStarParams, anyangle_plan, astar_plan


def test_classic_map_astar_optima() -> None:
    g = classic_20x20()
    r = astar_plan(g, CLASSIC_START, CLASSIC_GOAL)
    assert r.grid_length == pytest.approx(28 + 7 * math.sqrt(2), abs=1e-9)
    assert round(r.grid_length, 4) == 37.8995
    rc = astar_plan(g, CLASSIC_START, CLASSIC_GOAL, AStarParams(corner_cutting=True))
    assert rc.grid_length == pytest.approx(16 + 13 * math.sqrt(2), abs=1e-9)
    assert round(rc.grid_length, 4) == 34.3848
    assert r.iterations == 0 and r.best_per_iteration.size == 0 and r.lost_ants == 0


def test_astar_open_and_corner_rule() -> None:
    g = GridMap.from_strings(["...", "...", "..."])
    r = astar_plan(g, (0, 0), (2, 2))
    assert r.cells.tolist() == [[0, 0], [1, 1], [2, 2]] and r.turns == 0
    gap = GridMap.from_strings([".@", "@."])
    assert not astar_plan(gap, (0, 0), (1, 1)).success
    assert astar_plan(gap, (0, 0), (1, 1), AStarParams(True)).grid_length == pytest.approx(math.sqrt(2))


def test_anyangle_straight_when_in_sight() -> None:
    g = GridMap.from_strings(["....", "....", "...."])
    r = anyangle_plan(g, (0, 0), (2, 3))
    assert r.cells.tolist() == [[0, 0], [2, 3]]
    assert r.length == pytest.approx(math.hypot(2, 3), abs=1e-12)


def test_anyangle_goes_round_a_wall_with_clearance() -> None:
    # wall in column 1, rows 0-1: the way from (0,0) to (0,2) passes row 2
    g = GridMap.from_strings([".@.", ".@.", "..."])
    r = anyangle_plan(g, (0, 0), (0, 2))
    assert r.cells.tolist() == [[0, 0], [2, 0], [2, 2], [0, 2]]
    assert r.length == pytest.approx(6.0, abs=1e-12)
    assert g.path_clearance(r.waypoints) >= 0.175
    # a radius too large for the 1 m corridor closes it
    big = anyangle_plan(g, (0, 0), (0, 2), AnyAngleParams(robot_radius=0.6))
    assert not big.success


def test_anyangle_refuses_huge_maps() -> None:
    g = GridMap(np.zeros((10, 10), bool))
    with pytest.raises(ParameterError, match="max_nodes"):
        anyangle_plan(g, (0, 0), (9, 9), AnyAngleParams(max_nodes=50))


@settings(max_examples=40)
@given(st.integers(3, 7), st.integers(3, 7), st.data())
def test_anyangle_never_longer_than_astar(h: int, w: int, data: st.DataObject) -> None:
    occ = np.array(data.draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)
    occ &= np.array(data.draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)
    occ[0, 0] = occ[h - 1, w - 1] = False
    g = GridMap(occ)
    a = astar_plan(g, (0, 0), (h - 1, w - 1))
    v = anyangle_plan(g, (0, 0), (h - 1, w - 1))
    assert v.success == a.success  # with 1 m cells every legal grid step keeps 0.175 m clear
    if a.success:
        assert v.length <= a.grid_length + 1e-9
        assert v.length >= math.hypot(h - 1, w - 1) - 1e-9
        assert g.path_clearance(v.waypoints) >= 0.175 - 1e-9
