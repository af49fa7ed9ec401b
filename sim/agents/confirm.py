"""Scan hits confirmed before they enter the obstacle memory (:class:`HitConfirmation`): k of the last n scans.

A still obstacle is hit again by the next scans at nearly the same place (the robot moves a few centimetres
per 0.1 s tick, range noise scatters the hits by a few centimetres); a phantom return (speckle, dust, a
reflection: fault ``range_spurious``) lies anywhere along its ray and is not seen there again. A hit is
passed on to the memory only if its cell of ``cell`` [m], or one of the 8 cells around it, held a hit in at
least ``k`` of the last ``n`` scans (this one included). Off (``k = 1``) it passes every hit unchanged.

The remembered hits need no such test again: the memory (:class:`sim.agents.memory.ObstacleMemory`) keeps
them through the sensor's blind zone, and they were confirmed on their way in.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

__all__ = ["HitConfirmation"]

#: One int per cell (as the obstacle memory's keys: maps up to ~100 km at 0.1 m cells).
_ROW = 1_000_003


@dataclass
class HitConfirmation:
    """Pass on only the hits seen (about) where they are in ``k`` of the last ``n`` scans.

    Attributes:
        k: Scans of the last ``n`` that must have hit the cell or a neighbour [-] (1: off).
        n: Scans looked at, this one included [-].
        cell: Cell size of the test [m].
    """

    k: int = 1
    n: int = 1
    cell: float = 0.1  # [m]
    _past: deque[np.ndarray] = field(default_factory=deque, init=False)

    def __post_init__(self) -> None:
        if not (1 <= self.k <= self.n):
            raise ValueError(f"HitConfirmation needs 1 <= k <= n, got k={self.k}, n={self.n}")

    def filter(self, points: np.ndarray) -> np.ndarray:
        """The hits ``(N, 2)`` of this scan (world [m]) that are confirmed, in their order."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if self.k <= 1:
            return pts
        ij = np.floor(pts / self.cell).astype(np.int64)
        keys = ij[:, 0] * _ROW + ij[:, 1]
        seen = np.ones(len(pts), dtype=np.int64)  # this scan
        for near in self._past:  # each past scan's cells and their 8 neighbours, sorted
            if len(near):
                pos = np.minimum(np.searchsorted(near, keys), len(near) - 1)
                seen += near[pos] == keys
        # a cell is next to a past hit exactly when that hit's 3 x 3 block holds the cell, so each scan is kept as
        # its blocks once (one sorted search a past scan instead of 9 membership tests a hit)
        self._past.append(_sorted_unique((keys[:, None] + _AROUND[None, :]).ravel()))
        while len(self._past) > self.n - 1:
            self._past.popleft()
        return pts[seen >= self.k]


def _sorted_unique(keys: np.ndarray) -> np.ndarray:
    """The distinct values of ``keys`` ``(K,)`` int, sorted: ``np.unique(keys)`` by one sort (numpy's unique
    hashes integers first, 4x slower on the ~1600 keys of a scan's blocks)."""
    ordered = np.sort(keys)
    if len(ordered) < 2:
        return ordered
    starts = np.empty(len(ordered), dtype=bool)
    starts[0] = True
    np.not_equal(ordered[1:], ordered[:-1], out=starts[1:])
    return ordered[starts]


_DI = np.array([-1, -1, -1, 0, 0, 0, 1, 1, 1], dtype=np.int64)
_DJ = np.array([-1, 0, 1, -1, 0, 1, -1, 0, 1], dtype=np.int64)
#: The keys' offsets to a cell's 3 x 3 block (key = i * _ROW + j, so (i + di) * _ROW + (j + dj) = key + this).
_AROUND = _DI * _ROW + _DJ
