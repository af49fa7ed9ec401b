"""``iaco-dwa profiles``: the robot profiles (:mod:`sim.profiles`) and their overrides."""

from __future__ import annotations

import argparse
from typing import Any

from experiments.tables import Column, to_terminal

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser("profiles", help="list the robot profiles (--profile NAME on run and bench)")
    p.add_argument("profile", nargs="?", default=None, help="show only this profile (a name or a .toml file)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sim.profiles import DEFAULT_PROFILE, get_profile, profile_names

    names = [args.profile] if args.profile else profile_names()
    profiles = [get_profile(n) for n in names]
    rows = [{"name": p.name + (" (default)" if p.name == DEFAULT_PROFILE else ""), "description": p.description,
             "overrides": len(p.params)} for p in profiles]  # fmt: skip
    print(to_terminal(rows, [Column(k) for k in ("name", "description", "overrides")]))
    for p in profiles:
        print(f"\n{p.name}:" + ("" if p.params else " no overrides (the built-in AgentConfig)"))
        for k, v in p.params.items():
            print(f"  {k} = {v:.6g}" if isinstance(v, float) else f"  {k} = {v!r}")
    print("\nA profile can also be a TOML file: --profile my_robot.toml (format: sim/profiles.py).")
    return 0
