"""Sweep throughput on the local process pool: episodes per second at 1 and 2 workers (target: >= 1.8x).

Run: ``python -m experiments.bench sweep`` (writes ``runs/bench/sweep.md``). Each sweep is whole carton-room
episodes (IACO-DWA and DWA, ``n`` seeds each, about 0.6 s of wall time an episode on one free core), each time
into a fresh ledger, at two sizes: 24 episodes (the size of a quick check) and 96.

Measured, per backend and size:
- wall time of :func:`experiments.sweep.run_sweep`, including the spawn of the workers, their imports (MuJoCo,
  dm_control, scipy, numba: about 0.9 s) and their first episode's extra cost (numba loads its compiled
  kernels from the cache: about 0.5 s), and the ledger writes;
- start-up: the time until the first episode's row reaches the ledger, minus one warm episode's time;
- steady rate: episodes per second between the arrival of row ``workers`` and of the last row, that is once
  every worker has run its first episode (the throughput of a long sweep).
One worker runs in this process, as ``iaco-dwa sweep`` does; "spawn pool, 1 worker" is one spawned worker,
the fair base of the pool's own speed-up. The whole-sweep speed-up of a short sweep is bounded by the fixed
start-up S of every worker: (S + N e) / (S + N e / 2). The machine is shared, so the figures are noisy: the
1-minute load average before each measurement is reported (at 2 or more, a second worker has no free core).
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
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
    Column("speedup", "speed-up vs 1 spawned", ".2f"),
    Column("startup_s", "start-up [s]", ".2f"),
    Column("steady", "steady episodes/s", ".3f"),
    Column("steady_speedup", "steady speed-up", ".2f"),
    Column("load", "load avg before", ".2f"),
]


def _config(n_seeds: int) -> SweepConfig:
    eps = tuple(
        EpisodeSpec("bench", "carton_room", planner, seed)
        for planner in ("iaco-dwa", "dwa")
        for seed in range(n_seeds)
    )
    return SweepConfig("bench", eps)


@dataclass(frozen=True)
class _Timing:
    wall_s: float  # whole sweep [s]
    arrivals: tuple[float, ...]  # time of each row's arrival in the parent, from the start [s]


def _time(cfg: SweepConfig, workers: int, pool: bool) -> _Timing:
    with tempfile.TemporaryDirectory() as d:
        arrivals: list[float] = []
        t0 = time.perf_counter()

        def on_row(row: dict[str, object]) -> None:
            arrivals.append(time.perf_counter() - t0)

        # run_sweep runs one worker in process; one spawned worker goes through the pool directly
        if pool and workers == 1:
            stats = _pooled_one(cfg, Path(d) / "l.sqlite", on_row)
        else:
            stats = run_sweep(cfg, Path(d) / "l.sqlite", workers=workers, on_row=on_row)
        assert stats.failed == 0 and stats.done == len(cfg.episodes)
        return _Timing(stats.wall_s, tuple(arrivals))


def _pooled_one(cfg: SweepConfig, ledger: Path, on_row: Callable[[dict[str, object]], None]) -> SweepStats:
    """The sweep on one spawned worker (what ``run_sweep`` does for more workers)."""

    t0 = time.perf_counter()
    with Ledger(ledger) as led:
        pool = make_pool(1)
        try:
            n = 0
            for row in pool.imap_unordered(run_spec, [(e, None, None) for e in cfg.episodes]):
                led.record(row)
                on_row(row)
                n += 1
        finally:
            pool.terminate()
            pool.join()
    return SweepStats(len(cfg.episodes), 0, n, 0, time.perf_counter() - t0)


def _row(backend: str, workers: int, t: _Timing, load: float) -> dict[str, object]:
    a = t.arrivals
    n = len(a)
    steady = (n - workers) / (a[-1] - a[workers - 1])  # rows after every worker's first, over their span
    return {"backend": backend, "workers": workers, "episodes": n, "wall_s": t.wall_s, "rate": n / t.wall_s,
            "startup_s": a[0] - 1.0 / steady * workers, "steady": steady, "load": load}  # fmt: skip


def main(out: Path, sizes: tuple[int, ...] = (12, 48)) -> None:
    rows: list[dict[str, object]] = []
    for n_seeds in sizes:
        cfg = _config(n_seeds)
        group: list[dict[str, object]] = []
        for backend, workers, pool in (
            ("in process", 1, False),
            ("spawn pool", 1, True),
            ("spawn pool", 2, True),
        ):
            load = os.getloadavg()[0]
            group.append(_row(backend, workers, _time(cfg, workers, pool), load))
        base = group[1]  # one spawned worker
        for r in group:
            r["speedup"] = float(base["wall_s"]) / float(r["wall_s"])  # type: ignore[arg-type]
            r["steady_speedup"] = float(r["steady"]) / float(base["steady"])  # type: ignore[arg-type]
        rows += group
    title = "Sweep throughput: carton-room episodes (IACO-DWA and DWA)"
    print(to_terminal(rows, COLUMNS, title=title))
    two = [r for r in rows if r["workers"] == 2]
    note = (
        "\n"
        + "; ".join(
            f"{r['episodes']} episodes, 2 spawned workers vs 1: {float(r['speedup']):.2f}x whole sweep, "  # type: ignore[arg-type]
            f"{float(r['steady_speedup']):.2f}x steady"  # type: ignore[arg-type]
            for r in two
        )
        + " (target >= 1.8x). The machine's 2 cores are shared with the parent process and other jobs.\n"
    )
    print(note)
    write_text(out / "sweep.md", f"# {title}\n\n" + to_markdown(rows, COLUMNS) + note)
