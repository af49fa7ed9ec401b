"""Key-node optimisation: the paper's steps by hand, the greedy and shortest variants, clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import GridGraph
from iaco_dwa.metrics import grid_path_length, path_length
from iaco_dwa.search import astar
from iaco_dwa.smoothing import METHODS, optimise_path, segments_clearance

RING = GridMap.from_strings(["...", ".@.", "..."])
AROUND = np.array([[0, 0], [0, 1], [0, 2], [1, 2], [2, 2]])


def test_paper_steps_by_hand() -> None:
    # anchor S=(0,0) sees (0,2) but not (1,2) (the segment cuts the centre block): (0,2) and (1,2) become
    # key nodes, (1,2) the new anchor, which sees T
    wp = optimise_path(RING, AROUND, 0.175, "paper")
    np.testing.assert_array_equal(RING.world_to_cell(wp), [[0, 0], [0, 2], [1, 2], [2, 2]])
    assert path_length(wp) == pytest.approx(4.0)


def test_greedy_drops_the_redundant_key_node() -> None:
    wp = optimise_path(RING, AROUND, 0.175, "greedy")
    np.testing.assert_array_equal(RING.world_to_cell(wp), [[0, 0], [0, 2], [2, 2]])
    wp = optimise_path(RING, AROUND, 0.175, "shortest")
    np.testing.assert_array_equal(RING.world_to_cell(wp), [[0, 0], [0, 2], [2, 2]])


@pytest.mark.parametrize("method", METHODS)
def test_open_map_becomes_a_straight_line(method: str) -> None:
    g = GridMap(np.zeros((5, 5), bool))
    cells = np.array([[0, 0], [0, 1], [0, 2], [0, 3], [0, 4], [1, 4], [2, 4], [3, 4], [4, 4]])
    wp = optimise_path(g, cells, 0.175, method)
    assert len(wp) == 2 and path_length(wp) == pytest.approx(4 * math.sqrt(2))


def test_segments_clearance_matches_grid() -> None:
    rng = np.random.default_rng(1)
    g = GridMap(rng.random((6, 7)) < 0.3, resolution=0.5, origin=(1.0, -2.0))
    p = rng.uniform([1.0, -2.0], [4.5, 1.0], size=(60, 2))
    q = rng.uniform([1.0, -2.0], [4.5, 1.0], size=(60, 2))
    q[:5] = p[:5]  # degenerate segments too
    got = segments_clearance(g, p, q)
    want = [g.segment_clearance(a, b) for a, b in zip(p, q, strict=True)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


@settings(max_examples=40)
@given(st.integers(3, 8), st.integers(3, 8), st.data())
def test_optimised_paths_clear_and_never_longer(h: int, w: int, data: st.DataObject) -> None:
    occ = np.array(data.draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)
    occ &= np.array(data.draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)
    occ[0, 0] = occ[h - 1, w - 1] = False
    g = GridMap(occ)
    graph = GridGraph.build(g)
    nodes, _ = astar(graph, graph.node((0, 0)), graph.node((h - 1, w - 1)))
    if not nodes.size:
        return
    cells = graph.cells[nodes]
    lens = {}
    for m in METHODS:
        wp = optimise_path(g, cells, 0.175, m)
        assert tuple(g.world_to_cell(wp[0])) == (0, 0) and tuple(g.world_to_cell(wp[-1])) == (h - 1, w - 1)
        assert g.path_clearance(wp) >= 0.175
        lens[m] = path_length(wp)
        assert lens[m] <= grid_path_length(cells) + 1e-9
    assert lens["shortest"] <= lens["greedy"] + 1e-9 <= lens["paper"] + 2e-9
