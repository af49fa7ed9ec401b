"""Scan points -> planning grid (the paper's mapping steps)."""

from __future__ import annotations

import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from sim.mapping import grid_from_points


def test_outline_of_a_box_lands_on_its_cells() -> None:
    like = GridMap(np.zeros((20, 20), bool), resolution=0.1)
    # the west and south faces of a box [0.8, 1.2] x [0.8, 1.2] m, sampled every 2 cm as a scan would
    t = np.arange(0.8, 1.2001, 0.02)
    pts = np.concatenate([np.stack([np.full_like(t, 0.801), t], 1), np.stack([t, np.full_like(t, 0.801)], 1)])
    g = grid_from_points(pts, like, close_radius=0.0)
    occ = np.argwhere(g.occupancy)
    xy = g.cell_to_world(occ)
    # every occupied cell touches the faces, and every face cell is occupied
    assert set(map(tuple, g.world_to_cell(pts))) == set(map(tuple, occ))
    assert (xy[:, 0] >= 0.8).all() and (xy[:, 1] >= 0.8).all()


def test_closing_bridges_sparse_beams_and_inflation_grows() -> None:
    like = GridMap(np.zeros((30, 30), bool), resolution=0.1)
    t = np.arange(0.5, 2.5, 0.09)  # beams 9 cm apart: gaps between cells without closing
    pts = np.stack([t, np.full_like(t, 1.55)], 1)
    sparse = grid_from_points(pts, like, close_radius=0.0, image_resolution=0.01)
    closed = grid_from_points(pts, like, close_radius=0.06, image_resolution=0.01)
    assert closed.occupancy.sum() >= sparse.occupancy.sum()
    row = closed.world_to_cell((1.0, 1.55))[0]
    assert closed.occupancy[row, 5:25].all()
    fat = grid_from_points(pts, like, inflate_radius=0.2)
    assert fat.occupancy.sum() > closed.occupancy.sum()


def test_bad_parameters_and_empty_scan() -> None:
    like = GridMap(np.zeros((5, 5), bool), resolution=0.1)
    assert not grid_from_points(np.zeros((0, 2)), like).occupancy.any()
    with pytest.raises(ParameterError, match="image_resolution"):
        grid_from_points(np.zeros((0, 2)), like, image_resolution=0.5)
    with pytest.raises(ParameterError, match="close_radius"):
        grid_from_points(np.zeros((0, 2)), like, close_radius=-1)
