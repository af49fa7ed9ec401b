"""The 8-connected move graph over the free cells of a grid, shared by the ant colonies and A*.

Moves (``shared/benchmarks/README.md``): straight step 1 cell, diagonal step sqrt(2) cells. With
``corner_cutting=False`` (the default everywhere) a diagonal move is allowed only if both orthogonal cells
it passes are free; with ``corner_cutting=True`` only the target cell must be free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from iaco_dwa._kernels import reach
from iaco_dwa.grid import Cell, GridMap

__all__ = ["MOVES", "STEP", "GridGraph"]

#: The 8 moves as ``(d_row, d_col)``: N, E, S, W, then NE, SE, SW, NW (row 0 is north).
MOVES = np.array([(-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1)], dtype=np.int64)
#: Length of each move [cells].
STEP = np.array([1.0, 1.0, 1.0, 1.0, math.sqrt(2), math.sqrt(2), math.sqrt(2), math.sqrt(2)])


@dataclass(frozen=True, eq=False)
class GridGraph:
    """Free cells numbered row-major, with a neighbour table.

    Attributes:
        grid: The map.
        corner_cutting: Whether a diagonal move may pass an occupied orthogonal cell.
        index: ``(H, W)`` int64, node number of each free cell, -1 on occupied cells.
        cells: ``(N, 2)`` int64 ``(row, col)`` of each node.
        nbr: ``(N, 8)`` int32, the node reached by each move of :data:`MOVES`, -1 where the move is illegal.
    """

    grid: GridMap
    corner_cutting: bool
    index: np.ndarray
    cells: np.ndarray
    nbr: np.ndarray

    @classmethod
    def build(cls, grid: GridMap, corner_cutting: bool = False) -> GridGraph:
        """Build the neighbour table with numpy (no Python loop over cells)."""
        free = ~grid.occupancy
        h, w = grid.shape
        index = np.full((h, w), -1, dtype=np.int64)
        rr, cc = np.nonzero(free)
        index[rr, cc] = np.arange(rr.size)
        pad = np.full((h + 2, w + 2), False)
        pad[1:-1, 1:-1] = free
        pidx = np.full((h + 2, w + 2), -1, dtype=np.int64)
        pidx[1:-1, 1:-1] = index
        nbr = np.full((rr.size, 8), -1, dtype=np.int32)
        for k, (dr, dc) in enumerate(MOVES):
            tr, tc = rr + 1 + dr, cc + 1 + dc
            ok = pad[tr, tc]
            if dr != 0 and dc != 0 and not corner_cutting:
                ok &= pad[rr + 1 + dr, cc + 1] & pad[rr + 1, cc + 1 + dc]
            nbr[:, k] = np.where(ok, pidx[tr, tc], -1)
        cells = np.stack([rr, cc], axis=1).astype(np.int64)
        return cls(grid, bool(corner_cutting), index, cells, nbr)

    @property
    def n(self) -> int:
        """Number of free cells (nodes)."""
        return int(self.cells.shape[0])

    def node(self, cell: Cell) -> int:
        """Node number of a free cell (-1 if occupied)."""
        return int(self.index[cell[0], cell[1]])

    def reachable(self, source: int) -> np.ndarray:
        """``(N,)`` bool: nodes reachable from ``source`` by legal moves (a breadth-first search:
        :func:`iaco_dwa._kernels.reach`)."""
        out = np.zeros(self.n, dtype=bool)
        reach(self.nbr, source, out, np.empty(self.n, dtype=np.int64))
        return out
