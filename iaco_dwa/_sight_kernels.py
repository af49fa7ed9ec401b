"""Compiled line of sight and sub-goal look-ahead (issue 17).

:meth:`iaco_dwa.grid.GridMap.line_of_sight` is a small compiled call (``segment_box_min``) wrapped in a dozen
Python lines (the map's edges, the ends inside an obstacle, the cap), and the look-ahead of
:meth:`iaco_dwa.hybrid.SubgoalTracker.target` calls it from a bisection 3-6 times a control tick: the Python
around the call cost more than the call. ``sight`` is the whole of ``line_of_sight`` in one compiled call and
``look_ahead`` the whole of ``target`` (its polyline, its bisections and :meth:`~iaco_dwa.hybrid.SubgoalTracker._back_on_leg`)
in one. Both do the same float operations in the same order as the Python they replace (the same ``min``/``max``
choices, ``hypot`` from the C library as numpy's, no fused multiply-add), so they give the same answers bit for
bit (``tests/test_sight_kernels.py`` compares them on random cases). Compiled ahead of time with the other kernels
(:mod:`iaco_dwa.aot`), else numba's JIT of the same loops.
"""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA, _jit_after
from iaco_dwa._kernels import _segment_box_min_py as _box_min
from iaco_dwa.aot import Kernel, njit_globals

__all__ = ["look_ahead", "sight"]


def _clearance(px: float, py: float, qx: float, qy: float, limit: float, edges: bool, x0: float, x1: float,
               y0: float, y1: float, ox: float, oy: float, res: float, occ: np.ndarray, lo: np.ndarray,
               hi: np.ndarray) -> float:  # fmt: skip
    """:meth:`iaco_dwa.grid.GridMap.segment_clearance` of the segment ``p``-``q``: the map's extent
    ``x0, x1, y0, y1``, origin ``(ox, oy)``, cell ``res``, occupancy ``occ`` and boundary boxes ``lo``, ``hi``
    (``boundary_boxes``). Python's ``min``/``max`` written out (the first of equal values is kept)."""
    best = limit
    if edges:
        for k in range(2):
            ax = px if k == 0 else qx
            ay = py if k == 0 else qy
            m = ax - x0  # min(ax - x0, x1 - ax, ay - y0, y1 - ay)
            if x1 - ax < m:
                m = x1 - ax
            if ay - y0 < m:
                m = ay - y0
            if y1 - ay < m:
                m = y1 - ay
            v = 0.0  # max(0.0, m)
            if m > v:
                v = m
            if v < best:  # min(best, v)
                best = v
        if best <= 0.0:
            return 0.0
    if lo.shape[0] == 0:
        return best
    height, width = occ.shape
    for k in range(2):  # an end inside an obstacle touches it
        ax = px if k == 0 else qx
        ay = py if k == 0 else qy
        c = math.floor((ax - ox) / res)
        r = height - 1 - math.floor((ay - oy) / res)
        if 0 <= r < height and 0 <= c < width and occ[r, c]:
            return 0.0
    cap = best if math.isfinite(best) else 1e300
    d = _box_min(px, py, qx, qy, lo, hi, cap)
    return d if d < best else best


def _see(px: float, py: float, qx: float, qy: float, margin: float, geo: np.ndarray, occ: np.ndarray,
         lo: np.ndarray, hi: np.ndarray) -> bool:  # fmt: skip
    """:meth:`iaco_dwa.grid.GridMap.line_of_sight` with ``clearance = margin`` (already ``max(clearance, 0)``)
    and edges; ``geo``: ``x0, x1, y0, y1, ox, oy, res`` of the map."""
    d = _clearance(px, py, qx, qy, margin + 1e-6, True, geo[0], geo[1], geo[2], geo[3], geo[4], geo[5], geo[6],
                   occ, lo, hi)  # fmt: skip
    return d > 0.0 if margin == 0.0 else d >= margin


def _sight_py(px: float, py: float, qx: float, qy: float, margin: float, geo: np.ndarray, occ: np.ndarray,
              lo: np.ndarray, hi: np.ndarray) -> bool:  # fmt: skip
    """:func:`_see` as a kernel."""
    return _see(px, py, qx, qy, margin, geo, occ, lo, hi)


def _point(at: float, px: float, py: float, tail: np.ndarray, seg: np.ndarray, cum: np.ndarray,
           out: np.ndarray) -> None:  # fmt: skip
    """``target``'s ``point(at)`` into ``out[0:2]``: the polyline robot ``(px, py)`` -> ``tail``, its segments'
    lengths ``seg`` and arc lengths ``cum``."""
    n = seg.shape[0]
    k = 0  # bisect_right(cum, at) - 1, clamped to the segments
    while k + 1 < cum.shape[0] and cum[k + 1] <= at:
        k += 1
    if k > n - 1:
        k = n - 1
    t = (at - cum[k]) / seg[k] if seg[k] > 0 else 0.0
    f = t  # min(max(t, 0.0), 1.0)
    if 0.0 > f:
        f = 0.0
    if 1.0 < f:
        f = 1.0
    ax = px if k == 0 else tail[k - 1, 0]
    ay = py if k == 0 else tail[k - 1, 1]
    bx, by = tail[k, 0], tail[k, 1]
    out[0] = ax + f * (bx - ax)
    out[1] = ay + f * (by - ay)


def _look_ahead_py(px: float, py: float, tail: np.ndarray, tail_seg: np.ndarray, lookahead: float, step: float,
                   reacquire: bool, leg: bool, lx: float, ly: float, margin: float, geo: np.ndarray,
                   occ: np.ndarray, lo: np.ndarray, hi: np.ndarray, out: np.ndarray) -> None:  # fmt: skip
    """:meth:`iaco_dwa.hybrid.SubgoalTracker.target` with ``can_see`` :func:`_see` (``margin``, the map ``geo``,
    ``occ``, ``lo``, ``hi``) from the robot ``(px, py)``, into ``out[0:2]``. ``tail`` ``(M, 2)``: the sub-goals
    from the current one, ``tail_seg`` ``(M - 1,)`` their segments' lengths (``_polyline``'s); ``leg``: the route
    has a leg before the current sub-goal, starting at ``(lx, ly)`` (``_back_on_leg``)."""
    m = tail.shape[0]
    seg = np.empty(m)
    cum = np.empty(m + 1)
    gx, gy = tail[0, 0], tail[0, 1]
    seg[0] = math.hypot(gx - px, gy - py)
    for k in range(1, m):
        seg[k] = tail_seg[k - 1]
    cum[0] = 0.0
    run = 0.0
    for k in range(m):
        run = seg[k] if k == 0 else run + seg[k]
        cum[k + 1] = run
    s = lookahead  # min(lookahead, cum[-1])
    if cum[m] < s:
        s = float(cum[m])
    first = cum[1]
    q = np.empty(2)
    back = False
    if s > first:
        _point(s, px, py, tail, seg, cum, q)
        if not _see(px, py, q[0], q[1], margin, geo, occ, lo, hi):
            if reacquire and not _see(px, py, gx, gy, margin, geo, occ, lo, hi):
                back = True
            else:
                lo_s, hi_s = first, s
                while hi_s - lo_s > step:
                    mid = 0.5 * (lo_s + hi_s)
                    _point(mid, px, py, tail, seg, cum, q)
                    if _see(px, py, q[0], q[1], margin, geo, occ, lo, hi):
                        lo_s = mid
                    else:
                        hi_s = mid
                s = lo_s
    elif reacquire and not _see(px, py, gx, gy, margin, geo, occ, lo, hi):
        back = True
    if back:  # _back_on_leg
        out[0], out[1] = gx, gy
        if not leg:
            return
        dx, dy = gx - lx, gy - ly
        ln = math.hypot(dx, dy)
        f = 1.0
        if ln > 0:
            f = ((px - lx) * dx + (py - ly) * dy) / (ln * ln)  # vdot(p - a, cur - a) / ln**2, clamped
            if 0.0 > f:
                f = 0.0
            if 1.0 < f:
                f = 1.0
        if not _see(px, py, lx + f * dx, ly + f * dy, margin, geo, occ, lo, hi):
            return
        top = 1.0
        while (top - f) * ln > step:
            mid = 0.5 * (f + top)
            if _see(px, py, lx + mid * dx, ly + mid * dy, margin, geo, occ, lo, hi):
                f = mid
            else:
                top = mid
        out[0], out[1] = lx + f * dx, ly + f * dy
        return
    if s > first:
        _point(s, px, py, tail, seg, cum, out)
    else:
        out[0], out[1] = gx, gy


#: The plain loops the kernels call: numba functions (found by name among this module's globals) before the
#: kernels are compiled, by :func:`jit_helpers`.
_HELPERS = ("_box_min", "_clearance", "_see", "_point")


def jit_helpers() -> None:
    """Make :data:`_HELPERS` numba functions, once (before a kernel of this module is compiled)."""
    if HAVE_NUMBA:
        njit_globals(globals(), _HELPERS)


_with_helpers = _jit_after(jit_helpers)


sight = Kernel("sight", _with_helpers(_sight_py))
look_ahead = Kernel("look_ahead", _with_helpers(_look_ahead_py))
