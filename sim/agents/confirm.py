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

from dataclasses import dataclass, field

import numpy as np

from iaco_dwa._dwa_kernels import confirm_hash
from iaco_dwa._kernels import HAVE_NUMBA

__all__ = ["HitConfirmation"]

#: One int per cell (as the obstacle memory's keys: maps up to ~100 km at 0.1 m cells).
_ROW = 1_000_003
#: Hits this many cells or more from the origin (and NaN, inf) are never confirmed nor kept: their keys would
#: overflow int64 (``2**43 * _ROW`` is just below ``2**63``), and a cell index of a float beyond ``2**63`` is not
#: defined at all (numpy and the compiled count made different ones: review s9 F2). No map is that large.
_FAR_CELLS = float(2**43)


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
    # the last n - 1 scans' blocks (see filter), each a row's first _lens[s] keys, distinct (sorted without numba),
    # written in turn (_head: the next row, the oldest)
    _ring: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int64), init=False)
    _lens: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64), init=False)
    _head: int = field(default=0, init=False)
    # with numba (decided at the first scan): every row's keys (in no order) are also indexed by a hash set, a row
    # of _tables (a power of two long), and the compiled count looks them up (iaco_dwa._dwa_kernels.confirm_hash)
    _hashed: bool | None = field(default=None, init=False)
    _tables: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int64), init=False)

    def __post_init__(self) -> None:
        if not (1 <= self.k <= self.n):
            raise ValueError(f"HitConfirmation needs 1 <= k <= n, got k={self.k}, n={self.n}")
        self._ring = np.zeros((self.n - 1, 0), dtype=np.int64)
        self._lens = np.zeros(self.n - 1, dtype=np.int64)

    def filter(self, points: np.ndarray) -> np.ndarray:
        """The hits ``(N, 2)`` of this scan (world [m]) that are confirmed, in their order."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if self.k <= 1:
            return pts
        far = _FAR_CELLS * self.cell
        if len(pts) and not np.abs(pts).max() < far:  # NaN, inf or beyond every map: dropped first
            pts = pts[(np.abs(pts) < far).all(axis=1)]
        if self._hashed is None:
            self._hashed = HAVE_NUMBA
        if self._hashed:  # the count and this scan's blocks by one compiled call, hash sets for sorted rows
            return pts[self._filter_hashed(np.ascontiguousarray(pts))]
        ij = np.floor(pts / self.cell).astype(np.int64)
        keys = ij[:, 0] * _ROW + ij[:, 1]
        seen = np.ones(len(pts), dtype=np.int64)  # this scan
        for s in range(len(self._lens)):  # each past scan's cells and their 8 neighbours, sorted
            near = self._ring[s, : self._lens[s]]
            if len(near):
                pos = np.minimum(np.searchsorted(near, keys), len(near) - 1)
                seen += near[pos] == keys
        ok = seen >= self.k
        # a cell is next to a past hit exactly when that hit's 3 x 3 block holds the cell, so each scan is kept as
        # its blocks once (one sorted search a past scan instead of 9 membership tests a hit)
        self._keep(_sorted_unique((keys[:, None] + _AROUND[None, :]).ravel()))
        return pts[ok]

    def _filter_hashed(self, pts: np.ndarray) -> np.ndarray:
        """``(N,)`` bool, the confirmed hits, by :func:`iaco_dwa._dwa_kernels.confirm_hash` (the same answer as
        the sorted rows' count); the rows and their hash sets grow first when this scan's blocks need it."""
        blocks = 9 * len(pts)
        if blocks > self._ring.shape[1]:
            grown = np.zeros((len(self._lens), max(blocks, 2 * self._ring.shape[1])), dtype=np.int64)
            grown[:, : self._ring.shape[1]] = self._ring
            self._ring = grown
        rebuild = 2 * blocks > self._tables.shape[1]
        if rebuild:  # a load of at most one half
            size = 16
            while size < 2 * max(blocks, int(self._lens.max(initial=0))):
                size *= 2
            self._tables = np.empty((len(self._lens), size), dtype=np.int64)
        ok = np.empty(len(pts), dtype=bool)
        # (direct: every array here is made by this class, of the built dtypes and layout; no per-call check)
        m = confirm_hash.direct()(pts, float(self.cell), _ROW, _AROUND, self._ring, self._lens, self._tables,
                                  self._head, int(self.k), bool(rebuild), ok)  # fmt: skip
        self._lens[self._head] = m
        self._head = (self._head + 1) % len(self._lens)
        return ok

    def _keep(self, blocks: np.ndarray) -> None:
        """Keep this scan's blocks in place of the oldest scan's."""
        if len(blocks) > self._ring.shape[1]:
            grown = np.zeros((len(self._lens), max(len(blocks), 2 * self._ring.shape[1])), dtype=np.int64)
            grown[:, : self._ring.shape[1]] = self._ring
            self._ring = grown
        self._ring[self._head, : len(blocks)] = blocks
        self._lens[self._head] = len(blocks)
        self._head = (self._head + 1) % len(self._lens)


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
