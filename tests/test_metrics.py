"""Path metrics on hand-made polylines."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iaco_dwa.grid import GridMap
from iaco_dwa.metrics import (
    count_turns,
    grid_path_length,
    key_cells,
    max_turn_angle,
    min_clearance,
    path_length,
    turning_angles,
)


def test_length() -> None:
    assert path_length([[0, 0], [3, 4], [3, 10]]) == 11.0
    assert path_length([[1, 1]]) == 0.0
    assert grid_path_length([[0, 0], [1, 1], [1, 2]], resolution=0.5) == pytest.approx(
        0.5 * (math.sqrt(2) + 1)
    )


def test_turns_and_angles() -> None:
    pts = [[0, 0], [1, 0], [2, 0], [2, 1], [3, 2]]
    np.testing.assert_allclose(turning_angles(pts), [0.0, math.pi / 2, math.pi / 4], atol=1e-12)
    assert count_turns(pts) == 2
    assert count_turns(pts, tol=math.pi / 3) == 1
    assert max_turn_angle(pts) == pytest.approx(math.pi / 2)
    assert count_turns([[0, 0], [1, 0], [1, 0], [2, 0]]) == 0  # a repeated point is no turn
    assert max_turn_angle([[0, 0], [1, 0], [0, 0]]) == pytest.approx(math.pi)
    assert max_turn_angle([[0, 0], [1, 1]]) == 0.0


def test_min_clearance_exact() -> None:
    g = GridMap.from_strings(["...", ".@.", "..."])  # block at x in [1,2], y in [1,2]
    assert min_clearance(g, [[0.5, 2.5], [2.5, 2.5]]) == pytest.approx(0.5)
    assert min_clearance(g, [[0.2, 0.5], [0.2, 2.5]]) == pytest.approx(0.2)  # the map edge is a wall
    assert min_clearance(g, [[0.5, 0.5], [2.5, 2.5]]) == 0.0


def test_key_cells() -> None:
    c = [[0, 0], [0, 1], [0, 2], [1, 3], [2, 4], [3, 4]]
    assert key_cells(c).tolist() == [[0, 0], [0, 2], [2, 4], [3, 4]]
    assert key_cells([[1, 1]]).tolist() == [[1, 1]]
