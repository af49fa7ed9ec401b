"""The ``iaco-dwa`` command line.

Each sub-command lives in a module of :data:`COMMAND_MODULES` that defines ``register(subparsers)``; it sets
``func`` on its parser. Errors a user can cause (:class:`~iaco_dwa.errors.IacoDwaError`) end with one line on
stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
from collections.abc import Iterator, Sequence

# MuJoCo reads MUJOCO_GL when it is imported: importing sim normalises it first (sim/gl_env.py: headless
# EGL unless the user asked for another backend, any case, surrounding blanks ignored).
import sim  # noqa: F401
from experiments.cli.args import LazyParser
from iaco_dwa.errors import IacoDwaError

__all__ = ["COMMAND_MODULES", "build_parser", "main"]

COMMAND_MODULES: list[str] = [
    "experiments.cli.cmd_experiment",
    "experiments.cli.cmd_demo",
    "experiments.cli.cmd_scenarios",
    "experiments.cli.cmd_planners",
    "experiments.cli.cmd_profiles",
    "experiments.cli.cmd_plan",
    "experiments.cli.cmd_inspect",
    "experiments.cli.cmd_run",
    "experiments.cli.cmd_compare",
    "experiments.report",
    "experiments.cli.cmd_bench",
    "experiments.cli.cmd_sweep",
]


class _Parser(LazyParser):
    """argparse exits with code 2 on bad usage already; keep its one-line message short."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="iaco-dwa",
        description="IACO-DWA testbed: global planning, fuzzy DWA and closed-loop episodes of a QBot 2e in MuJoCo",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for mod in COMMAND_MODULES:
        importlib.import_module(mod).register(sub)
    return parser


#: Signals that end a command the way Ctrl-C does: ``timeout``, ``kill`` and ``docker stop`` send SIGTERM,
#: a closed terminal SIGHUP.
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)

#: The exit code after stdout was closed by its reader (``iaco-dwa scenarios | head -1``): 128 + SIGPIPE,
#: what a shell reports for a program that SIGPIPE ended.
EXIT_BROKEN_PIPE = 128 + int(signal.SIGPIPE)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(signal.Signals(signum).name)


@contextlib.contextmanager
def _stop_signals_interrupt() -> Iterator[None]:
    """SIGTERM and SIGHUP raise KeyboardInterrupt, as SIGINT does (the episode closes its log as ``aborted``,
    removes its partial video, and the command exits with 130); the old handlers are restored after."""
    try:
        old = {s: signal.signal(s, _interrupt) for s in STOP_SIGNALS}
    except ValueError:  # not the main thread: signals cannot be handled here
        yield
        return
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _silence_stdout() -> None:
    """After a broken pipe: send what is left of stdout to /dev/null so the interpreter's exit flush is quiet."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        with _stop_signals_interrupt():
            from experiments.gl import load_mujoco

            if getattr(args, "needs_mujoco", True):  # `plan` sets it False: it needs no MuJoCo
                load_mujoco()  # a GL backend that cannot load must not stop what needs no GL (experiments/gl.py)
            code = int(args.func(args) or 0)
            sys.stdout.flush()  # a reader that went away (| head) shows here, not in the interpreter's exit
            return code
    except IacoDwaError as e:
        print(f"iaco-dwa: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        print(f"iaco-dwa: interrupted{f' ({e})' if str(e) else ''}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
