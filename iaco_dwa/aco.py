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

The ant walk runs all ants in lock-step (:mod:`iaco_dwa.colony.walk`). Two interchangeable back-ends give the same result bit for bit
(same generator, same draws, same arithmetic): a numpy one that steps all ants at once with the precomputed
neighbour table, and a numba-compiled loop of the same steps (``backend="numba"``, the default when numba is
installed), which is what brings a run on the classic map under the 0.06 s target (see
``experiments/bench/bench_aco.py``).

The colony itself is in :mod:`iaco_dwa.colony` (parameters, equations, walk, run); this module plans with it
and re-exports its public names.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from iaco_dwa.colony.equations import (
    adaptive_q0,
    adaptive_rho,
    angle_factor,
    ant_system_update,
    line_factor,
    reward_punish_update,
)
from iaco_dwa.colony.params import HAVE_NUMBA, ACOParams
from iaco_dwa.colony.run import ColonyRun, _generator, run_colony
from iaco_dwa.colony.run import _offer as _offer  # re-exported for the tests
from iaco_dwa.colony.walk import _get_shortcut as _get_shortcut  # re-exported for the tests
from iaco_dwa.colony.walk import _get_walk as _get_walk  # re-exported for the tests
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import GridGraph
from iaco_dwa.metrics import count_turns, grid_path_length, key_cells, path_length
from iaco_dwa.result import PlanResult

__all__ = [
    "HAVE_NUMBA",
    "ACOParams",
    "ColonyRun",
    "adaptive_q0",
    "adaptive_rho",
    "angle_factor",
    "ant_system_update",
    "line_factor",
    "plan",
    "reward_punish_update",
    "run_colony",
]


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


def _one_cell(name: str, grid: GridMap, cells: np.ndarray, n_it: int, t0: float) -> PlanResult:
    """The result when start and goal are the same cell: the one-cell path, found without a search."""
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
        np.zeros(n_it),
        0,
        time.perf_counter() - t0,
    )


def _optimised(
    grid: GridMap, graph: GridGraph, run: ColonyRun, p: ACOParams
) -> tuple[np.ndarray, np.ndarray]:
    """Section 3.1.3 on each of the run's candidate grid paths: ``(cells, waypoints)`` of the shortest result."""
    from iaco_dwa.smoothing import optimise_path

    best_wp: np.ndarray | None = None
    best_wl = math.inf
    cells = graph.cells[run.best_nodes]
    for t in run.candidates:
        tc = graph.cells[t]
        wp = optimise_path(grid, tc, clearance=p.robot_radius, method=p.smoothing)
        wl = path_length(wp)
        if wl < best_wl - 1e-12:
            best_wp, best_wl, cells = wp, wl, tc
    assert best_wp is not None
    return cells, best_wp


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
        return _one_cell(name, grid, graph.cells[[si]], p.n_iterations, t0)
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
        cells, waypoints = _optimised(grid, graph, run, p)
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
