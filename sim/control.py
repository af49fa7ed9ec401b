"""Differential-drive kinematics and the per-wheel PID that turns (v, w) into wheel torques.

The local planner commands a body velocity ``(v, w)`` at control rate (10 Hz); :class:`WheelPID` turns it into
wheel speed set-points with :func:`diff_drive_inverse` and tracks them with one PID per wheel at physics rate
(500 Hz), writing motor torques into ``data.ctrl`` within the actuators' torque limit. The paper's section 5
drives the real QBot 2e with "a PID controller in Simulink"; its gains are not given, so ours are chosen for
a fast, non-oscillating wheel-speed response (``tests/test_control.py`` states what they achieve).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from iaco_dwa.errors import ParameterError
from sim.robot import RobotParams, element_id, raw_mujoco, robot_prefix

__all__ = ["PIDGains", "WheelPID", "diff_drive_forward", "diff_drive_inverse"]


def diff_drive_inverse(v: float, w: float, params: RobotParams) -> tuple[float, float]:
    """Wheel speeds for a body velocity.

    ``w_l = (v - w b / 2) / r``, ``w_r = (v + w b / 2) / r`` with track ``b`` and wheel radius ``r``.

    Args:
        v: Forward speed [m/s].
        w: Yaw rate [rad/s], counter-clockwise positive.
        params: Robot geometry.

    Returns:
        ``(left, right)`` wheel speeds [rad/s].
    """
    half = 0.5 * params.track * w
    return (v - half) / params.wheel_radius, (v + half) / params.wheel_radius


def diff_drive_forward(wl: float, wr: float, params: RobotParams) -> tuple[float, float]:
    """Body velocity from wheel speeds: ``v = r (w_r + w_l) / 2``, ``w = r (w_r - w_l) / b``.

    Args:
        wl: Left wheel speed [rad/s].
        wr: Right wheel speed [rad/s].
        params: Robot geometry.

    Returns:
        ``(v [m/s], w [rad/s])``.
    """
    r = params.wheel_radius
    return 0.5 * r * (wr + wl), r * (wr - wl) / params.track


@dataclass(frozen=True)
class PIDGains:
    """Gains of the wheel-speed PID (the same for both wheels).

    Attributes:
        kp: Proportional gain [N m / (rad/s)].
        ki: Integral gain [N m / rad].
        kd: Derivative gain, on the measured speed (no kick on a set-point step) [N m s^2/rad].
    """

    kp: float = 0.2  # [N m s/rad]
    ki: float = 0.4  # [N m/rad]
    kd: float = 0.0  # [N m s^2/rad]

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value < 0.0:
                raise ParameterError(f"PIDGains.{name} must be a finite number >= 0, got {value!r}")
        if self.kp == 0.0 and self.ki == 0.0:
            raise ParameterError("PIDGains: kp and ki cannot both be 0")


@dataclass
class WheelPID:
    """One PID per drive wheel, run at physics rate, writing the two motor torques into ``data.ctrl``.

    Anti-windup by conditional integration: the integral does not grow while the output is saturated in the
    direction of the error, and it never holds more than the torque limit. The output is clamped to each
    actuator's ``ctrlrange`` (the motor's torque limit).

    Args:
        model: ``mujoco.MjModel`` (or dm_control ``physics.model``): actuators are looked up by name.
        params: Robot geometry for the kinematics and the wheel speed limit ``max_speed / wheel_radius``.
        gains: PID gains.
        prefix: Name prefix of the robot; ``None`` finds it.
    """

    model: Any
    params: RobotParams = field(default_factory=RobotParams)
    gains: PIDGains = field(default_factory=PIDGains)
    prefix: str | None = None

    def __post_init__(self) -> None:
        m: mujoco.MjModel = raw_mujoco(self.model)
        self.model = m
        if self.prefix is None:
            self.prefix = robot_prefix(m)
        obj = mujoco.mjtObj
        names = ("wheel_left", "wheel_right")
        self._act = np.array(
            [element_id(m, obj.mjOBJ_ACTUATOR, self.prefix + n) for n in names], dtype=np.int64
        )
        joints = [element_id(m, obj.mjOBJ_JOINT, self.prefix + n) for n in names]
        self._dof = np.array([m.jnt_dofadr[j] for j in joints], dtype=np.int64)
        lo = np.asarray(m.actuator_ctrlrange[self._act, 0], dtype=float)
        hi = np.asarray(m.actuator_ctrlrange[self._act, 1], dtype=float)
        if not np.all(m.actuator_ctrllimited[self._act]) or np.any(hi <= 0.0) or np.any(lo >= 0.0):
            raise ParameterError("WheelPID: both wheel motors need a ctrlrange around 0 (their torque limit)")
        self._lo, self._hi = lo, hi
        self._lo_list, self._hi_list = lo.tolist(), hi.tolist()
        self._dof_list, self._act_list = self._dof.tolist(), self._act.tolist()
        self.target = np.zeros(2)
        self.reset()

    def reset(self) -> None:
        """Forget the integral and the last measurement (call at the start of an episode)."""
        self._integral_list = [0.0, 0.0]
        self._last: list[float | None] = [None, None]

    @property
    def integral(self) -> np.ndarray:
        """``(2,)`` the integral terms of the two wheels [N m]."""
        return np.array(self._integral_list)

    @property
    def torque_limit(self) -> np.ndarray:
        """``(2,)`` largest torque of each motor [N m] (the upper end of its ``ctrlrange``)."""
        return self._hi.copy()

    @property
    def target(self) -> np.ndarray:
        """``(2,)`` wheel speed set-points ``(left, right)`` [rad/s] (a copy)."""
        return np.array(self._target_list)

    @target.setter
    def target(self, value: np.ndarray) -> None:
        self._target_list = [float(value[0]), float(value[1])]

    def set_wheel_target(self, left: float, right: float) -> None:
        """Set the wheel speed set-points directly [rad/s] (clamped to +/- ``max_wheel_speed``)."""
        lim = self.params.max_wheel_speed
        self.target = np.clip(np.array([left, right], dtype=float), -lim, lim)

    def set_target(self, v: float, w: float) -> None:
        """Set the body velocity to track: forward speed ``v`` [m/s], yaw rate ``w`` [rad/s].

        If a wheel would exceed ``max_wheel_speed`` both set-points are scaled down together, which keeps
        the curvature ``w / v`` of the commanded arc.
        """
        if not (math.isfinite(v) and math.isfinite(w)):
            raise ParameterError(f"WheelPID.set_target: (v, w) must be finite, got ({v!r}, {w!r})")
        left, right = diff_drive_inverse(v, w, self.params)  # plain floats: once a tick, numpy costs more
        peak = max(abs(left), abs(right))
        lim = self.params.max_wheel_speed
        if peak > lim:
            scale = lim / peak
            left, right = left * scale, right * scale
        self._target_list = [float(left), float(right)]

    def update(self, model: Any, data: Any) -> np.ndarray:
        """One PID step (call once per physics step, before ``mj_step``): write and return the torques.

        Args:
            model: The model (or dm_control ``physics.model``); only its time step is read.
            data: The data (or ``physics.data``): wheel speeds are read from ``qvel``, torques written to ``ctrl``.

        Returns:
            ``(2,)`` torques [N m] written to the left and right motor.
        """
        d: mujoco.MjData = raw_mujoco(data)
        dt = float(raw_mujoco(model).opt.timestep)
        g = self.gains
        qvel, ctrl = d.qvel, d.ctrl
        out = [0.0, 0.0]
        # Plain floats: this runs 500 times a simulated second, and two-element numpy arithmetic costs
        # several times more than the physics step it precedes.
        for k in range(2):
            speed = float(qvel[self._dof_list[k]])
            err = self._target_list[k] - speed
            last = self._last[k]
            rate = 0.0 if last is None else (speed - last) / dt
            self._last[k] = speed
            lo, hi = self._lo_list[k], self._hi_list[k]
            integral = self._integral_list[k]
            candidate = integral + g.ki * err * dt
            raw = g.kp * err + candidate - g.kd * rate
            u = hi if raw > hi else lo if raw < lo else raw
            # Conditional integration: keep the old integral while the output saturates in the error's direction.
            if raw == u or (err > 0.0) != (raw > u):
                integral = candidate
            self._integral_list[k] = hi if integral > hi else lo if integral < lo else integral
            ctrl[self._act_list[k]] = u
            out[k] = u
        return np.array(out)

    def native_layout(self) -> tuple[list[int], list[int], list[float], list[float]]:
        """``(dofs, actuators, lo, hi)`` of (left, right): what :mod:`sim.native` needs to run :meth:`update`."""
        return self._dof_list, self._act_list, self._lo_list, self._hi_list

    def native_state(self) -> tuple[list[float], list[float], list[float | None]]:
        """``(target, integral, last)`` of (left, right): the state :meth:`update` reads (``last`` None before
        the first update), handed to the native loop before a tick (:mod:`sim.native`)."""
        return self._target_list, self._integral_list, self._last

    def load_native_state(self, integral: list[float], last: list[float | None]) -> None:
        """Take back the integral and the last measurement after the native loop ran :meth:`update`'s steps."""
        self._integral_list = [float(integral[0]), float(integral[1])]
        self._last = [last[0], last[1]]

    def step(self, model: Any, data: Any, nstep: int = 1) -> None:
        """Advance the physics ``nstep`` steps with a PID update before each (one control period: 50).

        dm_control's ``Environment`` calls ``Task.before_step`` once per control step and then steps the
        physics ``n_sub_steps`` times; a physics-rate PID needs this loop instead (e.g. from an overridden
        ``Physics.step``, passing ``physics.model`` and ``physics.data``).
        """
        m, d = raw_mujoco(model), raw_mujoco(data)
        for _ in range(nstep):
            self.update(m, d)
            mujoco.mj_step(m, d)


#: The update the native loop reproduces (:mod:`sim.native`): a ``WheelPID`` whose ``update`` is another
#: function (a subclass's, a wrapper, a patch) runs in the Python loop.
PYTHON_UPDATE = WheelPID.update
