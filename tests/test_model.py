"""The robot file and every scene: dimensions as documented, names everywhere, a clean second of noisy driving."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from iaco_dwa.benchmarks import classic_20x20
from sim.robot import RobotParams
from sim.scene import CARTON_ROOM_XML, MODELS_DIR, ROBOT_XML, build_scene, carton_room_grid, compile_scene
from sim.sensors import RangeRingParams, ring_angles

SCENE_FILES = sorted((MODELS_DIR / "scenes").glob("*.xml"))


def _robot() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(ROBOT_XML))


def test_scene_folder_holds_the_carton_room() -> None:
    assert CARTON_ROOM_XML in SCENE_FILES


def test_robot_options_follow_the_modelling_guide() -> None:
    m = _robot()
    assert m.opt.timestep == 0.002
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC


def test_robot_dimensions_match_robot_params() -> None:
    m, p = _robot(), RobotParams()
    assert m.body_subtreemass[m.body("base").id] == pytest.approx(p.mass, abs=1e-12)
    assert m.body_mass[m.body("wheel_left").id] == pytest.approx(p.wheel_mass)
    left, right = m.body_pos[m.body("wheel_left").id], m.body_pos[m.body("wheel_right").id]
    assert left[1] - right[1] == pytest.approx(p.track)
    assert left[2] == right[2] == pytest.approx(p.wheel_radius)
    assert m.geom_size[m.geom("wheel_left").id][0] == pytest.approx(p.wheel_radius)
    assert m.geom_size[m.geom("shell").id][0] == pytest.approx(p.radius)
    for name in ("wheel_left", "wheel_right"):
        assert tuple(m.actuator_ctrlrange[m.actuator(name).id]) == (-p.torque_limit, p.torque_limit)
    kinect = m.geom("kinect")
    assert m.geom_pos[kinect.id][2] + m.geom_size[kinect.id][2] == pytest.approx(p.height)
    # The axle is level with the wheel centres and the wheels' axes are the body's y axis.
    assert tuple(m.jnt_axis[m.joint("wheel_left").id]) == (0.0, 1.0, 0.0)


def test_casters_are_frictionless_and_win_against_the_floor() -> None:
    m = _robot()
    for name in ("caster_front", "caster_back"):
        g = m.geom(name).id
        assert m.geom_condim[g] == 1
        assert m.geom_priority[g] == 1
        assert np.all(m.geom_friction[g] == 0.0)
        # 1 mm above the floor: the wheels carry the weight, as the Kobuki's sprung wheels do
        assert m.geom_pos[g][2] - m.geom_size[g][0] == pytest.approx(0.001)


def test_robot_sensors() -> None:
    m = _robot()
    types = {m.sensor(i).name: m.sensor_type[i] for i in range(m.nsensor)}
    s = mujoco.mjtSensor
    assert types["wheel_left_pos"] == types["wheel_right_pos"] == s.mjSENS_JOINTPOS
    assert types["wheel_left_vel"] == types["wheel_right_vel"] == s.mjSENS_JOINTVEL
    assert types["gyro"] == s.mjSENS_GYRO
    assert types["accelerometer"] == s.mjSENS_ACCELEROMETER
    ring = sorted(n for n, t in types.items() if t == s.mjSENS_RANGEFINDER)
    assert len(ring) == RangeRingParams().count
    assert all(m.sensor_cutoff[m.sensor(n).id] == RangeRingParams().max_range for n in ring)
    # The ring's rays are the default ring of RangeRingParams: horizontal, every 5 degrees from -180.
    angles = []
    for n in ring:
        site = m.sensor_objid[m.sensor(n).id]
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, m.site_quat[site])
        z = mat.reshape(3, 3)[:, 2]
        assert z[2] == pytest.approx(0.0, abs=1e-12)
        angles.append(math.atan2(z[1], z[0]))
    assert np.allclose(
        np.angle(np.exp(1j * (np.array(angles) - ring_angles(RangeRingParams())))), 0.0, atol=1e-9
    )
    head = m.camera("head").id
    assert m.cam_fovy[head] == pytest.approx(45.6)  # the Kinect's vertical field of view
    assert m.cam_bodyid[head] == m.body("base").id


def _all_named(m: mujoco.MjModel) -> None:
    kinds = {
        "body": (m.nbody, mujoco.mjtObj.mjOBJ_BODY),
        "geom": (m.ngeom, mujoco.mjtObj.mjOBJ_GEOM),
        "joint": (m.njnt, mujoco.mjtObj.mjOBJ_JOINT),
        "actuator": (m.nu, mujoco.mjtObj.mjOBJ_ACTUATOR),
        "sensor": (m.nsensor, mujoco.mjtObj.mjOBJ_SENSOR),
        "site": (m.nsite, mujoco.mjtObj.mjOBJ_SITE),
        "camera": (m.ncam, mujoco.mjtObj.mjOBJ_CAMERA),
        "light": (m.nlight, mujoco.mjtObj.mjOBJ_LIGHT),
    }
    for kind, (n, obj) in kinds.items():
        names = [mujoco.mj_id2name(m, obj, i) for i in range(n)]
        unnamed = [i for i, name in enumerate(names) if not name]
        assert not unnamed, f"unnamed {kind}(s) {unnamed}"
        assert len(set(names)) == n, f"duplicate {kind} names"


def _models() -> list[tuple[str, mujoco.MjModel]]:
    out = [(p.name, mujoco.MjModel.from_xml_path(str(p))) for p in SCENE_FILES]
    out.append(("robot", _robot()))
    out.append(("classic_20x20", compile_scene(build_scene(classic_20x20(), (0.5, 19.5, 0.0)))))
    out.append(
        ("carton_grid", compile_scene(build_scene(carton_room_grid(), (0.0, 0.0, 0.0), rangefinders=True)))
    )
    return out


@pytest.mark.parametrize(("label", "model"), _models(), ids=lambda v: v if isinstance(v, str) else "")
def test_every_scene_names_everything_and_steps_cleanly(label: str, model: mujoco.MjModel) -> None:
    _all_named(model)
    assert model.nu == 2
    d = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    steps = round(1.0 / model.opt.timestep)
    for _ in range(steps):
        d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, d)
    assert np.all(np.isfinite(d.qpos))
    assert d.time == pytest.approx(1.0)
    assert np.all(d.warning.number == 0), f"{label}: MuJoCo warnings {d.warning.number}"


def test_robot_readme_cites_every_dimension() -> None:
    text = (MODELS_DIR / "README.md").read_text(encoding="utf-8")
    for needle in ("0.175", "0.035", "0.235", "0.230", "0.7", "3.5", "0.35", "kobuki", "Quanser", "58.5"):
        assert needle.lower() in text.lower(), needle


def test_models_dir_is_the_repository_folder() -> None:
    assert MODELS_DIR == Path(__file__).resolve().parent.parent / "models"
