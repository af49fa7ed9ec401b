"""The result every global planner returns, and the registry of planners by name.

Every planner is called as ``plan(grid, start_cell, goal_cell, params=None, rng=None) -> PlanResult``:

* ``grid``: a :class:`~iaco_dwa.grid.GridMap`; plan on the grid the robot must respect (inflate it by the
  robot radius first when its cells are smaller than the robot, see :mod:`iaco_dwa.smoothing`).
* ``start_cell``, ``goal_cell``: grid ``(row, col)``; validated with :meth:`GridMap.check_cell`, so a cell
  outside the map or in an obstacle raises :class:`~iaco_dwa.errors.MapError`.
* ``params``: the planner's own frozen parameter set (``None``: its defaults).
* ``rng``: a :class:`numpy.random.Generator` or an int seed (``None``: seed 0), used by the ant colonies only.

An unreachable goal is a result (``success=False`` with a ``reason``), never an exception.

Registered names: ``iaco`` (all of the paper's improvements), ``sim1`` (Table 1's "Simulation 1": all but
the path optimisation), ``aco`` (classic ant colony), ``astar`` (8-connected grid optimum) and ``anyangle``
(shortest polyline through cell centres that keeps the robot radius clear). Two IACO variants for large
maze-like maps, both departures from the paper (``iaco_dwa.aco``): ``iaco-bt`` (ants step back out of dead
ends instead of being dropped, ``dead_end="backtrack"``) and ``iaco-ls`` (``iaco-bt`` plus a local search
that cuts detours out of every arrived ant's grid path before the pheromone update, ``shortcut=True``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from iaco_dwa.errors import ScenarioError
from iaco_dwa.grid import GridMap

__all__ = ["PLANNERS", "PlanResult", "Planner", "get_planner"]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What a global planner found.

    Attributes:
        planner: Registered name of the planner that produced it (``iaco``, ``aco``, ...).
        success: True if a path from start to goal was found.
        reason: ``""`` on success, else why not (e.g. ``"goal unreachable from start"``).
        cells: ``(N, 2)`` int grid path ``(row, col)``, start first, goal last; 8-connected for the grid
            planners (ACO variants, A*); for ``anyangle`` the cell centres of its polyline's vertices.
            ``(0, 2)`` on failure.
        waypoints: ``(M, 2)`` float world ``(x, y)`` [m]. For IACO and ``anyangle``: the optimised polyline.
            For the others: the cell centres of the start, every cell where the grid path changes heading,
            and the goal (the same polyline as the grid path, without the collinear cells).
        length: Length of the ``waypoints`` polyline [m] (``inf`` on failure).
        grid_length: Length of the ``cells`` path as a polyline of cell centres [m] (``inf`` on failure).
        turns: Heading changes along ``waypoints`` (:func:`iaco_dwa.metrics.count_turns`).
        iterations: First iteration (1-based) at which the best-so-far grid length reached its final value;
            0 for planners that do not iterate (A*, any-angle) and on failure.
        best_per_iteration: ``(n_iterations,)`` float, the best-so-far grid-path length [m] after each
            iteration (``inf`` until an ant first reaches the goal); empty for non-iterating planners.
        lost_ants: Ants dropped in dead ends, summed over all iterations (0 for non-colony planners).
        runtime_s: Wall-clock time of the call [s].
    """

    planner: str
    success: bool
    reason: str
    cells: np.ndarray
    waypoints: np.ndarray
    length: float
    grid_length: float
    turns: int
    iterations: int
    best_per_iteration: np.ndarray
    lost_ants: int
    runtime_s: float


Planner = Callable[..., PlanResult]
"""``plan(grid, start_cell, goal_cell, params=None, rng=None) -> PlanResult``."""


def _iaco(grid: GridMap, start: Any, goal: Any, params: Any = None, rng: Any = None) -> PlanResult:
    from iaco_dwa import aco

    return aco.plan(grid, start, goal, aco.ACOParams.iaco() if params is None else params, rng, name="iaco")


def _sim1(grid: GridMap, start: Any, goal: Any, params: Any = None, rng: Any = None) -> PlanResult:
    from iaco_dwa import aco

    p = aco.ACOParams.simulation1() if params is None else params
    return aco.plan(grid, start, goal, p, rng, name="sim1")


def _aco(grid: GridMap, start: Any, goal: Any, params: Any = None, rng: Any = None) -> PlanResult:
    from iaco_dwa import aco

    return aco.plan(grid, start, goal, aco.ACOParams.classic() if params is None else params, rng, name="aco")


def _iaco_bt(grid: GridMap, start: Any, goal: Any, params: Any = None, rng: Any = None) -> PlanResult:
    from iaco_dwa import aco

    p = aco.ACOParams.iaco(dead_end="backtrack") if params is None else params
    return aco.plan(grid, start, goal, p, rng, name="iaco-bt")


def _iaco_ls(grid: GridMap, start: Any, goal: Any, params: Any = None, rng: Any = None) -> PlanResult:
    from iaco_dwa import aco

    p = aco.ACOParams.iaco(dead_end="backtrack", shortcut=True) if params is None else params
    return aco.plan(grid, start, goal, p, rng, name="iaco-ls")


def _astar(grid: GridMap, start: Any, goal: Any, params: Any = None, rng: Any = None) -> PlanResult:
    from iaco_dwa import search

    return search.astar_plan(grid, start, goal, params, rng)


def _anyangle(grid: GridMap, start: Any, goal: Any, params: Any = None, rng: Any = None) -> PlanResult:
    from iaco_dwa import search

    return search.anyangle_plan(grid, start, goal, params, rng)


#: Every global planner by name (see the module docstring for the call convention).
PLANNERS: dict[str, Planner] = {
    "iaco": _iaco,
    "aco": _aco,
    "sim1": _sim1,
    "iaco-bt": _iaco_bt,
    "iaco-ls": _iaco_ls,
    "astar": _astar,
    "anyangle": _anyangle,
}


def get_planner(name: str) -> Planner:
    """The planner registered as ``name``.

    Raises:
        ScenarioError: for an unknown name, listing the known ones.
    """
    try:
        return PLANNERS[name]
    except KeyError:
        raise ScenarioError(f"unknown planner {name!r} (known: {', '.join(sorted(PLANNERS))})") from None
