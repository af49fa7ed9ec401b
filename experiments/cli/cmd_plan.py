"""``iaco-dwa plan``: plan one path on a map file and print a small result table (optionally a PNG)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from experiments.cli.args import seed_arg
from experiments.io import check_writable, write_figure
from experiments.tables import Column, to_terminal
from iaco_dwa.errors import ParameterError
from iaco_dwa.plan import PLANNERS, get_planner

__all__ = ["parse_cell", "register", "run"]


def parse_cell(text: str, what: str) -> tuple[int, int]:
    """``"R,C"`` -> ``(R, C)``; :class:`ParameterError` naming ``what`` otherwise."""
    parts = [s.strip() for s in str(text).split(",")]
    try:
        if len(parts) != 2:
            raise ValueError
        return (int(parts[0]), int(parts[1]))
    except ValueError:
        raise ParameterError(f"--{what} must be ROW,COL (two whole numbers), got {text!r}") from None


def register(sub: Any) -> None:
    p = sub.add_parser("plan", help="plan a global path on a map file", description=__doc__)
    p.add_argument("--map", required=True, type=Path, help="MovingAI .map or 0/1 matrix file")
    p.add_argument("--start", required=True, help="start cell ROW,COL (row 0 at the top)")
    p.add_argument("--goal", required=True, help="goal cell ROW,COL")
    p.add_argument("--algo", default="iaco", choices=sorted(PLANNERS), help="planner (default iaco)")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the ant colonies (default 0)")
    p.add_argument("--resolution", type=float, default=1.0, help="cell side [m] (default 1)")
    p.add_argument("--png", type=Path, default=None, help="also draw the map and the path into this PNG")
    p.add_argument("--force", action="store_true", help="overwrite an existing --png")
    p.set_defaults(func=run, needs_mujoco=False)


def run(args: argparse.Namespace) -> int:
    from iaco_dwa.grid import load_map
    from iaco_dwa.metrics import max_turn_angle, min_clearance

    start = parse_cell(args.start, "start")
    goal = parse_cell(args.goal, "goal")
    if not (math.isfinite(args.resolution) and args.resolution > 0):
        raise ParameterError(f"--resolution must be a positive number of metres, got {args.resolution}")
    if args.png is not None:
        check_writable(args.png, args.force)
    grid = load_map(args.map, resolution=args.resolution)
    res = get_planner(args.algo)(grid, start, goal, rng=args.seed)
    row: dict[str, object] = {
        "planner": res.planner,
        "success": res.success,
        "length": res.length if res.success else None,
        "grid_length": res.grid_length if res.success else None,
        "turns": res.turns,
        "max_turn": math.degrees(max_turn_angle(res.waypoints)) if res.success else None,
        "clearance": min_clearance(grid, res.waypoints) if res.success else None,
        "iterations": res.iterations,
        "lost": res.lost_ants,
        "time": res.runtime_s,
    }
    cols = [
        Column("planner"),
        Column("success"),
        Column("length", "length [m]", ".4f"),
        Column("grid_length", "grid length [m]", ".4f"),
        Column("turns"),
        Column("max_turn", "max turn [deg]", ".1f"),
        Column("clearance", "clearance [m]", ".3f"),
        Column("iterations"),
        Column("lost", "lost ants"),
        Column("time", "time [s]", ".4f"),
    ]
    print(to_terminal([row], cols, title=f"{args.map}: {start} -> {goal}"))
    if not res.success:
        print(f"no path: {res.reason}")
    if args.png is not None:
        from experiments.plots import draw_grid, draw_path, new_axes

        fig, axes = new_axes()
        ax = axes[0, 0]
        draw_grid(ax, grid)
        if res.success:
            draw_path(ax, grid.cell_to_world(res.cells), label="grid path", color="0.5", lw=1.0, ls=":")
            draw_path(ax, res.waypoints, label=f"{res.planner} ({res.length:.2f} m)", color="tab:blue", lw=2)
            ax.legend(loc="best", fontsize=8)
        ax.plot(*grid.cell_to_world(start), "o", color="k")
        ax.plot(*grid.cell_to_world(goal), "*", color="k", ms=10)
        write_figure(args.png, fig)
        print(f"wrote {args.png}")
    return 0 if res.success else 1
