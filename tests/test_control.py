"""Differential-drive kinematics and the wheel PID on the simulated robot."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from sim.control import PIDGains, WheelPID, diff_drive_forward, diff_drive_inverse
from sim.robot import QBot, RobotParams
from sim.scene import build_scene, compile_scene, load_carton_room

P = RobotParams()


def test_inverse_kinematics_by_hand() -> None:
    assert diff_drive_inverse(0.35, 0.0, P) == pytest.approx((10.0, 10.0))
    # spin in place at 1 rad/s: each wheel rim moves track/2 = 0.1175 m/s
    assert diff_drive_inverse(0.0, 1.0, P) == pytest.approx((-0.1175 / 0.035, 0.1175 / 0.035))
    assert diff_drive_forward(10.0, 10.0, P) == pytest.approx((0.35, 0.0))
    assert diff_drive_forward(-1.0, 1.0, P) == pytest.approx((0.0, 2 * 0.035 / 0.235))


@given(st.floats(-1.0, 1.0), st.floats(-4.0, 4.0))
def test_kinematics_round_trip(v: float, w: float) -> None:
    wl, wr = diff_drive_inverse(v, w, P)
    assert diff_drive_forward(wl, wr, P) == pytest.approx((v, w), abs=1e-12)


def _open_floor() -> tuple[mujoco.MjModel, mujoco.MjData, QBot, WheelPID]:
    grid = GridMap(np.zeros((10, 10), dtype=bool), resolution=1.0)
    m = compile_scene(build_scene(grid, (1.0, 5.0, 0.0), cameras=False))
    d = mujoco.MjData(m)
    bot = QBot(m, d)
    for _ in range(100):  # settle on the floor
        mujoco.mj_step(m, d)
    return m, d, bot, WheelPID(m, P)


def _run(m: mujoco.MjModel, d: mujoco.MjData, pid: WheelPID, seconds: float) -> np.ndarray:
    torques = []
    for _ in range(round(seconds / m.opt.timestep)):
        torques.append(pid.update(m, d).copy())
        mujoco.mj_step(m, d)
    return np.array(torques)


def test_step_is_tracked_within_5_percent_inside_0_3_s() -> None:
    m, d, bot, pid = _open_floor()
    pid.set_target(0.3, 0.0)
    target = pid.target.copy()
    assert target == pytest.approx([0.3 / 0.035] * 2)
    errors = []
    for _k in range(round(0.8 / m.opt.timestep)):
        pid.update(m, d)
        mujoco.mj_step(m, d)
        if d.time >= 0.2 + 0.3 - 1e-9:  # 0.3 s after the step (0.2 s of settling before it)
            errors.append(np.max(np.abs(np.array(bot.wheel_speeds()) - target) / target))
    assert max(errors) < 0.05


def test_straight_line_0_9_m_in_3_s() -> None:
    m, d, bot, pid = _open_floor()
    x0, y0, _ = bot.pose()
    pid.set_target(0.3, 0.0)
    torques = _run(m, d, pid, 3.0)
    x, y, yaw = bot.pose()
    assert math.hypot(x - x0, y - y0) == pytest.approx(0.9, rel=0.03)
    assert abs(math.degrees(yaw)) < 2.0
    assert np.all(np.abs(torques) <= P.torque_limit + 1e-12)
    assert np.isclose(np.abs(torques), P.torque_limit).any()  # the step saturates at first


def test_spin_matches_the_commanded_rate() -> None:
    m, d, bot, pid = _open_floor()
    pid.set_target(0.0, 1.0)
    _run(m, d, pid, 0.5)
    yaw0 = bot.pose()[2]
    _run(m, d, pid, 1.0)
    turned = (bot.pose()[2] - yaw0) % (2 * math.pi)
    assert turned == pytest.approx(1.0, rel=0.05)
    assert bot.velocity()[1] == pytest.approx(1.0, rel=0.05)
    x, y, _ = bot.pose()
    assert math.hypot(x - 1.0, y - 5.0) < 0.01  # spins in place


def test_set_target_keeps_the_arc_when_a_wheel_would_be_too_fast() -> None:
    _m, _, _, pid = _open_floor()
    pid.set_target(1.4, 0.0)
    assert pid.target == pytest.approx([20.0, 20.0])
    pid.set_target(0.7, 2.0)
    wl, wr = pid.target
    assert max(abs(wl), abs(wr)) == pytest.approx(20.0)
    v, w = diff_drive_forward(wl, wr, P)
    assert w / v == pytest.approx(2.0 / 0.7)
    with pytest.raises(ParameterError, match="finite"):
        pid.set_target(math.nan, 0.0)


def test_anti_windup_against_a_wall() -> None:
    room = load_carton_room((1.25 - 0.175 - 0.002, 0.0, 0.0))  # 2 mm from carton 3
    d = mujoco.MjData(room)
    pid = WheelPID(room, P)
    pid.set_target(0.5, 0.0)
    _run(room, d, pid, 2.0)  # pushing against the carton, saturated
    assert np.all(np.abs(pid.integral) < 0.05)  # not wound up to the torque limit
    pid.set_target(0.0, 0.0)
    speed = np.array(QBot(room, d).wheel_speeds())
    first = pid.update(room, d)
    # the first torque is the proportional term and a small integral, not a stored-up push
    assert np.all(np.abs(first + pid.gains.kp * speed) < 0.05)


def test_gains_and_missing_actuators() -> None:
    with pytest.raises(ParameterError, match="kp"):
        PIDGains(kp=-1.0)
    with pytest.raises(ParameterError, match="cannot both be 0"):
        PIDGains(kp=0.0, ki=0.0)
    m = load_carton_room()
    with pytest.raises(ParameterError, match="actuator named 'x/wheel_left'"):
        WheelPID(m, prefix="x/")
    pid = WheelPID(m)
    assert pid.torque_limit == pytest.approx([0.35, 0.35])
    pid.set_wheel_target(30.0, -1.0)
    assert pid.target == pytest.approx([20.0, -1.0])


def test_driving_is_deterministic() -> None:
    poses = []
    for _ in range(2):
        m, d, bot, pid = _open_floor()
        pid.set_target(0.4, 0.8)
        _run(m, d, pid, 0.5)
        poses.append((bot.pose(), bot.wheel_speeds(), d.ctrl.tolist()))
    assert poses[0] == poses[1]


def test_step_runs_the_pid_before_every_physics_step() -> None:
    m, d, bot, pid = _open_floor()
    m2, d2, bot2, pid2 = _open_floor()
    pid.set_target(0.3, 0.5)
    pid2.set_target(0.3, 0.5)
    pid.step(m, d, 50)
    _run(m2, d2, pid2, 50 * m2.opt.timestep)
    assert bot.pose() == bot2.pose()
    assert d.time == pytest.approx(d2.time)
