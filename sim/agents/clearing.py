"""Free-space clearing of the obstacle memory: a remembered hit that a ray of the current scan passes through
is forgotten (:func:`seen_through`), as an occupancy grid's ray casting clears the cells a beam crossed.

The evidence is a *return*: a ray that hit something at range ``r`` crossed free space up to ``r``, so a
remembered hit on that ray's line nearer than ``r`` (by more than ``beyond``) is not there any more. A ray
without a return proves nothing: the range ring (:class:`sim.sensors.RangeScanner`) reports the same "no hit"
for nothing within ``max_range``, an obstacle nearer than ``min_range``, a dropout and a dead sector, and the
agent only gets the valid hits. So a missing return never clears anything, and hits nearer than the sensor's
minimum range are only cleared by a return beyond them along the same line (the robot still has to see past
them), never by their not being seen.
"""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa._clear_kernels import EPS
from iaco_dwa._clear_kernels import seen_through as compiled_seen_through
from iaco_dwa._kernels import HAVE_NUMBA

__all__ = ["passed", "seen_through", "seen_through_numpy"]


def seen_through(
    points: np.ndarray, origin: tuple[float, float], hits: np.ndarray, lateral: float, beyond: float
) -> np.ndarray:
    """``(K,)`` bool: which remembered ``points`` ``(K, 2)`` [m] a ray from ``origin`` to one of the scan's
    ``hits`` ``(N, 2)`` [m] passes: within ``lateral`` [m] of the ray's line, ahead of the origin, and at least
    ``beyond`` [m] nearer than the ray's return (:func:`seen_through_numpy`'s answer, see :func:`passed`)."""
    return passed(points, origin, hits, lateral, beyond)[0]


def passed(
    points: np.ndarray, origin: tuple[float, float], hits: np.ndarray, lateral: float, beyond: float
) -> tuple[np.ndarray, int]:
    """:func:`seen_through` and how many points it marks: by one compiled loop
    (:mod:`iaco_dwa._clear_kernels`, the same answer) with numba, and by :func:`seen_through_numpy` without it
    or when the loop leaves a point to numpy's bearings (a ray on the edge of its window)."""
    if HAVE_NUMBA:
        pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
        out = np.empty(len(pts), dtype=bool)
        n = compiled_seen_through(pts, float(origin[0]), float(origin[1]),
                                  np.ascontiguousarray(hits, dtype=float).reshape(-1, 2), float(lateral),
                                  float(beyond), EPS, out)  # fmt: skip
        if n >= 0:
            return out, int(n)
    out = seen_through_numpy(points, origin, hits, lateral, beyond)
    return out, int(np.count_nonzero(out))


def seen_through_numpy(
    points: np.ndarray, origin: tuple[float, float], hits: np.ndarray, lateral: float, beyond: float
) -> np.ndarray:
    """:func:`seen_through` in numpy (the reference the compiled loop is tested against).

    Each point is compared only with the hits whose bearing lies within ``asin(lateral / distance)`` of its own
    (the same test as the distance from the line: ``distance * sin(bearing difference) < lateral``), found by
    a sorted search over the hits' bearings.
    """
    k = len(points)
    out = np.zeros(k, dtype=bool)
    if k == 0 or len(hits) == 0:
        return out
    ox, oy = origin
    hb = np.arctan2(hits[:, 1] - oy, hits[:, 0] - ox)
    hr = np.hypot(hits[:, 0] - ox, hits[:, 1] - oy)
    order = np.argsort(hb, kind="stable")
    n = len(order)
    ext_b = np.concatenate([hb[order] - 2 * math.pi, hb[order], hb[order] + 2 * math.pi])  # around the wrap
    ext_i = np.concatenate([order, order, order])
    pb = np.arctan2(points[:, 1] - oy, points[:, 0] - ox)
    pd = np.hypot(points[:, 0] - ox, points[:, 1] - oy)
    # only points nearer than the farthest return and farther than the lateral band can be passed
    cand = np.flatnonzero((pd > lateral) & (pd < hr.max() - beyond))
    if not len(cand):
        return out
    half = np.arcsin(lateral / pd[cand])
    lo = np.searchsorted(ext_b, pb[cand] - half, side="left")
    hi = np.searchsorted(ext_b, pb[cand] + half, side="right")
    count = np.minimum(hi - lo, n)
    rel = points[cand] - np.array([ox, oy])
    hit = np.zeros(len(cand), dtype=bool)
    for j in range(int(count.max()) if len(count) else 0):
        live = np.flatnonzero((j < count) & ~hit)
        if not len(live):
            break
        i = ext_i[lo[live] + j]
        ux = (hits[i, 0] - ox) / hr[i]
        uy = (hits[i, 1] - oy) / hr[i]
        along = rel[live, 0] * ux + rel[live, 1] * uy
        across = np.abs(rel[live, 0] * uy - rel[live, 1] * ux)
        hit[live] = (along > 0) & (across < lateral) & (hr[i] > along + beyond)
    out[cand] = hit
    return out
