"""Compiled inner loops (numba, when installed) for the exact clearance tests and the graph search.

``segment_box_min`` returns the smallest distance between one segment and a set of axis-aligned boxes. The
numpy version in :mod:`iaco_dwa.grid` costs about 80 us a call on the carton room, almost all of it numpy call
overhead on a few hundred boxes; the compiled loop does the same arithmetic in a few microseconds and stops
at the first box it touches. Both give the same numbers (tests compare them). ``reach`` marks the nodes a
breadth-first search reaches in a neighbour table.

Each kernel is the ahead-of-time compiled one of :mod:`iaco_dwa.aot` when it is built, else numba's JIT of
the same Python loop (compiled at its first call, ``cache=True``), else the loop itself: numba is imported
only when the JIT is needed.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from iaco_dwa.aot import Kernel, njit_globals

__all__ = [
    "HAVE_NUMBA",
    "arc_clearance",
    "arc_geometry",
    "arc_point_min",
    "arcs",
    "memory_keep",
    "moving_gap_mins",
    "normalise",
    "reach",
    "scan_hits",
    "segment_box_min",
]

HAVE_NUMBA = importlib.util.find_spec("numba") is not None


def _jit(fn: Callable[..., Any]) -> Callable[[], Callable[..., Any]]:
    """The fallback of a :class:`~iaco_dwa.aot.Kernel`: numba's JIT of ``fn``, or ``fn`` without numba."""

    def make() -> Callable[..., Any]:
        if not HAVE_NUMBA:
            return fn
        import numba

        return numba.njit(cache=True, nogil=True)(fn)

    return make


def _jit_after(
    prepare: Callable[[], None],
) -> Callable[[Callable[..., Any]], Callable[[], Callable[..., Any]]]:
    """The fallback maker of a module's kernels whose loops call its helpers: ``prepare()`` (the module's
    ``jit_helpers``) makes the helpers numba functions, then :func:`_jit` of the kernel."""

    def with_helpers(fn: Callable[..., Any]) -> Callable[[], Callable[..., Any]]:
        def make() -> Callable[..., Any]:
            prepare()
            return _jit(fn)()

        return make

    return with_helpers


def _segment_box_min_py(
    px: float, py: float, qx: float, qy: float, lo: np.ndarray, hi: np.ndarray, best: float
) -> float:
    dx, dy = qx - px, qy - py
    dd = dx * dx + dy * dy
    sx0, sx1 = min(px, qx), max(px, qx)
    sy0, sy1 = min(py, qy), max(py, qy)
    for k in range(lo.shape[0]):
        bx0, by0, bx1, by1 = lo[k, 0], lo[k, 1], hi[k, 0], hi[k, 1]
        # the gap between the segment's bounding box and the box bounds the distance from below
        gx = max(bx0 - sx1, sx0 - bx1, 0.0)
        gy = max(by0 - sy1, sy0 - by1, 0.0)
        if gx * gx + gy * gy >= best * best:
            continue
        # slab test: does the segment meet the box?
        t0, t1 = 0.0, 1.0
        hit = True
        for a in range(2):
            o = px if a == 0 else py
            v = dx if a == 0 else dy
            lo_a = bx0 if a == 0 else by0
            hi_a = bx1 if a == 0 else by1
            if abs(v) <= 1e-15:
                if o < lo_a or o > hi_a:
                    hit = False
                    break
            else:
                ta = (lo_a - o) / v
                tb = (hi_a - o) / v
                if ta > tb:
                    ta, tb = tb, ta
                t0 = max(t0, ta)
                t1 = min(t1, tb)
                if t0 > t1:
                    hit = False
                    break
        if hit:
            return 0.0
        # ends to the box
        for ex, ey in ((px, py), (qx, qy)):
            ux = max(bx0 - ex, ex - bx1, 0.0)
            uy = max(by0 - ey, ey - by1, 0.0)
            d = math.sqrt(ux * ux + uy * uy)
            if d < best:
                best = d
        # the box's corners to the segment
        if dd > 0.0:
            for cx, cy in ((bx0, by0), (bx1, by1), (bx0, by1), (bx1, by0)):
                t = ((cx - px) * dx + (cy - py) * dy) / dd
                t = min(max(t, 0.0), 1.0)
                fx, fy = px + t * dx - cx, py + t * dy - cy
                d = math.sqrt(fx * fx + fy * fy)
                if d < best:
                    best = d
    return best


segment_box_min = Kernel("segment_box_min", _jit(_segment_box_min_py))


def _arc_min_py(
    c_x: float, c_y: float, e_x: float, e_y: float, s: float, r_abs: float, reach: float, q: np.ndarray,
    dist0: np.ndarray,
) -> float:  # fmt: skip
    """Smallest distance from the arc of centre ``c`` and radius ``r_abs`` from the origin to ``e`` (turning
    side ``s``) to the points ``q`` ``(M, 2)``, sorted by their distance ``dist0`` from the origin, stopping
    past ``reach`` (the arc's length and the slack) beyond the nearest so far (:func:`_arc_point_min_py`)."""
    b_x, b_y = e_x - c_x, e_y - c_y
    m_x, m_y = 0.5 * e_x, 0.5 * e_y  # the chord's midpoint: every point of the arc is within half the chord
    half = 0.5 * math.sqrt(e_x * e_x + e_y * e_y) + 1e-6
    near = math.inf  # smallest squared distance to an end
    best = 1e300  # smallest distance from a point inside the wedge
    bound = 1e300  # min(best, sqrt(near))
    for j in range(q.shape[0]):
        if dist0[j] - reach > bound:
            break
        qx, qy = q[j, 0], q[j, 1]
        g_x, g_y, lim = qx - m_x, qy - m_y, bound + half
        # (lim < 1e150: before the first point bound is the sentinel 1e300, whose square overflows; skipping is
        # only ever a shortcut, so not skipping there gives the same minimum)
        if lim < 1e150 and g_x * g_x + g_y * g_y > lim * lim:
            continue  # farther than the nearest so far from every point of the arc
        rx, ry = qx - c_x, qy - c_y
        # inside the wedge: (0 - c) x (q - c) and (q - c) x (e - c) both on the turning side
        w0 = s * (c_x * ry - c_y * rx) * -1.0
        w1 = s * (rx * b_y - ry * b_x)
        if w0 >= 0.0 and w1 >= 0.0:
            d = abs(math.sqrt(rx * rx + ry * ry) - r_abs)
            if d < best:
                best = d
                bound = min(bound, d)
        else:
            dx, dy = qx - e_x, qy - e_y
            sq = min(dx * dx + dy * dy, qx * qx + qy * qy)
            if sq < near:
                near = sq
                bound = min(bound, math.sqrt(sq))
    return min(math.sqrt(near), best)


def _segment_min_py(
    u_x: float, u_y: float, ln: float, reach: float, q: np.ndarray, dist0: np.ndarray
) -> float:
    """Smallest distance from the segment of length ``ln`` along ``u`` from the origin to the points ``q``
    (visited as in :func:`_arc_min_py`)."""
    near = math.inf  # smallest squared distance
    bound = 1e300  # sqrt(near)
    m_x, m_y, half = 0.5 * ln * u_x, 0.5 * ln * u_y, 0.5 * ln + 1e-6  # the midpoint, half the length
    for j in range(q.shape[0]):
        if dist0[j] - reach > bound:
            break
        qx, qy = q[j, 0], q[j, 1]
        g_x, g_y, lim = qx - m_x, qy - m_y, bound + half
        if lim < 1e150 and g_x * g_x + g_y * g_y > lim * lim:  # (lim < 1e150: as in _arc_min_py)
            continue  # farther than the nearest so far from every point of the segment
        t = min(max(qx * u_x + qy * u_y, 0.0), ln)
        dx, dy = qx - t * u_x, qy - t * u_y
        sq = dx * dx + dy * dy
        if sq < near:
            near = sq
            bound = min(bound, math.sqrt(sq))
    return min(math.sqrt(near), 1e300)


_arc_min = _arc_min_py
_segment_min = _segment_min_py
#: The helpers of :func:`_arc_point_min_py` and :func:`_arc_clearance_py`, made numba functions by
#: :func:`jit_helpers` (``_path_min`` and ``_points_min``, defined below, call the ones before them).
_HELPERS = ("_arc_min", "_segment_min", "_path_min", "_points_min")


def jit_helpers() -> None:
    """Make the helpers of :func:`_arc_point_min_py` numba functions, before it is compiled (JIT or ahead of
    time): the compiled loop finds them by name among this module's globals, so they are replaced there, once;
    before that they are the plain loops and this module imports no numba."""
    if HAVE_NUMBA:
        njit_globals(globals(), _HELPERS)


#: The fallback of a kernel that calls the helpers of :data:`_HELPERS`: they are made numba functions first.
_with_helpers = _jit_after(jit_helpers)


def _arc_point_min_py(
    curved: np.ndarray,
    rad: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    ex: np.ndarray,
    ey: np.ndarray,
    sg: np.ndarray,
    ux: np.ndarray,
    uy: np.ndarray,
    length: np.ndarray,
    q: np.ndarray,
    out: np.ndarray,
) -> None:
    """Smallest distance from each candidate path to the points ``q`` ``(M, 2)`` (relative to the start).

    A curved path is an arc of centre ``c`` and signed radius ``rad`` from the start (the origin) to ``e``,
    sweeping less than pi: a point inside its wedge is ``| |q - c| - |rad| |`` away, any other point is nearest
    an end. A straight path is a segment along ``u`` of ``length``. Writes ``out`` ``(N,)``.

    The points are visited by distance from the start: a path of length L (``length``) stays within L of the
    start, so a point farther than (the nearest distance so far) + L cannot be nearer, and the loop stops there
    (1 um of slack covers the rounding of the arcs' geometry); the smallest distance does not depend on the
    order. sqrt is monotone and correctly rounded, so the smallest root is the root of the smallest square:
    distances to the ends and to segments are compared squared, one root per candidate.
    """
    _points_min(curved, rad, cx, cy, ex, ey, sg, ux, uy, length, q, out)


def _points_min(
    curved: np.ndarray, rad: np.ndarray, cx: np.ndarray, cy: np.ndarray, ex: np.ndarray, ey: np.ndarray,
    sg: np.ndarray, ux: np.ndarray, uy: np.ndarray, length: np.ndarray, q: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """The loop of :func:`_arc_point_min_py` (a helper: :func:`_arc_clearance_py` calls it too)."""
    m = q.shape[0]
    dist0 = np.empty(m)
    for j in range(m):
        dist0[j] = math.sqrt(q[j, 0] * q[j, 0] + q[j, 1] * q[j, 1])
    order = np.argsort(dist0)
    qs, ds = np.empty((m, 2)), np.empty(m)  # the points in that order
    for k in range(m):
        qs[k, 0], qs[k, 1], ds[k] = q[order[k], 0], q[order[k], 1], dist0[order[k]]
    for i in range(rad.shape[0]):
        out[i] = _path_min(
            curved[i], rad[i], cx[i], cy[i], ex[i], ey[i], sg[i], ux[i], uy[i], length[i], qs, ds
        )


def _path_min(
    curved: bool, rad: float, cx: float, cy: float, ex: float, ey: float, sg: float, ux: float, uy: float,
    length: float, qs: np.ndarray, ds: np.ndarray,
) -> float:  # fmt: skip
    """One candidate of :func:`_arc_point_min_py`: its arc's (or segment's) smallest distance to the points
    ``qs`` sorted by their distance ``ds`` from the start."""
    reach = length + 1e-6
    if curved:
        return _arc_min(cx, cy, ex, ey, sg, abs(rad), reach, qs, ds)
    return _segment_min(ux, uy, length, reach, qs, ds)


arc_point_min = Kernel("arc_point_min", _with_helpers(_arc_point_min_py))


def _arc_clearance_py(
    points: np.ndarray, x0: float, y0: float, tan_half: np.ndarray, m: float, c0: float, s0: float,
    curved: np.ndarray, rad: np.ndarray, cx: np.ndarray, cy: np.ndarray, ex: np.ndarray, ey: np.ndarray,
    w: np.ndarray, v: np.ndarray, duration: float, radius: float, out: np.ndarray,
) -> None:  # fmt: skip
    """:meth:`iaco_dwa.dwa.obstacles.Obstacles._arc_distance` in one call: the broad phase of ``_near_arcs``
    (the points ``points`` ``(M, 2)``, world, relative to ``(x0, y0)``, within ``m`` of the box around every
    arc's triangle: its ends and its tangents' crossing at ``rad * tan_half`` along the start heading ``(c0,
    s0)``), then :func:`_arc_point_min_py` on them, less the obstacles' ``radius``; ``out`` ``(N,)`` is ``inf``
    everywhere when no point is near. The same float operations, in the same order, as the numpy code."""
    n = v.shape[0]
    lo_x, hi_x, lo_y, hi_y = 0.0, 0.0, 0.0, 0.0  # the start, (0, 0)
    for i in range(n):
        tl = rad[i] * tan_half[i] if curved[i] else 0.0
        tx, ty = tl * c0, tl * s0
        lo_x, hi_x = min(lo_x, ex[i], tx), max(hi_x, ex[i], tx)
        lo_y, hi_y = min(lo_y, ey[i], ty), max(hi_y, ey[i], ty)
    lo_x, hi_x, lo_y, hi_y = lo_x - m, hi_x + m, lo_y - m, hi_y + m
    q = np.empty((points.shape[0], 2))
    k = 0
    for j in range(points.shape[0]):
        rx, ry = points[j, 0] - x0, points[j, 1] - y0
        if rx >= lo_x and rx <= hi_x and ry >= lo_y and ry <= hi_y:
            q[k, 0], q[k, 1] = rx, ry
            k += 1
    if k == 0:
        out[:] = math.inf
        return
    sg, ux, uy, length = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        sg[i] = -1.0 if w[i] < 0 else 1.0
        vi = v[i]
        sgn = 1.0 if vi > 0 else (-1.0 if vi < 0 else (0.0 if vi == 0 else vi))  # np.sign
        ux[i], uy[i], length[i] = sgn * c0, sgn * s0, abs(vi) * duration
    _points_min(curved, rad, cx, cy, ex, ey, sg, ux, uy, length, q[:k], out)
    for i in range(n):
        out[i] = out[i] - radius


arc_clearance = Kernel("arc_clearance", _with_helpers(_arc_clearance_py))


def _arc_geometry_py(
    v: np.ndarray, w: np.ndarray, t: float, straight: float, x0: float, y0: float, yaw0: float, s0: float,
    c0: float, curved: np.ndarray, geo: np.ndarray, end: np.ndarray,
) -> None:  # fmt: skip
    """:func:`iaco_dwa.dwa.trajectories._arc_geometry` and the end poses in one loop: ``curved`` ``(N,)`` (``|w|
    >= straight``), ``geo`` ``(5, N)`` rows ``rad, cx, cy, ex, ey`` relative to the start, ``end`` ``(N, 3)``
    world ``(x0 + ex, y0 + ey, yaw0 + w t)``; the start heading's sine and cosine are ``s0``, ``c0``. The same
    float operations, in the same order, as the numpy code (sin and cos are the C library's in both)."""
    for i in range(v.shape[0]):
        vi, wi = v[i], w[i]
        cur = abs(wi) >= straight
        r = vi / wi if cur else 0.0
        cx, cy = -r * s0, r * c0
        yaw = yaw0 + wi * t
        if cur:
            ex, ey = cx + r * math.sin(yaw), cy - r * math.cos(yaw)
        else:
            ex, ey = vi * t * c0, vi * t * s0
        curved[i] = cur
        geo[0, i], geo[1, i], geo[2, i], geo[3, i], geo[4, i] = r, cx, cy, ex, ey
        end[i, 0], end[i, 1], end[i, 2] = x0 + ex, y0 + ey, yaw


arc_geometry = Kernel("arc_geometry", _jit(_arc_geometry_py))


def _reach_py(nbr: np.ndarray, source: int, out: np.ndarray, queue: np.ndarray) -> None:
    """Breadth-first search from node ``source`` over the neighbour table ``nbr`` ``(N, 8)`` (-1: no move):
    sets ``out`` ``(N,)`` (all False on entry) True on every node reached; ``queue`` ``(N,)`` is scratch."""
    out[source] = True
    queue[0] = source
    head, tail = 0, 1
    while head < tail:
        p = queue[head]
        head += 1
        for k in range(nbr.shape[1]):
            j = nbr[p, k]
            if j >= 0 and not out[j]:
                out[j] = True
                queue[tail] = j
                tail += 1


def _reach_scipy() -> Callable[..., None]:
    """Without the compiled module: scipy's breadth-first search (a loop in C), with :func:`_reach_py`'s
    arguments."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order

    def reach(nbr: np.ndarray, source: int, out: np.ndarray, queue: np.ndarray) -> None:
        n = nbr.shape[0]
        rows = np.repeat(np.arange(n), nbr.shape[1])
        cols = nbr.reshape(-1)
        keep = cols >= 0
        m = csr_matrix((np.ones(int(keep.sum())), (rows[keep], cols[keep])), shape=(n, n))
        out[breadth_first_order(m, source, directed=True, return_predecessors=False)] = True

    return reach


reach = Kernel("reach", _reach_scipy)


def _memory_keep_py(
    new: np.ndarray, old: np.ndarray, old_t: np.ndarray, t: float, rx: float, ry: float, since: float,
    blind: float, keep_range: float, voxel: float, out: np.ndarray, out_t: np.ndarray,
) -> int:  # fmt: skip
    """The obstacle memory's update (:meth:`sim.agents.memory.ObstacleMemory.update`) in one loop: of the points
    ``new`` (seen at ``t``) followed by ``old`` (seen at ``old_t``), those seen at ``since`` or later or within
    ``blind`` of the robot ``(rx, ry)``, and within ``keep_range`` of it, the first of each ``voxel`` cell,
    in their order, written to ``out`` ``(K, 2)`` and ``out_t`` ``(K,)``; returns ``K``. The same float
    operations as the numpy code (``hypot``, ``floor`` of a quotient), the same keys, the same first of each."""
    n_new = new.shape[0]
    n = n_new + old.shape[0]
    idx = np.empty(n, dtype=np.int64)
    keys = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        if i < n_new:
            x, y, ti = new[i, 0], new[i, 1], t
        else:
            x, y, ti = old[i - n_new, 0], old[i - n_new, 1], old_t[i - n_new]
        dist = math.hypot(x - rx, y - ry)
        if (ti >= since or dist <= blind) and dist <= keep_range:
            idx[m] = i
            keys[m] = np.int64(math.floor(x / voxel)) * 1_000_003 + np.int64(math.floor(y / voxel))
            m += 1
    # the first of each key, in order (what a stable sort of the keys gives, sorted back), by an open-addressing
    # table: one probe or so a point instead of two sorts
    cap = 16
    while cap < 2 * m:
        cap *= 2
    mask = cap - 1
    used = np.zeros(cap, dtype=np.bool_)
    table = np.empty(cap, dtype=np.int64)
    first = np.empty(m, dtype=np.int64)
    k = 0
    for j in range(m):
        key = keys[j]
        h = ((key * 6364136223846793005) >> 32) & mask  # spread as confirm_hash's (_dwa_kernels._probe)
        while used[h] and table[h] != key:
            h = (h + 1) & mask
        if not used[h]:
            used[h] = True
            table[h] = key
            first[k] = idx[j]
            k += 1
    for j in range(k):
        i = first[j]
        if i < n_new:
            out[j, 0], out[j, 1], out_t[j] = new[i, 0], new[i, 1], t
        else:
            out[j, 0], out[j, 1], out_t[j] = old[i - n_new, 0], old[i - n_new, 1], old_t[i - n_new]
    return k


memory_keep = Kernel("memory_keep", _jit(_memory_keep_py))


def _normalise_py(raw: np.ndarray, mask: np.ndarray, by_sum: bool, out: np.ndarray) -> None:
    """:func:`iaco_dwa.dwa.critics.normalise` of ``raw`` ``(K, N)``, ``K >= 2``, over the candidates ``mask``
    into ``out`` (zeros on entry): each row's admissible values divided by their sum, or ``minmax`` (``by_sum``
    False) scaled to [0, 1]; 0 where the sum is not positive or the row is flat.

    The sum is numpy's of ``raw[:, mask]``: that copy is in Fortran order (advanced indexing on the second
    axis), so numpy adds each row one value after the other, from 0 (not pairwise): so does this loop."""
    idx = np.flatnonzero(mask)
    m = idx.shape[0]
    for k in range(raw.shape[0]):
        if by_sum:
            s = 0.0
            for j in range(m):
                s += raw[k, idx[j]]
            if s > 0:
                for j in range(m):
                    out[k, idx[j]] = raw[k, idx[j]] / s
        elif m > 0:
            lo, hi = raw[k, idx[0]], raw[k, idx[0]]
            for j in range(1, m):
                x = raw[k, idx[j]]
                lo, hi = min(lo, x), max(hi, x)
            if hi > lo:
                for j in range(m):
                    out[k, idx[j]] = (raw[k, idx[j]] - lo) / (hi - lo)


normalise = Kernel("normalise", _jit(_normalise_py))


def _arcs_py(
    v: np.ndarray, w: np.ndarray, times: np.ndarray, straight: float, x0: float, y0: float, yaw0: float,
    s0: float, c0: float, out: np.ndarray,
) -> None:  # fmt: skip
    """:func:`iaco_dwa.dwa.trajectories._arcs` (``times`` ``(1, K)``) and ``_arcs_at`` (``(N, K)``, each
    candidate its own) in one loop: ``out`` ``(N, K, 3)`` world poses of the constant ``(v, w)`` arcs from
    ``(x0, y0, yaw0)`` (heading sine and cosine ``s0``, ``c0``). The same float operations, in the same order,
    as the numpy code (sin and cos are the C library's in both)."""
    rows = times.shape[0]
    for i in range(v.shape[0]):
        vi, wi = v[i], w[i]
        line = abs(wi) < straight
        r = i if rows > 1 else 0
        for k in range(times.shape[1]):
            t = times[r, k]
            yaw = yaw0 + wi * t
            if line:
                out[i, k, 0] = x0 + vi * t * c0
                out[i, k, 1] = y0 + vi * t * s0
            else:
                out[i, k, 0] = x0 + vi / wi * (math.sin(yaw) - s0)
                out[i, k, 1] = y0 - vi / wi * (math.cos(yaw) - c0)
            out[i, k, 2] = yaw


arcs = Kernel("arcs", _jit(_arcs_py))


def _moving_gap_mins_py(
    robot: np.ndarray, robot_speed: np.ndarray, t: np.ndarray, h: float, pts: np.ndarray, vel: np.ndarray,
    stop: np.ndarray, back: np.ndarray, robot_radius: float, radius: float, clearance: np.ndarray,
    hit: np.ndarray, by_point: np.ndarray,
) -> None:  # fmt: skip
    """What :func:`iaco_dwa.dwa.moving.moving_clearance` reads of ``_moving_gaps`` (the ``(N, M, K)`` gap
    bounds between the robot paths ``robot`` ``(N, K+1 or 1, 2)`` and the points ``pts`` moving at ``vel``,
    over the ``K`` intervals of ``t``), without the ``(N, M, K)`` arrays: ``clearance`` ``(N,)`` the smallest
    gap of each path, ``hit`` ``(N, K)`` whether some point's gap is <= 0 in an interval, ``by_point`` ``(N,
    M)`` each point's smallest gap. Each gap by the same float operations, in the same order, as the numpy
    code (hypot is the C library's in both); the minima are exact."""
    n, m, k = robot.shape[0], pts.shape[0], t.shape[0] - 1
    standing_robot = robot.shape[1] == 1
    ox, oy = np.empty((m, k + 1)), np.empty((m, k + 1))
    u_speed = np.empty((m, k))
    for p in range(m):
        for j in range(k + 1):
            tm = min(t[j], stop[p]) - (max(t[j] - stop[p], 0.0) if back[p] else 0.0)
            ox[p, j], oy[p, j] = pts[p, 0] + vel[p, 0] * tm, pts[p, 1] + vel[p, 1] * tm
        speed = math.hypot(vel[p, 0], vel[p, 1])
        for j in range(k):
            u_speed[p, j] = 0.0 if (not back[p] and t[j] >= stop[p] - 1e-12) else speed
    d = np.empty(k + 1)
    for i in range(n):
        best = math.inf
        for j in range(k):
            hit[i, j] = False
        for p in range(m):
            for j in range(k + 1):
                r = 0 if standing_robot else j
                d[j] = math.hypot(robot[i, r, 0] - ox[p, j], robot[i, r, 1] - oy[p, j])
            low_p = math.inf
            for j in range(k):
                low = 0.5 * (d[j] + d[j + 1] - (robot_speed[i, j] + u_speed[p, j]) * h)
                low = min(low, min(d[j], d[j + 1]))
                gap = low - robot_radius - radius
                if gap <= 0.0:
                    hit[i, j] = True
                low_p = min(low_p, gap)
            by_point[i, p] = low_p
            best = min(best, low_p)
        clearance[i] = best


moving_gap_mins = Kernel("moving_gap_mins", _jit(_moving_gap_mins_py))


def _scan_hits_py(
    dist: np.ndarray, draw: np.ndarray, noise_std: float, u: np.ndarray, dropout: float, min_range: float,
    max_range: float, ox: float, oy: float, dirs: np.ndarray, ranges: np.ndarray, valid: np.ndarray,
    pts: np.ndarray,
) -> int:  # fmt: skip
    """The range scan's noise, limits and hit points (:meth:`sim.sensors.RangeScanner.scan`) in one loop: ray
    ``i`` is valid when ``min_range <= dist[i] < max_range`` and ``u[i] >= dropout``; its range is ``max(dist[i]
    + draw[i] * noise_std, 0)`` (``inf`` where not valid) and its hit ``(ox, oy) + range * dirs[i, :2]``, written
    in ray order to ``pts``; returns how many. The same float operations as the numpy code."""
    k = 0
    for i in range(dist.shape[0]):
        r = dist[i] + draw[i] * noise_std
        ok = dist[i] >= min_range and dist[i] < max_range and u[i] >= dropout
        valid[i] = ok
        if ok:
            r = r if r >= 0.0 else 0.0
            ranges[i] = r
            pts[k, 0], pts[k, 1] = ox + r * dirs[i, 0], oy + r * dirs[i, 1]
            k += 1
        else:
            ranges[i] = math.inf
    return k


scan_hits = Kernel("scan_hits", _jit(_scan_hits_py))
