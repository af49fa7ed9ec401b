"""The native physics loop (sim/native.py): the same steps as the Python loop bit for bit, the contact check of
every physics step, and MuJoCo's process-global control callback set only while a native tick runs. Every test
runs with each build of the callback (the C library of sim/_native.c and numba's cfunc)."""

from __future__ import annotations

import ctypes
from typing import Any

import mujoco
import numpy as np
import pytest

import sim.episode as episode
from iaco_dwa.errors import ParameterError
from sim import native
from sim.scenarios import get_scenario
from sim.sensors import RangeRingParams, Scan
from sim.task import STEPPING_ENV


@pytest.fixture(autouse=True, params=native.BACKENDS)
def build(request: pytest.FixtureRequest) -> Any:
    """The build of the callback the test runs with (the C library is compiled first if it is not built)."""
    if request.param == "c":
        request.getfixturevalue("compiled_native")
    chosen, why = native.make_backend(request.param)
    assert chosen is not None, why
    old = native.backend()
    native.use_backend(chosen)
    yield chosen
    native.use_backend(old)


def _world(stepping: str, scenario: str = "carton_room") -> Any:
    w = episode.build_world(get_scenario(scenario), 0)
    w.physics.stepping = stepping
    w.env.reset()
    return w


def _drive(stepping: str, action: tuple[float, float], ticks: int) -> tuple[dict[str, np.ndarray], Any]:
    """Per tick: qpos, qvel, ctrl, the PID's integral; until the episode ends or ``ticks`` ticks."""
    w = _world(stepping)
    rows: dict[str, list[np.ndarray]] = {"qpos": [], "qvel": [], "ctrl": [], "integral": [], "time": []}
    d = w.physics.data
    for _ in range(ticks):
        ts = w.env.step(np.array(action))
        for key, value in (("qpos", d.qpos), ("qvel", d.qvel), ("ctrl", d.ctrl)):
            rows[key].append(np.array(value))
        rows["integral"].append(w.task.wheels.integral)
        rows["time"].append(np.array([d.time]))
        if ts.last():
            break
    return {k: np.array(v) for k, v in rows.items()}, w


def test_native_and_python_loops_step_identically_into_a_carton() -> None:
    # straight ahead at 0.5 m/s from the carton room's start: the robot runs into a carton after about 1.5 s
    native_rows, nat = _drive("native", (0.5, 0.0), 60)
    python_rows, py = _drive("python", (0.5, 0.0), 60)
    assert nat.physics.python_reason == "" and py.physics.python_reason == "stepping is 'python'"
    assert nat.physics.native_backend == native.backend().name and py.physics.native_backend == ""
    assert nat.task.outcome == py.task.outcome == "collision"
    assert nat.physics.first_contact is not None
    assert nat.physics.first_contact == py.physics.first_contact  # the same physics step, bit for bit
    assert nat.physics._stepper.calls == 50 * len(native_rows["time"])  # one PID call a physics step
    for key, value in python_rows.items():
        assert np.array_equal(native_rows[key], value), key  # identical, not close
    assert not native.installed() and mujoco.get_mjcb_control() is None


class _Ball:
    """An episode hook: a ball that falls past the robot's right side, grazing its top plate and base for a few
    milliseconds in the middle of the first tick, then falls through the floor (the world's geoms and the ball
    do not collide) and away."""

    def scan_params(self, ring: RangeRingParams) -> RangeRingParams:
        return ring

    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        # the robot starts at (0, 0, 0): its plate and base have radius 0.175 m; the ball's surface reaches
        # 4 mm into them as it passes
        body = spec.worldbody.add_body(name="ball", pos=[0.0, -(0.175 + 0.02 - 0.004), 0.3])
        body.add_freejoint()
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], mass=0.05)
        spec.add_exclude(bodyname1="world", bodyname2="ball")

    def attach(self, physics: Any, task: Any) -> None:
        m, d = physics.model.ptr, physics.data.ptr
        j = m.body_jntadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "ball")]
        d.qvel[m.jnt_dofadr[j] + 2] = -4.0  # [m/s] downwards

    def before_step(self, physics: Any) -> None:
        pass

    def filter_scan(self, scan: Scan) -> Scan:
        return scan


def test_a_graze_shorter_than_a_tick_is_caught_by_the_native_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(episode, "scenario_hooks", lambda scenario: [_Ball()])
    results = {}
    for stepping in ("native", "python"):
        w = _world(stepping)
        ts = w.env.step(np.zeros(2))
        p = w.physics
        assert p.python_reason == ("" if stepping == "native" else "stepping is 'python'")
        # the graze is over at the end of the tick: a check once a tick would not see it
        assert not w.task.qbot.touching_obstacle()
        assert ts.last() and w.task.outcome == "collision"
        results[stepping] = (p.first_contact, np.array(p.data.qpos))
    first, qpos = results["native"]
    assert first is not None and 0.0 < first < 0.1 - 1e-9
    assert first == results["python"][0]
    assert np.array_equal(qpos, results["python"][1])


def test_the_callback_is_set_only_during_a_tick_and_acts_on_no_other_data() -> None:
    w = _world("native")
    m, d = w.physics.model.ptr, w.physics.data.ptr
    other = mujoco.MjData(m)
    mujoco.mj_copyData(other, m, d)
    seen: list[bool] = []

    def hook(model: Any, data: Any) -> None:
        # during the tick the callback is MuJoCo's; stepping another data must not run our PID on it
        seen.append(native.installed())
        other.ctrl[:] = 0.0
        mujoco.mj_step(m, other, 3)
        assert np.all(other.ctrl == 0.0)

    w.physics.hook, w.physics.hook_every = hook, 10
    calls = w.physics._stepper.calls if w.physics._stepper is not None else 0
    w.env.step(np.array([0.3, 0.0]))
    assert seen == [True] * 5
    assert w.physics._stepper.calls - calls == 50  # the 15 steps of the other data were not counted
    assert np.any(d.ctrl != 0.0)
    assert not native.installed() and mujoco.get_mjcb_control() is None
    # after the tick, a plain mj_step of the same data runs no PID either
    d.ctrl[:] = 0.0
    mujoco.mj_step(m, d)
    assert np.all(d.ctrl == 0.0)


def test_video_chunks_give_the_same_steps_as_one_call() -> None:
    frames: dict[str, list[float]] = {}
    states = {}
    for label, every in (("chunks", 7), ("one call", 0)):
        w = _world("native")
        times: list[float] = []
        w.physics.hook = lambda m, d, times=times: times.append(float(d.time))
        w.physics.hook_every = every
        for _ in range(3):
            w.env.step(np.array([0.4, 0.5]))
        frames[label] = times
        states[label] = np.array(w.physics.data.qpos)
    assert len(frames["chunks"]) == 150 // 7 and frames["one call"] == []
    assert np.array_equal(states["chunks"], states["one call"])


def test_a_foreign_callback_is_kept_and_the_python_loop_runs() -> None:
    w = _world("native")
    count = [0]

    def foreign(m: Any, d: Any) -> None:
        count[0] += 1

    mujoco.set_mjcb_control(foreign)
    try:
        w.env.step(np.array([0.3, 0.0]))
        assert w.physics.python_reason == "another mjcb_control callback is installed"
        assert mujoco.get_mjcb_control() is foreign and count[0] == 50
    finally:
        mujoco.set_mjcb_control(None)


def test_where_the_python_loop_runs_instead(monkeypatch: pytest.MonkeyPatch) -> None:
    from sim.control import WheelPID
    from sim.robot import QBot

    w = _world("native")
    w.physics.model.ptr.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    w.env.step(np.zeros(2))
    assert w.physics.python_reason == "the RK4 integrator runs the control callback four times a step"

    monkeypatch.setattr(QBot, "touching_obstacle", lambda self: False)
    w = _world("native")
    w.env.step(np.zeros(2))
    assert w.physics.python_reason == "the contact check is not QBot.touching_obstacle of this data"
    monkeypatch.undo()

    monkeypatch.setattr(WheelPID, "update", lambda self, m, d: np.zeros(2))
    w = _world("native")
    w.env.step(np.zeros(2))
    assert w.physics.python_reason == "WheelPID.update is replaced"
    monkeypatch.undo()

    monkeypatch.setattr(native, "_FREE", [])
    w = _world("native")
    w.env.step(np.zeros(2))
    assert w.physics.python_reason == "every native stepping slot is in use"
    monkeypatch.undo()

    monkeypatch.setenv(STEPPING_ENV, "python")
    w = _world("")
    w.env.step(np.zeros(2))
    assert w.physics.python_reason == "stepping is 'python'"
    monkeypatch.setenv(STEPPING_ENV, "fast")
    message = r"^\$IACO_DWA_STEPPING must be 'native' or 'python', got 'fast'$"
    with pytest.raises(ParameterError, match=message):
        w.env.step(np.zeros(2))
    with pytest.raises(ParameterError, match=message):  # before anything is built on the physics
        episode.build_world(get_scenario("carton_room"), 0)


def test_the_struct_offsets_match_this_mujoco(build: native.Backend) -> None:
    assert native.layout_problem() == "" and native.check_layout(native.LAYOUT) == ""
    # MuJoCo 4.0.1's headers (the C build) give the numba build's offsets
    assert build.layout == native.LAYOUT
    w = _world("native")
    d = w.physics.data.ptr
    assert d.ncon > 0  # the wheels and casters on the floor
    assert ctypes.c_int.from_address(d._address + native.LAYOUT.ncon).value == d.ncon
    assert (
        ctypes.c_void_p.from_address(d._address + native.LAYOUT.contact).value == d.contact.dist.ctypes.data
    )


def test_the_native_pid_is_the_python_pid_bit_for_bit(build: native.Backend) -> None:
    # random states, gains with a derivative term, saturating and not: one callback against one update
    from sim.control import PIDGains, WheelPID
    from sim.scene import load_carton_room

    m = load_carton_room()
    d_py, d_nat = mujoco.MjData(m), mujoco.MjData(m)
    pid = WheelPID(m)
    dofs, acts, _, _ = pid.native_layout()
    stepper = native.NativeStepper(m, d_nat)
    rng = np.random.default_rng(17)
    for _ in range(3000):
        pid.gains = PIDGains(*rng.uniform(0.01, 2.0, 3))
        pid.set_wheel_target(*rng.uniform(-25.0, 25.0, 2))
        last = [None if rng.random() < 0.2 else float(v) for v in rng.uniform(-25.0, 25.0, 2)]
        integral = rng.uniform(-0.4, 0.4, 2).tolist()
        speeds = rng.uniform(-25.0, 25.0, 2)
        for d in (d_py, d_nat):
            d.qvel[dofs] = speeds
        pid.load_native_state(integral, last)
        stepper._load_pid(pid)
        stepper._ints[native.ACTIVE] = 1
        build.callback(m._address, d_nat._address)  # what MuJoCo calls inside mj_step
        stepper._ints[native.ACTIVE] = 0
        stepper._save_pid(pid)
        nat_state = pid.native_state()[1:]
        pid.load_native_state(integral, last)
        pid.update(m, d_py)
        assert np.array_equal(d_nat.ctrl[acts], d_py.ctrl[acts])
        assert nat_state == pid.native_state()[1:]


def test_a_bad_stepping_variable_is_one_line_and_exit_2(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    from experiments.cli import main

    monkeypatch.setenv(STEPPING_ENV, "fast")
    log = tmp_path / "run.mcap"
    assert main(["run", "carton_room", "--quiet", "--log", str(log)]) == 2
    err = capsys.readouterr().err
    assert err == "iaco-dwa: error: $IACO_DWA_STEPPING must be 'native' or 'python', got 'fast'\n"
    assert not log.exists() and list(tmp_path.iterdir()) == []
