"""Deadlock escape (not part of the paper): the IDWA never stands still for long away from its goal.

Near obstacles the fuzzy weights of section 3.2.1 give the clearance critic most of the weight, and with Eq
(10) every candidate at ``v = 0`` is the command ``(0, 0)``: standing still keeps the clearance it has, so the
IDWA may choose it, tick after tick, as *admissible*, while the goal is metres away (PythonRobotics' DWA demo
field with its own limits: 2.7 m short of the goal for 80 s; with reversing allowed it jitters round it at
``v = -0.01`` m/s). :class:`DeadlockEscape` watches the decisions: after ``DWAParams.deadlock_s`` seconds of
admissible ``(0, 0)`` (within 1.5 resolution steps) farther than ``robot_radius`` from the goal it
replaces each further ``(0, 0)`` by the best-scoring admissible candidate that moves forward, or, if there is
none, by a turn in place towards the goal (a disc turning in place sweeps no new ground), until the goal is
``progress`` nearer than where the escape began. As Nav2's recovery behaviours do, it acts only on what the
planner decided, never on where the robot is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from iaco_dwa.dwa.params import DWAParams, RobotState
from iaco_dwa.dwa.parts import DWADecision
from iaco_dwa.dwa.trajectories import _single_arc

__all__ = ["DeadlockEscape"]


def _turn_towards(state: RobotState, goal: tuple[float, float], params: DWAParams) -> float:
    """A turn rate [rad/s] towards ``goal``: twice the bearing error a second, within ``w_max`` and the
    angular acceleration of one period."""
    err = math.atan2(goal[1] - state.y, goal[0] - state.x) - state.yaw
    err = (err + math.pi) % (2 * math.pi) - math.pi
    w = math.copysign(min(params.w_max, 2.0 * abs(err)), err)
    step = params.accel_w * params.dt
    return min(max(w, state.w - step), state.w + step)


@dataclass
class DeadlockEscape:
    """The escape's state over one run (see the module docstring).

    Attributes:
        params: The planner's limits (``deadlock_s``, ``dt``, ``robot_radius``, ``w_max``, ``accel_w``).
        progress: Getting this much nearer the goal [m] ends an escape.
        still: Seconds of admissible ``(0, 0)`` so far.
        start_gd: The goal distance [m] where the running escape began (None: none running).
    """

    params: DWAParams
    progress: float = 0.3  # [m]
    still: float = 0.0  # [s]
    start_gd: float | None = None

    def apply(self, state: RobotState, goal: tuple[float, float], gd: float, d: DWADecision) -> DWADecision:
        """The decision to drive: ``d``, or the escape's instead of an admissible ``(0, 0)``."""
        p = self.params
        if self.start_gd is not None and gd < self.start_gd - self.progress:
            self.start_gd, self.still = None, 0.0
        slow = (
            abs(d.v) < 1.5 * p.v_resolution and abs(d.w) < 1.5 * p.w_resolution
        )  # (0, 0) or a jitter round it
        standstill = d.admissible and slow and gd > p.robot_radius
        if not standstill:
            self.still = 0.0
            return d
        self.still += p.dt
        if self.start_gd is None and self.still < p.deadlock_s - 1e-9:
            return d
        if self.start_gd is None:
            self.start_gd = gd
        return self._escape(state, goal, d)

    def _escape(self, state: RobotState, goal: tuple[float, float], d: DWADecision) -> DWADecision:
        """The best admissible candidate with ``v > 0``, else a turn in place towards ``goal``."""
        p = self.params
        forward = d.admissible_mask & (d.candidates[:, 0] > 1e-9)
        if forward.any():
            i = int(np.argmax(np.where(forward, d.total, -np.inf)))
            v, w = float(d.candidates[i, 0]), float(d.candidates[i, 1])
            traj = d.trajectories[i] if d.trajectories is not None else _single_arc(state, v, w, p)
            return replace(d, v=v, w=w, chosen=i, trajectory=traj, reason="deadlock escape: forward")
        w = _turn_towards(state, goal, p)
        return replace(d, v=0.0, w=w, chosen=-1, trajectory=_single_arc(state, 0.0, w, p),
                       reason="deadlock escape: turn in place")  # fmt: skip
