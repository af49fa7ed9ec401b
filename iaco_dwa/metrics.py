"""Path metrics: length, turns, turning angles and clearance of a polyline.

A path here is a polyline of world points ``(N, 2)`` [m] (or of grid cells, where said). Definitions:

* **Length**: the sum of segment lengths.
* **Turning angle** at an inner vertex: the absolute change of heading between the segment that arrives and the
  segment that leaves, in ``[0, pi]`` [rad]. Zero-length segments (repeated points) are skipped.
* **Turns**: inner vertices whose turning angle exceeds ``tol`` [rad] (default 1e-6: any heading change).
  A straight run of collinear grid cells therefore counts no turn; a 45 degree bend counts one.
* **Minimum clearance**: the exact distance between the polyline and the nearest occupied square
  (:meth:`GridMap.path_clearance`, map edges count as walls).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from iaco_dwa.grid import GridMap

__all__ = [
    "TURN_TOL",
    "count_turns",
    "grid_path_length",
    "key_cells",
    "max_turn_angle",
    "min_clearance",
    "path_length",
    "turning_angles",
]

TURN_TOL = 1e-6
"""Default tolerance [rad] below which a heading change is not a turn."""


def _points(points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.size == 0:
        return pts.reshape(0, 2)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"a path must be an (N, 2) array, got shape {pts.shape}")
    return pts


def path_length(points: np.ndarray | Sequence[Sequence[float]]) -> float:
    """Length of a polyline ``(N, 2)`` [same unit as the points]; 0 for fewer than two points."""
    pts = _points(points)
    if pts.shape[0] < 2:
        return 0.0
    d = np.diff(pts, axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


def grid_path_length(cells: np.ndarray | Sequence[Sequence[int]], resolution: float = 1.0) -> float:
    """Length [m] of a grid path ``(N, 2)`` of ``(row, col)`` cells joined centre to centre."""
    return path_length(np.asarray(cells, dtype=float)) * float(resolution)


def turning_angles(points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """Absolute heading change [rad] at every inner vertex, ``(K,)``, zero-length segments removed."""
    pts = _points(points)
    if pts.shape[0] < 3:
        return np.zeros(0)
    d = np.diff(pts, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 0.0]
    if d.shape[0] < 2:
        return np.zeros(0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    dh = np.diff(heading)
    return np.abs((dh + np.pi) % (2.0 * np.pi) - np.pi)


def count_turns(points: np.ndarray | Sequence[Sequence[float]], tol: float = TURN_TOL) -> int:
    """Number of heading changes larger than ``tol`` [rad] along a polyline."""
    return int(np.count_nonzero(turning_angles(points) > tol))


def max_turn_angle(points: np.ndarray | Sequence[Sequence[float]]) -> float:
    """Largest heading change [rad] along a polyline (0 for a straight line)."""
    a = turning_angles(points)
    return float(a.max()) if a.size else 0.0


def min_clearance(grid: GridMap, points: np.ndarray | Sequence[Sequence[float]]) -> float:
    """Exact smallest distance [m] between a world polyline and any occupied square of ``grid``."""
    return grid.path_clearance(_points(points))


def key_cells(cells: np.ndarray | Sequence[Sequence[int]]) -> np.ndarray:
    """The start, every cell where a grid path changes direction, and the goal, ``(M, 2)`` int.

    Collinear cells in between are dropped; the polyline through the result equals the grid path.
    """
    c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    if c.shape[0] <= 2:
        return c.copy()
    d = np.diff(c, axis=0)
    change = np.any(d[1:] != d[:-1], axis=1)
    keep = np.concatenate([[True], change, [True]])
    return c[keep]
