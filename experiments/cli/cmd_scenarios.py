"""``iaco-dwa scenarios``: the scenario registry."""

from __future__ import annotations

import argparse
from typing import Any

from experiments.tables import Column, to_terminal
from sim.planners import known_planners

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser("scenarios", help="list the registered scenarios")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sim.scenarios import SCENARIOS, get_scenario, scenario_names

    rows = []
    for name in scenario_names():
        s = get_scenario(name)
        x0, x1, y0, y1 = s.grid.extent
        rows.append(
            {
                "name": name,
                "size": f"{x1 - x0:g} x {y1 - y0:g} m",
                "cells": f"{s.grid.width}x{s.grid.height} @ {s.grid.resolution:g} m",
                "start": f"({s.start[0]:.2f}, {s.start[1]:.2f})",
                "goal": f"({s.goal[0]:.2f}, {s.goal[1]:.2f})",
                "limit": f"{s.time_limit:g} s",
                "planner": s.planner,
                "description": SCENARIOS[name][0],
            }
        )
    cols = [Column(k) for k in ("name", "size", "cells", "start", "goal", "limit", "planner", "description")]
    print(to_terminal(rows, cols))
    print(
        "\nA scenario can also be a TOML file: iaco-dwa run my_scenario.toml (format: sim/scenarios.py), or a "
        "BARN world: iaco-dwa run barn:ID."
    )
    print(
        f"Planners: {', '.join(known_planners())} (iaco-dwa planners), or your own as package.module:Name or "
        "path/to/file.py:Name."
    )
    return 0
