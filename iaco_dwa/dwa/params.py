"""The parameters and the state of the dynamic window approach (paper section 3.2, Table 3; Eq (9)'s weights)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from iaco_dwa.errors import ParameterError
from iaco_dwa.limits import (
    SPEED,
    TURN,
    WHY_ACCEL,
    WHY_DISTANCE,
    WHY_DT,
    WHY_HORIZON,
    WHY_RES,
    WHY_SIZE,
    WHY_SPEED,
    WHY_TURN,
    check_limits,
    limited,
)
from iaco_dwa.work import check_dwa_work

__all__ = ["DWAParams", "DWAWeights", "RobotState", "wrap_angle", "wrap_angle_float"]


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to ``[-pi, pi)`` [rad]."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def wrap_angle_float(a: float) -> float:
    """:func:`wrap_angle` of one angle [rad], as a float: the same arithmetic without building an array
    (Python's float ``%`` is numpy's ``remainder``: the same result to the bit)."""
    return float((a + math.pi) % (2.0 * math.pi) - math.pi)


@dataclass(frozen=True)
class DWAParams:
    """Kinematic limits, resolutions and horizon of the dynamic window (Table 3 defaults).

    Angles are stored in radians; the defaults are Table 3's degrees converted.
    """

    # limits (iaco_dwa.limits, docs/parameters.md): practical bounds far outside every run; the window's work
    # (candidates x rollout steps) is bounded as a whole in __post_init__ (iaco_dwa.work)
    v_max: float = limited(0.5, 0, SPEED, "m/s", WHY_SPEED, open_lo=True)  # maximum linear speed
    v_min: float = limited(
        0.0, -SPEED, 0, "m/s", "reversing no faster than the forward limit"
    )  # (0: no reversing)
    accel_v: float = limited(0.2, 0, 50, "m/s^2", WHY_ACCEL, open_lo=True)  # linear acceleration limit v_a
    w_max: float = limited(
        math.radians(20.0), 0, TURN, "rad/s", WHY_TURN, open_lo=True
    )  # max |angular speed|
    accel_w: float = limited(
        math.radians(50.0), 0, 200, "rad/s^2", WHY_ACCEL, open_lo=True
    )  # w_a (50 deg/s^2)
    v_resolution: float = limited(0.01, 1e-4, SPEED, "m/s", WHY_RES)  # linear velocity resolution
    w_resolution: float = limited(math.radians(1.0), 1e-4, TURN, "rad/s", WHY_RES)  # (1 deg/s)
    # [s] time resolution: rollout step and control period of the window
    dt: float = limited(0.1, 1e-4, 1.0, "s", WHY_DT)
    horizon: float = limited(3.0, 0, 60, "s", WHY_HORIZON, open_lo=True)  # [s] forecast period
    # [m] collision radius of the robot disc (QBot 2e: 0.35 m diameter)
    robot_radius: float = limited(0.175, 0, 5, "m", WHY_SIZE)
    clearance_cap: float = limited(1.0, 0, 100, "m", WHY_DISTANCE)  # [m] the Dist critic saturates here
    # [steps] sampled fallback only (sweeps >= pi): check every this many steps
    clearance_stride: int = limited(1, 1, 100_000, "steps", "no more than the rollout steps can be")
    normalisation: str = "sum"  # delta of Eq (9): "sum" (score / sum over candidates) or "minmax"
    velocity_score: str = (
        "abs"  # Vel of Eq (9): "abs" (|v|) or "forward" (max(v, 0): reversing earns nothing)
    )
    # [s] time step of the check against moving obstacles (moving_clearance)
    moving_step: float = limited(0.05, 1e-3, 10, "s", WHY_DT, open_lo=False)
    # [s] the check against moving obstacles goes on this long past the horizon, the robot standing where its
    # path ended (0: off; not part of the paper): a path that ends in a walker's way is refused although the
    # walker gets there only after the horizon
    moving_rest: float = limited(0.0, 0, 60, "s", WHY_HORIZON)
    # [m] radius of the robot disc against moving obstacles (0: robot_radius; not part of the paper): a moving
    # point carries its own radius (MovingPoints.radius, the tracker's margin for its error), so the extra margin
    # of robot_radius against still hits need not be counted twice
    moving_radius: float = limited(0.0, 0, 5, "m", WHY_SIZE)
    # [m/s] MovingPoints.berth is kept only while a candidate that keeps it is this fast
    berth_speed: float = limited(0.1, 0, SPEED, "m/s", WHY_SPEED)
    # [s] deadlock escape (not part of the paper; 0: off, the paper's IDWA): after choosing the admissible
    # command (0, 0) this long away from the goal, drive the best admissible forward candidate, or turn in place
    # towards the goal, until the goal is 0.3 m nearer (iaco_dwa.dwa.deadlock.DeadlockEscape)
    deadlock_s: float = limited(0.0, 0, 60, "s", "a minute standing still before the escape is no escape")

    def __post_init__(self) -> None:
        positive = ("v_max", "accel_v", "w_max", "accel_w", "v_resolution", "w_resolution", "dt", "horizon")
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(f"DWAParams.{name} must be a positive finite number, got {v!r}")
        for name in (
            "robot_radius",
            "clearance_cap",
            "moving_rest",
            "berth_speed",
            "deadlock_s",
            "moving_radius",
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"DWAParams.{name} must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.v_min) and -self.v_max <= self.v_min < self.v_max):
            raise ParameterError(f"DWAParams.v_min must lie in [-v_max, v_max), got {self.v_min!r}")
        if self.v_min > 0.0:
            # the robot starts at rest and must be able to stop: the velocity space must contain v = 0
            raise ParameterError(
                f"DWAParams.v_min must be <= 0 so the window contains v = 0 (stopping), got {self.v_min!r}"
            )
        if self.horizon < self.dt:
            raise ParameterError(f"DWAParams.horizon ({self.horizon} s) is shorter than dt ({self.dt} s)")
        if not (isinstance(self.clearance_stride, int) and self.clearance_stride >= 1):
            raise ParameterError(
                f"DWAParams.clearance_stride must be an int >= 1, got {self.clearance_stride!r}"
            )
        if self.velocity_score not in ("abs", "forward"):
            raise ParameterError(
                f"DWAParams.velocity_score must be 'abs' or 'forward', got {self.velocity_score!r}"
            )
        if not (
            isinstance(self.moving_step, int | float)
            and math.isfinite(self.moving_step)
            and self.moving_step > 0
        ):
            raise ParameterError(
                f"DWAParams.moving_step must be a positive finite number, got {self.moving_step!r}"
            )
        if self.normalisation not in ("sum", "minmax"):
            raise ParameterError(
                f"DWAParams.normalisation must be 'sum' or 'minmax', got {self.normalisation!r}"
            )
        check_limits(self)
        check_dwa_work(self)

    @property
    def mover_radius(self) -> float:
        """The robot's radius [m] against moving obstacles: ``moving_radius``, or ``robot_radius`` if 0."""
        return self.moving_radius if self.moving_radius > 0 else self.robot_radius

    @property
    def steps(self) -> int:
        """Number of rollout steps T = round(horizon / dt)."""
        return max(1, round(self.horizon / self.dt))


@dataclass(frozen=True)
class DWAWeights:
    """Weights of Eq (9): heading ``alpha``, clearance ``beta``, velocity ``gamma`` (dimensionless, >= 0)."""

    alpha: float
    beta: float
    gamma: float

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"DWAWeights.{name} must be a finite number >= 0, got {v!r}")


@dataclass(frozen=True)
class RobotState:
    """Pose and velocity of the robot (world frame).

    Attributes:
        x, y: Position [m].
        yaw: Heading [rad], counter-clockwise from +x.
        v: Linear speed [m/s].
        w: Angular speed [rad/s], counter-clockwise positive.
    """

    x: float
    y: float
    yaw: float
    v: float = 0.0
    w: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw", "v", "w"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(f"RobotState.{name} must be finite, got {getattr(self, name)!r}")

    def as_array(self) -> np.ndarray:
        """``(5,)`` ``[x, y, yaw, v, w]``."""
        return np.array([self.x, self.y, self.yaw, self.v, self.w])
