"""The ant walk and the local search of the colony, as numpy and as numba-compiled loops.

The two walk back-ends give the same result bit for bit (same generator, same draws, same arithmetic):
:func:`_walk_numpy` steps all ants at once with the precomputed neighbour table, :func:`_walk_loop` is the
same steps as loops for numba. The compiled loops are those of :mod:`iaco_dwa.aot` when it is built, else
numba's JIT, compiled at their first call (``cache=True``); numba is imported only when the JIT is needed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from iaco_dwa.aot import Kernel, njit_globals
from iaco_dwa.colony.params import HAVE_NUMBA

__all__: list[str] = []  # private to the colony; iaco_dwa.aco re-exports what tests use


def _start_numpy(
    n: int,
    start: int,
    n_ants: int,
    nodes: np.ndarray,
    length: np.ndarray,
    nsteps: np.ndarray,
    arrived: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every ant at ``start`` with an empty path; returns the tabu lists ``(A, n)``, positions, active ants."""
    visited = np.zeros((n_ants, n), dtype=bool)
    visited[:, start] = True
    nodes[:, 0] = start
    length[:] = 0.0
    nsteps[:] = 0
    arrived[:] = False
    pos = np.full(n_ants, start, dtype=np.int64)
    act = np.arange(n_ants)
    return visited, pos, act


def _choose_numpy(ww: np.ndarray, u: np.ndarray, q0: float) -> tuple[np.ndarray, np.ndarray]:
    """Eqs (2)-(3) for every active ant: the chosen move ``k (A,)`` and whether it has one, ``alive (A,)``.

    ``ww (A, 8)``: the weights of the allowed moves (0 elsewhere); ``u (A, 2)``: the step's uniforms.
    """
    c = np.cumsum(ww, axis=1)
    tot = c[:, -1]
    alive = tot > 0.0
    kg = ww.argmax(axis=1)
    kr = np.count_nonzero(c <= (u[:, 1] * tot)[:, None], axis=1)
    last = 7 - (ww[:, ::-1] > 0.0).argmax(axis=1)
    kr = np.minimum(kr, last)
    k = np.where(u[:, 0] < q0, kg, kr)
    return k, alive


def _step_back_numpy(
    act: np.ndarray,
    alive: np.ndarray,
    keep: np.ndarray,
    nodes: np.ndarray,
    moves: np.ndarray,
    length: np.ndarray,
    nsteps: np.ndarray,
    pos: np.ndarray,
    step: np.ndarray,
) -> None:
    """``dead_end="backtrack"``: the stuck ants (``~alive``) that are not at the start step back one cell
    and stay active (``keep``, in place)."""
    st = act[~alive]
    sb = nsteps[st] - 1
    back = sb >= 0
    st, sb = st[back], sb[back]
    keep[np.flatnonzero(~alive)[back]] = True
    nsteps[st] = sb
    length[st] -= step[moves[st, sb]]
    pos[st] = nodes[st, sb]


def _walk_numpy(
    w: np.ndarray,
    nbr: np.ndarray,
    step: np.ndarray,
    start: int,
    goal: int,
    n_ants: int,
    q0: float,
    rng: np.random.Generator,
    nodes: np.ndarray,
    moves: np.ndarray,
    length: np.ndarray,
    nsteps: np.ndarray,
    arrived: np.ndarray,
    backtrack: bool = False,
) -> None:
    """All ants step together. Fills ``nodes (A, N)``, ``moves (A, N)``, ``length``, ``nsteps``, ``arrived``.

    Each step draws ``(active, 2)`` uniforms: column 0 decides arg-max vs roulette (Eq 3), column 1 is the
    roulette draw of Eq (2). An ant with no allowed move is dropped; with ``backtrack``
    (``dead_end="backtrack"``, a departure from the paper) it steps back to the previous cell of its path
    instead (the dead-end cell stays in its tabu list, so it is never entered again) and chooses again from
    there; it is dropped only when it is back at the start with no allowed move (which cannot happen when the
    goal is reachable). That walk is a randomised depth-first search, so it ends after at most ``2 N`` steps;
    ``nodes``/``moves`` hold the path without the abandoned branches, and a stuck ant consumes its draws of
    that step like a moving one.
    """
    visited, pos, act = _start_numpy(w.shape[0], start, n_ants, nodes, length, nsteps, arrived)
    if start == goal:
        arrived[:] = True
        return
    while act.size:
        p = pos[act]
        nb = nbr[p]
        ok = nb >= 0
        ok &= ~visited[act[:, None], np.where(ok, nb, 0)]
        ww = np.where(ok, w[p], 0.0)
        u = rng.random((act.size, 2))
        k, alive = _choose_numpy(ww, u, q0)
        keep = alive.copy()
        if backtrack:  # stuck ants step back one cell
            _step_back_numpy(act, alive, keep, nodes, moves, length, nsteps, pos, step)
        a = act[alive]
        k = k[alive]
        nxt = nb[alive, k]
        s = nsteps[a]
        moves[a, s] = k
        nodes[a, s + 1] = nxt
        nsteps[a] = s + 1
        length[a] += step[k]
        visited[a, nxt] = True
        pos[a] = nxt
        done = nxt == goal
        arrived[a[done]] = True
        keep[np.flatnonzero(alive)[done]] = False
        act = act[keep]


#: The helpers of :func:`_walk_loop`, made numba functions by :func:`inline_helpers`.
_HELPERS = ("_start_loop", "_weigh_loop", "_pick_loop")


def inline_helpers() -> None:
    """Make the helpers of :func:`_walk_loop` numba functions that are inlined into it when it is compiled
    (``inline="always"``: the compiled walk is the one loop it was before the helpers were split out). The
    compiled walk finds them by name among this module's globals, so they are replaced there, once; before
    that they are plain functions and this module imports no numba."""
    njit_globals(globals(), _HELPERS, inline="always")


def _njit(fn: Any) -> Any:
    """numba's JIT of a kernel of this module (compiled at its first call, ``cache=True``)."""
    import numba

    inline_helpers()
    return numba.njit(cache=True, nogil=True)(fn)


def _start_loop(
    n: int,
    start: int,
    n_ants: int,
    nodes: np.ndarray,
    length: np.ndarray,
    nsteps: np.ndarray,
    arrived: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - compiled by numba
    """:func:`_start_numpy` as a loop: the tabu lists ``(A, n)``, positions and active ants."""
    visited = np.zeros((n_ants, n), dtype=np.bool_)
    pos = np.empty(n_ants, dtype=np.int64)
    act = np.empty(n_ants, dtype=np.int64)
    for a in range(n_ants):
        visited[a, start] = True
        nodes[a, 0] = start
        length[a] = 0.0
        nsteps[a] = 0
        arrived[a] = False
        pos[a] = start
        act[a] = a
    return visited, pos, act


def _weigh_loop(
    w: np.ndarray, nbr: np.ndarray, visited: np.ndarray, a: int, p: int, c: np.ndarray
) -> tuple[float, int, int]:  # pragma: no cover - compiled by numba
    """Ant ``a`` at node ``p``: the running sums of its allowed moves' weights into ``c (8,)``; returns their
    total, the arg-max move (the first of equal ones) and the last move with a positive weight."""
    tot = 0.0
    kg = 0
    wg = -1.0
    last = 0
    for k in range(8):
        j = nbr[p, k]
        wk = 0.0
        if j >= 0 and not visited[a, j]:
            wk = w[p, k]
        tot += wk
        c[k] = tot
        if wk > wg:
            wg = wk
            kg = k
        if wk > 0.0:
            last = k
    return tot, kg, last


def _pick_loop(
    c: np.ndarray, u0: float, u1: float, q0: float, tot: float, kg: int, last: int
) -> int:  # pragma: no cover - compiled by numba
    """Eq (3): the arg-max move ``kg`` when ``u0 < q0``, else the roulette draw ``u1`` of Eq (2) on ``c``."""
    if u0 < q0:
        return kg
    r = u1 * tot
    k = 0
    for m in range(8):
        if c[m] <= r:
            k += 1
    if k > last:
        k = last
    return k


def _walk_loop(
    w: np.ndarray,
    nbr: np.ndarray,
    step: np.ndarray,
    start: int,
    goal: int,
    n_ants: int,
    q0: float,
    rng: np.random.Generator,
    nodes: np.ndarray,
    moves: np.ndarray,
    length: np.ndarray,
    nsteps: np.ndarray,
    arrived: np.ndarray,
    backtrack: bool,
) -> None:  # pragma: no cover - compiled by numba; its equality with _walk_numpy is tested
    """The same steps as :func:`_walk_numpy`, as loops for numba (identical draws and arithmetic)."""
    visited, pos, act = _start_loop(w.shape[0], start, n_ants, nodes, length, nsteps, arrived)
    c = np.empty(8)
    if start == goal:
        for a in range(n_ants):
            arrived[a] = True
        return
    na = n_ants
    while na > 0:
        nn = 0
        for i in range(na):
            # the step's two uniforms of each active ant, drawn in the order rng.random((na, 2)) fills them (the
            # same stream; drawn one by one they need no array a step: ~8 % of the walk)
            u0 = rng.random()
            u1 = rng.random()
            a = act[i]
            p = pos[a]
            tot, kg, last = _weigh_loop(w, nbr, visited, a, p, c)
            if not tot > 0.0:
                s = nsteps[a] - 1
                if backtrack and s >= 0:  # step back one cell and choose again next step
                    nsteps[a] = s
                    length[a] -= step[moves[a, s]]
                    pos[a] = nodes[a, s]
                    act[nn] = a
                    nn += 1
                continue  # otherwise a dead end (or back at the start with no move): dropped
            k = _pick_loop(c, u0, u1, q0, tot, kg, last)
            nxt = nbr[p, k]
            s = nsteps[a]
            moves[a, s] = k
            nodes[a, s + 1] = nxt
            nsteps[a] = s + 1
            length[a] += step[k]
            visited[a, nxt] = True
            pos[a] = nxt
            if nxt == goal:
                arrived[a] = True
            else:
                act[nn] = a
                nn += 1
        na = nn


_walk_numba = Kernel("walk", lambda: _njit(_walk_loop))


def _get_walk(backend: str, backtrack: bool = False) -> Any:
    """The ant walk of ``backend`` with the 13 arguments of :func:`_walk_numpy`; ``backtrack``: the walk of
    ``dead_end="backtrack"``."""
    if backend == "numpy" or (backend == "auto" and not HAVE_NUMBA):
        fn: Any = _walk_numpy
    else:
        fn = _walk_numba

    def walk(*args: Any) -> None:
        fn(*args, backtrack)

    return walk


def _recount_lengths(
    moves: np.ndarray, nsteps: np.ndarray, arrived: np.ndarray, step: np.ndarray, length: np.ndarray
) -> None:
    """Path lengths of the arrived ants from their move counts (straight and diagonal), in place.

    A backtracking walk adds and subtracts step lengths, which leaves rounding residue; counting gives
    two paths of the same make-up the same length bit for bit, whatever the walk that found them.
    """
    a = np.flatnonzero(arrived)
    if not a.size:
        return
    ns = nsteps[a]
    m = moves[a, : int(ns.max())] if ns.max() > 0 else np.zeros((a.size, 0), dtype=np.int64)
    inside = np.arange(m.shape[1])[None, :] < ns[:, None]
    nd = np.count_nonzero(inside & (m >= 4), axis=1)
    length[a] = (ns - nd) * step[0] + nd * step[4]


def _shortcut_loop(
    nodes: np.ndarray,
    moves: np.ndarray,
    nsteps: np.ndarray,
    arrived: np.ndarray,
    nbr: np.ndarray,
    step: np.ndarray,
    length: np.ndarray,
    pos: np.ndarray,
) -> None:
    """Local search ``shortcut=True`` (a departure from the paper): shorten every arrived ant's path in place.

    From the start, each step jumps to the furthest later cell of the same path that one legal move
    reaches (ties: the lowest move number), so a detour whose far end touches an earlier cell is cut out.
    The result is a legal, simple path from start to goal and never longer (a jump over ``m >= 2`` steps
    costs at most sqrt(2) < m cells). ``pos`` is an ``(N,)`` buffer of -1 (left as it was found).
    Plain Python loops: compiled by numba when installed, run as they are otherwise (same result).
    """
    tn = np.empty(nodes.shape[1], dtype=np.int64)
    tm = np.empty(nodes.shape[1], dtype=np.int64)
    for a in range(nodes.shape[0]):
        if not arrived[a]:
            continue
        n_old = nsteps[a]
        for i in range(n_old + 1):
            pos[nodes[a, i]] = i
        i = 0
        out = 0
        nd = 0
        while i < n_old:
            p = nodes[a, i]
            bj = -1
            bk = -1
            for k in range(8):
                j = nbr[p, k]
                if j >= 0 and pos[j] > bj:
                    bj = pos[j]
                    bk = k
            tm[out] = bk
            tn[out] = nodes[a, bj]
            if bk >= 4:
                nd += 1
            out += 1
            i = bj
        for i in range(n_old + 1):
            pos[nodes[a, i]] = -1
        for i in range(out):
            moves[a, i] = tm[i]
            nodes[a, i + 1] = tn[i]
        nsteps[a] = out
        length[a] = (out - nd) * step[0] + nd * step[4]


_shortcut_numba = Kernel("shortcut", lambda: _njit(_shortcut_loop))


def _get_shortcut(backend: str) -> Any:
    """The local search of ``shortcut=True`` for ``backend`` (numba-compiled unless ``"numpy"``)."""
    if backend == "numpy" or (backend == "auto" and not HAVE_NUMBA):
        return _shortcut_loop
    return _shortcut_numba
