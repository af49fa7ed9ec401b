"""The IDWA agent's CPU time per control tick, on recorded observations (issue 17: at most 0.6 ms a tick on the
carton room).

Run: ``python -m experiments.bench agent`` (writes ``runs/bench/agent.md``; part of ``make bench``).

One episode of each scenario is run and every observation the agent got is recorded; then fresh agents (reset
as the episode resets them) replay those observations ``REPS`` times, timed in CPU time (``time.process_time``,
not wall time: the machine is shared). Each replay must return the recorded actions (every field): the agent is
deterministic, so a difference is a bug, and the table says so. The first replay pays for the compiled kernels'
loading and is left out of the figures.
"""

from __future__ import annotations

import dataclasses
import pickle
import statistics
import time
from pathlib import Path
from typing import Any

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal

__all__ = ["SCENARIOS", "main", "record", "replay"]

SCENARIOS = ("carton_room", "u_trap")
REPS = 7


def _fresh_agent(name: str) -> Any:
    """The scenario's agent, reset as :func:`sim.episode.run_episode` resets it."""
    from sim.episode import _reset_agent, _setup
    from sim.scenarios import get_scenario

    sc = get_scenario(name)
    s = _setup(sc, sc.planner, sc.seed, None)
    s.env.reset()
    _reset_agent(s, logging=False)
    return s.agent


def _key(action: Any) -> bytes:
    return pickle.dumps(tuple(getattr(action, f.name) for f in dataclasses.fields(action)))


def record(name: str) -> tuple[list[Any], list[bytes]]:
    """The observations of one episode of scenario ``name`` and the agent's actions (pickled)."""
    from sim.agents.idwa import IdwaAgent
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    observations: list[Any] = []
    actions: list[bytes] = []
    act = IdwaAgent.act

    def recording(self: Any, obs: Any) -> Any:
        a = act(self, obs)
        observations.append(obs)
        actions.append(_key(a))
        return a

    IdwaAgent.act = recording  # type: ignore[method-assign]
    try:
        run_episode(get_scenario(name))
    finally:
        IdwaAgent.act = act  # type: ignore[method-assign]
    return observations, actions


def replay(name: str, observations: list[Any], actions: list[bytes]) -> tuple[float, bool]:
    """CPU milliseconds per tick of a fresh agent over ``observations``, and whether it acted as recorded."""
    agent = _fresh_agent(name)
    out = []
    t0 = time.process_time()
    for obs in observations:
        out.append(agent.act(obs))
    ms = (time.process_time() - t0) * 1e3 / max(len(observations), 1)
    return ms, [_key(a) for a in out] == actions


def main(out: Path) -> None:
    rows: list[dict[str, object]] = []
    for name in SCENARIOS:
        observations, actions = record(name)
        replay(name, observations, actions)  # warm-up: the compiled kernels load
        runs = [replay(name, observations, actions) for _ in range(REPS)]
        ms = [m for m, _ in runs]
        rows.append({"scenario": name, "ticks": len(observations), "min_ms": min(ms),
                     "median_ms": statistics.median(ms), "same": "yes" if all(s for _, s in runs) else "NO"})  # fmt: skip
    cols = [Column("scenario"), Column("ticks"), Column("min_ms", "min [ms/tick]", ".3f"),
            Column("median_ms", "median [ms/tick]", ".3f"), Column("same", "acts as recorded")]  # fmt: skip
    title = f"IDWA agent, CPU time per control tick on recorded observations ({REPS} replays)"
    print(to_terminal(rows, cols, title=title))
    write_text(out / "agent.md", f"# Agent per tick (`python -m experiments.bench agent`)\n\n## {title}\n\n"
               f"{to_markdown(rows, cols)}\n")  # fmt: skip
    print(f"wrote {out / 'agent.md'}")
