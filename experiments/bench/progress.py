"""The progress bar of the closed-loop benchmark commands (``bench barn|rooms|dynabarn``): one tick an episode,
the failures so far beside it; quiet when asked (or, as tqdm does, when not a terminal)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["episode_progress"]


@contextmanager
def episode_progress(total: int, desc: str, quiet: bool) -> Iterator[Callable[[Any], None]]:
    """A callback for each finished run (anything with a ``success`` attribute); the bar closes on exit."""
    from tqdm import tqdm

    bar = tqdm(total=total, unit="episode", desc=desc, disable=quiet)
    fails = 0

    def done(run: Any) -> None:
        nonlocal fails
        fails += not run.success
        bar.update(1)
        bar.set_postfix_str(f"failed {fails}")

    try:
        yield done
    finally:
        bar.close()
