"""One colony run on the move graph: iterations of ants, pheromone updates, the best paths found."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from iaco_dwa.colony.equations import (
    adaptive_q0,
    adaptive_rho,
    angle_factor,
    ant_system_update,
    line_factor,
    reward_punish_update,
)
from iaco_dwa.colony.params import ACOParams
from iaco_dwa.colony.walk import _get_shortcut, _get_walk, _recount_lengths
from iaco_dwa.errors import ParameterError
from iaco_dwa.gridgraph import STEP, GridGraph
from iaco_dwa.work import check_colony_work

__all__ = ["ColonyRun", "run_colony"]


@dataclass(frozen=True, eq=False)
class ColonyRun:
    """What one colony run found on the move graph (before any path optimisation).

    Attributes:
        best_nodes: ``(K,)`` node numbers of the best path (empty if no ant ever arrived).
        best_length: Its length [m] (``inf`` if none).
        candidates: Node paths of the shortest distinct iteration-best paths of the run, shortest first
            (at most ``ACOParams.candidates``; the first is ``best_nodes``), for the path optimisation.
        best_per_iteration: ``(n_iterations,)`` best-so-far length after each iteration [m].
        iterations: First iteration (1-based) at which the best-so-far length reached its final value.
        lost_ants: Ants dropped in dead ends over all iterations.
    """

    best_nodes: np.ndarray
    best_length: float
    candidates: tuple[np.ndarray, ...]
    best_per_iteration: np.ndarray
    iterations: int
    lost_ants: int


def _generator(rng: np.random.Generator | int | None) -> np.random.Generator:
    if rng is None:
        return np.random.default_rng(0)
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, int | np.integer) and not isinstance(rng, bool):
        return np.random.default_rng(int(rng))
    raise ParameterError(
        f"rng must be a numpy.random.Generator, an int seed or None, got {type(rng).__name__}"
    )


def _offer(pool: list[tuple[float, np.ndarray]], length: float, path: np.ndarray, cap: int) -> None:
    """Keep the ``cap`` shortest distinct paths in ``pool`` (sorted by length, stable for equal lengths)."""
    if len(pool) >= cap and length >= pool[-1][0] - 1e-12:
        return
    for ln, q in pool:
        if abs(ln - length) <= 1e-9 and q.shape == path.shape and np.array_equal(q, path):
            return
    k = len(pool)
    while k > 0 and pool[k - 1][0] > length + 1e-9:
        k -= 1
    pool.insert(k, (length, path.copy()))
    del pool[cap:]


def _heuristic(graph: GridGraph, start: int, goal: int, p: ACOParams) -> tuple[np.ndarray, float]:
    """The heuristic of every move ``(N, 8)`` (``eta^beta mu^lambda`` of its target cell, Eqs 1-2; 0 for
    moves off the graph) and the straight start-goal distance ``L_sg`` [m]."""
    res = graph.grid.resolution
    gcell = (int(graph.cells[goal, 0]), int(graph.cells[goal, 1]))
    scell = graph.cells[start]
    nbr = graph.nbr
    d_goal = np.hypot(graph.cells[:, 0] - gcell[0], graph.cells[:, 1] - gcell[1])  # [cells]
    eta = 1.0 / np.maximum(d_goal, 0.5)
    node_h = eta**p.beta
    if p.angle_heuristic:
        if p.mu_mode == "x_axis":
            mu = angle_factor(graph.cells, gcell, p.mu_min)
        else:
            mu = line_factor(graph.cells, (int(scell[0]), int(scell[1])), gcell, p.mu_min)
        node_h = node_h * mu**p.lam
    valid = nbr >= 0
    heur = np.where(valid, node_h[np.where(valid, nbr, 0)], 0.0)
    l_sg = float(math.hypot(scell[0] - gcell[0], scell[1] - gcell[1])) * res
    return heur, l_sg


@dataclass(frozen=True, eq=False)
class _Ants:
    """The walk's buffers of one iteration: ``nodes``, ``moves`` ``(A, N)``, ``length`` [m], ``nsteps``."""

    nodes: np.ndarray
    moves: np.ndarray
    length: np.ndarray
    nsteps: np.ndarray

    @classmethod
    def empty(cls, n_ants: int, n: int) -> _Ants:
        """Buffers for ``n_ants`` ants on a graph of ``n`` nodes."""
        return cls(
            np.full((n_ants, n), -1, dtype=np.int64),
            np.full((n_ants, n), -1, dtype=np.int64),
            np.zeros(n_ants),
            np.zeros(n_ants, dtype=np.int64),
        )

    def edges(self, a: int) -> tuple[np.ndarray, np.ndarray]:
        """The edges ``(nodes, moves)`` of ant ``a``'s path."""
        return (self.nodes[a, : self.nsteps[a]], self.moves[a, : self.nsteps[a]])

    def dead_edges(self, arrived: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The last edge of every ant that moved but did not arrive (``dead_end="punish"``)."""
        stuck = np.flatnonzero(~arrived & (self.nsteps > 0))
        last = self.nsteps[stuck] - 1
        return (self.nodes[stuck, last], self.moves[stuck, last])


class _Best:
    """The best-so-far path of a run and the pool of its shortest distinct iteration-best paths."""

    def __init__(self) -> None:
        self.length = math.inf
        self.nodes = np.zeros(0, dtype=np.int64)
        self.edges: tuple[np.ndarray, np.ndarray] | None = None
        self.pool: list[tuple[float, np.ndarray]] = []

    def offer(self, ants: _Ants, ib: int, cap: int) -> None:
        """The iteration's best ant ``ib``: the new best-so-far if shorter; offered to the pool of ``cap``."""
        lb = float(ants.length[ib])
        ns = int(ants.nsteps[ib])
        if lb < self.length - 1e-9:
            self.length = lb
            self.nodes = ants.nodes[ib, : ns + 1].copy()
            self.edges = (ants.nodes[ib, :ns].copy(), ants.moves[ib, :ns].copy())
        _offer(self.pool, lb, ants.nodes[ib, : ns + 1], cap)

    def candidates(self) -> tuple[np.ndarray, ...]:
        """The pool's node paths, shortest first."""
        return tuple(c for _, c in self.pool)


def _first(curve: np.ndarray, best_len: float) -> int:
    """The first iteration (1-based) at which the best-so-far length reached ``best_len`` (0: never)."""
    if math.isfinite(best_len):
        return int(np.flatnonzero(np.abs(curve - best_len) <= 1e-9)[0]) + 1
    return 0


def _update(
    tau: np.ndarray,
    p: ACOParams,
    rho: float,
    ants: _Ants,
    ok: np.ndarray,
    ib: int,
    iw: int,
    best_edges: tuple[np.ndarray, np.ndarray] | None,
    best_len: float,
    tmin: float,
    tmax: float,
) -> None:
    """The pheromone update of an iteration in which the ants ``ok`` arrived, in place: Eqs (5)-(7) (reward
    the best-so-far or the iteration's best ``ib``, punish its worst ``iw``) or the Ant System update."""
    if p.reward_punish:
        if p.elitist and best_edges is not None:
            rew, l_rew = best_edges, best_len
        else:
            rew = ants.edges(ib)
            l_rew = float(ants.length[ib])
        lw = float(ants.length[iw])
        pun = None
        if lw > l_rew + 1e-9:
            pun = ants.edges(iw)
        reward_punish_update(tau, rho, p.Q, rew, l_rew, pun, lw, tmin, tmax)
    else:
        edges = [ants.edges(a) for a in ok]
        ant_system_update(tau, rho, p.Q, edges, [float(ants.length[a]) for a in ok], tmin, tmax)


def run_colony(
    graph: GridGraph, start: int, goal: int, params: ACOParams, rng: np.random.Generator
) -> ColonyRun:
    """Run ``n_iterations`` iterations of ``n_ants`` ants from node ``start`` to node ``goal``.

    Raises:
        ParameterError: if the run would exceed the colony's work limits (:func:`iaco_dwa.work.check_colony_work`).
    """
    p = params
    check_colony_work(p, graph.n)
    res = graph.grid.resolution
    n = graph.n
    nbr = graph.nbr
    heur, l_sg = _heuristic(graph, start, goal, p)
    tau0 = p.tau0 if p.tau0 is not None else p.Q / max(l_sg, res)
    tmin, tmax = p.tau_min * tau0, p.tau_max * tau0
    tau = np.full((n, 8), tau0)
    step = STEP * res
    walk = _get_walk(p.backend, p.dead_end == "backtrack")
    a_n = p.n_ants
    ants = _Ants.empty(a_n, n)
    nodes, moves, length, nsteps = ants.nodes, ants.moves, ants.length, ants.nsteps
    arrived = np.zeros(a_n, dtype=bool)
    best = _Best()
    curve = np.full(p.n_iterations, math.inf)
    lost = 0
    backtrack = p.dead_end == "backtrack"
    cut = _get_shortcut(p.backend) if p.shortcut else None
    pos_buf = np.full(n, -1, dtype=np.int64)
    for it in range(1, p.n_iterations + 1):
        q0 = adaptive_q0(it, p.n_iterations) if p.adaptive_q0 else p.q0
        w = heur if p.alpha == 0 else (tau * heur if p.alpha == 1 else tau**p.alpha * heur)
        walk(w, nbr, step, start, goal, a_n, q0, rng, nodes, moves, length, nsteps, arrived)
        if backtrack:
            _recount_lengths(moves, nsteps, arrived, step, length)
        if cut is not None:
            cut(nodes, moves, nsteps, arrived, nbr, step, length, pos_buf)
        ok = np.flatnonzero(arrived)
        lost += a_n - ok.size
        if ok.size:
            lens = length[ok]
            ib = int(ok[np.argmin(lens)])
            iw = int(ok[np.argmax(lens)])
            best.offer(ants, ib, p.candidates)
        curve[it - 1] = best.length
        if p.dead_end == "punish":
            dead_edges = ants.dead_edges(arrived)
        if not ok.size:
            if p.dead_end == "punish":
                tau[dead_edges] = tmin
            continue
        rho = (
            adaptive_rho(it, p.n_iterations, p.rho_min, p.rho_max, l_sg, best.length)
            if p.adaptive_rho
            else p.rho
        )
        _update(tau, p, rho, ants, ok, ib, iw, best.edges, best.length, tmin, tmax)
        if p.dead_end == "punish":
            tau[dead_edges] = tmin
    return ColonyRun(best.nodes, best.length, best.candidates(), curve, _first(curve, best.length), lost)
