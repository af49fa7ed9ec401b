"""Named experiments: each module in :data:`EXPERIMENT_MODULES` registers its experiments on import.

An experiment is a function ``run(args) -> int`` plus an optional ``add_args(parser)`` for its own options;
every experiment also gets the common options ``--out DIR``, ``--seed N`` and ``--force``.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable
from dataclasses import dataclass

from iaco_dwa.errors import ScenarioError

__all__ = ["EXPERIMENTS", "EXPERIMENT_MODULES", "Experiment", "all_experiments", "get", "register"]

#: Modules that define experiments (imported lazily, so ``iaco-dwa --help`` stays fast).
EXPERIMENT_MODULES: list[str] = [
    "experiments.table1",
    "experiments.table4",
    "experiments.table56",
]

RunFn = Callable[[argparse.Namespace], int]
ArgsFn = Callable[[argparse.ArgumentParser], None]


@dataclass(frozen=True)
class Experiment:
    """A registered experiment."""

    name: str
    summary: str
    run: RunFn
    add_args: ArgsFn | None = None


EXPERIMENTS: dict[str, Experiment] = {}


def register(name: str, summary: str, add_args: ArgsFn | None = None) -> Callable[[RunFn], RunFn]:
    """Decorator: register ``run`` under ``name``."""

    def deco(fn: RunFn) -> RunFn:
        EXPERIMENTS[name] = Experiment(name, summary, fn, add_args)
        return fn

    return deco


def all_experiments() -> dict[str, Experiment]:
    """Import every experiment module and return the registry."""
    for mod in EXPERIMENT_MODULES:
        importlib.import_module(mod)
    return EXPERIMENTS


def get(name: str) -> Experiment:
    """The experiment called ``name``; :class:`ScenarioError` listing the known ones otherwise."""
    exps = all_experiments()
    if name not in exps:
        raise ScenarioError(f"unknown experiment {name!r} (known: {', '.join(sorted(exps))})")
    return exps[name]
