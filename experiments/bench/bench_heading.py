"""Benchmark of the start heading: every registered static scenario from 8 start headings.

Every registered scenario without moving obstacles (``moving.*``) is run from its start position with the
start yaw set to 0, 45, ..., 315 deg (world frame), by ``iaco-dwa`` and ``astar-dwa`` with the default robot
profile, seed 0. Per run: the outcome and driven length / plan length; per planner: runs reached and the
largest driven / plan. The issue-14 target: every run reaches, driven / plan <= 1.5 in every run (a robot
that starts facing away from its path must turn, not drive a circle round an obstacle).

Run: ``python -m experiments.bench heading`` (part of ``make bench``; writes ``runs/bench/heading.md`` and
``heading.csv``) or alone, ``python -m experiments.bench.bench_heading [--profile NAME] [--planners a,b]
[--scenarios a,b] [--workers N] [--out DIR]``. Two worker processes by default.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments.io import write_text
from experiments.tables import Column, to_csv, to_markdown, to_terminal

HEADINGS_DEG = tuple(range(0, 360, 45))
PLANNERS = ("iaco-dwa", "astar-dwa")
#: The target of issue 14: driven / plan in every run at most this [-].
MAX_RATIO = 1.5


def static_scenarios() -> list[str]:
    """Registered scenarios without moving obstacles."""
    from sim.scenarios import get_scenario, scenario_names

    return [n for n in scenario_names() if not any(k.startswith("moving.") for k in get_scenario(n).params)]


def _run(job: tuple[str, str, int, str | None]) -> dict[str, Any]:
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    name, planner, deg, profile = job
    s = get_scenario(name)
    s = s.with_(
        start=(s.start[0], s.start[1], math.radians(deg)), **({} if profile is None else {"profile": profile})
    )
    r = run_episode(s, planner=planner, seed=0)
    ratio = r.path_length / r.plan_length if r.plan_length and math.isfinite(r.plan_length) else math.nan
    return {"scenario": name, "planner": planner, "profile": r.profile, "heading_deg": deg, "outcome": r.outcome,
            "time_s": round(r.time, 2), "path_length_m": round(r.path_length, 3),
            "plan_length_m": round(r.plan_length, 3), "driven_per_plan": round(ratio, 3),
            "collisions": r.collisions}  # fmt: skip


ROW_COLUMNS = [Column(k) for k in ("scenario", "planner", "profile", "heading_deg", "outcome", "time_s",
                                   "path_length_m", "plan_length_m", "driven_per_plan", "collisions")]  # fmt: skip
SUMMARY_COLUMNS = [Column("planner"), Column("profile"), Column("runs"), Column("reached"),
                   Column("collisions", "collision runs"), Column("over", f"driven/plan > {MAX_RATIO:g}"),
                   Column("max_ratio", "max driven / plan", ".3f"), Column("mean_ratio", "mean driven / plan", ".3f")]  # fmt: skip


def summarise(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per planner: runs, reached, collision runs, runs over :data:`MAX_RATIO`, max and mean driven / plan."""
    out = []
    for p in dict.fromkeys(r["planner"] for r in rows):
        sel = [r for r in rows if r["planner"] == p]
        ratios = [r["driven_per_plan"] for r in sel if math.isfinite(r["driven_per_plan"])]
        out.append({"planner": p, "profile": ",".join(dict.fromkeys(r["profile"] for r in sel)), "runs": len(sel),
                    "reached": sum(r["outcome"] == "reached" for r in sel),
                    "collisions": sum(r["outcome"] == "collision" for r in sel),
                    "over": sum(not (r["driven_per_plan"] <= MAX_RATIO) for r in sel),
                    "max_ratio": max(ratios, default=math.nan),
                    "mean_ratio": sum(ratios) / len(ratios) if ratios else math.nan})  # fmt: skip
    return out


def run_heading(
    scenarios: Sequence[str] | None = None,
    planners: Sequence[str] = PLANNERS,
    profile: str | None = None,
    workers: int = 2,
) -> list[dict[str, Any]]:
    """Every (scenario, planner, heading) run, in that order."""
    names = list(scenarios) if scenarios else static_scenarios()
    jobs = [(n, p, d, profile) for n in names for p in planners for d in HEADINGS_DEG]
    if workers <= 1:
        return [_run(j) for j in jobs]
    with mp.get_context("spawn").Pool(workers) as pool:
        return list(pool.imap(_run, jobs))


def main(out: Path, argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="bench_heading")
    ap.add_argument("--profile", default=None)
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--scenarios", default="")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(list(argv or []))
    rows = run_heading([s for s in args.scenarios.split(",") if s], args.planners.split(","), args.profile,
                       args.workers)  # fmt: skip
    summary = summarise(rows)
    print(to_terminal(summary, SUMMARY_COLUMNS, title="start-heading sweep (8 headings, seed 0)"))
    bad = [r for r in rows if r["outcome"] != "reached" or not (r["driven_per_plan"] <= MAX_RATIO)]
    if bad:
        print(to_terminal(bad, ROW_COLUMNS, title="runs that miss the target"))
    md = ["# Start-heading sweep\n",
          "Every registered static scenario, start yaw 0, 45, ..., 315 deg, seed 0. Target (issue 14): every run "
          f"reaches, driven / plan <= {MAX_RATIO:g}. Command: `python -m experiments.bench heading`.\n",
          to_markdown(summary, SUMMARY_COLUMNS), "\n## Per run\n", to_markdown(rows, ROW_COLUMNS)]  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "heading.md", "\n".join(md))
    write_text(out / "heading.csv", to_csv(rows, ROW_COLUMNS))
    print(f"wrote {out / 'heading.md'}, {out / 'heading.csv'}")


if __name__ == "__main__":
    ap0 = sys.argv[1:]
    dest = Path("runs/bench")
    if "--out" in ap0:
        k = ap0.index("--out")
        dest = Path(ap0[k + 1])
        ap0 = ap0[:k] + ap0[k + 2 :]
    main(dest, ap0)
