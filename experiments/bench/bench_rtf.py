"""The closed loop against the physics limit, the per-tick split of an episode, and the command line's start-up.

Run: ``python -m experiments.bench rtf`` (writes ``runs/bench/rtf.md``; part of ``make bench``).

- **Real-time factor as a ratio** (issue 17): the carton-room episode (its default planner, no log, no video)
  and raw ``mj_step`` of *the same model* from the episode's own start state, measured in alternating
  blocks in one process, so that the ratio ``episode RTF / mj_step RTF`` shows a regression as a number on a
  shared, noisy machine (the issue's target: >= 0.6).
- **Per-tick split**: one more episode with timers around ``mj_step``, the wheel PID
  (:meth:`sim.control.WheelPID.update`), the per-step contact check
  (:meth:`sim.robot.QBot.touching_obstacle`), the rest of ``env.step`` (scan, task, observation) and the
  agent's ``act``; what is left of the loop (trace, clearance, progress) is the remainder. The timers add a
  little (a ``perf_counter`` pair per call); the table gives the instrumented episode's wall time next to the
  plain one.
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

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal

__all__ = ["cli_startup", "main", "mj_step_rtf", "tick_split"]

SCENARIO = "carton_room"
BLOCKS = 3  # alternating (episode, raw mj_step) blocks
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


def _episode(capture: dict[str, Any] | None = None) -> Any:
    """One carton-room episode; with ``capture``, the model and a copy of the data at the first PID call."""
    from sim.control import WheelPID
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    if capture is None:
        return run_episode(get_scenario(SCENARIO))
    old = WheelPID.update

    def first(self: Any, model: Any, data: Any) -> Any:
        capture.setdefault("model", model)
        capture.setdefault("data", mujoco.MjData(model))
        if "copied" not in capture:
            mujoco.mj_copyData(capture["data"], model, data)
            capture["copied"] = True
        return old(self, model, data)

    WheelPID.update = first  # type: ignore[method-assign]
    try:
        return run_episode(get_scenario(SCENARIO))
    finally:
        WheelPID.update = old  # type: ignore[method-assign]


def mj_step_rtf(model: Any, start: Any, steps: int) -> float:
    """Real-time factor of ``steps`` raw ``mj_step`` calls of ``model`` from the state ``start`` (no control)."""
    d = mujoco.MjData(model)
    mujoco.mj_copyData(d, model, start)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, d)
    return steps * float(model.opt.timestep) / (time.perf_counter() - t0)


def tick_split() -> tuple[dict[str, float], Any]:
    """Milliseconds per control tick of each part of an instrumented episode, and its result."""
    from dm_control.rl import control

    from sim.agents.idwa import IdwaAgent
    from sim.control import WheelPID
    from sim.robot import QBot

    parts = {k: _Timer() for k in ("mj_step", "pid", "contact", "env_step", "agent")}
    with contextlib.ExitStack() as stack:
        stack.enter_context(_patched(mujoco, "mj_step", parts["mj_step"]))
        stack.enter_context(_patched(WheelPID, "update", parts["pid"]))
        stack.enter_context(_patched(QBot, "touching_obstacle", parts["contact"]))
        stack.enter_context(_patched(control.Environment, "step", parts["env_step"]))
        stack.enter_context(_patched(IdwaAgent, "act", parts["agent"]))
        result = _episode()
    ticks = max(parts["agent"].calls, 1)
    ms = {k: v.seconds * 1e3 / ticks for k, v in parts.items()}
    inner = ms["mj_step"] + ms["pid"] + ms["contact"]
    split = {
        "mj_step": ms["mj_step"],
        "pid": ms["pid"],
        "contact": ms["contact"],
        "scan_task_obs": ms["env_step"] - inner,
        "agent": ms["agent"],
        "loop_rest": result.wall_time * 1e3 / ticks - ms["env_step"] - ms["agent"],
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


def main(out: Path) -> None:
    capture: dict[str, Any] = {}
    _episode(capture)  # warm-up (numba kernels, caches) and the episode's model and start state
    model, start = capture["model"], capture["data"]
    rows: list[dict[str, object]] = []
    for b in range(BLOCKS):
        res = _episode()
        steps = round(res.time / float(model.opt.timestep))
        raw = mj_step_rtf(model, start, steps)
        rows.append({"block": b + 1, "episode_rtf": res.real_time_factor, "mj_step_rtf": raw,
                     "ratio": res.real_time_factor / raw})  # fmt: skip
    ratio = statistics.median(float(r["ratio"]) for r in rows)  # type: ignore[arg-type]
    rows.append({"block": "median", "episode_rtf": statistics.median(float(r["episode_rtf"]) for r in rows),  # type: ignore[arg-type]
                 "mj_step_rtf": statistics.median(float(r["mj_step_rtf"]) for r in rows), "ratio": ratio})  # type: ignore[arg-type]  # fmt: skip
    rtf_cols = [Column("block"), Column("episode_rtf", "episode RTF", ".1f"),
                Column("mj_step_rtf", "raw mj_step RTF", ".1f"), Column("ratio", "episode / mj_step", ".3f")]  # fmt: skip

    split, res = tick_split()
    split_rows = [{"part": k, "ms_per_tick": v} for k, v in split.items()]
    split_cols = [Column("part"), Column("ms_per_tick", "ms per 0.1 s tick", ".3f")]

    startup = cli_startup()
    startup_cols = [
        Column("command"),
        Column("median_s", "median [s]", ".2f"),
        Column("min_s", "min [s]", ".2f"),
    ]

    title_rtf = f"{SCENARIO}: episode RTF vs raw mj_step of the same model ({BLOCKS} alternating blocks)"
    title_split = f"{SCENARIO}: per-tick split (instrumented episode, {res.time:.1f} s simulated)"
    title_startup = f"command-line start-up, whole process ({STARTUP_RUNS} runs each, alternating)"
    print(to_terminal(rows, rtf_cols, title=title_rtf))
    print(to_terminal(split_rows, split_cols, title=title_split))
    print(to_terminal(startup, startup_cols, title=title_startup))
    text = "\n\n".join(
        [
            "# Real-time factor, per-tick split, start-up (`python -m experiments.bench rtf`)",
            f"## {title_rtf}\n\n{to_markdown(rows, rtf_cols)}",
            f"## {title_split}\n\n{to_markdown(split_rows, split_cols)}",
            f"## {title_startup}\n\n{to_markdown(startup, startup_cols)}",
        ]
    )
    write_text(out / "rtf.md", text + "\n")
    print(f"wrote {out / 'rtf.md'}")
