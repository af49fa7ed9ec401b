"""The hybrid IACO-DWA sub-goal logic (paper section 3.3).

The key nodes of the optimised IACO path become virtual sub-goals ("local target points") for the local
planner. The robot drives to the current sub-goal and switches to the next one when it comes within a
switching radius; the last sub-goal is the goal itself, which counts as reached only within its own
(usually tighter) tolerance.

Readings where the paper is silent (section 3.3 names no rule for switching):

* The start point is not a sub-goal; the first sub-goal is the first key node after it.
* Switching radius: a parameter (default 0.4 m, a little over two robot radii), so the robot cuts the corner
  at a key node instead of stopping on it.
* A sub-goal is also passed once the robot, within twice the switching radius of it, has gone beyond it along
  the next segment and is nearer the next sub-goal than the sub-goal itself is; a sub-goal skirted just
  outside the radius then does not pull the robot back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from iaco_dwa.errors import ParameterError

__all__ = ["SubgoalParams", "SubgoalTracker", "SubgoalUpdate"]


@dataclass(frozen=True)
class SubgoalParams:
    """Sub-goal switching.

    Attributes:
        switch_radius: Distance [m] to an intermediate sub-goal at which the next one becomes current.
        goal_tolerance: Distance [m] to the final goal at which it counts as reached.
        pass_by: Also switch when the robot has gone past an intermediate sub-goal (see module docstring).
    """

    switch_radius: float = 0.4  # [m]
    goal_tolerance: float = 0.2  # [m]
    pass_by: bool = True

    def __post_init__(self) -> None:
        for name in ("switch_radius", "goal_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(f"SubgoalParams.{name} must be a positive number of metres, got {v!r}")


@dataclass(frozen=True)
class SubgoalUpdate:
    """What :meth:`SubgoalTracker.update` decided this tick.

    Attributes:
        index: Index of the current sub-goal in the tracker's sub-goal list.
        subgoal: The current sub-goal ``(x, y)`` world [m].
        switched: True if the current sub-goal changed during this update.
        is_final: True if the current sub-goal is the goal.
        reached: True if the goal is reached (within ``goal_tolerance``).
    """

    index: int
    subgoal: tuple[float, float]
    switched: bool
    is_final: bool
    reached: bool


@dataclass
class SubgoalTracker:
    """Follows a polyline of key nodes, one sub-goal at a time.

    Args:
        waypoints: ``(M, 2)`` world [m], the global path including its start point.
        params: Switching parameters.
    """

    waypoints: np.ndarray
    params: SubgoalParams = field(default_factory=SubgoalParams)
    index: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        wp = np.asarray(self.waypoints, dtype=float).reshape(-1, 2)
        if wp.shape[0] == 0 or not np.isfinite(wp).all():
            raise ParameterError("a sub-goal path needs at least one finite waypoint")
        # sub-goals: every key node after the start (a one-point path is its own goal)
        self.subgoals = wp[1:] if wp.shape[0] > 1 else wp
        self.index = 0

    @property
    def goal(self) -> tuple[float, float]:
        """The final goal ``(x, y)`` [m]."""
        g = self.subgoals[-1]
        return (float(g[0]), float(g[1]))

    @property
    def current(self) -> tuple[float, float]:
        """The current sub-goal ``(x, y)`` [m]."""
        g = self.subgoals[self.index]
        return (float(g[0]), float(g[1]))

    def update(self, xy: tuple[float, float] | np.ndarray) -> SubgoalUpdate:
        """Advance past every sub-goal the robot at ``xy`` (world [m]) has reached; return the current one."""
        p = np.asarray(xy, dtype=float)
        start = self.index
        last = len(self.subgoals) - 1
        while self.index < last:
            g = self.subgoals[self.index]
            d = float(np.hypot(*(p - g)))
            if d <= self.params.switch_radius:
                self.index += 1
                continue
            if self.params.pass_by:
                nxt = self.subgoals[self.index + 1]
                seg = nxt - g
                # past g along the next segment, and nearer the next sub-goal than g is
                beyond = float((p - g) @ seg) > 0.0
                if (
                    beyond
                    and d <= 2 * self.params.switch_radius
                    and float(np.hypot(*(p - nxt))) < float(np.hypot(*seg))
                ):
                    self.index += 1
                    continue
            break
        g = self.subgoals[self.index]
        final = self.index == last
        reached = final and float(np.hypot(*(p - g))) <= self.params.goal_tolerance
        return SubgoalUpdate(
            index=self.index,
            subgoal=(float(g[0]), float(g[1])),
            switched=self.index != start,
            is_final=final,
            reached=reached,
        )
