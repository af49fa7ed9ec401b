"""A grid's line of sight for one clearance as a callable (:class:`Sight`), by one compiled call.

The agents ask :meth:`iaco_dwa.grid.GridMap.line_of_sight` the same question with the same map and clearance
many times a control tick (the sub-goal switch, the look-ahead's bisection, the passing and narrow behaviours);
:class:`Sight` holds the map's arrays once and answers each by :func:`iaco_dwa._sight_kernels.sight`, the same
answer bit for bit (``tests/test_sight_kernels.py``). :meth:`iaco_dwa.hybrid.SubgoalTracker.target` given a
:class:`Sight` does its whole look-ahead in one compiled call (:func:`iaco_dwa._sight_kernels.look_ahead`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA
from iaco_dwa.grid import GridMap

__all__ = ["Sight"]


class Sight:
    """``grid.line_of_sight(p, q, clearance=clearance)`` as a function of ``(p, q)`` (world [m]).

    Args:
        grid: The map (its occupancy is read-only: the arrays taken here stay its own).
        clearance: The disc's radius [m] (as :meth:`~iaco_dwa.grid.GridMap.line_of_sight`'s).

    The compiled answer is used for a plain :class:`~iaco_dwa.grid.GridMap` and finite ends; a subclass of
    GridMap, and non-finite ends, are answered by the grid's own ``line_of_sight``.
    """

    __slots__ = ("args", "clearance", "grid", "kernel", "margin")

    def __init__(self, grid: GridMap, clearance: float) -> None:
        self.grid = grid
        self.clearance = clearance
        self.margin = max(clearance, 0.0)  # as line_of_sight's
        x0, x1, y0, y1 = grid.extent
        lo, hi, _ = grid.boundary_boxes()
        geo = np.array([x0, x1, y0, y1, grid.origin[0], grid.origin[1], grid.resolution], dtype=np.float64)
        occ = np.ascontiguousarray(grid.occupancy, dtype=bool)
        #: ``(geo, occ, lo, hi)``: the map as the kernels read it (each of the built dtype and layout)
        self.args: tuple[np.ndarray, ...] = (geo, occ, np.ascontiguousarray(lo), np.ascontiguousarray(hi))
        self.kernel: Callable[..., Any] | None = None
        # a GridMap subclass may answer line_of_sight its own way (keep-out zones, virtual walls): it is asked
        if HAVE_NUMBA and type(grid) is GridMap:
            from iaco_dwa._sight_kernels import sight

            self.kernel = sight.direct()  # every argument made above or a float: no per-call check

    def __call__(self, p: Sequence[float] | np.ndarray, q: Sequence[float] | np.ndarray) -> bool:
        px, py, qx, qy = float(p[0]), float(p[1]), float(q[0]), float(q[1])
        if self.kernel is None or not math.isfinite(px + py + qx + qy):
            # (non-finite ends: line_of_sight's own answer or error; numba's NaN-to-int is undefined)
            return self.grid.line_of_sight(p, q, clearance=self.clearance)
        return bool(self.kernel(px, py, qx, qy, self.margin, *self.args))
