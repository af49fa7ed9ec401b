"""Benchmark of harsh sensor noise: does the obstacle memory need its hit confirmation?

The carton room (time limit 40 s, seeds 0..19, the default profile) under range faults harsher than
``bench robust``'s 5 cm / 30 % dropout: 10 cm noise with 50 % dropout; phantom returns (``range_spurious``,
:mod:`sim.spurious`) on 1 % and 3 % of the rays; 10 cm / 50 % with 2 % phantoms. Each case with the profile
as it is (hits confirmed in ``agent.confirm_k`` of the last ``agent.confirm_n`` scans,
:mod:`sim.agents.confirm`) and with the confirmation off (``agent.confirm_k = 1``: every hit remembered).
Per case: reached, stuck, collisions, mean time of the runs reached.

Run: ``python -m experiments.bench noise`` (part of ``make bench``; writes ``runs/bench/noise.md``). Two
worker processes.
"""

from __future__ import annotations

import multiprocessing as mp
from pathlib import Path
from typing import Any

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal

RUNS = 20
LIMIT = 40.0  # [s]
CASES: dict[str, dict[str, float]] = {
    "noise 5 cm, dropout 30 %": {"fault.range_noise": 0.05, "fault.range_dropout": 0.3},
    "noise 10 cm, dropout 50 %": {"fault.range_noise": 0.10, "fault.range_dropout": 0.5},
    "phantoms 1 %": {"fault.range_spurious": 0.01},
    "phantoms 3 %": {"fault.range_spurious": 0.03},
    "noise 10 cm, dropout 50 %, phantoms 2 %": {
        "fault.range_noise": 0.10,
        "fault.range_dropout": 0.5,
        "fault.range_spurious": 0.02,
    },
}
FILTERS = {"profile": {}, "off (confirm_k = 1)": {"agent.confirm_k": 1}}


def _run(job: tuple[str, str, int]) -> dict[str, Any]:
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    case, filt, seed = job
    s = get_scenario("carton_room")
    s = s.with_(params={**s.params, **CASES[case], **FILTERS[filt]}, time_limit=LIMIT)
    r = run_episode(s, seed=seed)
    return {"case": case, "confirmation": filt, "seed": seed, "outcome": r.outcome, "time": r.time}


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (case, confirmation): runs reached, stuck, collisions, mean time reached."""
    out = []
    for key in dict.fromkeys((r["case"], r["confirmation"]) for r in rows):
        sel = [r for r in rows if (r["case"], r["confirmation"]) == key]
        ok = [r["time"] for r in sel if r["outcome"] == "reached"]
        out.append({"case": key[0], "confirmation": key[1], "reached": f"{len(ok)}/{len(sel)}",
                    "stuck": sum(r["outcome"] == "stuck" for r in sel),
                    "collisions": sum(r["outcome"] == "collision" for r in sel),
                    "mean_time": sum(ok) / len(ok) if ok else None})  # fmt: skip
    return out


COLUMNS = [Column("case"), Column("confirmation"), Column("reached"), Column("stuck"), Column("collisions"),
           Column("mean_time", "mean time reached [s]", ".1f")]  # fmt: skip


def main(out: Path) -> None:
    jobs = [(c, f, k) for c in CASES for f in FILTERS for k in range(RUNS)]
    with mp.get_context("spawn").Pool(2) as pool:
        rows = pool.map(_run, jobs, chunksize=4)
    table = summarise(rows)
    title = f"Harsh range faults in the carton room ({RUNS} seeds each, limit {LIMIT:g} s, default profile)"
    print(to_terminal(table, COLUMNS, title=title))
    text = f"# Harsh sensor noise (`python -m experiments.bench noise`)\n\n## {title}\n\n{to_markdown(table, COLUMNS)}\n"
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "noise.md", text)
    print(f"wrote {out / 'noise.md'}")
