"""The free-space clearing's test as one compiled loop (issue 17; the numpy code it replaces is
:func:`sim.agents.clearing.seen_through_numpy`, kept as the reference and the path without numba).

The numpy code is some twenty numpy calls over the memory's few hundred points every control tick; their set-up,
not the arithmetic, was its cost (~0.1 ms a tick on the carton room). The loop makes the same decisions: a
remembered point is *passed* by a ray when, among the rays whose bearing lies within ``asin(lateral /
distance)`` of the point's, one has the point ahead of the origin, less than ``lateral`` from its line and more
than ``beyond`` nearer than its return. That last test is plain arithmetic (differences, a quotient, products and
sums, compared), done by the same float operations in the same order as the numpy code, so it is bit for bit the
same. Only the bearing window depends on ``arctan2`` and ``arcsin``, which numpy computes with its own SIMD code
(on an AVX-512 machine ~7 % of ``arctan2`` and ~1.5 % of ``arcsin`` results differ from the C library's in the last
bit). So the loop searches a window wider by ``eps`` (a margin far above those few ulps); a ray that passes the
point from well inside the window is in numpy's window too, one that passes it from within ``eps`` of the
window's edge might not be, and then the loop answers "undecided" (``-1``) and the caller runs the numpy code.
``tests/test_clear_exact.py`` checks the result against the numpy code, with rays placed on the window's edge.
"""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA, _jit, _jit_after
from iaco_dwa._kernels import _memory_keep_py as _keep
from iaco_dwa._map_kernels import _on_map_py as _mapped
from iaco_dwa.aot import Kernel, njit_globals

__all__ = ["EPS", "memory_step", "seen_through"]

#: The bearing window's margin [rad]: numpy's and the C library's ``arctan2``/``arcsin`` differ by a few ulps
#: (~1e-15 rad at pi); 1e-9 rad is a millionfold margin and, at 4 m, a band of 4 nm beside the window's edge.
EPS = 1e-9


def _seen_through_py(
    points: np.ndarray,
    ox: float,
    oy: float,
    hits: np.ndarray,
    lateral: float,
    beyond: float,
    eps: float,
    out: np.ndarray,
) -> int:
    """``out[k]``: whether a ray from ``(ox, oy)`` to one of ``hits`` ``(N, 2)`` passes ``points[k]`` (see the
    module); returns how many points are passed, or ``-1`` when a ray passes a point from within ``eps`` [rad]
    of its bearing window's edge and no ray from well inside does (numpy's window decides that one)."""
    k = points.shape[0]
    n = hits.shape[0]
    for p in range(k):
        out[p] = False
    if k == 0 or n == 0:
        return 0
    hb = np.empty(n)
    hr = np.empty(n)
    rmax = -np.inf
    for i in range(n):
        dx = hits[i, 0] - ox
        dy = hits[i, 1] - oy
        hb[i] = np.arctan2(dy, dx)
        hr[i] = np.hypot(dx, dy)
        if hr[i] != hr[i]:
            return 0  # numpy's max is NaN: no point is nearer than it
        if hr[i] > rmax:
            rmax = hr[i]
    order = np.argsort(hb, kind="mergesort")
    ext_b = np.empty(3 * n)
    ext_i = np.empty(3 * n, dtype=np.int64)
    two_pi = 2 * math.pi
    for j in range(n):
        b = hb[order[j]]
        ext_b[j] = b - two_pi  # around the wrap, as the numpy code
        ext_b[n + j] = b
        ext_b[2 * n + j] = b + two_pi
        ext_i[j] = order[j]
        ext_i[n + j] = order[j]
        ext_i[2 * n + j] = order[j]
    far = rmax - beyond
    passed = 0
    for p in range(k):
        rx = points[p, 0] - ox
        ry = points[p, 1] - oy
        pd = np.hypot(rx, ry)
        if not (pd > lateral and pd < far):
            continue
        pb = np.arctan2(ry, rx)
        x = lateral / pd
        # >= asin(x) + eps (x / sqrt(1 - x^2) is tan(asin(x)), and asin(x) <= pi / 2): the window searched
        # holds numpy's, and at most pi + 2 eps wide it holds no ray twice (numpy's count cap never bites)
        wide = min(x / np.sqrt(1.0 - x * x), 0.5 * math.pi) + eps
        j = np.searchsorted(ext_b, pb - wide, side="left")
        stop = min(j + n, 3 * n)
        top = pb + wide
        sure = False
        edge = False
        while j < stop and ext_b[j] <= top:
            i = ext_i[j]
            b = ext_b[j]
            j += 1
            if hr[i] == 0.0:
                continue  # numpy's unit vector is NaN there: no test passes
            ux = (hits[i, 0] - ox) / hr[i]
            uy = (hits[i, 1] - oy) / hr[i]
            along = rx * ux + ry * uy
            across = abs(rx * uy - ry * ux)
            if along > 0 and across < lateral and hr[i] > along + beyond:
                half = np.arcsin(x)  # numpy's window is pb +- half, give or take a few ulps
                if b >= pb - half + eps and b <= pb + half - eps:
                    sure = True
                    break
                edge = True
        if sure:
            out[p] = True
            passed += 1
        elif edge:
            return -1
    return passed


seen_through = Kernel("seen_through", _jit(_seen_through_py))


_passed = _seen_through_py  # the helper's name in memory_step (the kernel's own function stays a plain one)


def _memory_step_py(old: np.ndarray, old_t: np.ndarray, ox: float, oy: float, hits: np.ndarray, lateral: float,
                    beyond: float, eps: float, gox: float, goy: float, res: float, height: int,
                    mapped: np.ndarray, new: np.ndarray, t: float, since: float, blind: float,
                    keep_range: float, voxel: float, out: np.ndarray, out_t: np.ndarray) -> int:  # fmt: skip
    """The obstacle memory's tick in one call: :meth:`sim.agents.memory.ObstacleMemory.clear` of the points
    ``old`` (times ``old_t``) by the rays from ``(ox, oy)`` to ``hits`` (``lateral``, ``beyond``; the passed
    points on the map, :func:`iaco_dwa._map_kernels.on_map` of ``mapped``, never cleared), then
    :meth:`~sim.agents.memory.ObstacleMemory.update` with the confirmed hits ``new`` at ``t`` (robot at
    ``(ox, oy)``; ``since``, ``blind``, ``keep_range``, ``voxel``): the remembered points into ``out``, ``out_t``
    (``len(new) + len(old)`` long); returns their number, or ``-1`` when the clearing is undecided
    (:func:`_seen_through_py`) and nothing was written. The same helpers as the separate calls, in their order."""
    k = old.shape[0]
    kept = old
    kept_t = old_t
    if k:
        gone = np.empty(k, dtype=np.bool_)
        n = _passed(old, ox, oy, hits, lateral, beyond, eps, gone)
        if n < 0:
            return -1
        if n:
            idx = np.flatnonzero(gone)
            sub = np.empty((idx.shape[0], 2))
            for j in range(idx.shape[0]):
                sub[j, 0] = old[idx[j], 0]
                sub[j, 1] = old[idx[j], 1]
            fixed = np.empty(idx.shape[0], dtype=np.bool_)
            _mapped(sub, gox, goy, res, height, mapped, fixed)
            m = 0
            for j in range(idx.shape[0]):
                if fixed[j]:
                    gone[idx[j]] = False
                else:
                    m += 1
            if m:
                kept = np.empty((k - m, 2))
                kept_t = np.empty(k - m)
                c = 0
                for i in range(k):
                    if not gone[i]:
                        kept[c, 0] = old[i, 0]
                        kept[c, 1] = old[i, 1]
                        kept_t[c] = old_t[i]
                        c += 1
    return _keep(new, kept, kept_t, t, ox, oy, since, blind, keep_range, voxel, out, out_t)


#: The plain loops :func:`_memory_step_py` calls, made numba functions by :func:`jit_helpers`.
_HELPERS = ("_passed", "_mapped", "_keep")


def jit_helpers() -> None:
    """Make :data:`_HELPERS` numba functions, once (before :func:`_memory_step_py` is compiled)."""
    if HAVE_NUMBA:
        njit_globals(globals(), _HELPERS)


_with_helpers = _jit_after(jit_helpers)


memory_step = Kernel("memory_step", _with_helpers(_memory_step_py))
