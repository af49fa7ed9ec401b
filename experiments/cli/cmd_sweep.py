"""``iaco-dwa sweep CONFIG.toml`` (run or resume a sweep) and ``iaco-dwa sweep --summary LEDGER`` (its table)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from iaco_dwa.errors import ParameterError

__all__ = ["register"]

_MAX_ERRORS = 5  # distinct errors of failed episodes shown after a sweep

SUMMARY_HELP = "print the table of a ledger, grouped by scenario, planner and parameters (no sweep is run)"


def register(sub: Any) -> None:
    p = sub.add_parser("sweep", help="run a sweep (scenarios x planners x parameters x seeds) into a ledger",
                       description=__doc__)  # fmt: skip
    p.add_argument("config", nargs="?", type=Path, help="the sweep's TOML file")
    p.add_argument("--workers", type=int, default=1, help="processes or Ray actors (default 1)")
    p.add_argument("--ray", default=None, metavar="ADDRESS",
                   help="run on Ray at ADDRESS ('local': a local Ray; default: $RAY_ADDRESS, else the "
                        "local process pool)")  # fmt: skip
    p.add_argument(
        "--ledger", type=Path, default=None, help="SQLite ledger (default runs/sweeps/NAME.sqlite)"
    )
    p.add_argument("--summary", type=Path, default=None, metavar="LEDGER", help=SUMMARY_HELP)
    p.add_argument("--plot", type=Path, default=None, metavar="OUT.png", help="with --summary: draw it")
    p.add_argument("--force", action="store_true", help="overwrite an existing --plot file")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.summary is not None:
        return _summary(args)
    if args.config is None:
        raise ParameterError("give a sweep file (iaco-dwa sweep CONFIG.toml) or --summary LEDGER")
    from tqdm import tqdm

    from experiments.ledger import Ledger
    from experiments.sweep import load_sweep, pending, ray_address_from, run_sweep

    cfg = load_sweep(args.config)
    ledger = args.ledger or Path("runs/sweeps") / f"{cfg.name}.sqlite"
    with Ledger(ledger) as led:
        remaining = len(pending(cfg, led))
    total = len({e.hash for e in cfg.episodes})
    bar = tqdm(
        total=total,
        initial=total - remaining,
        unit="episode",
        desc=cfg.name,
        disable=True if args.quiet else None,
    )
    counts = {"done": total - remaining, "failed": 0}

    def on_row(row: dict[str, Any]) -> None:
        counts[row["status"]] += 1
        bar.update(1)
        left = total - counts["done"] - counts["failed"]
        bar.set_postfix_str(f"done {counts['done']} failed {counts['failed']} remaining {left}")

    address = ray_address_from(args.ray)
    try:
        stats = run_sweep(cfg, ledger, workers=args.workers, ray_address=address, on_row=on_row)
    finally:
        bar.close()
    print(f"{cfg.name}: {stats.total} episodes, {stats.skipped} already in the ledger, {stats.done} done now, "
          f"{stats.failed} failed, {stats.wall_s:.1f} s ({'ray ' + address if address else 'local pool'})")  # fmt: skip
    if stats.held:
        print(f"{stats.held} episodes left to another sweep running on this ledger (they are claimed by it)")
    for error, n in stats.errors[:_MAX_ERRORS]:
        print(f"failed {n}x: {error}", file=sys.stderr)
    if len(stats.errors) > _MAX_ERRORS:
        print(
            f"... and {len(stats.errors) - _MAX_ERRORS} other errors (column 'error' of the ledger)",
            file=sys.stderr,
        )
    print(f"ledger: {ledger}")
    return 0 if stats.failed == 0 else 1


def _summary(args: argparse.Namespace) -> int:
    from experiments.io import check_outputs, write_figure
    from experiments.ledger import Ledger, LedgerError
    from experiments.sweep import summary_figure, summary_rows
    from experiments.tables import Column, to_terminal

    if not args.summary.is_file():
        raise LedgerError(f"{args.summary}: no such ledger")
    if args.plot is not None:
        check_outputs({"--plot": args.plot}, args.force, inputs={"--summary": args.summary})
    with Ledger.open_readonly(args.summary) as led:  # never writes to its input, refuses a foreign file
        rows = summary_rows(led.rows())
    cols = [Column("scenario"), Column("planner"), Column("params"), Column("settings"), Column("episodes"),
            Column("failed"),
            Column("success", "success", ".3f"), Column("collision", "collision", ".3f"),
            Column("mean_time_s", "mean time [s]", ".2f"), Column("mean_length_m", "mean length [m]", ".3f")]  # fmt: skip
    print(to_terminal(rows, cols, title=f"sweep ledger {args.summary}"))
    if args.plot is not None and rows:
        write_figure(args.plot, summary_figure(rows))
        print(f"plot: {args.plot}")
    return 0
