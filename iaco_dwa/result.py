"""The result every global planner returns (:mod:`iaco_dwa.plan` registers the planners by name).

Its own module so that the planners (:mod:`iaco_dwa.aco`, :mod:`iaco_dwa.search`) depend on it and the
registry on them, without an import circle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PlanResult"]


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
