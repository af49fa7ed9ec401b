"""Figures of episodes: the map, the global plan and the driven path."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from experiments.io import write_figure
from experiments.plots import draw_grid, fit_limits, new_axes
from iaco_dwa.grid import GridMap

__all__ = ["PLANNER_STYLE", "episode_figure", "planner_style", "save_episode_figure"]

#: One look per planner in every figure (the paper's method drawn thickest, on top).
PLANNER_STYLE: dict[str, dict[str, Any]] = {
    "iaco-dwa": {"color": "tab:red", "lw": 2.4, "zorder": 5},
    "astar-dwa": {"color": "tab:green", "lw": 1.6, "ls": "--", "zorder": 4},
    "iaco-pid": {"color": "tab:orange", "lw": 1.4, "zorder": 3},
    "dwa": {"color": "tab:purple", "lw": 1.4, "zorder": 3},
    "dwa-table2": {"color": "tab:brown", "lw": 1.4, "zorder": 3},
}
_FALLBACK = ["tab:cyan", "tab:olive", "tab:pink", "tab:gray"]


def planner_style(label: str, k: int = 0) -> dict[str, Any]:
    """Line style of a planner (falls back to a colour cycle for other labels)."""
    name = label.split(":")[0].split(" (")[0].strip()  # "iaco-dwa: stuck", "iaco-dwa (seed 3)"
    return dict(PLANNER_STYLE.get(name, {"color": _FALLBACK[k % len(_FALLBACK)], "lw": 1.6}))


def episode_figure(
    grid: GridMap,
    runs: Sequence[tuple[str, np.ndarray]],
    plan: np.ndarray | None = None,
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    title: str = "",
    robot_radius: float | None = None,
    ax: Any = None,
) -> Any:
    """Draw the map with the plan (dashed) and driven paths ``(label, (N, 2))``; returns the figure."""
    fig = None
    if ax is None:
        x0, x1, y0, y1 = grid.extent
        aspect = (y1 - y0) / max(x1 - x0, 1e-9)
        fig, axes = new_axes(size=6.0)
        fig.set_size_inches(6.0, max(3.0, 6.0 * aspect))
        ax = axes[0, 0]
    inflated = grid.inflate(robot_radius) if robot_radius else None
    draw_grid(ax, grid, inflated, f"inflation (robot radius {robot_radius:g} m)" if robot_radius else "")
    if plan is not None and len(plan) > 1:
        ax.plot(
            plan[:, 0],
            plan[:, 1],
            ":o",
            color="tab:blue",
            lw=1.2,
            ms=4,
            label="global plan (key nodes)",
            zorder=6,
        )
    for k, (label, xy) in enumerate(runs):
        xy = np.asarray(xy, float)
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], label=label, **planner_style(label, k))
    fit_limits(ax, grid.extent, [np.asarray(xy, float) for _, xy in runs])  # a run off the map stays in view
    if start is not None:
        ax.plot(start[0], start[1], "o", color="red", ms=8, label="start")
    if goal is not None:
        ax.plot(goal[0], goal[1], "*", color="green", ms=13, label="goal")
    ax.legend(loc="best", fontsize=8, framealpha=0.85)
    if title:
        ax.set_title(title)
    return fig if fig is not None else ax.figure


def save_episode_figure(path: str | Path, *args: Any, **kw: Any) -> Path:
    """:func:`episode_figure` written atomically to ``path`` (PNG)."""
    return write_figure(path, episode_figure(*args, **kw))
