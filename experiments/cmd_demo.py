"""``iaco-dwa demo``: the main job of ``make demo``.

Until the closed-loop simulator lands, the demo runs the Table 1 experiment into ``runs/demo/``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from experiments import registry

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser("demo", help="run the demo (make demo)")
    p.add_argument("--out", type=Path, default=Path("runs/demo"), help="output folder (default runs/demo)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    exp = registry.get("table1")
    ns = argparse.Namespace(out=args.out, seed=0, force=True, runs=20)
    return exp.run(ns)
