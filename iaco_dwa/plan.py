"""The registry of global planners by name; their result, :class:`PlanResult`, is in :mod:`iaco_dwa.result`.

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
from typing import TYPE_CHECKING, Any

from iaco_dwa.errors import ScenarioError
from iaco_dwa.result import PlanResult

if TYPE_CHECKING:
    from iaco_dwa.grid import GridMap

# The planners' modules (numpy, scipy, numba) are imported when a planner runs, so the names in PLANNERS are
# known cheaply (``iaco-dwa plan --help`` lists them).

__all__ = ["PLANNERS", "PlanResult", "Planner", "get_planner"]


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
