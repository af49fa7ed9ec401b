"""Key-node path optimisation (paper section 3.1.3) and the exact visibility test it relies on.

A grid path joins cell centres; the optimisation keeps a subset of its cells ("key nodes") and joins them by
straight segments that keep a disc of radius ``clearance`` (the robot radius, default 0.175 m = the QBot 2e's
0.35 m diameter / 2) clear of every occupied square and of the map edge. Visibility is exact: the
segment-to-square distance of :meth:`GridMap.segment_clearance`, evaluated for many segments at once, and
every segment of a returned path is confirmed with :meth:`GridMap.line_of_sight`.

Methods (``method=``):

* ``"paper"``: Steps 1-3 as written. From the anchor (first the start ``S``), connect the path points in
  turn; when the segment from the anchor to the current point is blocked, the previous point and the current
  point become key nodes and the current point the new anchor. Key nodes plus ``S`` and ``T`` are joined.
* ``"greedy"`` (default): the paper's key nodes, then a "furthest visible" pass over them: from each kept node jump to
  the furthest later key node in sight. (A departure from the paper: it drops redundant key nodes, e.g. the
  pair ``B, C`` of the paper's Figure 3 when ``B`` sees past ``C``.)
* ``"shortest"``: the shortest polyline whose vertices are a subsequence of the grid path's cells
  (dynamic programming over the visibility among the path's cells). Never longer than ``"paper"`` or
  ``"greedy"``, since those are subsequences too. (A departure from the paper, which stops at Step 3.)

Every method returns a subsequence of the grid path's cells, so by the triangle inequality it is never longer
than the grid path. A grid segment that itself fails the clearance (possible when cells are smaller than the
robot and the grid was not inflated, or with corner cutting) is kept as it is: the optimisation never makes a
path less clear, but it cannot clear a path that was not. Plan on ``grid.inflate(radius)`` for such maps.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from iaco_dwa.grid import GridMap, segment_box_distances

__all__ = ["METHODS", "key_node_indices", "optimise_path", "segments_clearance", "segments_visible"]

METHODS: tuple[str, ...] = ("paper", "greedy", "shortest")


def segments_clearance(
    grid: GridMap, p: np.ndarray, q: np.ndarray, limit: float = math.inf, chunk: int = 4096
) -> np.ndarray:
    """Exact clearance [m] of many world segments ``p[i]``-``q[i]`` (``(S, 2)`` each), map edges as walls.

    The same quantity as :meth:`GridMap.segment_clearance` (distance to the nearest occupied square, 0 on
    contact), for all segments at once, capped at ``limit``. Only (segment, square) pairs whose bounding boxes
    come within ``limit`` of each other are evaluated.
    """
    p = np.asarray(p, dtype=float).reshape(-1, 2)
    q = np.asarray(q, dtype=float).reshape(-1, 2)
    x0, x1, y0, y1 = grid.extent
    out = np.full(p.shape[0], float(limit))
    for pt in (p, q):
        edge = np.minimum(np.minimum(pt[:, 0] - x0, x1 - pt[:, 0]), np.minimum(pt[:, 1] - y0, y1 - pt[:, 1]))
        out = np.minimum(out, np.maximum(edge, 0.0))
    lo, hi, _ = grid.boundary_boxes()  # segment ends are free cells: interior squares are never nearest
    if lo.shape[0] == 0 or p.shape[0] == 0:
        return out
    span = float(limit) if math.isfinite(limit) else math.inf
    smin = np.minimum(p, q) - span
    smax = np.maximum(p, q) + span
    for s0 in range(0, p.shape[0], max(1, chunk // max(1, lo.shape[0] // 64 + 1))):
        sl = slice(s0, s0 + max(1, chunk // max(1, lo.shape[0] // 64 + 1)))
        near = (
            (lo[None, :, 0] <= smax[sl, None, 0])
            & (hi[None, :, 0] >= smin[sl, None, 0])
            & (lo[None, :, 1] <= smax[sl, None, 1])
            & (hi[None, :, 1] >= smin[sl, None, 1])
        )
        si, bi = np.nonzero(near)
        if si.size == 0:
            continue
        si_g = si + s0
        dist = segment_box_distances(p[si_g], q[si_g], lo[bi], hi[bi])
        np.minimum.at(out, si_g, dist)
    return out


def segments_visible(
    grid: GridMap, p: np.ndarray, q: np.ndarray, clearance: float, slack: float = 0.0
) -> np.ndarray:
    """``(S,)`` bool: segments along which a disc of radius ``clearance`` [m] touches nothing.

    The rule of :meth:`GridMap.line_of_sight`: clearance ``> 0`` if ``clearance == 0``, else ``>= clearance``.
    ``slack`` [m] loosens the test (used by the any-angle search so it is never stricter than the exact one).
    """
    m = max(float(clearance), 0.0)
    d = segments_clearance(grid, p, q, limit=m + 1e-6)
    return d > 0.0 - slack if m == 0.0 else d >= m - slack


def _confirm(grid: GridMap, points: np.ndarray, idx: list[int], clearance: float) -> list[int]:
    """Check every shortcut of ``idx`` with the exact per-segment test; expand to the grid steps if it fails.

    The batched test and :meth:`GridMap.line_of_sight` compute the same distance, but not with the same
    floating-point operations: this makes the exact test the one that decides.
    """
    out = [idx[0]]
    for a, b in itertools.pairwise(idx):
        if b - a > 1 and not grid.line_of_sight(points[a], points[b], clearance=clearance):
            out.extend(range(a + 1, b + 1))
        else:
            out.append(b)
    return out


def key_node_indices(grid: GridMap, points: np.ndarray, clearance: float) -> list[int]:
    """Steps 2-3 of section 3.1.3: indices into ``points`` ``(N, 2)`` [m] of ``S``, the key nodes and ``T``.

    From the anchor, the segments to all later points are tested at once; the first blocked one, ``j``, makes
    ``j - 1`` and ``j`` key nodes and ``j`` the new anchor (the same outcome as testing them one by one).
    """
    n = points.shape[0]
    if n <= 2:
        return list(range(n))
    keys = [0]
    anchor = 0
    while anchor < n - 2:
        j = -1
        lo, width = anchor + 2, 8
        while lo < n:  # windows of growing width: the first blocked point is usually near the anchor
            js = np.arange(lo, min(n, lo + width))
            vis = segments_visible(grid, np.repeat(points[[anchor]], js.size, axis=0), points[js], clearance)
            blocked = np.flatnonzero(~vis)
            if blocked.size:
                j = int(js[blocked[0]])
                break
            lo, width = lo + width, width * 2
        if j < 0:
            break
        for k in (j - 1, j):
            if keys[-1] != k:
                keys.append(k)
        anchor = j
    if keys[-1] != n - 1:
        keys.append(n - 1)
    return _confirm(grid, points, keys, clearance)


def _visibility(grid: GridMap, points: np.ndarray, idx: list[int], clearance: float) -> np.ndarray:
    """``(K, K)`` bool, True where ``points[idx[a]]`` sees ``points[idx[b]]`` (upper triangle; steps always)."""
    k = len(idx)
    sel = points[idx]
    ii, jj = np.triu_indices(k, k=1)
    vis = np.zeros((k, k), dtype=bool)
    vis[ii, jj] = segments_visible(grid, sel[ii], sel[jj], clearance)
    vis[np.arange(k - 1), np.arange(1, k)] = True  # kept as they are (see the module docstring)
    return vis


def _greedy(grid: GridMap, points: np.ndarray, idx: list[int], clearance: float) -> list[int]:
    vis = _visibility(grid, points, idx, clearance)
    out = [idx[0]]
    i = 0
    while i < len(idx) - 1:
        nxt = int(np.flatnonzero(vis[i])[-1])  # the furthest later node in sight
        out.append(idx[nxt])
        i = nxt
    return _confirm(grid, points, out, clearance)


def _shortest(grid: GridMap, points: np.ndarray, clearance: float) -> list[int]:
    n = points.shape[0]
    adj = _visibility(grid, points, list(range(n)), clearance)
    seg = np.hypot(*(points[None, :, :] - points[:, None, :]).transpose(2, 0, 1))
    cost = np.full(n, math.inf)
    prev = np.full(n, -1, dtype=np.int64)
    cost[0] = 0.0
    for j in range(1, n):
        cand = np.where(adj[:j, j], cost[:j] + seg[:j, j], math.inf)
        k = int(np.argmin(cand))
        cost[j] = cand[k]
        prev[j] = k
    out = [n - 1]
    while out[-1] != 0:
        out.append(int(prev[out[-1]]))
    out.reverse()
    return _confirm(grid, points, out, clearance)


def optimise_path(
    grid: GridMap,
    cells: np.ndarray | Sequence[Sequence[int]],
    clearance: float = 0.175,
    method: str = "greedy",
) -> np.ndarray:
    """Optimise a grid path into world waypoints.

    Args:
        grid: The map the clearance is measured against.
        cells: ``(N, 2)`` grid path ``(row, col)``, start first.
        clearance: Radius [m] of the disc that must pass every segment (the robot radius).
        method: ``"paper"``, ``"greedy"`` or ``"shortest"`` (see the module docstring).

    Returns:
        ``(M, 2)`` world waypoints [m], the centres of a subsequence of ``cells`` (first and last kept).
    """
    if method not in METHODS:
        raise ValueError(f"unknown smoothing method {method!r} (known: {', '.join(METHODS)})")
    c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    if c.shape[0] <= 2:
        return grid.cell_to_world(c)
    pts = grid.cell_to_world(c)  # Step 1: U = every point of the grid path
    if method == "shortest":
        return pts[_shortest(grid, pts, clearance)]
    idx = key_node_indices(grid, pts, clearance)
    if method == "greedy":
        idx = _greedy(grid, pts, idx, clearance)
    return pts[idx]
