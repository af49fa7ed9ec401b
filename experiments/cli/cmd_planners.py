"""``iaco-dwa planners [PLANNER]``: the planner registry (built-in and entry points), or one planner's Params."""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from experiments.tables import Column, to_terminal

__all__ = ["register"]

HINT = (
    "A planner of your own: iaco-dwa run carton_room --planner path/to/file.py:Name (or package.module:Name, or "
    "an entry point in the group 'iaco_dwa.planners'); the protocol is in docs/agents.md."
)


def register(sub: Any) -> None:
    p = sub.add_parser("planners", help="list the closed-loop planners (built-in and entry points)",
                       description=__doc__)  # fmt: skip
    p.add_argument("planner", nargs="?", default=None,
                   help="show this planner (a name, package.module:Name or path/to/file.py:Name) and its Params")  # fmt: skip
    p.set_defaults(func=run)


def _params_text(params_class: type | None) -> str:
    if params_class is None:
        return "-"
    return ", ".join(
        f"{f.name}={getattr(params_class(), f.name)!r}" for f in dataclasses.fields(params_class)
    )


def run(args: argparse.Namespace) -> int:
    from sim.planners import BUILTIN, entry_point_planners, resolve_planner

    if args.planner is not None:
        e = resolve_planner(args.planner)
        print(f"{e.name} ({e.origin}): {e.description or '-'}")
        if e.params_class is None:
            print("no Params: the planner takes no planner.* overrides")
            return 0
        rows = [{"field": f"planner.{f.name}", "default": repr(getattr(e.params_class(), f.name)),
                 "type": str(f.type)} for f in dataclasses.fields(e.params_class)]  # fmt: skip
        print(to_terminal(rows, [Column("field"), Column("default"), Column("type")]))
        return 0
    entries = list(BUILTIN.values())
    entries += [resolve_planner(n) for n in sorted(entry_point_planners()) if n not in BUILTIN]
    rows = [{"name": e.name, "origin": e.origin, "params": _params_text(e.params_class),
             "description": e.description} for e in entries]  # fmt: skip
    print(to_terminal(rows, [Column("name"), Column("origin"), Column("params"), Column("description")]))
    print(f"\nBuilt-in planners take agent.*, dwa.*, subgoal.*, follower.* and aco.* overrides. {HINT}")
    return 0
