"""Figures of episodes: the map, the global plan and the driven path."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from experiments.io import write_figure
from experiments.plots import draw_grid, new_axes
from iaco_dwa.grid import GridMap

__all__ = ["episode_figure", "save_episode_figure"]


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
    draw_grid(ax, grid, inflated)
    if plan is not None and len(plan) > 1:
        ax.plot(plan[:, 0], plan[:, 1], "--o", color="tab:blue", lw=1.2, ms=3, label="global plan")
    colours = ["tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown"]
    for k, (label, xy) in enumerate(runs):
        xy = np.asarray(xy, float)
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], "-", color=colours[k % len(colours)], lw=1.8, label=label)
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
