"""A kinematic unicycle simulator to run a local planner alone (the paper's MATLAB-style simulation, 4.2).

The robot is a disc of the planner's ``robot_radius``. Every control period the controller is asked for a
command, which the robot then follows exactly (perfect velocity tracking, as in the MATLAB DWA simulation)
along the constant-``(v, w)`` arc: the same motion model the planner predicts with. Collisions are checked at
``substeps`` points along every arc against the same obstacles the controller sees (all obstacles are known).

The episode ends when the robot is within ``goal_tolerance`` of the goal (reached), when its disc overlaps an
obstacle by more than 1e-9 m (collision; touching is not), or at ``max_time`` (timeout). The planner rejects
every candidate that would touch, so with a :class:`~iaco_dwa.dwa.DWAPlanner` a collision cannot happen here;
``min_clearance`` shows how close a run came.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from iaco_dwa.dwa import DWAParams, IDWAStep, Obstacles, RobotState, rollout
from iaco_dwa.errors import ParameterError

__all__ = ["LocalController", "UnicycleTrace", "simulate"]

_CONTACT = 1e-9  # [m] overlap below this is touching (rounding), not a collision


class LocalController(Protocol):
    """Anything with the :class:`~iaco_dwa.dwa.IDWA` interface."""

    params: DWAParams

    def command(
        self, state: RobotState, goal_xy: Sequence[float] | np.ndarray, obstacles: Obstacles
    ) -> IDWAStep:
        """The command for this tick."""
        ...


@dataclass(frozen=True)
class UnicycleTrace:
    """The record of one simulated run (K control ticks).

    Attributes:
        times: ``(K+1,)`` [s], the state times.
        states: ``(K+1, 5)`` ``[x, y, yaw, v, w]`` [m, m, rad, m/s, rad/s].
        commands: ``(K, 2)`` commanded ``(v, w)``.
        weights: ``(K, 3)`` ``(alpha, beta, gamma)`` used.
        fuzzy_c: ``(K,)`` F3's coefficient ``c`` (NaN with fixed weights).
        fuzzy_inputs: ``(K, 3)`` ``(Gd [m], Hd [rad], Od [m])``.
        admissible: ``(K,)`` False where the planner found no admissible candidate.
        outcome: ``"reached"``, ``"collision"`` or ``"timeout"``.
        path_length: Length of the driven path [m].
        min_clearance: Smallest clearance robot surface to obstacle surface along the run [m] (<= 0: contact).
        time: Time at the end [s].
    """

    times: np.ndarray
    states: np.ndarray
    commands: np.ndarray
    weights: np.ndarray
    fuzzy_c: np.ndarray
    fuzzy_inputs: np.ndarray
    admissible: np.ndarray
    outcome: str
    path_length: float
    min_clearance: float
    time: float

    @property
    def reached(self) -> bool:
        return self.outcome == "reached"

    @property
    def collision(self) -> bool:
        return self.outcome == "collision"

    @property
    def timeout(self) -> bool:
        return self.outcome == "timeout"


def simulate(
    controller: LocalController,
    start_state: RobotState,
    goal: Sequence[float] | np.ndarray,
    obstacles: Obstacles,
    goal_tolerance: float = 0.5,
    max_time: float = 120.0,
    substeps: int = 5,
) -> UnicycleTrace:
    """Run ``controller`` from ``start_state`` to ``goal`` at the control period ``controller.params.dt``.

    Args:
        controller: Gives a command every tick.
        start_state: Initial pose and velocity (world frame).
        goal: ``(2,)`` world goal [m].
        obstacles: The world's obstacles (seen entirely by the controller).
        goal_tolerance: Reached when the centre is closer than this to the goal [m] (paper: 0.5 m).
        max_time: Timeout [s].
        substeps: Collision checks per control period along the driven arc.

    Returns:
        The trace. Deterministic: same inputs, same trace.
    """
    _check_run(goal_tolerance, max_time, substeps)
    p = controller.params
    g = np.asarray(goal, dtype=float).reshape(2)
    r = p.robot_radius
    sub = DWAParams(**{**p.__dict__, "dt": p.dt / substeps, "horizon": p.dt})
    n_max = int(math.ceil(max_time / p.dt - 1e-9))
    state = start_state
    rec = _Record([state.as_array()])
    min_clear = obstacles.nearest_distance(state.x, state.y) - r
    outcome = "timeout"
    length = 0.0
    if min_clear < -_CONTACT:
        outcome = "collision"
    for _ in range(n_max):
        if outcome == "collision":
            break
        if math.hypot(g[0] - state.x, g[1] - state.y) < goal_tolerance:
            outcome = "reached"
            break
        step = controller.command(state, g, obstacles)
        rec.tick(step)
        state, clear, driven = _follow(state, step.decision.v, step.decision.w, sub, obstacles, r)
        min_clear = min(min_clear, clear)
        length += driven
        rec.states.append(state.as_array())
        if clear < -_CONTACT:
            outcome = "collision"
    else:
        if math.hypot(g[0] - state.x, g[1] - state.y) < goal_tolerance:
            outcome = "reached"
    return rec.trace(p.dt, outcome, length, float(min_clear))


def _check_run(goal_tolerance: float, max_time: float, substeps: int) -> None:
    """Raise :class:`ParameterError` unless the arguments of :func:`simulate` make a run."""
    if not (math.isfinite(goal_tolerance) and goal_tolerance > 0):
        raise ParameterError(f"simulate: goal_tolerance must be positive, got {goal_tolerance!r}")
    if not (math.isfinite(max_time) and max_time > 0):
        raise ParameterError(f"simulate: max_time must be positive, got {max_time!r}")
    if substeps < 1:
        raise ParameterError(f"simulate: substeps must be >= 1, got {substeps!r}")


def _follow(
    state: RobotState, v: float, w: float, sub: DWAParams, obstacles: Obstacles, r: float
) -> tuple[RobotState, float, float]:
    """Drive ``(v, w)`` exactly for one control period, checked at ``sub``'s sample times.

    Returns:
        The state after it, the smallest clearance [m] at the samples, and the length driven [m].
    """
    arc = rollout(state, np.array([v]), np.array([w]), sub)[0]  # (substeps, 3)
    clear = obstacles.distance(arc[:, :2]) - r
    prev = np.array([state.x, state.y])
    driven = float(np.hypot(*np.diff(np.vstack([prev, arc[:, :2]]), axis=0).T).sum())
    x, y, yaw = arc[-1]
    after = RobotState(float(x), float(y), float(np.arctan2(np.sin(yaw), np.cos(yaw))), v, w)
    return after, float(clear.min()), driven


@dataclass
class _Record:
    """What :func:`simulate` records, a tick at a time."""

    states: list[np.ndarray]
    commands: list[tuple[float, float]] = field(default_factory=list)
    weights: list[tuple[float, float, float]] = field(default_factory=list)
    cs: list[float] = field(default_factory=list)
    inputs: list[tuple[float, float, float]] = field(default_factory=list)
    adm: list[bool] = field(default_factory=list)

    def tick(self, step: IDWAStep) -> None:
        """Record one tick's command, weights, fuzzy coefficient, fuzzy inputs and admissibility."""
        self.commands.append((step.decision.v, step.decision.w))
        self.weights.append((step.weights.alpha, step.weights.beta, step.weights.gamma))
        self.cs.append(step.fuzzy.c if step.fuzzy is not None else math.nan)
        self.inputs.append((step.gd, step.hd, step.od))
        self.adm.append(step.decision.admissible)

    def trace(self, dt: float, outcome: str, length: float, min_clear: float) -> UnicycleTrace:
        """The record as a :class:`UnicycleTrace` (control period ``dt`` [s])."""
        k = len(self.commands)
        return UnicycleTrace(
            times=dt * np.arange(k + 1),
            states=np.array(self.states),
            commands=np.array(self.commands, dtype=float).reshape(k, 2),
            weights=np.array(self.weights, dtype=float).reshape(k, 3),
            fuzzy_c=np.array(self.cs, dtype=float),
            fuzzy_inputs=np.array(self.inputs, dtype=float).reshape(k, 3),
            admissible=np.array(self.adm, dtype=bool),
            outcome=outcome,
            path_length=length,
            min_clearance=min_clear,
            time=dt * k,
        )
