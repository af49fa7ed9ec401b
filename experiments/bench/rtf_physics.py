"""The physics side of the real-time-factor bench (:mod:`experiments.bench.bench_rtf`, which runs and reports
them): the raw ``mj_step`` baselines, standing (:func:`mj_step_rtf`, the headline one) and driven by the
episode's recorded wheel torques (:func:`record_controls`, :func:`mj_step_driven_rtf`), the physics alone a tick
(:func:`physics_ladder`) and the native callback alone (:func:`callback_cost`). See the bench's docstring for
what each figure means.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

__all__ = ["BLOCKS", "SCENARIO", "callback_cost", "mj_step_driven_rtf", "mj_step_rtf", "physics_ladder",
           "record_controls"]  # fmt: skip

SCENARIO = "carton_room"
BLOCKS = 3  # alternating blocks


def mj_step_rtf(model: Any, start: Any, steps: int) -> tuple[float, float]:
    """Real-time factors (wall-clock, CPU time) of ``steps`` raw ``mj_step`` calls of ``model`` from the state
    ``start`` (no control)."""
    d = mujoco.MjData(model)
    mujoco.mj_copyData(d, model, start)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        mujoco.mj_step(model, d)
    sim_time = steps * float(model.opt.timestep)
    return sim_time / (time.perf_counter() - t0), sim_time / (time.process_time() - c0)


def record_controls(loop_episode: Callable[[], Any] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The actuator controls the carton-room episode applied at each of its physics steps, ``(steps, nu)``, and
    its final ``qpos``: one episode in the Python loop (where each step is one ``mujoco.mj_step`` call, with
    ``ctrl`` as the wheel PID just set it; the native loop gives the same episode bit for bit)."""
    ctrls: list[np.ndarray] = []
    final: list[np.ndarray] = []
    old = mujoco.mj_step

    def recording(m: Any, d: Any, nstep: int = 1) -> None:
        for _ in range(nstep):
            ctrls.append(np.array(d.ctrl))
            old(m, d)
        final[:] = [np.array(d.qpos)]

    mujoco.mj_step = recording
    try:
        if loop_episode is None:
            from experiments.bench.bench_rtf import _episode  # the bench's episode (it imports this module)

            _episode("python")
        else:
            loop_episode()
    finally:
        mujoco.mj_step = old
    return np.array(ctrls), final[0]


def mj_step_driven_rtf(model: Any, start: Any, ctrls: np.ndarray) -> tuple[float, float, np.ndarray]:
    """Real-time factors (wall-clock, CPU time) of raw ``mj_step`` of ``model`` from the state ``start`` with
    ``ctrl`` set before each step to the recorded row of ``ctrls`` (:func:`record_controls`), and the final
    ``qpos`` (the episode's own when the replay is exact)."""
    d = mujoco.MjData(model)
    mujoco.mj_copyData(d, model, start)
    ctrl, copyto, step = d.ctrl, np.copyto, mujoco.mj_step
    rows = list(ctrls)
    t0, c0 = time.perf_counter(), time.process_time()
    for row in rows:
        copyto(ctrl, row)
        step(model, d)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim_time = len(rows) * float(model.opt.timestep)
    return sim_time / wall, sim_time / cpu, np.array(d.qpos)


def physics_ladder(model: Any, start: Any, commands: np.ndarray, ctrls: np.ndarray) -> dict[str, float]:
    """CPU milliseconds per tick of the physics alone from the episode's start state over the episode's ticks:
    raw ``mj_step`` (one call a tick) with zero control (the robot stands), raw ``mj_step`` with the episode's
    own torques set before each step (``ctrls``, :func:`record_controls`; one call a step), and
    ``NavigationPhysics.step`` in the native and the Python loop (PID and contact check each step) driven by
    the episode's own commands ``(N, 2)`` (v, w) a tick; ``BLOCKS`` alternating blocks, the minimum of each.

    (Until session 9 the loops drove straight at 0.3 m/s for 200 ticks, which runs the robot into the cartons:
    measured in one run, 0.50-0.61 CPU ms a tick in the native loop against 0.42-0.43 with the episode's own
    commands and 0.41 standing: the contacts, not the driving, were the figure behind "a driven robot costs
    more".)"""
    from dm_control.mujoco import wrapper

    from sim.control import WheelPID
    from sim.robot import QBot
    from sim.task import NavigationPhysics

    n = round(0.1 / float(model.opt.timestep))
    ticks = min(len(commands), len(ctrls) // n)
    best: dict[str, float] = {}

    def note(key: str, c0: float) -> None:
        best[key] = min(best.get(key, math.inf), (time.process_time() - c0) * 1e3 / ticks)

    for _ in range(BLOCKS):
        d = mujoco.MjData(model)
        mujoco.mj_copyData(d, model, start)
        c0 = time.process_time()
        for _ in range(ticks):
            mujoco.mj_step(model, d, n)
        note("raw mj_step, standing (zero control)", c0)
        mujoco.mj_copyData(d, model, start)
        ctrl, copyto, rows = d.ctrl, np.copyto, list(ctrls[: ticks * n])
        c0 = time.process_time()
        for row in rows:
            copyto(ctrl, row)
            mujoco.mj_step(model, d)
        note("raw mj_step, the episode's torques (set each step)", c0)
        for loop in ("native", "python"):
            physics = NavigationPhysics.from_model(wrapper.MjModel(model))
            mujoco.mj_copyData(physics.data.ptr, model, start)
            physics.stepping = loop
            physics.wheels = WheelPID(physics.model.ptr)
            physics.contact_check = QBot(physics.model.ptr, physics.data.ptr).touching_obstacle
            targets = [(float(v), float(w)) for v, w in commands[:ticks]]
            c0 = time.process_time()
            for v, w in targets:
                physics.wheels.set_target(v, w)
                physics.step(n)
            note(f"{loop} loop (PID + contact), the episode's commands", c0)
    return best


def callback_cost(calls: int = 1_000_000, build: str = "c") -> float:
    """CPU microseconds of 50 calls of the native callback alone (the PID and the contact check of one tick,
    :mod:`sim.native`; ``build``: ``c`` or ``numba``, of ``native.BACKENDS``), called from a compiled loop on the
    carton room's data while driving (best of 3); NaN where that build is unavailable."""
    import ctypes

    from numba import njit

    from sim import native
    from sim.episode import build_world
    from sim.scenarios import get_scenario

    w = build_world(get_scenario(SCENARIO), 0)
    w.env.reset()
    w.task.wheels.set_target(0.3, 0.0)
    for _ in range(10):
        w.physics.step(50)
    m, d, stepper = w.physics.model.ptr, w.physics.data.ptr, w.physics._stepper
    chosen, _ = native.make_backend(build)
    if chosen is None:
        return math.nan
    callback = ctypes.cast(chosen.callback, ctypes.CFUNCTYPE(None, ctypes.c_int64, ctypes.c_int64))

    @njit
    def run(m_at: int, d_at: int, n: int) -> None:  # pragma: no cover - compiled
        for _ in range(n):
            callback(m_at, d_at)

    stepper._load_pid(w.task.wheels)
    stepper._load_check(w.task.qbot)
    stepper._ints[native.ACTIVE] = 1
    try:
        run(m._address, d._address, 10)
        best = math.inf
        for _ in range(3):
            c0 = time.process_time()
            run(m._address, d._address, calls)
            best = min(best, (time.process_time() - c0) / calls)
    finally:
        stepper._ints[native.ACTIVE] = 0
        stepper._ints[native.CHECK] = native.OFF
    return best * 50 * 1e6
