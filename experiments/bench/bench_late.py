"""Benchmark of walkers coming head-on who set off late (issue 19): the robot is mid-way when they start.

The robust bench's head-on rows start the walker 0, 2.5 or 5 s late (plus 0.5 s per seed). Here the walker of
``carton_headon`` and ``corridor_headon`` sets off 8, 10, ..., 22 s late (``moving.start_delay``), at 0.2,
0.35 and 0.5 m/s, seed 0: 48 runs in which the robot has driven into the carton room's gap or the corridor
when the walker starts. Then the carton room again at the half seconds between, 8.5, 9.5, ..., 21.5 s
(42 runs): the delays at which the walker sets off while the robot is inside the gap. Each run: outcome,
whether the robot was closing in at a collision (:func:`sim.moving.moving_contact`), time.

Run: ``python -m experiments.bench late`` (part of ``make bench``); writes ``runs/bench/late.md``. Two worker
processes, ~2-4 min.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from pathlib import Path
from typing import Any

from experiments.bench.bench_robust import SPEEDS, _moving_run, _summarise
from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal

SCENES = ("carton_headon", "corridor_headon")
DELAYS = tuple(8.0 + 2.0 * k for k in range(8))  # 8 .. 22 s
HALF_DELAYS = tuple(8.5 + 1.0 * k for k in range(14))  # 8.5 .. 21.5 s, the carton room only


def jobs() -> list[tuple[str, float, int, float]]:
    """The runs: ``(scene, walker speed, seed, start delay)``."""
    out = [(n, v, 0, d) for n in SCENES for v in SPEEDS for d in DELAYS]
    return out + [("carton_headon", v, 0, d) for v in SPEEDS for d in HALF_DELAYS]


def main(out: Path) -> None:
    t0 = time.perf_counter()
    todo = jobs()
    from tqdm import tqdm

    with mp.get_context("spawn").Pool(2) as pool:  # (the bar is quiet when not a terminal)
        it = pool.imap(_moving_run, todo)
        rows: list[dict[str, Any]] = list(
            tqdm(it, total=len(todo), desc="late walkers", unit="run", disable=None)
        )
    wall = time.perf_counter() - t0
    whole = [r for r in rows if r["delay"] in DELAYS]
    half = [r for r in rows if r["delay"] in HALF_DELAYS]
    cols = [
        Column("scenario"), Column("speed", "walker [m/s]", ".2f"), Column("runs"), Column("reached"),
        Column("collisions"), Column("still_hit", "of them robot not closing in"), Column("other"),
        Column("mean_time", "mean time reached [s]", ".1f"), Column("max_time", "longest [s]", ".1f"),
        Column("limit", "limit [s]", ".0f"),
    ]  # fmt: skip
    tabs = [
        (f"Walker setting off {DELAYS[0]:g}, {DELAYS[1]:g}, ..., {DELAYS[-1]:g} s late (seed 0)",
         _summarise(whole, ("scenario", "speed"), None)),
        (f"Carton room, the half seconds between: {HALF_DELAYS[0]:g}, ..., {HALF_DELAYS[-1]:g} s late (seed 0)",
         _summarise(half, ("scenario", "speed"), None)),
    ]  # fmt: skip
    n_coll = sum(r["outcome"] == "collision" for r in rows)
    closing = sum(r["outcome"] == "collision" and not r["still_hit"] for r in rows)
    note = (f"{n_coll} collisions in {len(rows)} runs ({closing} with the robot closing in); "
            f"wall time {wall:.0f} s with 2 worker processes.")  # fmt: skip
    parts = ["# Late head-on walkers (`python -m experiments.bench late`)"]
    for title, tab in tabs:
        print(to_terminal(tab, cols, title="\n" + title))
        parts += [f"## {title}", to_markdown(tab, cols)]
    print("\n" + note)
    write_text(out / "late.md", "\n\n".join([*parts, note]) + "\n")
