"""Sweep throughput on the local process pool: episodes per second at 1 and 2 workers (target: >= 1.8x).

Run: ``python -m experiments.bench sweep`` (writes ``runs/bench/sweep.md``). The sweep is 24 whole
carton-room episodes (IACO-DWA and DWA, 12 seeds, about 0.6 s of wall time each on one free core; the first
episode of a process takes about 1 s more: imports and the numba cache), each time into a
fresh ledger. Measured: wall time of :func:`experiments.sweep.run_sweep`, including the spawn of the workers
(which import MuJoCo) and the ledger writes. One worker runs in this process, as ``iaco-dwa sweep`` does;
"pool, 1 worker" is one spawned worker, the fair base of the pool's own speed-up. The machine is shared,
so the figures are noisy: each is the best of ``repeats``, and the 1-minute load average before each
measurement is reported (with the load of other jobs at 2 or more, a second worker has no free core).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from experiments.io import write_text
from experiments.ledger import Ledger
from experiments.sweep import EpisodeSpec, SweepConfig, SweepStats, make_pool, run_spec, run_sweep
from experiments.tables import Column, to_markdown, to_terminal

COLUMNS = [
    Column("backend"),
    Column("workers"),
    Column("episodes"),
    Column("wall_s", "wall [s]", ".2f"),
    Column("rate", "episodes/s", ".3f"),
    Column("speedup", "speed-up vs 1 worker", ".2f"),
    Column("load", "load avg before", ".2f"),
]


def _config(n_seeds: int) -> SweepConfig:
    eps = tuple(
        EpisodeSpec("bench", "carton_room", planner, seed)
        for planner in ("iaco-dwa", "dwa")
        for seed in range(n_seeds)
    )
    return SweepConfig("bench", eps)


def _time(cfg: SweepConfig, workers: int, pool: bool, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            # run_sweep runs one worker in process; one spawned worker goes through the pool directly
            if pool and workers == 1:
                stats = _pooled_one(cfg, Path(d) / "l.sqlite")
            else:
                stats = run_sweep(cfg, Path(d) / "l.sqlite", workers=workers)
            assert stats.failed == 0 and stats.done == len(cfg.episodes)
            best = min(best, stats.wall_s)
    return best


def _pooled_one(cfg: SweepConfig, ledger: Path) -> SweepStats:
    """The sweep on one spawned worker (what ``run_sweep`` does for more workers)."""

    t0 = time.perf_counter()
    with Ledger(ledger) as led:
        pool = make_pool(1)
        try:
            n = 0
            for row in pool.imap_unordered(run_spec, [(e, None, None) for e in cfg.episodes]):
                led.record(row)
                n += 1
        finally:
            pool.terminate()
            pool.join()
    return SweepStats(len(cfg.episodes), 0, n, 0, time.perf_counter() - t0)


def main(out: Path, n_seeds: int = 12, repeats: int = 1) -> None:
    cfg = _config(n_seeds)
    n = len(cfg.episodes)
    rows: list[dict[str, object]] = []
    load = os.getloadavg()[0]
    base = _time(cfg, 1, pool=False, repeats=repeats)
    rows.append({"backend": "in process", "workers": 1, "episodes": n, "wall_s": base, "rate": n / base,
                 "load": load})  # fmt: skip
    load = os.getloadavg()[0]
    pool1 = _time(cfg, 1, pool=True, repeats=repeats)
    rows.append({"backend": "spawn pool", "workers": 1, "episodes": n, "wall_s": pool1, "rate": n / pool1,
                 "load": load})  # fmt: skip
    load = os.getloadavg()[0]
    pool2 = _time(cfg, 2, pool=True, repeats=repeats)
    rows.append({"backend": "spawn pool", "workers": 2, "episodes": n, "wall_s": pool2, "rate": n / pool2,
                 "load": load})  # fmt: skip
    for r in rows:
        r["speedup"] = base / float(r["wall_s"])  # type: ignore[arg-type]
    title = f"Sweep throughput: {n} carton-room episodes, best of {repeats}"
    print(to_terminal(rows, COLUMNS, title=title))
    note = (
        f"\n2 workers vs 1 in process: {base / pool2:.2f}x; vs 1 spawned worker: {pool1 / pool2:.2f}x "
        "(target >= 1.8x). The machine's 2 cores are shared with other jobs.\n"
    )
    print(note)
    write_text(out / "sweep.md", f"# {title}\n\n" + to_markdown(rows, COLUMNS) + note)
