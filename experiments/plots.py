"""Shared drawing helpers (matplotlib, Agg backend): maps, paths, curves."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from iaco_dwa.grid import GridMap

__all__ = ["draw_grid", "draw_path", "new_axes", "plt"]


def new_axes(ncols: int = 1, nrows: int = 1, size: float = 5.0) -> tuple[Any, Any]:
    """A figure with ``nrows x ncols`` axes of ``size`` inches."""
    fig, axes = plt.subplots(nrows, ncols, figsize=(size * ncols, size * nrows), squeeze=False)
    return fig, axes


def draw_grid(ax: Any, grid: GridMap, inflated: GridMap | None = None) -> None:
    """Occupied cells in dark grey (and the inflated margin in light grey), in world metres."""
    x0, x1, y0, y1 = grid.extent
    if inflated is not None:
        ax.imshow(
            np.where(inflated.occupancy, 0.82, 1.0),
            cmap="gray",
            vmin=0,
            vmax=1,
            extent=(x0, x1, y0, y1),
            origin="upper",
            interpolation="nearest",
        )
    img = np.where(grid.occupancy, 0.25, 1.0)
    ax.imshow(
        np.ma.masked_where(~grid.occupancy, img) if inflated is not None else img,
        cmap="gray",
        vmin=0,
        vmax=1,
        extent=(x0, x1, y0, y1),
        origin="upper",
        interpolation="nearest",
    )
    if max(grid.shape) <= 40:
        ax.set_xticks(np.arange(x0, x1 + 1e-9, grid.resolution), minor=True)
        ax.set_yticks(np.arange(y0, y1 + 1e-9, grid.resolution), minor=True)
        ax.grid(which="minor", color="0.85", linewidth=0.4)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_path(ax: Any, xy: np.ndarray, label: str = "", **kw: Any) -> None:
    """A polyline of world points ``(N, 2)`` with its ends marked."""
    xy = np.asarray(xy, dtype=float)
    if xy.size == 0:
        return
    ax.plot(xy[:, 0], xy[:, 1], label=label, **kw)
