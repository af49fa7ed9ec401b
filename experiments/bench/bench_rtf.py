"""The closed loop against the physics limit, the per-tick split of an episode, and the command line's start-up.

Run: ``python -m experiments.bench rtf`` (writes ``runs/bench/rtf.md``; part of ``make bench``). The baselines
and the physics alone are measured by :mod:`experiments.bench.rtf_physics`.

- **Real-time factor as a ratio** (issue 17): the carton-room episode (its default planner, no log, no video)
  in the native physics loop (a tick is one ``mj_step`` call, the wheel PID and the contact check in MuJoCo's
  control callback, :mod:`sim.native`) and in the Python loop (``IACO_DWA_STEPPING=python``), and raw
  ``mj_step`` of *the same model* from the episode's own start state, measured in alternating blocks in one
  process, so that the ratio ``episode RTF / mj_step RTF`` shows a regression as a number on a shared, noisy
  machine (the issue's target: >= 0.6). Both loops give the same episode bit for bit.
- **The two baselines** (both raw ``mj_step`` of the episode's compiled model, one Python call per physics
  step, from the copy of the episode's data taken just before its first physics step, timed over as many steps
  as the episode has; nothing else runs: no PID, no contact check, no scan, no agent, no dm_control):

  * ``raw mj_step RTF`` (:func:`mj_step_rtf`, **the headline baseline**, the one the targets are stated
    against): ``ctrl`` stays as it is at the start (zero): the robot stands still on its wheels;
  * ``raw mj_step RTF, driven`` (:func:`mj_step_driven_rtf`): before every step ``ctrl`` is set to the torques
    the wheel PID gave at that step of the episode (recorded once, per physics step, from the same episode in
    the Python loop, :func:`record_controls`), so MuJoCo does the episode's own physics (the robot drives its
    path, wheels turning, contacts rolling): it ends in the episode's own final state bit for bit (checked:
    ``driven replay exact`` in the table). A driven robot costs MuJoCo more than a standing one, so this
    baseline is the lower of the two and its ratio the higher; it is reported beside the headline one for
    the lead to judge, not as the target's baseline. The ``ctrl`` copy adds one numpy call per step (its cost
    is in the figure).
- **With the MCAP log** (the issue's target: >= 0.5 x raw ``mj_step``): the same episode in the native loop
  writing its log (to a temporary file, as ``iaco-dwa run --log`` does), in the same alternating blocks, and
  its per-tick split with the logging (:func:`sim.outputs.log_tick`) as a part of its own.
- **The floor**: the same episode driven by an agent that replays the recorded commands (the same physics,
  scans and ticks, no planning): the ratio no agent can beat in this loop (the issue's 0.6 target is out of
  reach when even this stays below it).
- **Per-tick split** of each loop: one more episode with timers around ``mj_step``, the rest of
  ``NavigationPhysics.step``, the wheel PID (:meth:`sim.control.WheelPID.update`) and the per-step contact check
  (:meth:`sim.robot.QBot.touching_obstacle`) of the Python loop (inside ``mj_step`` in the native one), the
  rest of ``env.step`` (scan, task, observation) and the agent's ``act``; ``loop_rest`` is what is left of
  the control loop (:func:`sim.episode._loop`: trace, clearance, progress, the observation tuple), and
  ``start_end`` what the episode's wall time holds outside the loop, spread over its ticks: ``env.reset``,
  the agent's reset with its global plan (the colony), opening and closing the log, the last state
  (before session 9 both were one ``loop_rest``). The timers add a little (a ``perf_counter`` pair per call).
- **The physics alone**: ``NavigationPhysics.step`` a tick in each loop, driven by the episode's commands,
  against raw ``mj_step`` standing and with the episode's torques, from the episode's start state, and the
  native callback alone (50 calls from a compiled loop; its C and its numba
  build), in CPU time.
- **Start-up**: whole-process wall time of ``iaco-dwa --help``, ``iaco-dwa plan`` on the classic 20x20 map
  and ``iaco-dwa run carton_room --quiet`` (medians of a few runs), next to ``python -c pass`` of the same
  run as the baseline of the interpreter itself.
"""

from __future__ import annotations

import contextlib
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from experiments.bench.rtf_physics import (
    BLOCKS,
    SCENARIO,
    callback_cost,
    mj_step_driven_rtf,
    mj_step_rtf,
    physics_ladder,
    record_controls,
)
from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal

__all__ = [
    "callback_cost",
    "cli_startup",
    "main",
    "mj_step_driven_rtf",
    "mj_step_rtf",
    "physics_ladder",
    "record_controls",
    "tick_split",
    "verdict",
]

STARTUP_RUNS = 3


class _Timer:
    """Accumulated seconds and calls of one wrapped function."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.calls = 0

    def wrap(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        clock = time.perf_counter

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds += clock() - t0
                self.calls += 1

        return timed


@contextlib.contextmanager
def _patched(owner: Any, name: str, timer: _Timer) -> Iterator[None]:
    old = getattr(owner, name)
    setattr(owner, name, timer.wrap(old))
    try:
        yield
    finally:
        setattr(owner, name, old)


@contextlib.contextmanager
def _stepping(loop: str) -> Iterator[None]:
    """Run the episodes inside with the ``native`` or the ``python`` physics loop (``$IACO_DWA_STEPPING``)."""
    from sim.task import STEPPING_ENV

    old = os.environ.get(STEPPING_ENV)
    os.environ[STEPPING_ENV] = loop
    try:
        yield
    finally:
        if old is None:
            del os.environ[STEPPING_ENV]
        else:
            os.environ[STEPPING_ENV] = old


class _Replay:
    """The smallest agent: it sends the recorded commands ``(N, 2)`` of an episode, one a tick (then stops)."""

    name = "replay"
    plan: Any = None

    def __init__(self, commands: np.ndarray, goal: tuple[float, float]) -> None:
        self._cmds = [(float(v), float(w)) for v, w in commands]
        self._goal = goal
        self._k = 0

    def reset(self, grid: Any, start: Any, goal: Any, goal_tolerance: float, rng: Any, truth: Any) -> None:
        self._k = 0

    def act(self, obs: Any) -> Any:
        from sim.agents import Action

        v, w = self._cmds[self._k] if self._k < len(self._cmds) else (0.0, 0.0)
        self._k += 1
        return Action(v, w, self._goal)


def _floor_rows(model: Any, start: Any, steps: int, commands: np.ndarray) -> list[dict[str, object]]:
    """``BLOCKS`` alternating blocks of (the replayed episode, raw mj_step): RTF ratios, wall and CPU time."""
    import sim.episode
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    sc = get_scenario(SCENARIO)
    rows: list[dict[str, object]] = []
    for b in range(BLOCKS):
        clocks = _BothClocks()
        old = sim.episode.time
        sim.episode.time = clocks  # type: ignore[assignment]
        try:
            res = run_episode(sc, agent=_Replay(commands, sc.goal))
        finally:
            sim.episode.time = old
        (w0, c0), (w1, c1) = clocks.marks[0], clocks.marks[-1]
        raw, raw_cpu = mj_step_rtf(model, start, steps)
        rows.append({"block": b + 1, "replay": res.time / (w1 - w0), "mj_step_rtf": raw,
                     "ratio": res.time / (w1 - w0) / raw, "cpu": res.time / (c1 - c0) / raw_cpu,
                     "tick_ms": (c1 - c0) * 1e3 / max(len(commands), 1)})  # fmt: skip
    keys = ("replay", "mj_step_rtf", "ratio", "cpu", "tick_ms")
    rows.append({"block": "median", **{k: statistics.median(float(r[k]) for r in rows) for k in keys}})  # type: ignore[arg-type]
    return rows


def _episode(loop: str = "native", capture: dict[str, Any] | None = None, log: bool = False) -> Any:
    """One carton-room episode in the ``loop`` (with ``log``: writing its MCAP log to a temporary file); with
    ``capture``, the model and a copy of the data at the first physics step, and the loop that step ran in."""
    from sim.episode import run_episode
    from sim.scenarios import get_scenario
    from sim.task import NavigationPhysics

    if log:
        with tempfile.TemporaryDirectory() as tmp, _stepping(loop):
            return run_episode(get_scenario(SCENARIO), log=Path(tmp) / "episode.mcap")
    with _stepping(loop):
        if capture is None:
            return run_episode(get_scenario(SCENARIO))
        old = NavigationPhysics.step

        def first(self: Any, nstep: int = 1) -> None:
            if "data" not in capture:
                capture["model"] = self.model.ptr
                capture["data"] = mujoco.MjData(self.model.ptr)
                mujoco.mj_copyData(capture["data"], self.model.ptr, self.data.ptr)
            old(self, nstep)
            capture.setdefault("python_reason", self.python_reason)
            capture.setdefault("native_backend", self.native_backend)

        NavigationPhysics.step = first  # type: ignore[method-assign]
        try:
            return run_episode(get_scenario(SCENARIO))
        finally:
            NavigationPhysics.step = old  # type: ignore[method-assign]


class _BothClocks:
    """Stands in for the ``time`` module in :mod:`sim.episode`: its ``perf_counter`` (read at the start and the
    end of the episode loop) also notes the process's CPU time, so one episode gives both spans."""

    def __init__(self) -> None:
        self.marks: list[tuple[float, float]] = []

    def perf_counter(self) -> float:
        self.marks.append((time.perf_counter(), time.process_time()))
        return self.marks[-1][0]

    def __getattr__(self, name: str) -> Any:
        return getattr(time, name)


def _clocked_episode(loop: str, log: bool = False) -> tuple[float, float]:
    """Real-time factors of one episode in the ``loop`` (``log``: writing its log): against wall-clock and
    against CPU time (the process's: on a shared, loaded machine it counts only what this process computed)."""
    import sim.episode

    clocks = _BothClocks()
    old = sim.episode.time
    sim.episode.time = clocks  # type: ignore[assignment]
    try:
        res = _episode(loop, log=log)
    finally:
        sim.episode.time = old
    (w0, c0), (w1, c1) = clocks.marks[0], clocks.marks[-1]
    return res.time / (w1 - w0), res.time / (c1 - c0)


def tick_split(loop: str = "native", log: bool = False) -> tuple[dict[str, float], Any]:
    """Milliseconds per control tick of each part of an episode instrumented in the ``loop``, and its result;
    with ``log`` the episode writes its log, and ``log`` is the time in :func:`sim.outputs.log_tick` (else 0).

    ``native``: ``mj_step`` is one call a tick with the wheel PID and the contact check inside (MuJoCo's control
    callback, :mod:`sim.native`); ``step_rest`` is the rest of ``NavigationPhysics.step`` (the callback's state
    in and out, installing it). ``python``: ``mj_step`` is 50 calls, ``pid`` and ``contact`` the Python calls
    around them (timing them runs the Python loop anyway: a wrapped function is not the one the callback
    stands in for), ``step_rest`` the loop itself."""
    from dm_control.rl import control

    import sim.episode
    from sim.agents.idwa import IdwaAgent
    from sim.control import WheelPID
    from sim.robot import QBot
    from sim.task import NavigationPhysics

    names = ("mj_step", "pid", "contact", "physics", "env_step", "agent", "log", "loop")
    parts = {k: _Timer() for k in names}
    with contextlib.ExitStack() as stack:
        stack.enter_context(_patched(mujoco, "mj_step", parts["mj_step"]))
        if loop == "python":
            stack.enter_context(_patched(WheelPID, "update", parts["pid"]))
            stack.enter_context(_patched(QBot, "touching_obstacle", parts["contact"]))
        stack.enter_context(_patched(NavigationPhysics, "step", parts["physics"]))
        stack.enter_context(_patched(control.Environment, "step", parts["env_step"]))
        stack.enter_context(_patched(IdwaAgent, "act", parts["agent"]))
        stack.enter_context(_patched(sim.episode, "log_tick", parts["log"]))
        stack.enter_context(_patched(sim.episode, "_loop", parts["loop"]))
        result = _episode(loop, log=log)
    ticks = max(parts["agent"].calls, 1)
    ms = {k: v.seconds * 1e3 / ticks for k, v in parts.items()}
    split = {
        "mj_step": ms["mj_step"],
        "pid": ms["pid"],
        "contact": ms["contact"],
        "step_rest": ms["physics"] - ms["mj_step"] - ms["pid"] - ms["contact"],
        "scan_task_obs": ms["env_step"] - ms["physics"],
        "agent": ms["agent"],
        "log": ms["log"],
        "loop_rest": ms["loop"] - ms["env_step"] - ms["agent"] - ms["log"],
        "start_end": result.wall_time * 1e3 / ticks - ms["loop"],
        "tick_total": result.wall_time * 1e3 / ticks,
    }
    return split, result


def _classic_map(folder: Path) -> Path:
    from iaco_dwa.benchmarks import classic_20x20

    path = folder / "classic20.txt"
    np.savetxt(path, classic_20x20().occupancy.astype(int), fmt="%d")
    return path


def cli_startup(runs: int = STARTUP_RUNS) -> list[dict[str, object]]:
    """Median whole-process wall time [s] of the commands, alternating, from a neutral working directory."""
    exe = Path(sys.executable)
    cli = exe.with_name("iaco-dwa")
    base = [str(cli)] if cli.exists() else [str(exe), "-m", "experiments.cli"]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        classic = _classic_map(folder)
        commands = {
            "python -c pass": [str(exe), "-c", "pass"],
            "iaco-dwa --help": [*base, "--help"],
            "iaco-dwa plan (classic 20x20, iaco)": [*base, "plan", "--map", str(classic), "--start", "0,0",
                                                   "--goal", "19,19"],
            f"iaco-dwa run {SCENARIO} --quiet": [*base, "run", SCENARIO, "--quiet"],
        }  # fmt: skip
        times: dict[str, list[float]] = {k: [] for k in commands}
        here = str(
            Path(__file__).resolve().parents[2]
        )  # the tree this bench runs from, not the installed one
        env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH")) if p),
        }
        for _ in range(runs):
            for name, cmd in commands.items():
                t0 = time.perf_counter()
                subprocess.run(cmd, cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                times[name].append(time.perf_counter() - t0)
    return [{"command": k, "median_s": statistics.median(v), "min_s": min(v)} for k, v in times.items()]


def _rtf_rows(
    model: Any, start: Any, steps: int, ctrls: np.ndarray, final: np.ndarray
) -> tuple[list[dict[str, object]], list[Column]]:
    """The RTF table: ``BLOCKS`` alternating blocks of (native episode, Python episode, native episode with
    the log, raw mj_step, raw mj_step driven by the episode's recorded controls), median."""
    rows: list[dict[str, object]] = []
    for b in range(BLOCKS):
        (nat, nat_cpu), (py, py_cpu) = _clocked_episode("native"), _clocked_episode("python")
        logged, logged_cpu = _clocked_episode("native", log=True)
        raw, raw_cpu = mj_step_rtf(model, start, steps)
        driven, driven_cpu, end = mj_step_driven_rtf(model, start, ctrls)
        rows.append({"block": b + 1, "native": nat, "python": py, "mj_step_rtf": raw, "ratio": nat / raw,
                     "ratio_py": py / raw, "ratio_log": logged / raw, "cpu": nat_cpu / raw_cpu,
                     "cpu_py": py_cpu / raw_cpu, "cpu_log": logged_cpu / raw_cpu, "driven_rtf": driven,
                     "exact": "yes" if end.tobytes() == final.tobytes() else "NO",
                     "cpu_driven": nat_cpu / driven_cpu, "cpu_log_driven": logged_cpu / driven_cpu})  # fmt: skip
    keys = ("native", "python", "mj_step_rtf", "ratio", "ratio_py", "ratio_log", "cpu", "cpu_py", "cpu_log",
            "driven_rtf", "cpu_driven", "cpu_log_driven")  # fmt: skip
    med: dict[str, object] = {k: statistics.median(float(r[k]) for r in rows) for k in keys}  # type: ignore[arg-type]
    med["exact"] = "yes" if all(r["exact"] == "yes" for r in rows) else "NO"
    rows.append({"block": "median", **med})
    cols = [Column("block"), Column("native", "episode RTF, native loop", ".1f"),
            Column("python", "episode RTF, Python loop", ".1f"), Column("mj_step_rtf", "raw mj_step RTF", ".1f"),
            Column("ratio", "native / mj_step", ".3f"), Column("ratio_py", "Python / mj_step", ".3f"),
            Column("ratio_log", "native + log / mj_step", ".3f"),
            Column("cpu", "native / mj_step, CPU time", ".3f"),
            Column("cpu_py", "Python / mj_step, CPU time", ".3f"),
            Column("cpu_log", "native + log / mj_step, CPU time", ".3f"),
            Column("driven_rtf", "raw mj_step RTF, driven", ".1f"), Column("exact", "driven replay exact"),
            Column("cpu_driven", "native / driven mj_step, CPU time", ".3f"),
            Column("cpu_log_driven", "native + log / driven mj_step, CPU time", ".3f")]  # fmt: skip
    return rows, cols


def _split_rows() -> tuple[list[dict[str, object]], Any]:
    """The per-tick split of each loop (and of the native one with the log): ``BLOCKS`` alternating instrumented
    episodes, the median of each part."""
    runs: dict[str, list[dict[str, float]]] = {"native": [], "python": [], "native_log": []}
    res = None
    for _ in range(BLOCKS):
        for key, got in runs.items():
            split, res = tick_split(key.split("_")[0], log=key.endswith("_log"))
            got.append(split)
    rows = [{"part": k, **{loop: statistics.median(r[k] for r in got) for loop, got in runs.items()}}
            for k in runs["native"][0]]  # fmt: skip
    return rows, res


def verdict(rtf: dict[str, Any], floor: dict[str, Any], split: list[dict[str, object]]) -> list[str]:
    """What the medians say about the issue's two targets (>= 0.6 x raw ``mj_step`` without the log, >= 0.5 x
    with it), in CPU time, and why: the floor (no planning) against the target, the agent's and the log's
    share of a tick. Every number is this run's."""
    part = {str(r["part"]): r for r in split}
    tick, agent = float(part["tick_total"]["native"]), float(part["agent"]["native"])  # type: ignore[arg-type]
    log = float(part["log"]["native_log"])  # type: ignore[arg-type]
    out = []
    for what, key, target in (("without the log", "cpu", 0.6), ("with the MCAP log", "cpu_log", 0.5)):
        got = float(rtf[key])
        out.append(f"- Episode RTF / raw mj_step {what} (CPU time): {got:.3f}, target {target}: "
                   f"{'met' if got >= target else 'not met'}.")  # fmt: skip
    f = float(floor["cpu"])
    reach = "above" if f >= 0.6 else "below"
    out.append(f"- The floor (the same episode's commands replayed by an agent that plans nothing): {f:.3f} "
               f"({float(floor['tick_ms']):.3f} CPU ms a tick), {reach} 0.6: the best any agent could reach in this "
               "loop; the rest of a tick is the physics, the scan and the loop.")  # fmt: skip
    out.append(f"- Of a native tick ({tick:.3f} ms, wall) the agent takes {agent:.3f} ms and, with the log, the "
               f"logging {log:.3f} ms (the split above): the gap between the episode and the floor is the agent's.")  # fmt: skip
    if "cpu_driven" in rtf:
        out.append(f"- Against the second baseline, raw mj_step driven by the episode's own recorded wheel torques "
                   f"(replay exact: {rtf.get('exact', '?')}; not the baseline the targets are stated against): "
                   f"{float(rtf['cpu_driven']):.3f} without the log, {float(rtf['cpu_log_driven']):.3f} with it "
                   "(CPU time).")  # fmt: skip
    return out


def main(out: Path) -> None:
    capture: dict[str, Any] = {}
    # the warm-up (numba kernels, caches), and the episode's model and start state
    warm = _episode("native", capture)
    model, start = capture["model"], capture["data"]
    if capture["python_reason"]:
        print(f"rtf: the native loop did not run: {capture['python_reason']}", file=sys.stderr)
    else:
        print(f"rtf: the native loop runs the {capture['native_backend']} build of the callback")
    ctrls, final = record_controls()
    rows, rtf_cols = _rtf_rows(model, start, round(warm.time / float(model.opt.timestep)), ctrls, final)
    floor = _floor_rows(model, start, round(warm.time / float(model.opt.timestep)), warm.commands)
    floor_cols = [Column("block"), Column("replay", "replayed episode RTF", ".1f"),
                  Column("mj_step_rtf", "raw mj_step RTF", ".1f"), Column("ratio", "replay / mj_step", ".3f"),
                  Column("cpu", "replay / mj_step, CPU time", ".3f"), Column("tick_ms", "CPU ms per tick", ".3f")]  # fmt: skip
    split_rows, res = _split_rows()
    split_cols = [Column("part"), Column("native", "native loop [ms]", ".3f"), Column("python", "Python loop [ms]", ".3f"),
                  Column("native_log", "native loop, with the log [ms]", ".3f")]  # fmt: skip

    ladder = physics_ladder(model, start, warm.commands, ctrls)
    for build in ("c", "numba"):
        ladder[f"the native callback alone (50 calls, {build} build)"] = callback_cost(build=build) * 1e-3
    ladder_rows = [{"loop": k, "ms_per_tick": v} for k, v in ladder.items()]
    ladder_cols = [Column("loop"), Column("ms_per_tick", "CPU ms per 0.1 s tick", ".4f")]

    startup = cli_startup()
    startup_cols = [
        Column("command"),
        Column("median_s", "median [s]", ".2f"),
        Column("min_s", "min [s]", ".2f"),
    ]

    title_rtf = f"{SCENARIO}: episode RTF vs raw mj_step of the same model ({BLOCKS} alternating blocks)"
    title_floor = f"{SCENARIO}: the floor, the episode's commands replayed by an agent that plans nothing ({BLOCKS} alternating blocks)"
    title_split = (
        f"{SCENARIO}: per-tick split (instrumented episodes, {res.time:.1f} s simulated, median of {BLOCKS})"
    )
    title_ladder = f"{SCENARIO}: the physics alone, from the episode's start state (the episode's own commands, best of {BLOCKS}, CPU time)"
    title_startup = f"command-line start-up, whole process ({STARTUP_RUNS} runs each, alternating)"
    print(to_terminal(rows, rtf_cols, title=title_rtf))
    print(to_terminal(floor, floor_cols, title=title_floor))
    print(to_terminal(split_rows, split_cols, title=title_split))
    print(to_terminal(ladder_rows, ladder_cols, title=title_ladder))
    print(to_terminal(startup, startup_cols, title=title_startup))
    summary = verdict(rows[-1], floor[-1], split_rows)
    print("\n".join(summary))
    text = "\n\n".join(
        [
            "# Real-time factor, per-tick split, start-up (`python -m experiments.bench rtf`)",
            f"## {title_rtf}\n\n{to_markdown(rows, rtf_cols)}",
            f"## {title_floor}\n\n{to_markdown(floor, floor_cols)}",
            f"## {title_split}\n\n{to_markdown(split_rows, split_cols)}",
            f"## {title_ladder}\n\n{to_markdown(ladder_rows, ladder_cols)}",
            f"## {title_startup}\n\n{to_markdown(startup, startup_cols)}",
            "## The targets\n\n" + "\n".join(summary),
        ]
    )
    write_text(out / "rtf.md", text + "\n")
    print(f"wrote {out / 'rtf.md'}")
