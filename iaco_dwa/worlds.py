"""Worlds of our own design that both the kinematic simulator and the MuJoCo scenarios use.

The Table 4 field (section 4.2): the paper draws its obstacle field only in Figure 11, so this one is ours:
ten pillars of radius 0.3 m between the start (0, 0) and the target (8, 8). Three pairs form gates on and
beside the diagonal; the last three surround the target. ``experiments/table4.py`` describes why fixed
weights struggle in it.
"""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa.grid import GridMap

__all__ = ["TABLE4_GOAL", "TABLE4_PILLARS", "TABLE4_PILLAR_RADIUS", "TABLE4_START", "table4_grid"]

TABLE4_START: tuple[float, float, float] = (0.0, 0.0, math.pi / 2)  # x [m], y [m], yaw [rad] (facing +y)
TABLE4_GOAL: tuple[float, float] = (8.0, 8.0)  # [m]
TABLE4_PILLAR_RADIUS = 0.3  # [m]
#: Pillar centres [m] of our Table 4 field.
TABLE4_PILLARS: tuple[tuple[float, float], ...] = (
    (1.5, 1.5),
    (3.0, 2.2),
    (2.2, 3.0),
    (4.0, 4.0),
    (5.4, 4.6),
    (4.6, 5.4),
    (6.4, 6.4),
    (7.4, 8.6),
    (8.6, 7.4),
    (8.8, 8.8),
)


def table4_grid(resolution: float = 0.05, margin: float = 1.5) -> GridMap:
    """The Table 4 field rasterised: a cell is occupied when its centre lies inside a pillar.

    The map covers the start, the target and every pillar with ``margin`` [m] around them.
    """
    pts = np.array([*TABLE4_PILLARS, TABLE4_START[:2], TABLE4_GOAL])
    lo = np.floor((pts.min(axis=0) - margin) / resolution) * resolution
    hi = np.ceil((pts.max(axis=0) + margin) / resolution) * resolution
    w, h = round((hi[0] - lo[0]) / resolution), round((hi[1] - lo[1]) / resolution)
    g = GridMap(
        np.zeros((h, w), dtype=bool),
        resolution=resolution,
        origin=(float(lo[0]), float(lo[1])),
        name="table4_field",
    )
    rr, cc = np.mgrid[0:h, 0:w]
    centres = g.cell_to_world(np.stack([rr.ravel(), cc.ravel()], axis=1))
    d = np.min(np.hypot(*(centres[:, None, :] - np.array(TABLE4_PILLARS)[None]).transpose(2, 0, 1)), axis=1)
    return g.with_occupancy((d <= TABLE4_PILLAR_RADIUS).reshape(h, w))
