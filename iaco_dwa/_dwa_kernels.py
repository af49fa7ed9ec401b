"""The paper's static DWA step (:data:`~iaco_dwa.dwa.PAPER_DWA` without moving obstacles) as two compiled calls
(issue 17; :mod:`iaco_dwa.dwa.fast` calls them, the parts pipeline of :mod:`iaco_dwa.dwa.planner` is the
reference and the path without numba).

On the carton room one step is ~185 candidates and ~400 obstacle points: the exact clearance's arithmetic is ~45
us, the parts' thirty-odd numpy calls and objects around it as much again (~0.16 ms a step in all, ~0.08 ms
here). :func:`_window_py` builds the
candidates of the dynamic window (with Eq (10)) and their arcs; :func:`_score_py` checks them (static clearance,
braking condition, speed cap) and scores them (the critics of Eq (9), ``delta``, the total, the argmax). Between
the two the caller takes numpy's ``tan`` and ``arctan2`` of what the first one wrote: those are the only
transcendental functions of the step that the parts take from numpy, whose SIMD code differs from the C
library's in the last bit for some arguments (on an AVX-512 machine ~7 % of ``arctan2`` results), so they stay
numpy's. Everything else is ``+ - * /``, ``sqrt``, comparisons and the C library's ``sin``/``cos`` (which the
parts' compiled geometry uses too): the same float operations in the same order as the parts' code, so the same
bits (``tests/test_dwa_fast.py`` compares every field of the decision). The helpers are the parts' own kernels
(:mod:`iaco_dwa._kernels`): the arcs' geometry, the exact clearance with its broad phase, ``delta``.

:func:`_fuzzy_raw_py` is the fuzzy weight update (:meth:`iaco_dwa.fuzzy.FuzzyWeights.raw_outputs`, ~40 us of
Python floats and small numpy calls a tick) in one call: interpolation, min and max select among values, and
numpy's pairwise sums of the centroid are rebuilt as numpy adds them (``tests/test_fuzzy_kernel.py``).

:func:`_confirm_hash_py` is the hit confirmation's count (:class:`sim.agents.confirm.HitConfirmation`) by hash
sets instead of a sort and sorted searches: integers only, the same answer.

numpy's tie rules are kept where a signed zero could tell them apart: ``np.minimum(a, b)`` is ``a if a < b else
b``, ``np.maximum(a, b)`` is ``a if a > b else b``, ``np.clip(x, lo, hi)`` is the minimum of the maximum.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from iaco_dwa import _kernels
from iaco_dwa._kernels import HAVE_NUMBA
from iaco_dwa.aot import Kernel, njit_globals

__all__ = [
    "EMPTY_KEY",
    "ROWS",
    "confirm_hash",
    "dwa_score",
    "dwa_window",
    "fuzzy_raw",
    "jit_helpers",
    "nearest_sq",
]

#: The rows of the ``(len(ROWS), N)`` block :func:`_window_py` writes: the candidates' ``v, w``, their arcs'
#: geometry relative to the start (``rad, cx, cy, ex, ey``, as :func:`_kernels._arc_geometry_py`), the goal as
#: seen from each arc's end (``gdx, gdy``: numpy's ``arctan2`` of them is the heading critic's bearing), the
#: end heading ``yaw``, and ``half = 0.5 w T`` (numpy's ``tan`` of it is the broad phase's ``tan_half``).
ROWS = ("v", "w", "rad", "cx", "cy", "ex", "ey", "gdx", "gdy", "yaw", "half")

# the parts' kernels (and the fuzzy update's helpers, below), made numba functions by jit_helpers() before these
# are compiled
_geometry = _kernels._arc_geometry_py
_clearance = _kernels._arc_clearance_py
_normalise = _kernels._normalise_py
_HELPERS = ("_geometry", "_clearance", "_normalise", "_membership", "_pairwise_sum", "_probe")


def jit_helpers() -> None:
    """Make the helpers numba functions (their own helpers in :mod:`iaco_dwa._kernels` first), once."""
    if HAVE_NUMBA:
        _kernels.jit_helpers()
        njit_globals(globals(), _HELPERS)


#: The fallback of these kernels: numba's JIT of ``fn`` once the helpers are numba functions.
_make = _kernels._jit_after(jit_helpers)


def _window_py(
    v_lo: float, v_res: float, n_grid_v: int, nv: int, v_hi: float, w_lo: float, w_res: float, n_grid_w: int,
    nw: int, w_hi: float, corr: bool, v_max: float, t: float, straight: float, x0: float, y0: float,
    yaw0: float, s0: float, c0: float, gx: float, gy: float, cand: np.ndarray, curved: np.ndarray,
    rows: np.ndarray, end: np.ndarray,
) -> int:  # fmt: skip
    """The candidates of the window and their arcs over ``[0, t]``: ``nv`` speeds, ``v_lo + v_res k`` for the
    ``n_grid_v`` first and ``v_hi`` for one more (as :func:`~iaco_dwa.dwa.trajectories._samples` appends it),
    likewise ``nw`` turn rates, every speed with every turn rate (speed-major), with Eq (10)'s ``w' = clip(|v| /
    v_max * w, w_lo, w_hi)`` when ``corr``. Writes ``cand`` ``(N, 2)`` the candidates, ``curved`` ``(N,)``,
    ``rows`` (:data:`ROWS`; more rows are left alone) and ``end`` ``(N, 3)`` the world end poses; returns how many arcs sweep pi or more
    (``|w| t >= pi``; with none the exact clearance applies to all)."""
    i = 0
    wide = 0
    for a in range(nv):
        va = v_lo + v_res * float(a) if a < n_grid_v else v_hi
        for b in range(nw):
            wb = w_lo + w_res * float(b) if b < n_grid_w else w_hi
            if corr:
                x = abs(va) / v_max * wb
                x = x if x > w_lo else w_lo
                wb = x if x < w_hi else w_hi
            cand[i, 0], cand[i, 1] = va, wb
            rows[0, i], rows[1, i] = va, wb
            rows[10, i] = 0.5 * wb * t
            if not abs(wb) * t < math.pi:
                wide += 1
            i += 1
    _geometry(rows[0], rows[1], t, straight, x0, y0, yaw0, s0, c0, curved, rows[2:7], end)
    for k in range(i):
        rows[7, k] = gx - end[k, 0]
        rows[8, k] = gy - end[k, 1]
        rows[9, k] = end[k, 2]
    return wide


dwa_window = Kernel("dwa_window", _make(_window_py))


def _score_py(
    points: np.ndarray, x0: float, y0: float, tan_half: np.ndarray, m: float, c0: float, s0: float,
    curved: np.ndarray, rows: np.ndarray, t: float, radius: float, robot_radius: float, brake: float,
    v_cap: float, bearing: np.ndarray, cap: float, alpha: float, beta: float, gamma: float, forward: bool,
    by_sum: bool, clearance: np.ndarray, ok: np.ndarray, mask: np.ndarray, raw: np.ndarray, norm: np.ndarray,
    total: np.ndarray,
) -> int:  # fmt: skip
    """Check and score the candidates of :func:`_window_py` (``rows``, ``curved``); returns the chosen one (the
    first with the highest total) or -1 when none is admissible.

    ``clearance`` ``(N,)``: :class:`~iaco_dwa.dwa.checks.StaticClearance`'s (the exact distance to the obstacle
    discs ``points`` of ``radius``, within ``m`` of the arcs' box, less ``robot_radius``); ``ok`` ``(3, N)``: the
    static clearance's, the braking condition's (``|v| <= brake``) and the speed cap's (``v_cap``, ``inf``:
    none) verdicts; ``mask``: all three; ``raw`` ``(3, N)``: heading (``bearing`` numpy's), dist (saturated at
    ``cap``), velocity (``forward``: ``max(v, 0)``), NaN where rejected; ``norm`` ``(3, N)``, zeros on entry:
    ``delta`` (``by_sum`` or min-max); ``total``: Eq (9) with ``alpha, beta, gamma``, ``-inf`` where rejected."""
    n = curved.shape[0]
    v = rows[0]
    _clearance(points, x0, y0, tan_half, m, c0, s0, curved, rows[2], rows[3], rows[4], rows[5], rows[6],
               rows[1], v, t, radius, clearance)  # fmt: skip
    limit = math.inf
    if math.isfinite(v_cap) and n > 0:
        lo = v[0]
        for i in range(1, n):
            lo = v[i] if v[i] < lo else lo
        limit = (lo if lo > v_cap else v_cap) + 1e-9  # Python's max(v_cap, min)
    two_pi = 2.0 * math.pi
    for i in range(n):
        c = clearance[i] - robot_radius
        clearance[i] = c
        ok[0, i] = not c <= 0.0
        ok[1, i] = not abs(v[i]) > brake
        ok[2, i] = v[i] <= limit if math.isfinite(v_cap) else True
        mask[i] = ok[0, i] and ok[1, i] and ok[2, i]
        raw[0, i] = math.pi - abs((bearing[i] - rows[9, i] + math.pi) % two_pi - math.pi)
        raw[1, i] = c if c < cap else cap
        vi = v[i]
        raw[2, i] = (vi if vi > 0.0 else 0.0) if forward else abs(vi)
    _normalise(raw, mask, by_sum, norm)
    any_ok = False
    for i in range(n):
        if mask[i]:
            any_ok = True
            g = norm[0, i] * alpha  # sum_k w_k norm_k left to right (iaco_dwa.dots.dot)
            g = g + norm[1, i] * beta
            total[i] = g + norm[2, i] * gamma
        else:
            total[i] = -math.inf
            raw[0, i] = raw[1, i] = raw[2, i] = math.nan
    if not any_ok:
        return -1
    chosen, best = 0, total[0]  # np.argmax: the first of the largest (the first NaN, if any)
    for i in range(1, n):
        if math.isnan(best):
            break
        g = total[i]
        if g > best or math.isnan(g):
            chosen, best = i, g
    return chosen


dwa_score = Kernel("dwa_score", _make(_score_py))


def _membership(rows: np.ndarray, top: float, step: float, x: float, out: np.ndarray) -> None:
    """:meth:`iaco_dwa.fuzzy.FuzzyWeights._mu`: the memberships ``out`` ``(3,)`` of ``x`` (clamped to ``[0,
    top]``, Python's ``min(max(x, 0.0), top)``) by linear interpolation of the sampled ``rows`` ``(3, U)``."""
    x = 0.0 if 0.0 > x else x
    x = top if top < x else x
    s = x / step
    i = min(int(s), rows.shape[1] - 2)
    f = s - i
    for k in range(3):
        out[k] = rows[k, i] + (rows[k, i + 1] - rows[k, i]) * f


def _pairwise_sum(a: np.ndarray) -> float:
    """numpy's sum of ``a`` (at most 128 values: its pairwise sum of one block, eight running sums), from 0."""
    n = a.shape[0]
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return 0.0 + res
    r = np.empty(8)
    for j in range(8):
        r[j] = a[j]
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[i]
        i += 1
    return 0.0 + res


def _fuzzy_raw_py(
    gd: float, hd_deg: float, od: float, gd_rows: np.ndarray, hd_rows: np.ndarray, od_rows: np.ndarray,
    tops: np.ndarray, steps: np.ndarray, pair: np.ndarray, rules: np.ndarray, counts: np.ndarray,
    out_curves: np.ndarray, centroid_w: np.ndarray, eps: float, out: np.ndarray,
) -> None:  # fmt: skip
    """:meth:`iaco_dwa.fuzzy.FuzzyWeights.raw_outputs` in one call: ``out`` ``(5,)`` the defuzzified outputs.

    The memberships of ``gd``, ``hd_deg``, ``od`` (inputs 0, 1, 2; universes ``tops``, ``steps``); output ``k``
    reads inputs ``pair[k]``; its term ``t`` is concluded by the rules ``rules[k, t, :counts[k, t]]`` (row
    term, column term); rule strength = Python's ``min``, term activation = Python's ``max`` (the first of
    the largest; 0 without rules), clipping = ``np.minimum``, aggregation = the maximum over the terms, and
    the centroid's moment and area numpy's pairwise sums of the products with ``centroid_w`` ``(2, U)`` (U at
    most 128), from 0; the area at least ``eps``."""
    mu = np.empty((3, 3))
    _membership(gd_rows, tops[0], steps[0], gd, mu[0])
    _membership(hd_rows, tops[1], steps[1], hd_deg, mu[1])
    _membership(od_rows, tops[2], steps[2], od, mu[2])
    u = out_curves.shape[1]
    agg, prod = np.empty(u), np.empty(u)
    act = np.empty(3)
    for k in range(5):
        a, b = mu[pair[k, 0]], mu[pair[k, 1]]
        for t in range(3):
            best = 0.0
            for r in range(counts[k, t]):
                x, y = a[rules[k, t, r, 0]], b[rules[k, t, r, 1]]
                s = y if y < x else x  # Python's min(x, y)
                if r == 0 or s > best:  # Python's max over the list
                    best = s
            act[t] = best
        for j in range(u):
            m = act[0] if act[0] < out_curves[0, j] else out_curves[0, j]  # np.minimum
            for t in range(1, 3):
                c = act[t] if act[t] < out_curves[t, j] else out_curves[t, j]
                m = m if m > c else c  # the maximum over the terms
            agg[j] = m
        for j in range(u):
            prod[j] = agg[j] * centroid_w[0, j]
        moment = _pairwise_sum(prod)
        for j in range(u):
            prod[j] = agg[j] * centroid_w[1, j]
        area = _pairwise_sum(prod)
        out[k] = moment / (area if area > eps else eps)


fuzzy_raw = Kernel("fuzzy_raw", _make(_fuzzy_raw_py))


#: The empty slot of :func:`_confirm_hash_py`'s tables (no cell key is this small).
EMPTY_KEY = -(2**63)


def _probe(table: np.ndarray, key: Any, insert: bool) -> bool:
    """Whether ``key`` is in the open-addressing ``table`` (a power of two long); with ``insert`` it is put there
    if it is not."""
    mask = table.shape[0] - 1
    # the slot from the high half of a multiplicative hash (wrapping int64): neighbouring cells' keys differ by 1
    # or _ROW, and the former xor-shift put them in neighbouring slots, so linear probing walked long runs (2.8
    # probes a key on a carton scan's blocks, 1.04 now). Only where a key sits changes, not which keys are in it
    h = ((key * 6364136223846793005) >> 32) & mask
    while True:
        t = table[h]
        if t == key:
            return True
        if t == EMPTY_KEY:
            if insert:
                table[h] = key
            return False
        h = (h + 1) & mask


def _confirm_hash_py(
    pts: np.ndarray, cell: float, row: int, around: np.ndarray, ring: np.ndarray, lens: np.ndarray,
    tables: np.ndarray, head: int, k: int, rebuild: bool, ok: np.ndarray,
) -> int:  # fmt: skip
    """:meth:`sim.agents.confirm.HitConfirmation.filter` in one call, by hash sets: ``ok`` ``(N,)`` True where the
    cell key of hit ``i`` (``floor(p / cell)``, ``i * row + j``, as the numpy path computes it)
    lies in the blocks of at least ``k - 1`` of the past scans (``ring[s, :lens[s]]``, each indexed by
    ``tables[s]``); then this scan's blocks (each key plus ``around``, distinct) replace those of slot ``head``,
    the oldest (written to ``ring[head]`` and ``tables[head]``); returns how many. ``rebuild``: index every slot first
    (after the tables grew). Integers only: the same answer as the sorted search."""
    n_slots = tables.shape[0]
    if rebuild:
        tables[:, :] = EMPTY_KEY
        for s in range(n_slots):
            for j in range(lens[s]):
                _probe(tables[s], ring[s, j], True)
    n = pts.shape[0]
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        key = np.int64(math.floor(pts[i, 0] / cell)) * row + np.int64(math.floor(pts[i, 1] / cell))
        keys[i] = key
        seen = 1
        for s in range(n_slots):
            if _probe(tables[s], key, False):
                seen += 1
        ok[i] = seen >= k
    tables[head, :] = EMPTY_KEY
    m = 0
    for i in range(n):
        for d in range(around.shape[0]):
            key = keys[i] + around[d]
            if not _probe(tables[head], key, True):
                ring[head, m] = key
                m += 1
    return m


confirm_hash = Kernel("confirm_hash", _make(_confirm_hash_py))


def _nearest_sq_py(points: np.ndarray, x: float, y: float) -> float:
    """The smallest ``dx * dx + dy * dy`` from ``(x, y)`` to ``points`` ``(M, 2)``, ``M >= 1`` (what
    :meth:`iaco_dwa.dwa.obstacles.Obstacles.nearest_distance` takes the root of: each square as numpy's)."""
    best = math.inf
    for j in range(points.shape[0]):
        dx, dy = points[j, 0] - x, points[j, 1] - y
        sq = dx * dx + dy * dy
        if sq < best:
            best = sq
    return best


nearest_sq = Kernel("nearest_sq", _make(_nearest_sq_py))
