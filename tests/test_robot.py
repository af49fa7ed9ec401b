"""RobotParams validation and the named-access wrapper QBot."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from iaco_dwa.benchmarks import classic_20x20
from iaco_dwa.errors import ParameterError
from sim.robot import ROBOT_PREFIX, QBot, RobotParams, robot_prefix
from sim.scene import CARTON_ROOM_XML, build_scene, compile_scene, load_carton_room


def _room() -> tuple[mujoco.MjModel, mujoco.MjData, QBot]:
    m = load_carton_room()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d, QBot(m, d)


def test_defaults_are_the_documented_values() -> None:
    p = RobotParams()
    assert (p.radius, p.wheel_radius, p.track, p.max_speed) == (0.175, 0.035, 0.235, 0.7)
    assert p.max_wheel_speed == pytest.approx(20.0)
    assert p.max_yaw_rate == pytest.approx(math.pi)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"radius": 0.0}, "radius"),
        ({"mass": math.nan}, "mass"),
        ({"torque_limit": -1.0}, "torque_limit"),
        ({"track": 0.4}, "track"),
        ({"wheel_radius": 0.2}, "wheel_radius"),
        ({"mass": 0.15}, "mass"),
    ],
)
def test_invalid_params_raise(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        RobotParams(**kwargs)


def test_prefix_is_found() -> None:
    m, _, bot = _room()
    assert robot_prefix(m) == "" and bot.prefix == ""
    gen = compile_scene(build_scene(classic_20x20(), (0.5, 19.5, 0.0)))
    assert robot_prefix(gen) == ROBOT_PREFIX
    empty = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(ParameterError, match="no QBot"):
        robot_prefix(empty)
    with pytest.raises(ParameterError, match="body named 'x/base'"):
        QBot(m, mujoco.MjData(m), prefix="x/")


def test_set_pose_and_pose_round_trip() -> None:
    _m, d, bot = _room()
    for yaw in (0.0, 1.0, -2.5, math.pi):
        bot.set_pose(0.3, -0.7, yaw)
        x, y, got = bot.pose()
        assert (x, y) == pytest.approx((0.3, -0.7))
        assert math.cos(got - yaw) == pytest.approx(1.0)
        assert bot.velocity() == (0.0, 0.0)
    # the body really is there (kinematics recomputed)
    assert d.xpos[bot.base_id][:2] == pytest.approx([0.3, -0.7])
    with pytest.raises(ParameterError, match="yaw"):
        bot.set_pose(0.0, 0.0, math.inf)


def test_velocity_is_in_the_body_frame() -> None:
    m, d, bot = _room()
    bot.set_pose(0.0, 0.0, math.pi / 2)  # facing north
    root = m.joint("root").id
    dof = m.jnt_dofadr[root]
    d.qvel[dof : dof + 6] = [0.0, 0.4, 0.0, 0.0, 0.0, -0.3]  # moving north, turning clockwise
    v, w = bot.velocity()
    assert v == pytest.approx(0.4) and w == pytest.approx(-0.3)
    d.qvel[dof : dof + 6] = [0.4, 0.0, 0.0, 0.0, 0.0, 0.0]  # moving east = sideways to the right
    assert bot.velocity()[0] == pytest.approx(0.0, abs=1e-12)


def test_positive_wheel_speed_drives_forward() -> None:
    m, d, bot = _room()
    bot.set_pose(0.0, 0.0, math.pi / 2)
    for _ in range(250):
        d.ctrl[:] = [0.05, 0.05]
        mujoco.mj_step(m, d)
    left, right = bot.wheel_speeds()
    assert left > 1.0 and right > 1.0
    x, y, _ = bot.pose()
    assert y > 0.02 and abs(x) < 1e-6
    assert bot.velocity()[0] == pytest.approx(RobotParams().wheel_radius * left, rel=0.02)
    assert bot.wheel_angles()[0] > 0.0


def test_touching_obstacle() -> None:
    m, d, bot = _room()
    for _ in range(50):
        mujoco.mj_step(m, d)
    assert d.ncon > 0 and not bot.touching_obstacle()  # wheels and casters on the floor only
    bot.set_pose(1.25 - 0.175 + 0.002, 0.0, 0.0)  # the shell 2 mm inside carton 3's west face
    mujoco.mj_step(m, d)
    assert bot.touching_obstacle()
    bot.set_pose(1.25 - 0.175 - 0.01, 0.0, 0.0)  # 1 cm clear
    for _ in range(5):
        mujoco.mj_step(m, d)
    assert not bot.touching_obstacle()


def test_works_through_a_dm_control_physics() -> None:
    from dm_control import mujoco as dm_mujoco
    from dm_control.mujoco import wrapper

    physics = dm_mujoco.Physics.from_xml_path(str(CARTON_ROOM_XML))
    bot = QBot(physics.model, physics.data)
    bot.set_pose(0.5, 0.25, 0.5)
    assert physics.named.data.qpos["root"][:2] == pytest.approx([0.5, 0.25])
    assert bot.pose() == pytest.approx((0.5, 0.25, 0.5))
    gen = compile_scene(build_scene(classic_20x20(), (0.5, 19.5, 0.0)))
    physics = dm_mujoco.Physics.from_model(wrapper.MjModel(gen))
    assert QBot(physics.model, physics.data).pose() == pytest.approx((0.5, 19.5, 0.0))
    assert np.all(physics.named.data.qpos[ROBOT_PREFIX + "root"][:2] == [0.5, 19.5])
