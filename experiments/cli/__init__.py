"""The ``iaco-dwa`` command line.

Each sub-command lives in a module of :data:`COMMAND_MODULES` that defines ``register(subparsers)``; it sets
``func`` on its parser. Errors a user can cause (:class:`~iaco_dwa.errors.IacoDwaError`) end with one line on
stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import os

# MuJoCo reads MUJOCO_GL when it is imported: headless EGL unless the user asked for another backend.
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import importlib
import sys
from collections.abc import Sequence

from iaco_dwa.errors import IacoDwaError

__all__ = ["COMMAND_MODULES", "build_parser", "main"]

COMMAND_MODULES: list[str] = [
    "experiments.cli.cmd_experiment",
    "experiments.cli.cmd_demo",
    "experiments.cli.cmd_scenarios",
    "experiments.cli.cmd_profiles",
    "experiments.cli.cmd_plan",
    "experiments.cli.cmd_inspect",
    "experiments.cli.cmd_run",
    "experiments.report",
    "experiments.cli.cmd_bench",
    "experiments.cli.cmd_sweep",
]


class _Parser(argparse.ArgumentParser):
    """argparse exits with code 2 on bad usage already; keep its one-line message short."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="iaco-dwa", description=__doc__.splitlines()[0] if __doc__ else None)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for mod in COMMAND_MODULES:
        importlib.import_module(mod).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        from experiments.gl import load_mujoco

        load_mujoco()  # a GL backend that cannot load must not stop what needs no GL (experiments/gl.py)
        return int(args.func(args) or 0)
    except IacoDwaError as e:
        print(f"iaco-dwa: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("iaco-dwa: interrupted", file=sys.stderr)
        return 130
