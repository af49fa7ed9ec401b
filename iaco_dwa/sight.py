"""A grid's line of sight for one clearance as a callable (:class:`Sight`), by one compiled call.

The agents ask :meth:`iaco_dwa.grid.GridMap.line_of_sight` the same question with the same map and clearance
many times a control tick (the sub-goal switch, the look-ahead's bisection, the passing and narrow behaviours);
:class:`Sight` holds the map's arrays once and answers each by :func:`iaco_dwa._sight_kernels.sight`, the same
answer bit for bit (``tests/test_sight_kernels.py``). :meth:`iaco_dwa.hybrid.SubgoalTracker.target` given a
:class:`Sight` does its whole look-ahead in one compiled call (:func:`iaco_dwa._sight_kernels.look_ahead`).
"""

from __future__ import annotations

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
        if HAVE_NUMBA:
            from iaco_dwa._sight_kernels import sight

            self.kernel = sight.direct()  # every argument made above or a float: no per-call check

    def __call__(self, p: Sequence[float] | np.ndarray, q: Sequence[float] | np.ndarray) -> bool:
        if self.kernel is None:
            return self.grid.line_of_sight(p, q, clearance=self.clearance)
        return bool(self.kernel(float(p[0]), float(p[1]), float(q[0]), float(q[1]), self.margin, *self.args))
