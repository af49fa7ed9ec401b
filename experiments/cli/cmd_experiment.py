"""``iaco-dwa experiment NAME``: run a registered experiment (the paper's tables)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from experiments import registry
from experiments.cli.args import LazyParser, seed_arg

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser("experiment", help="run a named experiment (the paper's tables)")
    p.set_defaults(func=_no_name(p))
    if isinstance(p, LazyParser):
        p.populate = _add_experiments  # their modules are imported only when `experiment` is parsed
    else:
        _add_experiments(p)


def _add_experiments(p: argparse.ArgumentParser) -> None:
    """One sub-parser per registered experiment (this imports every experiment's module)."""
    names = p.add_subparsers(dest="experiment", metavar="NAME", parser_class=type(p))
    for exp in registry.all_experiments().values():
        e = names.add_parser(exp.name, help=exp.summary, description=exp.summary)
        e.add_argument("--out", type=Path, default=None, help="output folder (default: runs/NAME)")
        e.add_argument("--seed", type=seed_arg, default=0, help="base seed, >= 0 (default 0)")
        e.add_argument("--force", action="store_true", help="overwrite earlier results in --out")
        if exp.add_args:
            exp.add_args(e)
        e.set_defaults(func=exp.run)


def _no_name(p: argparse.ArgumentParser) -> Any:
    def run(args: argparse.Namespace) -> int:
        p.print_help()
        return 2

    return run
