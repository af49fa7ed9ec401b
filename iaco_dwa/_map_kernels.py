"""Compiled loops over the grid's cells (issue 17; beside :mod:`iaco_dwa._kernels`, which is near its size limit).

``on_map`` answers, for every world point of a scan, whether it lies off the grid or in a marked cell: the
numpy code (:func:`sim.agents.perception.on_map` on :meth:`iaco_dwa.grid.GridMap.world_to_cell`) is a dozen
numpy calls on a few hundred points, every control tick; the loop does the same float operations (a
difference, a quotient, ``floor``) on each point, so it gives the same answer for every point (tested,
``tests/test_agent_tick_exact.py``). Compiled ahead of time with the other kernels (:mod:`iaco_dwa.aot`),
else numba's JIT of the same loop.
"""

from __future__ import annotations

import numpy as np

from iaco_dwa._kernels import _jit
from iaco_dwa.aot import Kernel

__all__ = ["on_map"]


def _on_map_py(
    pts: np.ndarray, ox: float, oy: float, res: float, height: int, mapped: np.ndarray, out: np.ndarray
) -> None:
    """``out[i]``: whether the world point ``pts[i]`` lies off the grid (origin ``(ox, oy)`` [m], cells of
    ``res`` [m], ``height`` rows) or in a cell of ``mapped`` ``(H, W)``. The cell by ``world_to_cell``'s
    operations: ``col = floor((x - ox) / res)``, ``row = (height - 1) - floor((y - oy) / res)``, both as
    floats; a float row or column inside the map is a whole number there, the same as its integer."""
    h, w = mapped.shape
    for i in range(pts.shape[0]):
        col = np.floor((pts[i, 0] - ox) / res)
        row = (height - 1) - np.floor((pts[i, 1] - oy) / res)
        if row >= 0 and row < h and col >= 0 and col < w:
            out[i] = mapped[int(row), int(col)]
        else:
            out[i] = True  # off the grid (NaN too, as numpy's cast of NaN to int lands off the grid)


on_map = Kernel("on_map", _jit(_on_map_py))
