"""Argument types shared by the sub-commands."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["LazyParser", "seed_arg"]


class LazyParser(argparse.ArgumentParser):
    """A parser whose arguments a command may add on its first parse, not when the command line is built.

    A command whose arguments are expensive to know (``experiment``: its names import the experiments'
    modules) sets :attr:`populate`; ``iaco-dwa --help`` and every other command then never pay for it.
    """

    #: ``populate(parser)``, called once, before the first parse (None: nothing left to add).
    populate: Callable[[argparse.ArgumentParser], None] | None = None

    def parse_known_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: Any = None
    ) -> tuple[argparse.Namespace, list[str]]:
        if self.populate is not None:
            populate, self.populate = self.populate, None
            populate(self)
        return super().parse_known_args(args, namespace)


def seed_arg(text: str) -> int:
    """A seed: a whole number >= 0 (numpy's generators reject negative seeds, so every entry point does).

    Raises:
        argparse.ArgumentTypeError: shown by argparse as one line, exit code 2.
    """
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed must be a whole number >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"a seed must be a whole number >= 0, got {v}")
    return v
