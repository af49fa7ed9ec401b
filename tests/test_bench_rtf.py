"""The real-time-factor bench's baselines (:mod:`experiments.bench.bench_rtf`): the driven one replays a run's
own controls exactly, and the report names both."""

from __future__ import annotations

import mujoco
import numpy as np

from experiments.bench import bench_rtf

_XML = """<mujoco><option timestep="0.002"/><worldbody><geom type="plane" size="2 2 .1"/>
<body pos="0 0 .1"><freejoint/><geom type="box" size=".1 .05 .05"/>
<body pos=".12 0 0"><joint name="wheel" type="hinge" axis="0 1 0"/><geom type="cylinder" size=".05 .01"
  euler="90 0 0"/></body></body></worldbody><actuator><motor joint="wheel" gear="1"/></actuator></mujoco>"""


def test_the_driven_baseline_replays_the_recorded_controls_exactly() -> None:
    """Controls recorded per step from a run (a PID-like law of the state, set before each step) and replayed
    from the run's start state: the run's own final state, bit for bit; the standing baseline does not get
    there (zero control)."""
    model = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start = mujoco.MjData(model)
    mujoco.mj_copyData(start, model, data)

    def run() -> None:
        for k in range(300):
            data.ctrl[0] = 0.02 * np.sin(0.05 * k) - 0.001 * float(data.qvel[-1])
            mujoco.mj_step(model, data)

    ctrls, final = bench_rtf.record_controls(run)
    assert ctrls.shape == (300, 1) and np.ptp(ctrls) > 0
    assert final.tobytes() == data.qpos.tobytes()
    wall, cpu, end = bench_rtf.mj_step_driven_rtf(model, start, ctrls)
    assert wall > 0 and cpu > 0
    assert end.tobytes() == final.tobytes()
    standing = mujoco.MjData(model)
    mujoco.mj_copyData(standing, model, start)
    mujoco.mj_step(model, standing, 300)
    assert standing.qpos.tobytes() != final.tobytes()
    assert mujoco.mj_step is not None and bench_rtf.mujoco.mj_step.__name__ == "mj_step"  # put back


def test_the_report_gives_the_driven_ratio_apart_from_the_targets() -> None:
    split = [{"part": "tick_total", "native": 1.5, "native_log": 2.0}, {"part": "agent", "native": 0.6, "native_log": 0.6},
             {"part": "log", "native": 0.0, "native_log": 0.3}]  # fmt: skip
    rtf = {"cpu": 0.41, "cpu_log": 0.32, "cpu_driven": 0.48, "cpu_log_driven": 0.37, "exact": "yes"}
    lines = bench_rtf.verdict(rtf, {"cpu": 0.72, "tick_ms": 0.55}, split)
    assert "0.410, target 0.6: not met" in lines[0]  # the headline baseline decides
    assert "0.480 without the log, 0.370 with it" in lines[-1] and "not the baseline" in lines[-1]
    assert "exact: yes" in lines[-1]
    assert len(bench_rtf.verdict({"cpu": 0.41, "cpu_log": 0.32}, {"cpu": 0.72, "tick_ms": 0.55}, split)) == 4


def test_the_physics_ladder_times_each_rung_over_the_episodes_ticks() -> None:
    """The ladder on the carton room's model from its start state, a few ticks of commands and torques: one
    figure (CPU ms a tick, > 0) for each rung, standing and driven raw mj_step, the native and the Python loop."""
    from sim.episode import build_world
    from sim.scenarios import get_scenario

    w = build_world(get_scenario("carton_room"), 0)
    w.env.reset()
    model = w.physics.model.ptr
    start = mujoco.MjData(model)
    mujoco.mj_copyData(start, model, w.physics.data.ptr)
    commands = np.array([[0.2, 0.0], [0.2, 0.3], [0.1, -0.2], [0.0, 0.0]])
    ctrls = np.full((4 * 50 + 7, model.nu), 0.01)
    got = bench_rtf.physics_ladder(model, start, commands, ctrls)
    assert list(got) == [
        "raw mj_step, standing (zero control)",
        "raw mj_step, the episode's torques (set each step)",
        "native loop (PID + contact), the episode's commands",
        "python loop (PID + contact), the episode's commands",
    ]
    assert all(v > 0 and np.isfinite(v) for v in got.values())
