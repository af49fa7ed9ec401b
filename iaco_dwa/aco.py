"""Ant colony global planning on a grid: the classic ACO and the paper's IACO (section 3.1, Eqs 1-8).

One colony engine; every improvement of the paper is a switch of :class:`ACOParams`, so the rows of Table 1
are configurations of it:

===================  =====================================================================================
switch               what it turns on
===================  =====================================================================================
``angle_heuristic``  the angle factor mu of Eq (1) in the transition probability, Eq (2)
``adaptive_q0``      the pseudo-random transition of Eq (3) with the schedule of Eq (4)
``reward_punish``    the reward/punishment pheromone update of Eqs (5)-(7) (else the Ant System update)
``adaptive_rho``     the evaporation schedule of Eq (8) (else the constant ``rho``)
``optimise_path``    the key-node path optimisation of section 3.1.3 (:mod:`iaco_dwa.smoothing`)
===================  =====================================================================================

Two switches are not the paper's (departures, off in every preset; used by the ``iaco-bt`` and ``iaco-ls``
planners of :mod:`iaco_dwa.plan` for large maps): ``dead_end="backtrack"`` (ants step back out of dead ends
instead of being dropped) and ``shortcut`` (a local search on every arrived ant's grid path).

Presets: :meth:`ACOParams.classic` (all off), :meth:`ACOParams.simulation1` (all but ``optimise_path``),
:meth:`ACOParams.iaco` (all on; also the defaults).

Readings of the paper (``docs/DESIGN.md``), each a parameter:

* Eq (2), eta: the inverse distance from the candidate cell ``j`` to the goal, ``eta_j = 1 / d_jT`` with
  ``d`` in cells, as in the classic MATLAB demo; the goal itself gets ``eta = 1 / 0.5`` (as if half a cell
  away), more than any other cell. (The paper's text calls eta "the Euclidean distance"; taken literally that
  would push ants away from the goal.)
* Eq (1), mu: ``|x_T - x_j| / L_jT`` as written (x = east = column), floored at ``mu_min`` = 0.05 so it never
  zeroes a probability; ``mu = 1`` at the goal. Exponent ``lam`` (the paper's lambda, not given): 1.
  This reading depends on the axes (cells level with the goal score highest); ``mu_mode="line"`` offers an
  axis-free reading of the paper's Figure 2 (alignment of ``j -> T`` with ``S -> T``), which does better on
  the classic map (``experiments/bench/bench_aco.py``).
* Eqs (3)-(4): with probability ``q0`` the ant takes the arg-max of ``tau^alpha eta^beta mu^lambda``, else it
  draws from Eq (2); ``q0 = exp(-NC / (2 NC_max))`` with ``NC`` the 1-based iteration. Without the switch
  ``q0`` is the constant ``q0`` (0: pure roulette, the classic ACO).
* Eqs (5)-(7): after each iteration every edge evaporates by ``(1 - rho)``; the edges of the best path get
  ``+rho Q / L_best`` (Eq 6) and those of the iteration's worst path ``-rho 2Q / (L_best + L_worst)`` (Eq 7).
  ``L_best`` is the best-so-far path (``elitist=True``, default) or the iteration's best. Pheromone is then
  clamped to ``[tau_min, tau_max]`` (multiples of ``tau0``), so punishment never makes it negative or zero.
  Without the switch: Ant System, ``tau <- (1 - rho) tau + sum_k Q / L_k`` over the ants that arrived.
* Eq (8): ``rho = rho_min + (rho_max - rho_min) (NC / NC_max) (L_sg / L_gb)`` with ``L_sg`` the straight
  start-goal distance and ``L_gb`` the best-so-far length (``rho = rho_min`` before any ant arrived);
  ``rho_min = 0.2``, ``rho_max = 0.5`` bracket the paper's fixed 0.3.
* Pheromone lives on directed edges (cell, move); ``tau0 = Q / L_sg`` unless given (so a deposit
  ``Q / L`` is of the order of ``tau0``); bounds ``tau_min = 0.05 tau0`` and ``tau_max = 20 tau0`` (a ratio of
  400: the best path dominates the choice without ever zeroing another edge).
* Dead ends: an ant never revisits a cell (tabu list); an ant with no allowed move is dropped from the
  iteration and counted in ``lost_ants`` (``dead_end="punish"`` also sets the pheromone of its last edge to
  ``tau_min``). ``dead_end="backtrack"`` (not the paper's) lets it step back instead (a randomised
  depth-first walk), so on large dungeon maps ants are no longer lost by the hundred. Ants walk until they
  reach the goal or are dropped, so no step cap is needed (a walk enters each cell at most once, and a
  backtracking one leaves it at most once more). An iteration in which no ant arrives leaves the pheromone as it was.
* Path optimisation (IACO): the ``candidates`` shortest distinct iteration-best grid paths (default 1: the
  best) are optimised and the shortest result is returned with its grid path.
* Lengths are in metres (cells times the resolution). ``iterations`` is the first iteration at which the
  best-so-far length reached its final value.

The ant walk runs all ants in lock-step. Two interchangeable back-ends give the same result bit for bit
(same generator, same draws, same arithmetic): a numpy one that steps all ants at once with the precomputed
neighbour table, and a numba-compiled loop of the same steps (``backend="numba"``, the default when numba is
installed), which is what brings a run on the classic map under the 0.06 s target (see
``experiments/bench/bench_aco.py``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import STEP, GridGraph
from iaco_dwa.metrics import count_turns, grid_path_length, key_cells, path_length
from iaco_dwa.result import PlanResult

__all__ = ["ACOParams", "ColonyRun", "adaptive_q0", "adaptive_rho", "angle_factor", "plan", "run_colony"]

_numba: Any
try:  # pragma: no cover - exercised through the numba back-end tests
    import numba as _numba
except ImportError:  # pragma: no cover
    _numba = None

HAVE_NUMBA = _numba is not None


@dataclass(frozen=True)
class ACOParams:
    """Parameters of the ant colony (defaults: the paper's, section 4.1, with every improvement on).

    Attributes:
        n_ants: Ants per iteration [-].
        n_iterations: Iterations NC_max [-].
        alpha: Pheromone exponent of Eq (2) [-].
        beta: Distance-heuristic exponent of Eq (2) [-].
        lam: Angle-factor exponent lambda of Eq (2) [-] (not given in the paper).
        rho: Constant evaporation rate [-], used when ``adaptive_rho`` is off.
        rho_min: Smallest evaporation rate of Eq (8) [-].
        rho_max: Largest evaporation rate of Eq (8) [-].
        Q: Pheromone intensity of Eqs (5)-(7) [m] (deposits are Q / L with L in metres).
        q0: Constant exploitation probability of Eq (3) [-], used when ``adaptive_q0`` is off.
        tau0: Initial pheromone [-]; ``None``: Q / L_sg (straight start-goal distance [m]).
        tau_min: Lower pheromone bound [multiples of tau0].
        tau_max: Upper pheromone bound [multiples of tau0].
        mu_min: Floor of the angle factor mu of Eq (1) [-].
        dead_end: ``"drop"``: an ant with no allowed move is dropped and counted; ``"punish"``: also set the
            pheromone of the edge that led it into the dead end to ``tau_min``; ``"backtrack"`` (a departure
            from the paper, for large maze-like maps): the ant steps back along its path and chooses again,
            the dead-end cell staying in its tabu list (:func:`_walk_numpy`), so it is not lost.
        shortcut: Local search (a departure from the paper; ACO + local search as in Dorigo and Stuetzle's
            book): before the pheromone update every arrived ant's grid path is shortened by cutting out
            detours whose ends are one move apart (:func:`_shortcut_loop`). Off in every paper preset.
        mu_mode: ``"x_axis"``: Eq (1) as written (:func:`angle_factor`); ``"line"``: the cosine between
            ``j -> T`` and ``S -> T`` (:func:`line_factor`).
        corner_cutting: Allow a diagonal move past an occupied orthogonal cell.
        robot_radius: Clearance kept by the path optimisation [m] (QBot 2e: 0.35 m diameter / 2).
        angle_heuristic: Use mu (Eqs 1-2).
        adaptive_q0: Use the pseudo-random transition of Eqs (3)-(4).
        reward_punish: Use the reward/punishment update of Eqs (5)-(7).
        adaptive_rho: Use the evaporation schedule of Eq (8).
        optimise_path: Apply the key-node path optimisation (section 3.1.3).
        elitist: Reward the best-so-far path in Eq (6) (else the iteration's best).
        smoothing: Path optimisation method, see :func:`iaco_dwa.smoothing.optimise_path`.
        candidates: How many of the run's shortest distinct iteration-best grid paths are optimised; the
            shortest optimised one is returned [-].
        backend: Ant-walk back-end: ``"auto"`` (numba if installed), ``"numba"`` or ``"numpy"``.
    """

    n_ants: int = 50  # [-]
    n_iterations: int = 100  # [-]
    alpha: float = 1.0  # [-]
    beta: float = 7.0  # [-]
    lam: float = 1.0  # [-]
    rho: float = 0.3  # [-]
    rho_min: float = 0.2  # [-]
    rho_max: float = 0.5  # [-]
    Q: float = 1.0  # [m]
    q0: float = 0.0  # [-]
    tau0: float | None = None  # [-]
    tau_min: float = 0.05  # [x tau0]
    tau_max: float = 20.0  # [x tau0]
    mu_min: float = 0.05  # [-]
    dead_end: str = "drop"
    shortcut: bool = False
    mu_mode: str = "x_axis"
    corner_cutting: bool = False
    robot_radius: float = 0.175  # [m]
    angle_heuristic: bool = True
    adaptive_q0: bool = True
    reward_punish: bool = True
    adaptive_rho: bool = True
    optimise_path: bool = True
    elitist: bool = True
    smoothing: str = "greedy"
    candidates: int = 1  # [-]
    backend: str = "auto"

    def __post_init__(self) -> None:
        for name in ("n_ants", "n_iterations", "candidates"):
            v = getattr(self, name)
            if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < 1:
                raise ParameterError(f"ACOParams.{name} must be a whole number >= 1, got {v!r}")
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise ParameterError(f"ACOParams.{f.name} must be finite, got {v!r}")
        for name in ("alpha", "beta", "lam"):
            if getattr(self, name) < 0:
                raise ParameterError(f"ACOParams.{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("rho", "rho_min", "rho_max"):
            v = getattr(self, name)
            if not 0.0 < v < 1.0:
                raise ParameterError(f"ACOParams.{name} must lie in (0, 1), got {v!r}")
        if self.rho_min > self.rho_max:
            raise ParameterError(f"ACOParams.rho_min ({self.rho_min}) exceeds rho_max ({self.rho_max})")
        if self.Q <= 0:
            raise ParameterError(f"ACOParams.Q must be > 0, got {self.Q!r}")
        if not 0.0 <= self.q0 <= 1.0:
            raise ParameterError(f"ACOParams.q0 must lie in [0, 1], got {self.q0!r}")
        if self.tau0 is not None and not (math.isfinite(self.tau0) and self.tau0 > 0):
            raise ParameterError(f"ACOParams.tau0 must be > 0 (or None), got {self.tau0!r}")
        if not 0.0 < self.tau_min <= 1.0 <= self.tau_max:
            raise ParameterError(
                f"ACOParams needs 0 < tau_min <= 1 <= tau_max (multiples of tau0), got {self.tau_min}, {self.tau_max}"
            )
        if not 0.0 < self.mu_min <= 1.0:
            raise ParameterError(f"ACOParams.mu_min must lie in (0, 1], got {self.mu_min!r}")
        if self.robot_radius < 0:
            raise ParameterError(f"ACOParams.robot_radius must be >= 0 m, got {self.robot_radius!r}")
        from iaco_dwa.smoothing import METHODS

        if self.smoothing not in METHODS:
            raise ParameterError(
                f"ACOParams.smoothing must be one of {', '.join(METHODS)}, got {self.smoothing!r}"
            )
        if self.mu_mode not in ("x_axis", "line"):
            raise ParameterError(f"ACOParams.mu_mode must be x_axis or line, got {self.mu_mode!r}")
        if self.dead_end not in ("drop", "punish", "backtrack"):
            raise ParameterError(
                f"ACOParams.dead_end must be drop, punish or backtrack, got {self.dead_end!r}"
            )
        if self.backend not in ("auto", "numba", "numpy"):
            raise ParameterError(f"ACOParams.backend must be auto, numba or numpy, got {self.backend!r}")
        if self.backend == "numba" and not HAVE_NUMBA:
            raise ParameterError("ACOParams.backend='numba' but numba is not installed")

    @classmethod
    def iaco(cls, **overrides: Any) -> ACOParams:
        """IACO: every improvement on (Table 1, row "IACO")."""
        return cls(**overrides)

    @classmethod
    def simulation1(cls, **overrides: Any) -> ACOParams:
        """Table 1's "Simulation 1": every improvement but the path optimisation."""
        return replace(cls(optimise_path=False), **overrides)

    @classmethod
    def classic(cls, **overrides: Any) -> ACOParams:
        """The classic ACO (Ant System with roulette choice, constant rho, eta = 1/d only)."""
        base = cls(
            angle_heuristic=False,
            adaptive_q0=False,
            reward_punish=False,
            adaptive_rho=False,
            optimise_path=False,
            q0=0.0,
        )
        return replace(base, **overrides)


# ---------------------------------------------------------------------- the equations
def angle_factor(cells: np.ndarray, goal: tuple[int, int], mu_min: float) -> np.ndarray:
    """Eq (1): ``mu_j = |x_T - x_j| / L_jT`` for cells ``(N, 2)`` ``(row, col)``, floored at ``mu_min``.

    ``x`` is the east coordinate (the column); ``L_jT`` the straight distance to the goal. ``mu = 1`` at the
    goal itself. Scale-free, so cells and metres give the same value.
    """
    c = np.asarray(cells, dtype=float).reshape(-1, 2)
    dx = np.abs(goal[1] - c[:, 1])
    dist = np.hypot(goal[0] - c[:, 0], dx)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu = np.where(dist > 0, dx / np.where(dist > 0, dist, 1.0), 1.0)
    return np.maximum(mu, mu_min)


def line_factor(
    cells: np.ndarray, start: tuple[int, int], goal: tuple[int, int], mu_min: float
) -> np.ndarray:
    """Alternative reading of Eq (1): cosine between the directions ``j -> T`` and ``S -> T``, floored.

    Measures how well a cell lies on the ideal line ``L_ST`` of the paper's Figure 2 as seen from the goal;
    1 at the goal and on the line, ``mu_min`` at right angles or behind.
    """
    c = np.asarray(cells, dtype=float).reshape(-1, 2)
    st = np.array([goal[0] - start[0], goal[1] - start[1]], dtype=float)
    jt = np.array(goal, dtype=float)[None, :] - c
    nj = np.hypot(jt[:, 0], jt[:, 1])
    ns = math.hypot(st[0], st[1])
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.where((nj > 0) & (ns > 0), (jt @ st) / np.where(nj > 0, nj, 1.0) / max(ns, 1e-300), 1.0)
    return np.maximum(cos, mu_min)


def adaptive_q0(iteration: int, n_iterations: int) -> float:
    """Eq (4): ``q0 = exp(-(NC / NC_max) / 2)`` for the 1-based iteration NC."""
    return math.exp(-0.5 * iteration / n_iterations)


def adaptive_rho(
    iteration: int, n_iterations: int, rho_min: float, rho_max: float, l_sg: float, l_gb: float
) -> float:
    """Eq (8): ``rho = rho_min + (rho_max - rho_min) (NC / NC_max) (L_sg / L_gb)``; ``rho_min`` if no best yet."""
    if not math.isfinite(l_gb) or l_gb <= 0:
        return rho_min
    return rho_min + (rho_max - rho_min) * (iteration / n_iterations) * min(l_sg / l_gb, 1.0)


def reward_punish_update(
    tau: np.ndarray,
    rho: float,
    q: float,
    best_edges: tuple[np.ndarray, np.ndarray],
    l_best: float,
    worst_edges: tuple[np.ndarray, np.ndarray] | None,
    l_worst: float,
    tau_min: float,
    tau_max: float,
) -> None:
    """Eqs (5)-(7) in place: evaporate all, reward the best path, punish the worst, clamp.

    Args:
        tau: ``(N, 8)`` pheromone on directed edges (cell, move), updated in place.
        rho: Evaporation rate [-].
        q: Pheromone intensity Q [m].
        best_edges: ``(nodes, moves)`` of the best path's edges.
        l_best: Its length [m].
        worst_edges: Edges of the worst path (``None``: no punishment, e.g. it is the best path).
        l_worst: Its length [m].
        tau_min: Absolute lower bound.
        tau_max: Absolute upper bound.
    """
    tau *= 1.0 - rho
    tau[best_edges] += rho * q / l_best
    if worst_edges is not None:
        tau[worst_edges] -= rho * 2.0 * q / (l_best + l_worst)
    np.clip(tau, tau_min, tau_max, out=tau)


def ant_system_update(
    tau: np.ndarray,
    rho: float,
    q: float,
    edges: list[tuple[np.ndarray, np.ndarray]],
    lengths: list[float],
    tau_min: float,
    tau_max: float,
) -> None:
    """The classic update in place: ``tau <- (1 - rho) tau + sum_k Q / L_k`` over arrived ants, clamped."""
    tau *= 1.0 - rho
    for e, ln in zip(edges, lengths, strict=True):
        np.add.at(tau, e, q / ln)
    np.clip(tau, tau_min, tau_max, out=tau)


# ---------------------------------------------------------------------- the ant walk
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
    n = w.shape[0]
    visited = np.zeros((n_ants, n), dtype=bool)
    visited[:, start] = True
    nodes[:, 0] = start
    length[:] = 0.0
    nsteps[:] = 0
    arrived[:] = False
    pos = np.full(n_ants, start, dtype=np.int64)
    act = np.arange(n_ants)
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
        c = np.cumsum(ww, axis=1)
        tot = c[:, -1]
        alive = tot > 0.0
        kg = ww.argmax(axis=1)
        kr = np.count_nonzero(c <= (u[:, 1] * tot)[:, None], axis=1)
        last = 7 - (ww[:, ::-1] > 0.0).argmax(axis=1)
        kr = np.minimum(kr, last)
        k = np.where(u[:, 0] < q0, kg, kr)
        keep = alive.copy()
        if backtrack:  # stuck ants step back one cell
            st = act[~alive]
            sb = nsteps[st] - 1
            back = sb >= 0
            st, sb = st[back], sb[back]
            keep[np.flatnonzero(~alive)[back]] = True
            nsteps[st] = sb
            length[st] -= step[moves[st, sb]]
            pos[st] = nodes[st, sb]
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
    n = w.shape[0]
    visited = np.zeros((n_ants, n), dtype=np.bool_)
    pos = np.empty(n_ants, dtype=np.int64)
    act = np.empty(n_ants, dtype=np.int64)
    c = np.empty(8)
    for a in range(n_ants):
        visited[a, start] = True
        nodes[a, 0] = start
        length[a] = 0.0
        nsteps[a] = 0
        arrived[a] = False
        pos[a] = start
        act[a] = a
    if start == goal:
        for a in range(n_ants):
            arrived[a] = True
        return
    na = n_ants
    while na > 0:
        u = rng.random((na, 2))
        nn = 0
        for i in range(na):
            a = act[i]
            p = pos[a]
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
            if not tot > 0.0:
                s = nsteps[a] - 1
                if backtrack and s >= 0:  # step back one cell and choose again next step
                    nsteps[a] = s
                    length[a] -= step[moves[a, s]]
                    pos[a] = nodes[a, s]
                    act[nn] = a
                    nn += 1
                continue  # otherwise a dead end (or back at the start with no move): dropped
            if u[i, 0] < q0:
                k = kg
            else:
                r = u[i, 1] * tot
                k = 0
                for m in range(8):
                    if c[m] <= r:
                        k += 1
                if k > last:
                    k = last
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


_walk_numba: Any = None


def _get_walk(backend: str, backtrack: bool = False) -> Any:
    """The ant walk of ``backend`` with the 13 arguments of :func:`_walk_numpy`; ``backtrack``: the walk of
    ``dead_end="backtrack"``."""
    global _walk_numba
    if backend == "numpy" or (backend == "auto" and not HAVE_NUMBA):
        fn: Any = _walk_numpy
    else:
        assert _numba is not None
        if _walk_numba is None:
            _walk_numba = _numba.njit(cache=True, nogil=True)(_walk_loop)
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


_shortcut_numba: Any = None


def _get_shortcut(backend: str) -> Any:
    """The local search of ``shortcut=True`` for ``backend`` (numba-compiled unless ``"numpy"``)."""
    global _shortcut_numba
    if backend == "numpy" or (backend == "auto" and not HAVE_NUMBA):
        return _shortcut_loop
    if _shortcut_numba is None:
        assert _numba is not None
        _shortcut_numba = _numba.njit(cache=True, nogil=True)(_shortcut_loop)
    return _shortcut_numba


# ---------------------------------------------------------------------- the colony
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


def run_colony(
    graph: GridGraph, start: int, goal: int, params: ACOParams, rng: np.random.Generator
) -> ColonyRun:
    """Run ``n_iterations`` iterations of ``n_ants`` ants from node ``start`` to node ``goal``."""
    p = params
    res = graph.grid.resolution
    gcell = (int(graph.cells[goal, 0]), int(graph.cells[goal, 1]))
    scell = graph.cells[start]
    n = graph.n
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
    tau0 = p.tau0 if p.tau0 is not None else p.Q / max(l_sg, res)
    tmin, tmax = p.tau_min * tau0, p.tau_max * tau0
    tau = np.full((n, 8), tau0)
    step = STEP * res

    walk = _get_walk(p.backend, p.dead_end == "backtrack")
    a_n = p.n_ants
    nodes = np.full((a_n, n), -1, dtype=np.int64)
    moves = np.full((a_n, n), -1, dtype=np.int64)
    length = np.zeros(a_n)
    nsteps = np.zeros(a_n, dtype=np.int64)
    arrived = np.zeros(a_n, dtype=bool)

    best_len = math.inf
    best_nodes = np.zeros(0, dtype=np.int64)
    best_edges: tuple[np.ndarray, np.ndarray] | None = None
    pool: list[tuple[float, np.ndarray]] = []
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
            lb = float(length[ib])
            ns = int(nsteps[ib])
            if lb < best_len - 1e-9:
                best_len = lb
                best_nodes = nodes[ib, : ns + 1].copy()
                best_edges = (nodes[ib, :ns].copy(), moves[ib, :ns].copy())
            _offer(pool, lb, nodes[ib, : ns + 1], p.candidates)
        curve[it - 1] = best_len
        if p.dead_end == "punish":
            stuck = np.flatnonzero(~arrived & (nsteps > 0))
            last = nsteps[stuck] - 1
            dead_edges = (nodes[stuck, last], moves[stuck, last])
        if not ok.size:
            if p.dead_end == "punish":
                tau[dead_edges] = tmin
            continue
        rho = (
            adaptive_rho(it, p.n_iterations, p.rho_min, p.rho_max, l_sg, best_len)
            if p.adaptive_rho
            else p.rho
        )
        if p.reward_punish:
            if p.elitist and best_edges is not None:
                rew, l_rew = best_edges, best_len
            else:
                rew = (nodes[ib, : nsteps[ib]], moves[ib, : nsteps[ib]])
                l_rew = float(length[ib])
            lw = float(length[iw])
            pun = None
            if lw > l_rew + 1e-9:
                pun = (nodes[iw, : nsteps[iw]], moves[iw, : nsteps[iw]])
            reward_punish_update(tau, rho, p.Q, rew, l_rew, pun, lw, tmin, tmax)
        else:
            edges = [(nodes[a, : nsteps[a]], moves[a, : nsteps[a]]) for a in ok]
            ant_system_update(tau, rho, p.Q, edges, [float(length[a]) for a in ok], tmin, tmax)
        if p.dead_end == "punish":
            tau[dead_edges] = tmin
    if math.isfinite(best_len):
        first = int(np.flatnonzero(np.abs(curve - best_len) <= 1e-9)[0]) + 1
    else:
        first = 0
    return ColonyRun(best_nodes, best_len, tuple(c for _, c in pool), curve, first, lost)


def _fail(
    name: str, reason: str, n_it: int, lost: int, t0: float, curve: np.ndarray | None = None
) -> PlanResult:
    return PlanResult(
        planner=name,
        success=False,
        reason=reason,
        cells=np.zeros((0, 2), dtype=np.int64),
        waypoints=np.zeros((0, 2)),
        length=math.inf,
        grid_length=math.inf,
        turns=0,
        iterations=0,
        best_per_iteration=np.full(n_it, math.inf) if curve is None else curve,
        lost_ants=lost,
        runtime_s=time.perf_counter() - t0,
    )


def plan(
    grid: GridMap,
    start_cell: Any,
    goal_cell: Any,
    params: ACOParams | None = None,
    rng: np.random.Generator | int | None = None,
    name: str = "iaco",
) -> PlanResult:
    """Plan with the ant colony (and, if switched on, the key-node optimisation).

    Args:
        grid: Map to plan on (its cells must keep the robot clear; see :mod:`iaco_dwa.smoothing`).
        start_cell: ``(row, col)`` start.
        goal_cell: ``(row, col)`` goal.
        params: :class:`ACOParams` (``None``: IACO defaults).
        rng: Generator or seed (``None``: seed 0). Same seed, same result.
        name: Planner name recorded in the result.

    Raises:
        MapError: start or goal outside the map or in an obstacle.
        ParameterError: ``params`` is not an :class:`ACOParams`.
    """
    t0 = time.perf_counter()
    p = ACOParams.iaco() if params is None else params
    if not isinstance(p, ACOParams):
        raise ParameterError(f"planner {name!r} needs ACOParams, got {type(p).__name__}")
    s = grid.check_cell(start_cell, "start")
    g = grid.check_cell(goal_cell, "goal")
    gen = _generator(rng)
    graph = GridGraph.build(grid, p.corner_cutting)
    si, gi = graph.node(s), graph.node(g)
    if si == gi:  # nothing to search: the one-cell path
        cells = graph.cells[[si]]
        return PlanResult(
            name,
            True,
            "",
            cells,
            grid.cell_to_world(cells),
            0.0,
            0.0,
            0,
            0,
            np.zeros(p.n_iterations),
            0,
            time.perf_counter() - t0,
        )
    if not graph.reachable(si)[gi]:
        return _fail(name, "goal unreachable from start", p.n_iterations, 0, t0)
    run = run_colony(graph, si, gi, p, gen)
    if not run.best_nodes.size:
        return _fail(
            name, "all ants lost in dead ends", p.n_iterations, run.lost_ants, t0, run.best_per_iteration
        )
    cells = graph.cells[run.best_nodes]
    glen = grid_path_length(cells, grid.resolution)
    if p.optimise_path:
        from iaco_dwa.smoothing import optimise_path

        best_wp: np.ndarray | None = None
        best_wl = math.inf
        for t in run.candidates:
            tc = graph.cells[t]
            wp = optimise_path(grid, tc, clearance=p.robot_radius, method=p.smoothing)
            wl = path_length(wp)
            if wl < best_wl - 1e-12:
                best_wp, best_wl, cells = wp, wl, tc
        assert best_wp is not None
        waypoints = best_wp
    else:
        waypoints = grid.cell_to_world(key_cells(cells))
    return PlanResult(
        planner=name,
        success=True,
        reason="",
        cells=cells,
        waypoints=waypoints,
        length=path_length(waypoints),
        grid_length=glen,
        turns=count_turns(waypoints),
        iterations=run.iterations,
        best_per_iteration=run.best_per_iteration,
        lost_ants=run.lost_ants,
        runtime_s=time.perf_counter() - t0,
    )
