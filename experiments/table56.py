"""Tables 5 and 6 of the paper (sections 4.3 and 5), closed-loop in MuJoCo.

The paper compares IACO-DWA with ISSA and its references [25, 26] on a 20x20 grid (Table 5, start (0.5, 0.5),
goal (19.5, 16.5)) and on the QBot 2e among four cartons (Table 6). Those planners are not available; we
compare IACO-DWA with the baselines of this testbed on the same maps, each driven by the simulated QBot 2e:

* ``astar-dwa``: A* grid path reduced to key nodes, the same IDWA (a fusion of the kind of the references);
* ``iaco-pid``: the IACO path followed by a pure path follower (the paper's QBot step 3);
* ``dwa``: the IDWA alone, aimed at the goal.

Columns: driven path length, turns, smoothness, safety, reached, time. Definitions (in code,
:mod:`sim.episode`):

* turns: heading changes of more than 10 degrees along the driven path resampled every 0.1 m;
* smoothness: the largest angular acceleration |dw/dt| between control ticks [rad/s^2] and the total heading
  change per metre driven [rad/m] (lower is smoother); the paper's yes/no "smoothness" has no definition;
* safety: the smallest clearance between the robot's body and an obstacle [m], and whether it collided.

Our 20x20 map is the classic ACO map of Table 1 (the paper's is only drawn), and the carton room is our own
layout of four 0.5 x 0.5 x 1 m cartons (``models/scenes/carton_room.xml``): the lengths cannot match the
paper's, and the tables say so.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tqdm import tqdm

from experiments.figures import episode_figure, planner_style
from experiments.io import check_writable, write_figure, write_text
from experiments.plots import new_axes
from experiments.registry import register
from experiments.tables import Column, to_csv, to_markdown, to_terminal
from sim.scenarios import Scenario, get_scenario

__all__ = ["PAPER", "PLANNERS", "run_comparison"]

PLANNERS: tuple[str, ...] = ("iaco-dwa", "astar-dwa", "iaco-pid", "dwa")

#: The paper's rows: (algorithm, optimised path length [m], turns, smoothness, safety).
PAPER: dict[str, list[tuple[str, float, int, str, str]]] = {
    "table5": [
        ("ISSA", 25.9070, 6, "No", "No"),
        ("Reference [25]", 26.0660, 2, "Yes", "Yes"),
        ("Reference [26]", 26.7990, 5, "No", "No"),
        ("IACO-DWA", 25.5070, 2, "Yes", "Yes"),
    ],
    "table6": [
        ("ISSA", 3.508, 4, "No", "Yes"),
        ("Reference [25]", 3.539, 2, "Yes", "Yes"),
        ("Reference [26]", 3.570, 7, "No", "Yes"),
        ("IACO-DWA", 3.482, 2, "Yes", "Yes"),
    ],
}

COLUMNS = [
    Column("planner"),
    Column("outcome"),
    Column("path_length_m", "driven [m]", ".3f"),
    Column("plan_length_m", "plan [m]", ".3f"),
    Column("turns"),
    Column("max_angular_acceleration", "largest dw/dt [rad/s2]", ".2f"),
    Column("heading_change_per_m", "heading change [rad/m]", ".3f"),
    Column("min_clearance_m", "min clearance [m]", ".3f"),
    Column("collisions"),
    Column("time_s", "time [s]", ".1f"),
]
PAPER_COLUMNS = [
    Column("algorithm"),
    Column("length", "optimised path length [m]", ".4f"),
    Column("turns"),
    Column("smooth", "smoothness"),
    Column("safe", "safety"),
]
FILES = ("{name}.md", "{name}.csv", "{name}.png")


def run_comparison(scenario: Scenario, planners: tuple[str, ...] = PLANNERS, seed: int = 0) -> list[Any]:
    """One episode per planner on ``scenario``; returns the :class:`~sim.episode.EpisodeResult` list."""
    from sim.episode import run_episode

    out = []
    for p in tqdm(planners, desc=scenario.name, unit="episode"):
        out.append(run_episode(scenario, planner=p, seed=seed))
    return out


def _figure(scenario: Scenario, results: list[Any], title: str) -> Any:
    fig, axes = new_axes(ncols=3, size=5.0)
    runs = [(r.planner, r.trajectory[:, 1:3]) for r in results]
    plan = next((r.plan for r in results if r.planner == "iaco-dwa" and len(r.plan)), None)
    episode_figure(scenario.grid, runs, plan=plan, start=scenario.start, goal=scenario.goal, robot_radius=0.175,
                   title=title, ax=axes[0, 0])  # fmt: skip
    for k, r in enumerate(results):
        t = r.trajectory[:, 0]
        axes[0, 1].plot(t, r.trajectory[:, 4], label=r.planner, **planner_style(r.planner, k))
        axes[0, 2].plot(t, r.trajectory[:, 5], label=r.planner, **planner_style(r.planner, k))
    axes[0, 1].set(xlabel="t [s]", ylabel="v [m/s]", title="linear velocity (Figure 16a)")
    axes[0, 2].set(xlabel="t [s]", ylabel="w [rad/s]", title="angular velocity (Figure 16b)")
    for ax in axes[0, 1:]:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def _run(name: str, scenario_name: str, title: str, args: argparse.Namespace) -> int:
    out = Path(args.out) if args.out is not None else Path("runs") / name
    paths = [out / f.format(name=name) for f in FILES]
    for p in paths:
        check_writable(p, force=args.force)
    scenario = get_scenario(scenario_name).with_(profile="paper")  # the paper's IDWA as published
    results = run_comparison(scenario, seed=args.seed)
    rows = [r.summary() for r in results]
    print(
        to_terminal(rows, COLUMNS, title=f"\n{title} (ours, simulated QBot 2e in MuJoCo, seed {args.seed})")
    )
    paper = [
        dict(zip(("algorithm", "length", "turns", "smooth", "safe"), row, strict=True)) for row in PAPER[name]
    ]
    md = [
        f"# {title}\n",
        f"Scenario `{scenario.name}`: {scenario.description}. Start ({scenario.start[0]:g}, {scenario.start[1]:g}),"
        f" goal ({scenario.goal[0]:g}, {scenario.goal[1]:g}), goal tolerance {scenario.goal_tolerance:g} m,"
        f" seed {args.seed}. Command: `iaco-dwa experiment {name}`.\n",
        "## Ours (driven by the simulated QBot 2e)\n",
        to_markdown(rows, COLUMNS),
        "Smoothness: largest |dw/dt| between control ticks and the heading change per metre (lower is smoother).",
        " Safety: smallest body-to-obstacle clearance and the number of control ticks in contact.\n",
        "## The paper's\n",
        to_markdown(paper, PAPER_COLUMNS),
        "The paper's map and carton layout are only drawn in its figures; ours are our own"
        " (see `sim/scenarios.py`), so lengths are not comparable one to one. The paper's comparison planners"
        " (ISSA, references [25, 26]) are not available here; our baselines take their place.\n",
        f"![paths and velocities]({name}.png)\n",
    ]
    write_text(paths[0], "\n".join(md))
    write_text(paths[1], to_csv(rows, COLUMNS))
    write_figure(paths[2], _figure(scenario, results, title))
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return 0


@register(
    "table5", "Table 5: IACO-DWA and baselines driven on the 20x20 map, start (0.5, 0.5), goal (19.5, 16.5)"
)
def table5(args: argparse.Namespace) -> int:
    return _run("table5", "table5", "Table 5: the 20x20 map", args)


@register(
    "table6", "Table 6: IACO-DWA and baselines driven in the carton room (the paper's QBot 2e experiment)"
)
def table6(args: argparse.Namespace) -> int:
    return _run("table6", "carton_room", "Table 6: the carton room", args)
