"""IDWA, the local controller of the paper (section 3.2.1): the DWA with weights set every tick by the three
fuzzy controllers, with or without the angular correction of Eq (10), or with fixed weights (Table 2's DWA
cases)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from iaco_dwa.dwa.deadlock import DeadlockEscape
from iaco_dwa.dwa.obstacles import MovingPoints, Obstacles
from iaco_dwa.dwa.params import DWAParams, DWAWeights, RobotState, wrap_angle_float
from iaco_dwa.dwa.parts import DWADecision
from iaco_dwa.dwa.planner import DWAPlanner
from iaco_dwa.fuzzy import FuzzyOutput, FuzzyWeights

__all__ = ["IDWA", "IDWAStep"]


@dataclass(frozen=True)
class IDWAStep:
    """One tick of :class:`IDWA`.

    Attributes:
        decision: The planner's decision (``decision.v``, ``decision.w`` are the command).
        weights: The weights used.
        fuzzy: The fuzzy controllers' outputs, None with fixed weights.
        gd: Distance to the goal [m].
        hd: Absolute heading error to the goal [rad].
        od: Clearance to the nearest obstacle, robot surface to obstacle surface [m] (``inf``: none).
    """

    decision: DWADecision
    weights: DWAWeights
    fuzzy: FuzzyOutput | None
    gd: float
    hd: float
    od: float


class IDWA:
    """The local controller of the paper: DWA with fixed weights, IDWA1 (fuzzy) or IDWA (fuzzy + Eq (10)).

    Args:
        params: Kinematic limits (Table 3).
        fuzzy: The fuzzy weight controllers (used unless ``fixed_weights`` is given).
        fixed_weights: Constant weights (Table 2's DWA cases); disables the fuzzy controllers.
        angular_correction: Apply Eq (10).
    """

    def __init__(
        self,
        params: DWAParams | None = None,
        fuzzy: FuzzyWeights | None = None,
        fixed_weights: DWAWeights | None = None,
        angular_correction: bool = True,
    ) -> None:
        self.params = params or DWAParams()
        self.planner = DWAPlanner(self.params)
        self.fuzzy = fuzzy or FuzzyWeights()
        self.fixed_weights = fixed_weights
        self.angular_correction = angular_correction
        self.deadlock = DeadlockEscape(self.params) if self.params.deadlock_s > 0 else None

    @classmethod
    def dwa(cls, weights: DWAWeights, params: DWAParams | None = None) -> IDWA:
        """Classic DWA with constant weights and no Eq (10)."""
        return cls(params, fixed_weights=weights, angular_correction=False)

    @classmethod
    def idwa1(cls, params: DWAParams | None = None, fuzzy: FuzzyWeights | None = None) -> IDWA:
        """Fuzzy weights without the angular correction (the paper's IDWA1)."""
        return cls(params, fuzzy, angular_correction=False)

    def command(
        self,
        state: RobotState,
        goal_xy: Sequence[float] | np.ndarray,
        obstacles: Obstacles,
        keep_trajectories: bool = False,
        goal_distance: float | None = None,
        moving: MovingPoints | None = None,
        v_cap: float = math.inf,
    ) -> IDWAStep:
        """The command for this tick: fuzzy inputs, weights, one DWA step.

        Args:
            state: The robot's state.
            goal_xy: The target the DWA heads for (in the hybrid: the current sub-goal).
            obstacles: What the robot knows of its surroundings.
            keep_trajectories: Keep every candidate's trajectory in the decision (for logs).
            goal_distance: The fuzzy input Gd [m]; default the straight distance to ``goal_xy``. The hybrid
                passes the remaining path length to the final goal, so that the robot does not slow down as
                for a target at every intermediate sub-goal (section 3.2.1's phase 3 is about the target).
            moving: Obstacles moving at constant velocity (see :meth:`DWAPlanner.plan`); they count for the
                fuzzy input Od too.
            v_cap: Speed limit [m/s] for this tick (see :meth:`DWAPlanner.plan`).
        """
        gx, gy = float(goal_xy[0]), float(goal_xy[1])
        gd = math.hypot(gx - state.x, gy - state.y) if goal_distance is None else float(goal_distance)
        hd = abs(wrap_angle_float(math.atan2(gy - state.y, gx - state.x) - state.yaw)) if gd > 0 else 0.0
        near = obstacles.nearest_distance(state.x, state.y)
        if moving is not None:
            near = min(near, moving.nearest_distance(state.x, state.y))
        od = max(near - self.params.robot_radius, 0.0)
        fz: FuzzyOutput | None = None
        if self.fixed_weights is not None:
            weights = self.fixed_weights
        else:
            fz = self.fuzzy.evaluate(gd, hd, od)
            weights = DWAWeights(fz.alpha, fz.beta, fz.gamma)
        decision = self.planner.plan(
            state,
            (gx, gy),
            obstacles,
            weights,
            self.angular_correction,
            keep_trajectories=keep_trajectories,
            moving=moving,
            v_cap=v_cap,
        )
        if self.deadlock is not None:  # not part of the paper (DWAParams.deadlock_s)
            decision = self.deadlock.apply(state, (gx, gy), gd, decision)
        return IDWAStep(decision, weights, fz, gd, hd, od)
