"""Shared drawing helpers (matplotlib, Agg backend): maps, paths, curves."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from iaco_dwa.grid import GridMap

__all__ = ["draw_grid", "draw_path", "fit_limits", "new_axes", "plt"]


def new_axes(ncols: int = 1, nrows: int = 1, size: float = 5.0) -> tuple[Any, Any]:
    """A figure with ``nrows x ncols`` axes of ``size`` inches."""
    fig, axes = plt.subplots(nrows, ncols, figsize=(size * ncols, size * nrows), squeeze=False)
    return fig, axes


def draw_grid(ax: Any, grid: GridMap, inflated: GridMap | None = None, inflation_label: str = "") -> None:
    """Occupied cells in dark grey (and the inflated margin in light grey), in world metres.

    The shades get legend entries (``obstacle``; ``inflation_label`` or ``inflated margin``), shown once the
    caller draws the legend.
    """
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
    ax.fill([], [], color=str(0.25), label="obstacle")
    if inflated is not None:
        ax.fill([], [], color=str(0.82), label=inflation_label or "inflated margin")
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


def fit_limits(ax: Any, extent: tuple[float, float, float, float], points: list[np.ndarray]) -> None:
    """Axis limits: the map's ``extent``, widened (with a small margin) to every point drawn outside it."""
    x0, x1, y0, y1 = extent
    pts = [np.asarray(p, dtype=float).reshape(-1, 2) for p in points if len(p)]
    if not pts:
        return
    allxy = np.concatenate(pts)
    lo = np.minimum(allxy.min(axis=0), (x0, y0))
    hi = np.maximum(allxy.max(axis=0), (x1, y1))
    if (lo < (x0, y0)).any() or (hi > (x1, y1)).any():
        pad = 0.02 * max(float((hi - lo).max()), 1.0)
        lo, hi = lo - pad, hi + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
