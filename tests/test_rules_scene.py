"""The box merger's choice of the orientation with fewer rectangles, on a shape where the two differ."""

from __future__ import annotations

import numpy as np

from sim.scene import occupied_rectangles

#: Rows: runs (1,2), (0,2), (0,1) -> 3 rectangles along the rows; columns: rows 1..2 and 0..1 -> 2 along columns.
STAIR = np.array([[0, 1], [1, 1], [1, 0]], dtype=bool)


def test_merger_takes_the_columns_when_they_give_fewer_boxes() -> None:
    # column 0 (rows 1..2), then column 1 (rows 0..1), in the order the column pass finds them
    assert occupied_rectangles(STAIR).tolist() == [[1, 0, 3, 1], [0, 1, 2, 2]]


def test_merger_takes_the_rows_when_they_give_fewer_boxes() -> None:
    # the transpose: row 0 (cols 1..2), row 1 (cols 0..1); the columns would need 3
    assert occupied_rectangles(STAIR.T).tolist() == [[0, 1, 1, 3], [1, 0, 2, 2]]


def test_merger_on_a_tie_keeps_the_rows() -> None:
    # a plus sign: 3 boxes either way; along the rows the middle row is one full-width box
    plus = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)
    assert occupied_rectangles(plus).tolist() == [[0, 1, 1, 2], [1, 0, 2, 3], [2, 1, 3, 2]]
