"""The dynamic window approach as a pipeline of parts (paper section 3.2): :class:`DWAPlanner`.

:data:`PAPER_DWA` is the paper's DWA: the dynamic window with Eq (10), the static clearance and braking
checks, the critics of Eq (9), and stopping to turn in place when nothing is admissible; plus the per-tick
speed cap, which passes everything unless a ``v_cap`` is given. With moving obstacles the planner adds
:data:`~iaco_dwa.dwa.moving.MOVING_OBSTACLE_PARTS`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA
from iaco_dwa.dwa.checks import BrakingCondition, SpeedCap, StaticClearance
from iaco_dwa.dwa.critics import ClearanceCritic, HeadingCritic, VelocityCritic, evaluate
from iaco_dwa.dwa.fast import plan_static
from iaco_dwa.dwa.generators import DynamicWindow
from iaco_dwa.dwa.moving import MOVING_OBSTACLE_PARTS
from iaco_dwa.dwa.obstacles import MovingPoints, Obstacles
from iaco_dwa.dwa.params import DWAParams, DWAWeights, RobotState, wrap_angle_float
from iaco_dwa.dwa.parts import (
    Admissibility,
    CandidateSet,
    Critic,
    DWADecision,
    DWAParts,
    Evaluation,
    PlanInputs,
    Rollouts,
)
from iaco_dwa.dwa.trajectories import _single_arc, dynamic_window
from iaco_dwa.errors import PlanningError

__all__ = ["PAPER_DWA", "DWAPlanner", "StopAndTurn", "best_candidate", "rotate_in_place"]


def rotate_in_place(state: RobotState, goal: np.ndarray, params: DWAParams) -> float:
    """``w`` [rad/s] turning towards the goal (counter-clockwise when it is straight ahead or behind), within
    the window."""
    p = params
    err = wrap_angle_float(math.atan2(goal[1] - state.y, goal[0] - state.x) - state.yaw)
    sign = -1.0 if err < 0 else 1.0
    _, _, w_lo, w_hi = dynamic_window(state, p)
    w = min(max(sign * p.w_max, w_lo), w_hi)
    if abs(w) < p.w_resolution:  # the window still carries an opposite turn: at least start turning
        w = sign * min(p.w_max, p.accel_w * p.dt)
    return w


@dataclass(frozen=True)
class StopAndTurn:
    """The last resort when no candidate is admissible: stop (``v = 0``) and turn in place towards the goal
    (:func:`rotate_in_place`); it always decides, so the planner never loops or raises."""

    name: str = "stop and turn"

    def decide(self, evaluation: Evaluation) -> DWADecision:
        inp = evaluation.rollouts.inputs
        w_rot = rotate_in_place(inp.state, inp.goal, inp.params)
        stop = _single_arc(inp.state, 0.0, w_rot, inp.params)
        reason = "no admissible candidate (all collide or cannot brake): stop and turn in place"
        return evaluation.decision(-1, 0.0, w_rot, False, reason, stop)


#: The paper's DWA (section 3.2), in the order the parts run.
PAPER_DWA = DWAParts(
    generators=(DynamicWindow(),),
    checks=(StaticClearance(), BrakingCondition(), SpeedCap()),
    critics=(HeadingCritic(), ClearanceCritic(), VelocityCritic()),
    fallbacks=(StopAndTurn(),),
)


def best_candidate(evaluation: Evaluation) -> DWADecision | None:
    """Drive the admissible candidate with the highest Eq (9) total (None when none is admissible)."""
    if not evaluation.admissibility.mask.any():
        return None
    r = evaluation.rollouts
    i = int(np.argmax(evaluation.total))
    traj = r.known_trajectories
    chosen = traj[i] if traj is not None else _single_arc(r.state, float(r.v[i]), float(r.w[i]), r.params)
    return evaluation.decision(
        i, float(r.candidates.cmd_v[i]), float(r.candidates.cmd_w[i]), True, "ok", chosen
    )


#: The environment variable that switches the compiled static DWA step off (``0``: always the parts pipeline).
COMPILED_DWA_ENV = "IACO_DWA_COMPILED_DWA"


def compiled_dwa_enabled() -> bool:
    """False if ``$IACO_DWA_COMPILED_DWA`` is ``0`` (read when a planner is built): every plan then runs the parts
    one by one, the reference the compiled step is checked against (the same decisions, to the bit)."""
    return os.environ.get(COMPILED_DWA_ENV, "1") != "0"


class DWAPlanner:
    """The dynamic window approach: window, candidates, rollout, admissibility, critics, choice.

    Args:
        params: Kinematic limits, resolutions and horizon (Table 3).
        parts: The planner's parts (default :data:`PAPER_DWA`).
        moving_parts: The parts added when ``plan`` is given moving obstacles (default
            :data:`~iaco_dwa.dwa.moving.MOVING_OBSTACLE_PARTS`).
        compiled: With parts equal to :data:`PAPER_DWA` and no moving obstacle, take the compiled step
            (:func:`~iaco_dwa.dwa.fast.plan_static`: the same decision, to the bit) when numba is there and
            ``$IACO_DWA_COMPILED_DWA`` is not ``0``; False always runs the parts one by one. :attr:`parts` may
            be replaced after construction: the compiled step is then taken only if the new parts are the
            paper's too. Obstacles of a subclass of :class:`Obstacles` (which may measure distance its own way)
            always run the parts.
    """

    def __init__(
        self,
        params: DWAParams | None = None,
        parts: DWAParts | None = None,
        moving_parts: DWAParts | None = None,
        compiled: bool = True,
    ) -> None:
        self.params = params or DWAParams()
        self.moving_parts = MOVING_OBSTACLE_PARTS if moving_parts is None else moving_parts
        self._compiled_allowed = bool(compiled and HAVE_NUMBA and compiled_dwa_enabled())
        self.parts = PAPER_DWA if parts is None else parts

    @property
    def parts(self) -> DWAParts:
        """The planner's parts; assigning new ones decides again whether the compiled step may run."""
        return self._parts

    @parts.setter
    def parts(self, parts: DWAParts) -> None:
        self._parts = parts
        # exactly the paper's parts (equal dataclasses: the same classes with the same names), nothing else
        self._compiled = self._compiled_allowed and parts == PAPER_DWA

    @property
    def compiled(self) -> bool:
        """Whether :meth:`plan` takes the compiled step when nothing moves (see the class docstring)."""
        return self._compiled

    @property
    def critics(self) -> tuple[Critic, ...]:
        """The terms of Eq (9), in the order of their breakdown (the paper's: heading, dist, velocity)."""
        return self.parts.critics

    def parts_for(self, moving: MovingPoints | None) -> DWAParts:
        """The parts that run: :attr:`parts`, and :attr:`moving_parts` after them with moving obstacles."""
        return self.parts + self.moving_parts if moving is not None and len(moving) else self.parts

    def plan(
        self,
        state: RobotState,
        goal_xy: Sequence[float] | np.ndarray,
        obstacles: Obstacles,
        weights: DWAWeights,
        angular_correction: bool = False,
        keep_trajectories: bool = False,
        moving: MovingPoints | None = None,
        v_cap: float = math.inf,
    ) -> DWADecision:
        """One control step (section 3.2): the candidates of the dynamic window (Eq (10)), their rollout,
        admissibility, the critics of Eq (9), the best admissible candidate or else the first fallback that
        decides.

        Args:
            state: The robot now (world frame).
            goal_xy: ``(2,)`` world goal [m].
            obstacles: What the robot knows of its surroundings.
            weights: ``alpha, beta, gamma`` of Eq (9).
            angular_correction: Apply Eq (10) to the candidates.
            keep_trajectories: Return every candidate's trajectory (for logs and plots).
            moving: Obstacles moving at constant velocity (not part of the paper): :attr:`moving_parts` are
                added. A candidate is then admissible only if it also keeps clear of where they will be at
                every moment of the horizon, and its clearance is the smaller of the two; when then nothing
                is admissible the planner evades instead of stopping (:class:`~iaco_dwa.dwa.moving.Evade`,
                reason ``"evade: ..."``).
            v_cap: A speed limit [m/s] for this tick (not part of the paper; e.g. near an occlusion):
                candidates whose command is faster than ``v_cap`` (or than the window's slowest, if that is
                faster: the robot brakes as hard as it can) are not admissible (:class:`SpeedCap`).

        Returns:
            The decision with its full breakdown. Deterministic: same inputs, same decision.
        """
        # the compiled step measures the clearance itself: an Obstacles subclass (a user's own distance) runs the parts
        if self._compiled and type(obstacles) is Obstacles and (moving is None or not len(moving)):
            decision = plan_static(self.params, self.parts, state, goal_xy, obstacles, weights,
                                   angular_correction, keep_trajectories, moving, v_cap)  # fmt: skip
            if decision is not None:
                return decision
        goal = np.asarray(goal_xy, dtype=float).reshape(2)
        inputs = PlanInputs(
            state, goal, obstacles, self.params, angular_correction, keep_trajectories, moving, v_cap
        )
        parts = self.parts_for(moving)
        cands = CandidateSet.empty()
        for generator in parts.generators:  # the dynamic window and its samples (Eq (10)), braking paths
            cands = generator.generate(inputs, cands)
        rollouts = Rollouts.of(inputs, cands)  # the exact arcs over the horizon
        admissibility = Admissibility.start(len(cands))
        for check in parts.checks:  # collisions, braking, ...: rejected, not scored
            admissibility = admissibility.add(check.check(rollouts, admissibility))
        evaluation = evaluate(parts.critics, weights, rollouts, admissibility)  # Eq (9)
        for decide in (best_candidate, *(f.decide for f in parts.fallbacks)):
            decision = decide(evaluation)
            if decision is not None:
                return decision
        raise PlanningError(f"DWAPlanner: no admissible candidate and no fallback decided ({parts.names()})")
