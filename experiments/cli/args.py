"""Argument types shared by the sub-commands."""

from __future__ import annotations

import argparse

__all__ = ["seed_arg"]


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
