"""What the DWA knows of its surroundings: still obstacles as discs around points (:class:`Obstacles`, with
the exact distance from a point to a whole constant-``(v, w)`` arc) and points moving at constant velocity
(:class:`MovingPoints`, not part of the paper).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from iaco_dwa._dwa_kernels import nearest_sq
from iaco_dwa._kernels import HAVE_NUMBA, arc_clearance, arc_point_min
from iaco_dwa.dwa.params import RobotState
from iaco_dwa.dwa.trajectories import _arc_geometry
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap

if TYPE_CHECKING:  # scipy (0.3 s to import) only where a tree is built: most scenes never build one
    from scipy.spatial import cKDTree

__all__ = ["BRUTE_FORCE_POINTS", "MAX_POINTS", "MovingPoints", "Obstacles"]

#: Up to this many obstacle points the static arc clearance is one compiled call over all of them; with more, a
#: KD-tree picks the points near the arcs first (and the compiled DWA step, :mod:`iaco_dwa.dwa.fast`, declines).
MAX_POINTS = 4096

#: Up to this many points, :meth:`Obstacles.nearest_distance` searches them all rather than build a KD-tree
#: (building one for ~400 points costs ~85 us, the search ~9 us; both give the same distance).
BRUTE_FORCE_POINTS = 2048


@dataclass(frozen=True, eq=False)
class Obstacles:
    """Obstacles as discs around points in the world frame, with a KD-tree for clearance queries.

    Range-scan points are discs of radius 0; pillars are points with a radius; a grid becomes the centres of its
    boundary cells, each covered by a disc of radius ``res/sqrt(2)`` (conservative: it contains the square).

    The KD-tree is built on the first query that needs it (:meth:`tree`): a local planner that makes new
    obstacles from every scan mostly asks only :meth:`nearest_distance`, which a small set answers faster
    by brute force (the same number: the tree's distance is ``sqrt(dx*dx + dy*dy)`` too).

    Attributes:
        points: ``(N, 2)`` world ``(x, y)`` [m] (read-only copy).
        radius: Radius of every obstacle disc [m].
    """

    points: np.ndarray
    radius: float = 0.0
    _tree: cKDTree | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        pts = (
            np.array(self.points, dtype=float, copy=True).reshape(-1, 2)
            if np.size(self.points)
            else np.zeros((0, 2))
        )
        if not np.isfinite(pts).all():
            raise ParameterError("Obstacles: points must be finite")
        if not (math.isfinite(self.radius) and self.radius >= 0):
            raise ParameterError(f"Obstacles.radius must be finite and >= 0, got {self.radius!r}")
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)

    def tree(self) -> cKDTree | None:
        """The KD-tree of :attr:`points` (None when there are none), built on first use."""
        if self._tree is None and len(self.points):
            from scipy.spatial import cKDTree

            object.__setattr__(self, "_tree", cKDTree(self.points))
        return self._tree

    @classmethod
    def from_points(
        cls, points_world: np.ndarray | Sequence[Sequence[float]], radius: float = 0.0
    ) -> Obstacles:
        """Obstacle points ``(N, 2)`` in the world frame [m] (e.g. a range scan), each a disc of ``radius`` [m]."""
        pts = np.asarray(points_world, dtype=float)
        if pts.size and (pts.ndim != 2 or pts.shape[1] != 2):
            raise ParameterError(f"Obstacles.from_points: points must have shape (N, 2), got {pts.shape}")
        return cls(pts, radius)

    @classmethod
    def from_grid(cls, grid: GridMap, edges: bool = True) -> Obstacles:
        """The occupied cells of ``grid`` that border free space (and, with ``edges``, a wall ring around it)."""
        occ = np.asarray(grid.occupancy)
        pad = np.pad(occ, 1, constant_values=bool(edges))
        free = ~pad
        near_free = np.zeros_like(pad)
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                near_free |= np.roll(np.roll(free, dr, axis=0), dc, axis=1)
        boundary = pad & near_free
        boundary[0, :] &= edges
        boundary[-1, :] &= edges
        boundary[:, 0] &= edges
        boundary[:, -1] &= edges
        rr, cc = np.nonzero(boundary)
        pts = grid.cell_to_world(np.stack([rr - 1, cc - 1], axis=1)) if rr.size else np.zeros((0, 2))
        return cls(pts, grid.resolution / math.sqrt(2.0))

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def distance(self, xy: np.ndarray, upper_bound: float = math.inf) -> np.ndarray:
        """Distance [m] from world points ``(..., 2)`` to the nearest obstacle surface (``inf`` if none).

        Points farther than ``upper_bound`` [m] may be reported as ``inf`` (faster KD-tree search).
        """
        q = np.asarray(xy, dtype=float)
        shape = q.shape[:-1]
        tree = self.tree()
        if tree is None:
            return np.full(shape, math.inf)
        d, _ = tree.query(q.reshape(-1, 2), k=1, distance_upper_bound=upper_bound + self.radius)
        return (np.asarray(d) - self.radius).reshape(shape)

    def arc_distance(
        self, state: RobotState, v: np.ndarray, w: np.ndarray, duration: float, limit: float = math.inf
    ) -> np.ndarray:
        """Exact distance [m] from each constant-``(v, w)`` path over ``[0, duration]`` to the nearest obstacle surface.

        The path of a unicycle under constant ``(v, w)`` is a circular arc (a segment when ``w = 0``), so the
        distance from an obstacle point to the whole continuous path is closed-form: the distance to the circle
        when the point lies in the arc's angular wedge, else to the nearer end. Cost is candidates x nearby
        points, independent of the time resolution. Only points within ``limit`` of the box around all arcs are
        looked at: when none is, the result is ``inf`` (callers cap at ``limit`` anyway).

        Args:
            state: Start pose (world frame).
            v, w: ``(N,)`` commands [m/s], [rad/s]; every ``|w| * duration`` must stay below pi (one wedge).
            duration: Length of the path in time [s].
            limit: Distances beyond this need not be exact [m].

        Returns:
            ``(N,)`` distances; ``inf`` when no obstacle is within reach.
        """
        v = np.asarray(v, dtype=float)
        w = np.asarray(w, dtype=float)
        if np.any(np.abs(w) * duration >= math.pi):
            raise ParameterError("Obstacles.arc_distance: a sweep |w| * duration reaches pi (use distance())")
        return self._arc_distance(state, v, w, duration, limit, _arc_geometry(state, v, w, duration))

    def _arc_distance(
        self,
        state: RobotState,
        v: np.ndarray,
        w: np.ndarray,
        duration: float,
        limit: float,
        geo: tuple[np.ndarray, ...],
    ) -> np.ndarray:
        """:meth:`arc_distance` with the arcs' geometry ``geo`` (:func:`_arc_geometry`) already known."""
        n = v.size
        out = np.full(v.shape, math.inf)
        if not len(self.points) or n == 0:
            return out
        s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
        if HAVE_NUMBA and len(self.points) <= MAX_POINTS:
            # the broad phase and the distances in one compiled call (iaco_dwa._kernels.arc_clearance)
            curved, rad, cx, cy, ex, ey = geo
            arc_clearance(np.ascontiguousarray(self.points), float(state.x), float(state.y),
                          np.tan(0.5 * w * duration), limit + self.radius, c0, s0, curved, rad, cx, cy, ex, ey,
                          w, v, float(duration), float(self.radius), out)  # fmt: skip
            return out
        q = self._near_arcs(state, w, duration, limit, geo)
        if len(q) == 0:
            return out
        if HAVE_NUMBA:
            curved, rad, cx, cy, ex, ey = geo
            # the same distances by a compiled loop over candidates x points (no per-call numpy overhead)
            sg_ = np.where(w < 0, -1.0, 1.0)
            sgn_v = np.sign(v)
            res = np.empty(n)
            arc_point_min(curved, rad, cx, cy, ex, ey, sg_, sgn_v * c0, sgn_v * s0, np.abs(v) * duration,
                          np.ascontiguousarray(q), res)  # fmt: skip
            return res - self.radius
        return _arc_point_distance(q, v, w, duration, geo, s0, c0) - self.radius

    def _near_arcs(
        self, state: RobotState, w: np.ndarray, duration: float, limit: float, geo: tuple[np.ndarray, ...]
    ) -> np.ndarray:
        """``(M, 2)`` the obstacle points relative to the start [m] that can be within ``limit`` of an arc."""
        s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
        curved, rad, _, _, ex, ey = geo
        # Broad phase: an arc sweeping less than pi lies in the triangle of its ends and the crossing of its end
        # tangents, at rad * tan(sweep / 2) along the start heading; only points within ``limit`` (plus the
        # obstacle radius) of the box around all these triangles can matter.
        tl = np.where(curved, rad * np.tan(0.5 * w * duration), 0.0)
        xs = np.concatenate(([0.0], ex, tl * c0))
        ys = np.concatenate(([0.0], ey, tl * s0))
        m = limit + self.radius
        lo_x, hi_x, lo_y, hi_y = xs.min() - m, xs.max() + m, ys.min() - m, ys.max() + m
        if len(self.points) > MAX_POINTS:
            reach = math.hypot(max(-lo_x, hi_x), max(-lo_y, hi_y))
            tree = self.tree()
            assert tree is not None
            near = np.sort(np.asarray(tree.query_ball_point((state.x, state.y), reach), dtype=np.intp))
            rel = self.points[near] - (state.x, state.y)
        else:
            rel = self.points - (state.x, state.y)
        inside = (rel[:, 0] >= lo_x) & (rel[:, 0] <= hi_x) & (rel[:, 1] >= lo_y) & (rel[:, 1] <= hi_y)
        return np.compress(inside, rel, axis=0)  # rel[inside], at half the overhead

    def nearest_distance(self, x: float, y: float) -> float:
        """Distance [m] from one world point to the nearest obstacle surface (``inf`` if there is none).

        Without a KD-tree built yet, up to :data:`BRUTE_FORCE_POINTS` points are searched one by one: the
        same ``sqrt(dx*dx + dy*dy)`` as the tree's, without building it.
        """
        if self._tree is None and 0 < len(self.points) <= BRUTE_FORCE_POINTS:
            # the same smallest square by one compiled loop (iaco_dwa._dwa_kernels.nearest_sq, without the per-call
            # argument check: __post_init__ makes the points C-contiguous float64 (N, 2)); a NaN query gives
            # numpy's NaN (the points are finite, so only the query can make a square NaN: review s9 F5)
            if HAVE_NUMBA and x == x and y == y:
                return math.sqrt(nearest_sq.direct()(self.points, float(x), float(y))) - self.radius
            dx = self.points[:, 0] - x
            dy = self.points[:, 1] - y
            return float(np.sqrt((dx * dx + dy * dy).min())) - self.radius
        return float(self.distance(np.array([x, y]))[()])


def _arc_point_distance(
    q: np.ndarray,
    v: np.ndarray,
    w: np.ndarray,
    duration: float,
    geo: tuple[np.ndarray, ...],
    s0: float,
    c0: float,
) -> np.ndarray:
    """``(N,)`` distance [m] from the points ``q`` ``(M, 2)`` (relative to the start) to each whole arc of
    ``geo``, the path of the robot's centre (numpy; :func:`iaco_dwa._kernels.arc_point_min` is the compiled
    loop that computes the same)."""
    n = v.size
    curved, rad, cx, cy, ex, ey = geo
    qq = (q * q).sum(axis=1)  # (M,) |q|^2, q relative to the start
    d_start = math.sqrt(float(qq.min()))
    sg = np.where(w < 0, -1.0, 1.0)
    bx, by = ex - cx, ey - cy  # centre -> end
    # Every pairwise term is linear in (qx, qy, 1, |q|^2): one float32 matrix product gives, per candidate,
    #   wedge at the start  sg * ((s - c) x (q - c)) = sg * (q x c)              (>= 0 inside)
    #   wedge at the end    sg * ((q - c) x b) = sg * (q x b - c x b)            (>= 0 inside)
    #   num = |q - c|^2 - rad^2 = |q|^2 - 2 c.q    (no cancellation for huge radii)
    #   |q - e|^2 = |q|^2 - 2 e.q + |e|^2
    # float32 keeps the relative errors near 1e-7: about 1e-6 m at distances near the robot radius (the
    # expansion of |q - e|^2 blurs distances near 0, deep inside an obstacle, to ~0.5 mm: rejected anyway).
    #   |q - c|^2 = num + rad^2
    feats = np.stack([sg * cy, sg * cx, sg * by, sg * bx, sg * (cx * by - cy * bx), cx, cy, ex, ey])
    lin = np.empty((5, 4, n))
    lin[0, 0], lin[0, 1], lin[0, 2:] = feats[0], -feats[1], 0.0
    lin[1, 0], lin[1, 1], lin[1, 2], lin[1, 3] = feats[2], -feats[3], -feats[4], 0.0
    lin[2:, :2] = -2.0 * feats[[5, 6, 7, 8, 5, 6]].reshape(3, 2, n)
    lin[2, 2], lin[3, 2], lin[4, 2], lin[2:, 3] = 0.0, ex * ex + ey * ey, rad * rad, 1.0
    lin = lin.transpose(0, 2, 1)
    qa = np.empty((4, len(q)), dtype=np.float32)
    qa[0], qa[1], qa[2], qa[3] = q[:, 0], q[:, 1], 1.0, qq
    # summed term by term in one order on every CPU, not by BLAS (iaco_dwa.dots)
    l32 = lin.reshape(5 * n, 4).astype(np.float32)
    g = l32[:, 0, None] * qa[0] + l32[:, 1, None] * qa[1] + l32[:, 2, None] * qa[2] + l32[:, 3, None] * qa[3]
    w_in = (g[:n] >= 0.0) & (g[n : 2 * n] >= 0.0)
    ar = (np.abs(rad) + 1e-30).astype(np.float32)[:, None]
    # | |q - c| - |rad| | = |num| / (|q - c| + |rad|); the square drops the sign.
    d_arc = g[2 * n : 3 * n] / (np.sqrt(np.maximum(g[4 * n :], 0.0)) + ar)
    d_arc *= d_arc
    d = np.sqrt(np.maximum(np.where(w_in, d_arc, g[3 * n : 4 * n]).min(axis=1), 0.0)).astype(float)
    straight = ~curved
    if straight.any():
        ux, uy = np.sign(v[straight])[:, None] * c0, np.sign(v[straight])[:, None] * s0
        length = (np.abs(v[straight]) * duration)[:, None]
        qx, qy = q[:, 0][None, :], q[:, 1][None, :]
        t = np.clip(qx * ux + qy * uy, 0.0, length)
        d[straight] = np.sqrt((qx - t * ux) ** 2 + (qy - t * uy) ** 2).min(axis=1)
    return np.minimum(d, d_start)


@dataclass(frozen=True, eq=False)
class MovingPoints:
    """Obstacle points that move at constant velocity: the constant-velocity model of tracked scan clusters.

    Point ``k`` is at ``points[k] + t * velocities[k]`` at time ``t`` [s] from now, a disc of ``radius``.

    Attributes:
        points: ``(M, 2)`` world ``(x, y)`` now [m].
        velocities: ``(M, 2)`` world velocity [m/s].
        radius: Radius of every disc [m] (a margin for the velocity estimate's error).
        stop_after: ``(M,)`` time [s] after which each point stands still (``inf``: never; default), e.g.
            where its path meets a wall of the map.
        turn_back: ``(M,)`` bool: at ``stop_after`` the point turns back (velocity ``-velocities``) instead
            of standing still (default False).
        berth: ``(M,)`` extra distance [m] the robot should keep from each point on top of ``radius``
            (default 0): a preference, not a limit (see :class:`~iaco_dwa.dwa.moving.Berth`).
        rest_check: ``(M,)`` bool: which points :attr:`DWAParams.moving_rest` checks past the horizon
            (default all).
    """

    points: np.ndarray
    velocities: np.ndarray
    radius: float = 0.0
    stop_after: np.ndarray | None = None
    turn_back: np.ndarray | None = None
    berth: np.ndarray | None = None
    rest_check: np.ndarray | None = None

    def __post_init__(self) -> None:
        pts = np.array(self.points, dtype=float, copy=True).reshape(-1, 2)
        vel = np.array(self.velocities, dtype=float, copy=True).reshape(-1, 2)
        if pts.shape != vel.shape:
            raise ParameterError(f"MovingPoints: {len(pts)} points but {len(vel)} velocities")
        n = len(pts)
        self._per_point("stop_after", n, math.inf, "one time >= 0 [s]")
        self._per_point("turn_back", n, False, "one bool")
        self._per_point("berth", n, 0.0, "one finite distance >= 0 [m]")
        self._per_point("rest_check", n, True, "one bool")
        if not (np.isfinite(pts).all() and np.isfinite(vel).all()):
            raise ParameterError("MovingPoints: points and velocities must be finite")
        if not (math.isfinite(self.radius) and self.radius >= 0):
            raise ParameterError(f"MovingPoints.radius must be finite and >= 0, got {self.radius!r}")
        pts.setflags(write=False)
        vel.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "velocities", vel)

    def _per_point(self, name: str, n: int, default: float | bool, what: str) -> None:
        """Make field ``name`` a read-only ``(n,)`` array of ``default``'s type (``default`` everywhere when
        None); a float field must be >= 0, and finite unless its default is ``inf``."""
        value = getattr(self, name)
        dtype = bool if isinstance(default, bool) else float
        a: np.ndarray = np.full(n, default, dtype=dtype) if value is None else np.array(value, dtype=dtype)
        a = a.reshape(-1)
        ok = a.shape == (n,)
        if ok and dtype is float:
            ok = bool(
                not np.isnan(a).any() and (a >= 0).all() and (math.isinf(default) or np.isfinite(a).all())
            )
        if not ok:
            raise ParameterError(f"MovingPoints.{name} must hold {what} per point")
        a.setflags(write=False)
        object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def nearest_distance(self, x: float, y: float) -> float:
        """Distance [m] from one world point to the nearest disc surface now (``inf`` if there is none)."""
        if not len(self):
            return math.inf
        return float(np.hypot(self.points[:, 0] - x, self.points[:, 1] - y).min()) - self.radius
