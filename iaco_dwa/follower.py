"""A pure path follower: the paper's step 3 on the QBot 2e (section 5) and the ``iaco-pid`` baseline.

Section 5 sends the IACO path points to the robot and steers it along them with a PID controller until it
reaches the end. The paper gives no gains or rules; this module reads it as a pure-pursuit look-ahead point on
the path and a PID on the heading error to that point, with the linear speed reduced while the heading error
is large (so the robot turns on the spot at sharp key nodes instead of swinging wide). It ignores obstacles:
it is the baseline that shows what the DWA layer adds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from iaco_dwa.errors import ParameterError
from iaco_dwa.limits import (
    SPEED,
    TURN,
    WHY_ACCEL,
    WHY_DISTANCE,
    WHY_DT,
    WHY_GAIN,
    WHY_SPEED,
    WHY_TURN,
    check_limits,
    limited,
)

__all__ = ["FollowerParams", "PathFollower"]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class FollowerParams:
    """Path-follower gains and limits.

    Attributes:
        lookahead: Distance [m] along the path from the robot's projection to the aim point.
        v_max: Cruise speed [m/s].
        w_max: Largest turn rate [rad/s].
        kp: Heading gain [1/s].
        ki: Integral gain [1/s^2].
        kd: Derivative gain [1].
        slow_angle: Heading error [rad] at which the speed has fallen to zero (cosine law in between).
        goal_tolerance: Stop within this distance [m] of the path's end.
        dt: Control period [s].
        accel_v: Largest change of the speed command [m/s^2] (Table 3's v_a, as the DWA's window).
        accel_w: Largest change of the turn-rate command [rad/s^2].
    """

    lookahead: float = limited(0.3, 0, 100, "m", WHY_DISTANCE, open_lo=True)  # [m]
    v_max: float = limited(0.5, 0, SPEED, "m/s", WHY_SPEED, open_lo=True)  # [m/s]
    w_max: float = limited(math.radians(90.0), 0, TURN, "rad/s", WHY_TURN, open_lo=True)  # [rad/s]
    kp: float = limited(2.0, 0, 1000, "1/s", WHY_GAIN)  # [1/s]
    ki: float = limited(0.0, 0, 1000, "1/s^2", WHY_GAIN)  # [1/s^2]
    kd: float = limited(0.1, 0, 1000, "-", WHY_GAIN)  # [1]
    slow_angle: float = limited(
        math.radians(60.0), 0, 2 * math.pi, "rad", "a full turn", open_lo=True
    )  # [rad]
    goal_tolerance: float = limited(0.05, 0, 100, "m", WHY_DISTANCE, open_lo=True)  # [m]
    dt: float = limited(0.1, 1e-4, 1.0, "s", WHY_DT)  # [s]
    accel_v: float = limited(0.2, 0, 50, "m/s^2", WHY_ACCEL, open_lo=True)  # [m/s^2]
    accel_w: float = limited(math.radians(180.0), 0, 200, "rad/s^2", WHY_ACCEL, open_lo=True)  # [rad/s^2]

    def __post_init__(self) -> None:
        for name in (
            "lookahead",
            "v_max",
            "w_max",
            "slow_angle",
            "goal_tolerance",
            "dt",
            "accel_v",
            "accel_w",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"FollowerParams.{name} must be positive, got {v!r}")
        for name in ("kp", "ki", "kd"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"FollowerParams.{name} must be >= 0, got {v!r}")
        check_limits(self)


@dataclass
class PathFollower:
    """Steers a differential-drive robot along a polyline ``(M, 2)`` of world points [m]."""

    path: np.ndarray
    params: FollowerParams = field(default_factory=FollowerParams)

    def __post_init__(self) -> None:
        p = np.asarray(self.path, dtype=float).reshape(-1, 2)
        if p.shape[0] == 0 or not np.isfinite(p).all():
            raise ParameterError("a path to follow needs at least one finite point")
        self.path = p
        seg = np.diff(p, axis=0)
        self._seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self._cum = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self._integral = 0.0
        self._prev_err: float | None = None
        self._progress = 0.0  # arc length reached so far: never goes backwards
        self._last = (0.0, 0.0)  # the previous command, for the acceleration limits

    def _project(self, xy: np.ndarray) -> float:
        """Arc length of the nearest point of the path to ``xy`` (not behind earlier progress)."""
        if self.path.shape[0] == 1:
            return 0.0
        a = self.path[:-1]
        d = self.path[1:] - a
        L2 = np.maximum(self._seg_len**2, 1e-12)
        t = np.clip(((xy - a) * d).sum(axis=1) / L2, 0.0, 1.0)
        foot = a + t[:, None] * d
        dist = np.hypot(*(foot - xy).T)
        s = self._cum[:-1] + t * self._seg_len
        dist = np.where(s + 1e-9 >= self._progress, dist, np.inf)  # no going back along the path
        k = int(np.argmin(dist))
        return float(s[k]) if np.isfinite(dist[k]) else self._progress

    def _point_at(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), float(self._cum[-1]))
        k = int(np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, len(self._seg_len) - 1))
        if len(self._seg_len) == 0:
            return self.path[0]
        t = (s - self._cum[k]) / max(self._seg_len[k], 1e-12)
        return self.path[k] + t * (self.path[k + 1] - self.path[k])

    def command(self, x: float, y: float, yaw: float) -> tuple[float, float, bool]:
        """The command ``(v [m/s], w [rad/s], done)`` for a robot at pose ``(x, y, yaw)``."""
        p = self.params
        xy = np.array([x, y])
        end = self.path[-1]
        if float(np.hypot(*(end - xy))) <= p.goal_tolerance:
            self._last = (0.0, 0.0)
            return 0.0, 0.0, True
        self._progress = max(self._progress, self._project(xy))
        aim = self._point_at(self._progress + p.lookahead)
        err = _wrap(math.atan2(aim[1] - y, aim[0] - x) - yaw)
        deriv = 0.0 if self._prev_err is None else _wrap(err - self._prev_err) / p.dt
        self._prev_err = err
        w_unsat = p.kp * err + p.ki * self._integral + p.kd * deriv
        w = max(-p.w_max, min(p.w_max, w_unsat))
        if w == w_unsat:  # anti-windup: integrate only while not saturated
            self._integral += err * p.dt
        scale = max(0.0, math.cos(min(abs(err), p.slow_angle) * (math.pi / 2) / p.slow_angle))
        remaining = float(self._cum[-1] - self._progress) + float(
            np.hypot(*(self._point_at(self._progress) - xy))
        )
        v = min(p.v_max * scale, max(remaining, 0.0) / max(p.dt, 1e-9) * 0.5, p.v_max)
        # the same acceleration limits as the dynamic window, so the comparison with the DWA is fair
        v0, w0 = self._last
        v = min(max(v, v0 - p.accel_v * p.dt), v0 + p.accel_v * p.dt)
        w = min(max(w, w0 - p.accel_w * p.dt), w0 + p.accel_w * p.dt)
        self._last = (v, w)
        return v, w, False
