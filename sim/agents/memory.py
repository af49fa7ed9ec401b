"""Scan hits remembered in the world frame (:class:`ObstacleMemory`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from iaco_dwa._clear_kernels import EPS
from iaco_dwa._kernels import HAVE_NUMBA, memory_keep
from sim.agents.clearing import passed

__all__ = ["ObstacleMemory"]


@dataclass
class ObstacleMemory:
    """Scan hits remembered in the world frame, so obstacles inside the sensor's minimum range stay known.

    The QBot's depth sensor sees nothing nearer than 0.5 m: an obstacle the robot passes closely would vanish
    from a single scan just when it matters. Hits are kept on a grid of ``voxel`` [m] cells (the newest per
    cell), forgotten after ``keep_s`` seconds or beyond ``keep_range`` of the robot — but never while they lie
    within ``blind`` [m] of the robot, where the sensor could not see them again.
    """

    voxel: float = 0.05  # [m]
    keep_s: float = 30.0  # [s]
    keep_range: float = 4.0  # [m]
    blind: float = 0.6  # [m]
    _pts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    _t: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def update(self, t: float, points: np.ndarray, robot_xy: tuple[float, float]) -> np.ndarray:
        """Add a scan's hits at time ``t`` [s]; return the remembered points ``(K, 2)``."""
        new = np.asarray(points, dtype=float).reshape(-1, 2)
        if HAVE_NUMBA:  # the same points by one compiled loop (iaco_dwa._kernels.memory_keep)
            return self._update_compiled(float(t), new, (float(robot_xy[0]), float(robot_xy[1])))
        pts = np.concatenate([new, self._pts])
        ts = np.concatenate([np.full(len(new), t), self._t])
        dist = np.hypot(pts[:, 0] - robot_xy[0], pts[:, 1] - robot_xy[1])
        kept = np.flatnonzero(((ts >= t - self.keep_s) | (dist <= self.blind)) & (dist <= self.keep_range))
        if len(kept):
            ij = np.floor(pts / self.voxel).astype(np.int64)
            keys = ij[:, 0] * 1_000_003 + ij[:, 1]  # one int per voxel (maps up to ~50 km at 5 cm)
            kept = kept[_first_per_key(keys[kept])]  # the first occurrence is the newest
        pts, ts = pts[kept], ts[kept]
        self._pts, self._t = pts, ts
        return pts

    def _update_compiled(self, t: float, new: np.ndarray, robot_xy: tuple[float, float]) -> np.ndarray:
        """:meth:`update` by :func:`iaco_dwa._kernels.memory_keep`: the same points and times, in one call."""
        n = len(new) + len(self._pts)
        out, out_t = np.empty((n, 2)), np.empty(n)
        new = np.ascontiguousarray(new)
        k = memory_keep(new, self._pts, self._t, t, robot_xy[0], robot_xy[1], t - self.keep_s,
                        float(self.blind), float(self.keep_range), float(self.voxel), out, out_t)  # fmt: skip
        self._pts, self._t = out[:k], out_t[:k]
        return self._pts

    def clear_update(
        self,
        t: float,
        origin: tuple[float, float],
        hits: np.ndarray,
        points: np.ndarray,
        mapped: tuple[float, float, float, int, np.ndarray],
    ) -> np.ndarray:
        """:meth:`clear` by the scan's ``hits`` from ``origin``, the hits in a cell of ``mapped`` never cleared,
        then :meth:`update` with ``points`` at ``t`` from ``origin``: the same remembered points, by one compiled
        call (:func:`iaco_dwa._clear_kernels.memory_step`) with numba. ``mapped``: ``(grid origin x, y,
        resolution, height, the marked cells (H, W) bool, C order)``, as :func:`iaco_dwa._map_kernels.on_map`
        reads it (:func:`sim.agents.perception.on_map`'s answer); the compiled call tests the cells itself, the
        other paths by :func:`_fixed` of the same tuple, so the two cannot disagree."""
        if not HAVE_NUMBA:
            self.clear(origin, hits, _fixed(mapped))
            return self.update(t, points, origin)
        ox, oy = float(origin[0]), float(origin[1])
        new = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 2))
        h = np.ascontiguousarray(np.asarray(hits, dtype=float).reshape(-1, 2))
        n = len(new) + len(self._pts)
        out, out_t = np.empty((n, 2)), np.empty(n)
        gox, goy, res, height, cells = mapped
        t = float(t)
        k = _memory_step()(self._pts, self._t, ox, oy, h, 0.5 * self.voxel, float(self.voxel), EPS, gox, goy,
                           res, height, cells, new, t, t - self.keep_s, float(self.blind),
                           float(self.keep_range), float(self.voxel), out, out_t)  # fmt: skip
        if k < 0:  # a ray on the edge of its window: numpy's bearings decide (clearing.passed), as before
            self.clear(origin, hits, _fixed(mapped))
            return self.update(t, points, origin)
        self._pts, self._t = out[:k], out_t[:k]
        return self._pts

    def clear(
        self,
        origin: tuple[float, float],
        hits: np.ndarray,
        fixed: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        """Forget the remembered hits a ray of the scan from ``origin`` to its ``hits`` ``(N, 2)`` [m] passed
        (:func:`sim.agents.clearing.seen_through`): within half a cell of the ray's line and more than a cell
        nearer than its return, whatever their age or distance; a ray without a return clears nothing.
        ``fixed`` (points ``(K, 2)`` -> ``(K,)`` bool) marks hits that are never cleared (the map's obstacles)."""
        if not len(self._pts):
            return
        gone, n = passed(self._pts, origin, hits, 0.5 * self.voxel, self.voxel)
        if not n:
            return
        if fixed is not None:  # (asked of the passed points only: the same answer for them)
            idx = np.flatnonzero(gone)
            gone[idx[fixed(self._pts[idx])]] = False
            if not gone.any():
                return
        keep = ~gone
        self._pts, self._t = self._pts[keep], self._t[keep]


def _fixed(mapped: tuple[float, float, float, int, np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
    """:meth:`ObstacleMemory.clear`'s ``fixed`` for :meth:`ObstacleMemory.clear_update`'s ``mapped``: which points lie
    off the grid or in a marked cell (:func:`iaco_dwa._map_kernels.on_map`, the loop the compiled tick runs)."""
    from iaco_dwa._map_kernels import on_map

    def fixed(pts: np.ndarray) -> np.ndarray:
        p = np.ascontiguousarray(pts, dtype=float).reshape(-1, 2)
        hit = np.empty(len(p), dtype=bool)
        if len(p):
            on_map(p, *mapped, hit)
        return hit

    return fixed


def _memory_step() -> Callable[..., Any]:
    """The compiled tick of the memory (found once; no per-call check: :meth:`ObstacleMemory.clear_update` makes
    every array it passes, and the memory's own arrays are made by the kernels or by boolean indexing)."""
    from iaco_dwa._clear_kernels import memory_step

    return memory_step.direct()


def _first_per_key(keys: np.ndarray) -> np.ndarray:
    """Sorted indices of the first occurrence of every distinct value of ``keys`` ``(K,)`` (what
    ``np.unique(keys, return_index=True)`` gives, sorted, at a third of its overhead: a stable sort)."""
    order = np.argsort(keys, kind="stable")
    ordered = keys[order]
    starts = np.empty(len(keys), dtype=bool)
    starts[0] = True
    np.not_equal(ordered[1:], ordered[:-1], out=starts[1:])
    first = order[starts]
    first.sort()
    return first
