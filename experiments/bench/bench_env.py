"""The cost of one ``env.step`` of :func:`sim.make_env` against one control tick of ``run_episode``.

Run: ``python -m experiments.bench env`` (writes ``runs/bench/env.md``). On the carton room:

1. ``run_episode`` with IACO-DWA records its commands (and what a tick costs with the agent's own work).
2. The same commands are replayed through ``run_episode`` (an agent that only returns them) and through
   ``make_env(...).step``, so both drive the same trajectory (checked: the poses agree) and the agent costs
   nothing in either; the per-tick cost is the wall time of reset plus the loop over the ticks. The ratio
   ``env.step / run_episode tick`` is the environment's overhead against the episode loop (target: at most
   1.2). The bare dm_control step (``world.env.step``, what both wrap) is timed alike.

Each figure is the best of ``REPEATS`` interleaved runs (the machine is shared).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal
from sim.agents import Action, Observation
from sim.env import make_env
from sim.episode import build_world, run_episode
from sim.scenarios import get_scenario

REPEATS = 5
TARGET = 1.2


@dataclass
class Replay:
    """An agent that returns recorded commands, one a tick (then the last one)."""

    cmds: list[tuple[float, float]]
    name: str = "replay"
    plan: Any = None
    k: int = field(default=0)

    def reset(self, *args: Any) -> None:
        self.k = 0

    def act(self, obs: Observation) -> Action:
        v, w = self.cmds[min(self.k, len(self.cmds) - 1)]
        self.k += 1
        return Action(v, w, (0.0, 0.0))


def _episode(sc: Any, cmds: list[tuple[float, float]]) -> tuple[float, np.ndarray]:
    r = run_episode(sc, agent=Replay(cmds))
    return r.wall_time / len(r.commands), r.trajectory[:, 1:4]


def _env(sc: Any, cmds: list[tuple[float, float]]) -> tuple[float, np.ndarray]:
    env = make_env(sc)
    t0 = time.perf_counter()
    poses = [env.reset().observation["pose"]]
    for c in cmds:
        ts = env.step(c)
        poses.append(ts.observation["pose"])
        if ts.last():
            break
    wall = time.perf_counter() - t0
    return wall / (len(poses) - 1), np.array(poses)


def _bare(sc: Any, cmds: list[tuple[float, float]]) -> float:
    world = build_world(sc, sc.seed)
    t0 = time.perf_counter()
    ts = world.env.reset()
    n = 0
    for c in cmds:
        ts = world.env.step(np.array(c))
        n += 1
        if ts.last():
            break
    return (time.perf_counter() - t0) / n


def main(out: Path) -> None:
    sc = get_scenario("carton_room")
    real = run_episode(sc)
    cmds = [(float(v), float(w)) for v, w in real.commands]
    per_tick_agent = real.wall_time / len(cmds)
    episode, env, bare = math.inf, math.inf, math.inf
    same = True
    for _ in range(REPEATS):
        e_tick, e_traj = _episode(sc, cmds)
        v_tick, v_traj = _env(sc, cmds)
        episode, env, bare = min(episode, e_tick), min(env, v_tick), min(bare, _bare(sc, cmds))
        same = same and e_traj.shape == v_traj.shape and bool(np.array_equal(e_traj, v_traj))
    ratio = env / episode
    rows = [
        {"what": f"run_episode, iaco-dwa ({real.outcome}, {len(cmds)} ticks)", "ms": per_tick_agent * 1e3},
        {"what": "run_episode, replayed commands", "ms": episode * 1e3, "ratio": 1.0},
        {"what": "make_env(...).step, replayed commands", "ms": env * 1e3, "ratio": ratio},
        {"what": "bare dm_control step (world.env.step)", "ms": bare * 1e3, "ratio": bare / episode},
    ]
    cols = [
        Column("what"),
        Column("ms", "per tick [ms]", ".3f"),
        Column("ratio", "/ run_episode tick", ".2f"),
    ]
    verdict = (
        f"env.step / run_episode tick = {ratio:.2f} (target <= {TARGET}: {'met' if ratio <= TARGET else 'NOT met'}); "
        f"same trajectory through both: {'yes' if same else 'NO'}"
    )
    print(to_terminal(rows, cols, title="One control tick on the carton room (best of 5)"))
    print(verdict)
    md = [
        "# bench env",
        "",
        "`python -m experiments.bench env`",
        "",
        to_markdown(rows, cols),
        "",
        verdict,
        "",
    ]
    write_text(out / "env.md", "\n".join(md))
