"""The wheel PID's rules, one PID step at a time: the derivative on the measured speed (kd != 0), the torque
clamp at both ends, conditional integration (anti-windup) with its integral clamp, the set-point clamps, and
the set-up checks of :class:`PIDGains` and :class:`WheelPID`.

Each test sets the wheel speeds in ``qvel`` by hand and calls :meth:`WheelPID.update` without stepping the
physics, so every torque is a number worked out by hand from the gains (dt = 2 ms, torque limit 0.35 N m).
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from sim.control import PIDGains, WheelPID
from sim.robot import RobotParams
from sim.scene import build_scene, compile_scene

P = RobotParams()
DT = 0.002
HI = 0.35


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return compile_scene(build_scene(GridMap(np.zeros((4, 4), dtype=bool), resolution=1.0), (1.0, 2.0, 0.0),
                                     cameras=False))  # fmt: skip


def _ids(m: mujoco.MjModel) -> tuple[list[int], list[int]]:
    """Actuator ids and dof addresses of (left, right), looked up here independently of WheelPID."""
    obj = mujoco.mjtObj
    acts = [mujoco.mj_name2id(m, obj.mjOBJ_ACTUATOR, "qbot/wheel_" + s) for s in ("left", "right")]
    dofs = [
        int(m.jnt_dofadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, "qbot/wheel_" + s)]) for s in ("left", "right")
    ]
    return acts, dofs


class _Wheels:
    """A PID with hand-set wheel speeds."""

    def __init__(self, m: mujoco.MjModel, **gains: float) -> None:
        self.m, self.d = m, mujoco.MjData(m)
        self.pid = WheelPID(m, P, PIDGains(**gains))
        self.acts, self.dofs = _ids(m)

    def update(self, left: float, right: float) -> list[float]:
        self.d.qvel[self.dofs[0]], self.d.qvel[self.dofs[1]] = left, right
        out = self.pid.update(self.m, self.d)
        assert out.tolist() == [self.d.ctrl[self.acts[0]], self.d.ctrl[self.acts[1]]]  # written, in order
        return out.tolist()


def test_wheel_pid_drives_the_named_motors_from_the_named_joints(model: mujoco.MjModel) -> None:
    w = _Wheels(model, kp=0.01, ki=0.0)
    assert w.pid.model is model
    w.pid.set_wheel_target(1.0, -2.0)
    # each torque is kp * (its own target - its own speed): a swapped or shared motor or joint shows
    assert w.update(0.5, 3.0) == pytest.approx([0.01 * 0.5, 0.01 * -5.0], abs=1e-15)


def test_the_derivative_acts_on_the_measured_speed_change(model: mujoco.MjModel) -> None:
    w = _Wheels(model, kp=0.1, ki=0.0, kd=0.001)
    # first step: no earlier speed, so no derivative: kp * err only
    assert w.update(0.02, -0.02) == pytest.approx([0.1 * -0.02, 0.1 * 0.02], abs=1e-15)
    # the speeds rose by 0.01 rad/s in 2 ms: rate = +/-5 rad/s^2, torque = kp err - kd rate
    expect = [0.1 * -0.03 - 0.001 * 5.0, 0.1 * 0.03 + 0.001 * 5.0]
    assert w.update(0.03, -0.03) == pytest.approx(expect, rel=1e-9)
    # unchanged speeds: the derivative is 0 again
    assert w.update(0.03, -0.03) == pytest.approx([0.1 * -0.03, 0.1 * 0.03], rel=1e-9)
    w.pid.reset()  # forgets the last speed: no derivative on the next step
    assert w.update(0.5, -0.5) == pytest.approx([0.1 * -0.5, 0.1 * 0.5], rel=1e-9)


def test_torque_is_clamped_at_both_ends(model: mujoco.MjModel) -> None:
    w = _Wheels(model, kp=1.0, ki=0.0)
    w.pid.set_wheel_target(5.0, -5.0)
    assert w.update(0.0, 0.0) == [HI, -HI]
    w.pid.set_wheel_target(0.35, -0.35)  # exactly at the limit: passes unchanged
    assert w.update(0.0, 0.0) == pytest.approx([HI, -HI], abs=1e-15)


def test_integral_grows_unsaturated_and_holds_saturated(model: mujoco.MjModel) -> None:
    w = _Wheels(model, kp=0.01, ki=1.0)
    w.pid.set_wheel_target(-1.0, 1.0)  # unsaturated, error -1 and +1: the integral moves by ki err dt
    w.update(0.0, 0.0)
    assert w.pid.integral == pytest.approx([-DT, DT], rel=1e-12)
    w = _Wheels(model, kp=1.0, ki=1.0)
    w.pid.set_wheel_target(0.5, -0.5)  # error +/-0.5 (under 1): saturated the error's way, the integral holds
    assert w.update(0.0, 0.0) == [HI, -HI]
    assert w.pid.integral.tolist() == [0.0, 0.0]


def test_a_saturated_wheel_unwinds_its_integral(model: mujoco.MjModel) -> None:
    # kd drives the output to the opposite limit of the error: it saturates against the error, so the
    # integral moves (it unwinds), and is clamped to the torque limit
    w = _Wheels(model, kp=0.0, ki=1000.0, kd=1.0)
    w.pid.set_wheel_target(10.0, -10.0)
    assert w.update(0.0, 0.0) == [HI, -HI]  # candidate +/-20 N m: saturated the error's way, held
    assert w.pid.integral.tolist() == [0.0, 0.0]
    # rate +/-500 rad/s^2: raw = 20 - 500 (left), -20 + 500 (right): saturated against the error
    assert w.update(1.0, -1.0) == [-HI, HI]
    assert w.pid.integral.tolist() == [HI, -HI]  # took the candidate (+/-18 N m), clamped to the limit


def test_set_wheel_target_clamps_both_ways(model: mujoco.MjModel) -> None:
    lim = P.max_wheel_speed
    pid = WheelPID(model)
    pid.set_wheel_target(-1000.0, 1000.0)
    assert pid.target.tolist() == [-lim, lim]
    pid.set_wheel_target(3, -4)
    assert pid.target.tolist() == [3.0, -4.0]


def test_step_defaults_to_one_physics_step(model: mujoco.MjModel) -> None:
    d = mujoco.MjData(model)
    pid = WheelPID(model)
    pid.step(model, d)
    assert d.time == pytest.approx(DT, abs=1e-15)
    pid.step(model, d, 3)
    assert d.time == pytest.approx(4 * DT, abs=1e-15)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(kp="0.2"), "^PIDGains.kp must be a finite number >= 0, got '0.2'$"),
        (dict(ki=float("nan")), "^PIDGains.ki must be a finite number >= 0"),
        (dict(kd=-1e-9), "^PIDGains.kd must be a finite number >= 0"),
        (dict(kp=0.0, ki=0.0), "^PIDGains: kp and ki cannot both be 0$"),
    ],
)
def test_gains_reject_each_bad_value(kw: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        PIDGains(**kw)  # type: ignore[arg-type]


def test_gains_accept_one_of_kp_and_ki_zero() -> None:
    assert PIDGains(kp=0.0, ki=0.4).ki == 0.4
    assert PIDGains(kp=0.2, ki=0.0).kp == 0.2


_RANGE_MESSAGE = r"^WheelPID: both wheel motors need a ctrlrange around 0 \(their torque limit\)$"


@pytest.mark.parametrize(
    ("wheel", "limited", "lo", "hi"),
    [
        (0, 0, -0.35, 0.35),  # not limited, range fine
        (1, 1, -0.35, 0.0),  # no forward torque
        (1, 1, -0.35, -0.1),
        (0, 1, 0.0, 0.35),  # no backward torque
        (0, 1, 0.5, 0.9),
    ],
)
def test_wheel_pid_needs_a_torque_limit_around_zero(
    model: mujoco.MjModel, wheel: int, limited: int, lo: float, hi: float
) -> None:
    m = copy.copy(model)
    acts, _ = _ids(m)
    m.actuator_ctrllimited[acts[wheel]] = limited
    m.actuator_ctrlrange[acts[wheel]] = (lo, hi)
    with pytest.raises(ParameterError, match=_RANGE_MESSAGE):
        WheelPID(m)
