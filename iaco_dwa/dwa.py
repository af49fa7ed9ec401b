"""The dynamic window approach and its fuzzy improvement IDWA (paper section 3.2, Eqs (9)-(10)).

One control step of :class:`DWAPlanner` reads like the method:

1. the dynamic window: velocities reachable within one control period under the acceleration limits,
   intersected with the robot's velocity limits (Table 3);
2. the candidate set ``(v, w)`` sampled in the window at the resolutions of Table 3; with the angular
   correction of Eq (10) each candidate's ``w`` becomes ``(v / v_max) * w`` *before* the rollout, so what is
   scored is what is driven (DESIGN.md);
3. the rollout of every candidate at once over the horizon: exact constant-``(v, w)`` arcs of the unicycle;
4. admissibility: a candidate whose predicted disc (robot radius) touches an obstacle anywhere along its
   continuous arc over the horizon (exact point-to-arc distances, :meth:`Obstacles.arc_distance`; sampled
   every ``clearance_stride`` steps with a KD-tree only when an arc sweeps pi or more), or whose braking
   distance exceeds the checked free distance, is rejected, not scored;
5. the named critics of Eq (9): heading ``P``, clearance ``Dist``, velocity ``Vel``, each scoring all candidates
   in one call; ``delta`` is the classic DWA normalisation of each term over the admissible candidate set
   (each raw score divided by the sum over the set, as in the MATLAB DWA code the paper's Table 3 comes from;
   ``minmax`` is available as an option); total ``G = alpha*P + beta*Dist + gamma*Vel``; the best wins.

When no candidate is admissible the decision says so (``admissible=False``), stops (``v = 0``) and turns in
place towards the goal; it never loops or raises.

:class:`IDWA` is the controller the episode calls every tick: fixed weights (the DWA cases of Table 2),
fuzzy weights without Eq (10) (IDWA1) or fuzzy weights with Eq (10) (IDWA).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.spatial import cKDTree

from iaco_dwa._kernels import HAVE_NUMBA, arc_point_min
from iaco_dwa.errors import ParameterError
from iaco_dwa.fuzzy import FuzzyOutput, FuzzyWeights
from iaco_dwa.grid import GridMap

__all__ = [
    "IDWA",
    "BrakingPaths",
    "ClearanceCritic",
    "Critic",
    "CriticContext",
    "CriticScore",
    "DWADecision",
    "DWAParams",
    "DWAPlanner",
    "DWAWeights",
    "HeadingCritic",
    "IDWAStep",
    "MovingPoints",
    "Obstacles",
    "RobotState",
    "VelocityCritic",
    "braking_candidates",
    "dynamic_window",
    "moving_clearance",
    "rollout",
    "wrap_angle",
]

_STRAIGHT = 1e-6  # [rad/s] below this |w| a path is a segment (3 s at 0.5 m/s: < 1 um off the arc)


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to ``[-pi, pi)`` [rad]."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


# ---------------------------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class DWAParams:
    """Kinematic limits, resolutions and horizon of the dynamic window (Table 3 defaults).

    Angles are stored in radians; the defaults are Table 3's degrees converted.
    """

    v_max: float = 0.5  # [m/s] maximum linear speed
    v_min: float = 0.0  # [m/s] minimum linear speed (0: no reversing)
    accel_v: float = 0.2  # [m/s^2] linear acceleration limit v_a
    w_max: float = math.radians(20.0)  # [rad/s] maximum |angular speed| (20 deg/s)
    accel_w: float = math.radians(50.0)  # [rad/s^2] angular acceleration limit w_a (50 deg/s^2)
    v_resolution: float = 0.01  # [m/s] linear velocity resolution
    w_resolution: float = math.radians(1.0)  # [rad/s] angular velocity resolution (1 deg/s)
    dt: float = 0.1  # [s] time resolution: rollout step and control period of the window
    horizon: float = 3.0  # [s] forecast period
    robot_radius: float = 0.175  # [m] collision radius of the robot disc (QBot 2e: 0.35 m diameter)
    clearance_cap: float = 1.0  # [m] the Dist critic saturates at this clearance
    clearance_stride: int = 1  # [steps] sampled fallback only (sweeps >= pi): check every this many steps
    normalisation: str = "sum"  # delta of Eq (9): "sum" (score / sum over candidates) or "minmax"
    velocity_score: str = (
        "abs"  # Vel of Eq (9): "abs" (|v|) or "forward" (max(v, 0): reversing earns nothing)
    )
    moving_step: float = 0.05  # [s] time step of the check against moving obstacles (moving_clearance)
    # [s] the check against moving obstacles goes on this long past the horizon, the robot standing where its
    # path ended (0: off; not part of the paper): a path that ends in a walker's way is refused although the
    # walker gets there only after the horizon
    moving_rest: float = 0.0
    berth_speed: float = (
        0.1  # [m/s] MovingPoints.berth is kept only while a candidate that keeps it is this fast
    )

    def __post_init__(self) -> None:
        positive = ("v_max", "accel_v", "w_max", "accel_w", "v_resolution", "w_resolution", "dt", "horizon")
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(f"DWAParams.{name} must be a positive finite number, got {v!r}")
        for name in ("robot_radius", "clearance_cap", "moving_rest", "berth_speed"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"DWAParams.{name} must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.v_min) and -self.v_max <= self.v_min < self.v_max):
            raise ParameterError(f"DWAParams.v_min must lie in [-v_max, v_max), got {self.v_min!r}")
        if self.v_min > 0.0:
            # the robot starts at rest and must be able to stop: the velocity space must contain v = 0
            raise ParameterError(
                f"DWAParams.v_min must be <= 0 so the window contains v = 0 (stopping), got {self.v_min!r}"
            )
        if self.horizon < self.dt:
            raise ParameterError(f"DWAParams.horizon ({self.horizon} s) is shorter than dt ({self.dt} s)")
        if not (isinstance(self.clearance_stride, int) and self.clearance_stride >= 1):
            raise ParameterError(
                f"DWAParams.clearance_stride must be an int >= 1, got {self.clearance_stride!r}"
            )
        if self.velocity_score not in ("abs", "forward"):
            raise ParameterError(
                f"DWAParams.velocity_score must be 'abs' or 'forward', got {self.velocity_score!r}"
            )
        if not (
            isinstance(self.moving_step, int | float)
            and math.isfinite(self.moving_step)
            and self.moving_step > 0
        ):
            raise ParameterError(
                f"DWAParams.moving_step must be a positive finite number, got {self.moving_step!r}"
            )
        if self.normalisation not in ("sum", "minmax"):
            raise ParameterError(
                f"DWAParams.normalisation must be 'sum' or 'minmax', got {self.normalisation!r}"
            )

    @property
    def steps(self) -> int:
        """Number of rollout steps T = round(horizon / dt)."""
        return max(1, round(self.horizon / self.dt))


@dataclass(frozen=True)
class DWAWeights:
    """Weights of Eq (9): heading ``alpha``, clearance ``beta``, velocity ``gamma`` (dimensionless, >= 0)."""

    alpha: float
    beta: float
    gamma: float

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"DWAWeights.{name} must be a finite number >= 0, got {v!r}")


@dataclass(frozen=True)
class RobotState:
    """Pose and velocity of the robot (world frame).

    Attributes:
        x, y: Position [m].
        yaw: Heading [rad], counter-clockwise from +x.
        v: Linear speed [m/s].
        w: Angular speed [rad/s], counter-clockwise positive.
    """

    x: float
    y: float
    yaw: float
    v: float = 0.0
    w: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw", "v", "w"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(f"RobotState.{name} must be finite, got {getattr(self, name)!r}")

    def as_array(self) -> np.ndarray:
        """``(5,)`` ``[x, y, yaw, v, w]``."""
        return np.array([self.x, self.y, self.yaw, self.v, self.w])


# ---------------------------------------------------------------------------------------------- obstacles
@dataclass(frozen=True, eq=False)
class Obstacles:
    """Obstacles as discs around points in the world frame, with a KD-tree for clearance queries.

    Range-scan points are discs of radius 0; pillars are points with a radius; a grid becomes the centres of its
    boundary cells, each covered by a disc of radius ``res/sqrt(2)`` (conservative: it contains the square).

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
        object.__setattr__(self, "_tree", cKDTree(pts) if len(pts) else None)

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
        if self._tree is None:
            return np.full(shape, math.inf)
        d, _ = self._tree.query(q.reshape(-1, 2), k=1, distance_upper_bound=upper_bound + self.radius)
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
        n = v.size
        out = np.full(v.shape, math.inf)
        if self._tree is None or n == 0:
            return out
        s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
        curved, rad, cx, cy, ex, ey = geo
        # Broad phase: an arc sweeping less than pi lies in the triangle of its ends and the crossing of its end
        # tangents, at rad * tan(sweep / 2) along the start heading; only points within ``limit`` (plus the
        # obstacle radius) of the box around all these triangles can matter.
        tl = np.where(curved, rad * np.tan(0.5 * w * duration), 0.0)
        xs = np.concatenate(([0.0], ex, tl * c0))
        ys = np.concatenate(([0.0], ey, tl * s0))
        m = limit + self.radius
        lo_x, hi_x, lo_y, hi_y = xs.min() - m, xs.max() + m, ys.min() - m, ys.max() + m
        if len(self.points) > 4096:
            reach = math.hypot(max(-lo_x, hi_x), max(-lo_y, hi_y))
            near = np.sort(np.asarray(self._tree.query_ball_point((state.x, state.y), reach), dtype=np.intp))
            rel = self.points[near] - (state.x, state.y)
        else:
            rel = self.points - (state.x, state.y)
        inside = (rel[:, 0] >= lo_x) & (rel[:, 0] <= hi_x) & (rel[:, 1] >= lo_y) & (rel[:, 1] <= hi_y)
        q = rel[inside]
        if len(q) == 0:
            return out
        if HAVE_NUMBA:
            # the same distances by a compiled loop over candidates x points (no per-call numpy overhead)
            sg_ = np.where(w < 0, -1.0, 1.0)
            sgn_v = np.sign(v)
            res = np.empty(n)
            arc_point_min(curved, rad, cx, cy, ex, ey, sg_, sgn_v * c0, sgn_v * s0, np.abs(v) * duration,
                          np.ascontiguousarray(q), res)  # fmt: skip
            return res - self.radius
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
        g = lin.reshape(5 * n, 4).astype(np.float32) @ qa  # (5N, M)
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
        return np.minimum(d, d_start) - self.radius

    def nearest_distance(self, x: float, y: float) -> float:
        """Distance [m] from one world point to the nearest obstacle surface (``inf`` if there is none)."""
        return float(self.distance(np.array([x, y]))[()])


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
            (default 0): a preference, not a limit (see :meth:`DWAPlanner.plan`).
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


def moving_clearance(
    state: RobotState,
    v: np.ndarray,
    w: np.ndarray,
    params: DWAParams,
    moving: MovingPoints,
    braking: BrakingPaths | None = None,
    with_berth: bool = False,
) -> tuple[np.ndarray, ...]:
    """Clearance of each candidate path against obstacles moving at constant velocity.

    The robot follows the exact arc of :func:`rollout` (or, for the braking paths of ``braking``, the same
    circle with the braking timing), obstacle point ``k`` the line ``p_k + t u_k``; both are
    sampled every ``h = params.moving_step`` over ``[0, horizon]`` (``t = 0`` included). Between two samples
    ``d_j``, ``d_{j+1}`` of their distance the relative position moves at most ``S h`` with
    ``S = |v| + |u_k|`` (``|v|``: the path's top speed; ``|u_k|`` is 0 in intervals after it stopped), so by
    the triangle inequality the distance over the interval is at least ``(d_j + d_{j+1} - S h) / 2``: the
    result is a lower bound of the true continuous clearance (never optimistic; at most ``S h / 2``
    pessimistic, 2.5 cm at 0.5 + 0.5 m/s and h = 0.05 s, and exact when the distance changes at the full
    rate ``S``, as head-on).

    Args:
        state: Start pose.
        v, w: ``(N,)`` commands [m/s], [rad/s].
        params: ``horizon``, ``moving_step``, ``accel_v`` and ``robot_radius``.
        moving: The moving obstacles (each stops at its ``stop_after``, or turns back with ``turn_back``).
        braking: Which candidates are braking paths (:func:`braking_candidates`): path ``i`` brakes from
            ``b`` at ``a = accel_v``, then backs off to ``reverse_to``; its arc length at ``t`` is
            ``b t' - a t'^2 / 2`` (``t' = min(t, b / a)``) less what it backed off since the stop, on the
            circle of curvature ``w / v``.
        with_berth: Also return the clearance less each point's ``moving.berth``.

    Returns:
        ``(clearance, first_contact)``, each ``(N,)``: the smallest robot-surface-to-disc-surface distance
        bound [m] (``inf`` without moving obstacles), and the start time [s] of the first interval whose bound
        reaches 0 (``inf``: no contact within the horizon); with ``with_berth``, a third ``(N,)``: the
        smallest of those bounds less the point's berth.
    """
    v = np.asarray(v, dtype=float)
    w = np.asarray(w, dtype=float)
    n = v.size
    if not len(moving) or n == 0:
        none = np.full(n, math.inf)
        return (none, none.copy(), none.copy()) if with_berth else (none, none.copy())
    horizon = params.steps * params.dt
    k = max(1, math.ceil(horizon / params.moving_step - 1e-9))
    h = horizon / k
    k_rest = math.ceil(params.moving_rest / h - 1e-9) if params.moving_rest > 0 else 0
    t = h * np.arange(k + 1)  # (K+1,)
    robot = _arcs(state, v, w, t)[..., :2]  # (N, K+1, 2)
    vmax = np.abs(v)
    if braking is not None and np.isfinite(braking.brake_from).any():
        br = np.isfinite(braking.brake_from)
        b, vr = braking.brake_from[br, None], braking.reverse_to[br, None]
        a = params.accel_v
        ts = np.minimum(t[None, :], b / a)
        arc_len = b * ts - 0.5 * a * ts * ts - _reverse_length(t[None, :] - b / a, vr, a)
        vb = np.where(np.abs(v[br]) > 1e-12, v[br], 1e-12)
        robot[br] = _arcs_at(state, np.ones(int(br.sum())), w[br] / vb, arc_len)[..., :2]
        vmax = vmax.copy()
        vmax[br] = np.maximum(b[:, 0], vr[:, 0])
    robot_speed = np.repeat(vmax[:, None], k, axis=1)  # (N, K) the path's top speed in each interval
    gap = _moving_gaps(
        robot, robot_speed, t, h, moving, params.robot_radius, np.ones(len(moving), dtype=bool)
    )
    clearance = gap.min(axis=(1, 2))
    hit = np.asarray(np.asarray(gap <= 0.0).any(axis=1))  # (N, K)
    by_point = gap.min(axis=2) if with_berth else None  # (N, M)
    rest = np.asarray(moving.rest_check, dtype=bool)
    if k_rest and rest.any():
        # past the horizon the robot stands where its path ended while the obstacles go on
        t = h * np.arange(k + k_rest + 1)
        g_r = _moving_gaps(robot[:, -1:], np.zeros((n, k_rest)), t[k:], h, moving, params.robot_radius, rest)
        clearance = np.minimum(clearance, g_r.min(axis=(1, 2)))
        hit = np.concatenate([hit, np.asarray(np.asarray(g_r <= 0.0).any(axis=1))], axis=1)
        if by_point is not None:
            by_point[:, rest] = np.minimum(by_point[:, rest], g_r.min(axis=2))
    first = np.where(hit.any(axis=1), t[np.argmax(hit, axis=1)], math.inf)
    if by_point is not None:
        return clearance, first, (by_point - np.asarray(moving.berth)[None, :]).min(axis=1)
    return clearance, first


def _moving_gaps(
    robot: np.ndarray,
    robot_speed: np.ndarray,
    t: np.ndarray,
    h: float,
    moving: MovingPoints,
    robot_radius: float,
    which: np.ndarray,
) -> np.ndarray:
    """``(N, M', K)`` lower bound of the gap [m] between robot and each chosen point (``which``, ``(M,)`` bool)
    over the ``K`` intervals of the times ``t`` ``(K+1,)`` [s]; ``robot`` ``(N, K+1, 2)`` (or ``(N, 1, 2)``: it
    stands) and ``robot_speed`` ``(N, K)`` its top speed in each interval (see :func:`moving_clearance`)."""
    pts, vel = moving.points[which], moving.velocities[which]
    stop = np.asarray(moving.stop_after, dtype=float)[which, None]
    back = np.asarray(moving.turn_back, dtype=bool)[which, None]
    # (M', K+1) signed travel time: forward until stop_after, then standing, or walking back with turn_back
    tm = np.minimum(t[None, :], stop) - np.where(back, np.maximum(t[None, :] - stop, 0.0), 0.0)
    obs = pts[:, None, :] + vel[:, None, :] * tm[..., None]  # (M', K+1, 2)
    d = np.hypot(robot[:, None, :, 0] - obs[None, :, :, 0], robot[:, None, :, 1] - obs[None, :, :, 1])
    # (M', K) obstacle speed in each interval: 0 once it stands still at stop_after
    standing = ~back & (t[None, :-1] >= stop - 1e-12)
    u_speed = np.where(standing, 0.0, np.hypot(*vel.T)[:, None])
    speed = robot_speed[:, None, :] + u_speed[None]  # (N, M', K)
    low = 0.5 * (d[..., :-1] + d[..., 1:] - speed * h)  # (N, M', K)
    low = np.minimum(low, np.minimum(d[..., :-1], d[..., 1:]))  # never above a sampled distance
    return np.asarray(low - robot_radius - moving.radius)


# ---------------------------------------------------------------------------------------------- window, rollout
def dynamic_window(state: RobotState, params: DWAParams) -> tuple[float, float, float, float]:
    """The dynamic window ``(v_lo, v_hi, w_lo, w_hi)`` [m/s, rad/s].

    Velocities reachable within one period ``dt`` under ``accel_v``/``accel_w``, intersected with
    ``[v_min, v_max]`` x ``[-w_max, w_max]``. A current velocity outside the limits gives the nearest limit.
    """
    p = params
    v_lo = max(p.v_min, state.v - p.accel_v * p.dt)
    v_hi = min(p.v_max, state.v + p.accel_v * p.dt)
    w_lo = max(-p.w_max, state.w - p.accel_w * p.dt)
    w_hi = min(p.w_max, state.w + p.accel_w * p.dt)
    if v_lo > v_hi:
        v_lo = v_hi = p.v_max if state.v > p.v_max else p.v_min
    if w_lo > w_hi:
        w_lo = w_hi = p.w_max if state.w > p.w_max else -p.w_max
    return v_lo, v_hi, w_lo, w_hi


def _samples(lo: float, hi: float, res: float) -> np.ndarray:
    """``lo, lo + res, ...`` up to ``hi`` (and ``hi`` itself when the grid misses it by more than 1e-9)."""
    n = int(math.floor((hi - lo) / res + 1e-9)) + 1
    s = lo + res * np.arange(n)
    if hi - s[-1] > 1e-9:
        s = np.append(s, hi)
    return s


def candidates(
    state: RobotState, params: DWAParams, angular_correction: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The candidate set ``(v, w)`` of the window, each ``(N,)``; with Eq (10) ``w`` is corrected.

    Eq (10): ``w' = (v / v_max) * w``, applied to every candidate before the rollout; ``w'`` is kept inside
    the window's angular range (the acceleration limit still holds for what is driven).
    """
    v_lo, v_hi, w_lo, w_hi = dynamic_window(state, params)
    vs = _samples(v_lo, v_hi, params.v_resolution)
    ws = _samples(w_lo, w_hi, params.w_resolution)
    v = np.repeat(vs, ws.size)
    w = np.tile(ws, vs.size)
    if angular_correction:
        w = np.clip(np.abs(v) / params.v_max * w, w_lo, w_hi)
    return v, w


def rollout(state: RobotState, v: np.ndarray, w: np.ndarray, params: DWAParams) -> np.ndarray:
    """Predicted poses of constant ``(v, w)`` commands: exact unicycle arcs.

    Args:
        state: Start pose (its velocity is not used: the command is applied at once, as in DWA).
        v, w: ``(N,)`` commands [m/s], [rad/s].
        params: ``dt`` and ``horizon`` give the ``T`` sample times ``dt, 2 dt, ..., T dt``.

    Returns:
        ``(N, T, 3)`` world ``(x, y, yaw)`` [m, m, rad] (yaw not wrapped).
    """
    return _arcs(state, v, w, params.dt * np.arange(1, params.steps + 1))


def _arc_geometry(state: RobotState, v: np.ndarray, w: np.ndarray, t: float) -> tuple[np.ndarray, ...]:
    """Arcs of constant ``(v, w)`` over ``[0, t]``, relative to the start position (the arcs of :func:`rollout`).

    Returns:
        ``(curved, rad, cx, cy, ex, ey)``, each ``(N,)``: True where ``|w|`` is not negligible, the signed
        turning radius ``v / w`` (0 on segments), the circle centre and the end point [m].
    """
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    curved = np.abs(w) >= _STRAIGHT
    rad = np.where(curved, v / np.where(curved, w, 1.0), 0.0)
    cx, cy = -rad * s0, rad * c0
    yaw = state.yaw + w * t
    ex = np.where(curved, cx + rad * np.sin(yaw), v * t * c0)
    ey = np.where(curved, cy - rad * np.cos(yaw), v * t * s0)
    return curved, rad, cx, cy, ex, ey


def _single_arc(state: RobotState, v: float, w: float, params: DWAParams) -> np.ndarray:
    """``(T, 3)`` poses of one constant ``(v, w)`` command: :func:`rollout` for a single candidate."""
    t = params.dt * np.arange(1, params.steps + 1)
    out = np.empty((t.size, 3))
    yaw = out[:, 2]
    np.multiply(t, w, out=yaw)
    yaw += state.yaw
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    if abs(w) < _STRAIGHT:
        out[:, 0] = state.x + v * c0 * t
        out[:, 1] = state.y + v * s0 * t
    else:
        k = v / w
        out[:, 0] = state.x + k * (np.sin(yaw) - s0)
        out[:, 1] = state.y - k * (np.cos(yaw) - c0)
    return out


def _arcs(state: RobotState, v: np.ndarray, w: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``(N, len(times), 3)`` poses of constant ``(v, w)`` arcs at ``times`` [s]."""
    v = np.asarray(v, dtype=float)[:, None]
    w = np.asarray(w, dtype=float)[:, None]
    t = np.asarray(times, dtype=float)[None, :]
    yaw = state.yaw + w * t
    straight = np.abs(w) < _STRAIGHT
    w_safe = np.where(straight, 1.0, w)  # same split as _arc_geometry
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    sy, cy = np.sin(yaw), np.cos(yaw)
    x = np.where(straight, state.x + v * t * c0, state.x + v / w_safe * (sy - s0))
    y = np.where(straight, state.y + v * t * s0, state.y - v / w_safe * (cy - c0))
    return np.stack([x, y, yaw], axis=-1)


def _arcs_at(state: RobotState, v: np.ndarray, w: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``(N, K, 3)`` poses of constant ``(v, w)`` arcs, candidate ``i`` at its own ``times[i]`` ``(N, K)`` [s]."""
    v = np.asarray(v, dtype=float)[:, None]
    w = np.asarray(w, dtype=float)[:, None]
    t = np.asarray(times, dtype=float)
    yaw = state.yaw + w * t
    straight = np.abs(w) < _STRAIGHT
    w_safe = np.where(straight, 1.0, w)
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    x = np.where(straight, state.x + v * t * c0, state.x + v / w_safe * (np.sin(yaw) - s0))
    y = np.where(straight, state.y + v * t * s0, state.y - v / w_safe * (np.cos(yaw) - c0))
    return np.stack([x, y, yaw], axis=-1)


@dataclass(frozen=True, eq=False)
class BrakingPaths:
    """Which candidates of a set are braking paths (:func:`braking_candidates`), and how they run.

    Attributes:
        brake_from: ``(N,)`` NaN for constant-``(v, w)`` paths, else the speed [m/s] the path brakes from.
        reverse_to: ``(N,)`` reversing speed [m/s] (``>= 0``) the path backs off at after stopping (0: it
            stays stopped).
        ahead: ``(N,)`` for a path that stops and then backs off, the arc length [m] it runs forwards first
            (its candidate ``(v, w)`` is the backward arc; the forward one is checked too); else NaN.
    """

    brake_from: np.ndarray
    reverse_to: np.ndarray
    ahead: np.ndarray


def braking_candidates(
    state: RobotState, params: DWAParams, v: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, BrakingPaths]:
    """Add braking paths to a candidate set (used with moving obstacles; not part of the paper).

    A constant-``(v, w)`` rollout cannot stop: moving fast, every candidate of the window keeps its speed for
    the whole horizon, and an obstacle crossing ahead leaves none admissible. A braking path starts at the
    robot's speed ``b = state.v > 0``, decelerates at ``accel_v`` to a stop and holds the curvature ``w / v``
    of one of the window's slowest candidates (``v = v_lo``). Its first command is that candidate's, and it runs
    along the same circle, so geometrically it *is* the constant arc ``(L / T, (w / v) L / T)`` with ``L`` the
    braking distance (within the horizon ``T``): the static clearance and the critics take it as that arc
    (exact), :func:`moving_clearance` with its true timing. With ``v_min < 0`` and a stop within the horizon,
    a second path per curvature stops and then backs off along the same circle (accelerating at ``accel_v``
    to ``|v_min|``); its ``(v, w)`` is the backward arc from the start to where it ends (what the critics
    score), and the forward arc of length ``L`` is checked for clearance as well.

    Returns:
        ``(v, w, cmd_v, cmd_w, braking)``: the arcs to check and the commands to send, each ``(N + B,)``, and
        which of them brake.
    """
    nan = np.full(v.shape, math.nan)
    v_lo = float(v.min()) if v.size else 0.0
    b = float(state.v)
    if not v.size or v_lo <= 0.0 or b <= 0.0:
        return v, w, v, w, BrakingPaths(nan, np.zeros(v.shape), nan)
    row = np.flatnonzero(v == v_lo)
    kappa = w[row] / v_lo  # [1/m]
    horizon = params.steps * params.dt
    a = params.accel_v
    t_stop = min(b / a, horizon)
    length = b * t_stop - 0.5 * a * t_stop * t_stop
    v_eq = np.full(row.size, length / horizon)
    vs, ws, cv, cw = [v, v_eq], [w, kappa * v_eq], [v, v[row]], [w, w[row]]
    bf, rt, ah = (
        [nan, np.full(row.size, b)],
        [np.zeros(v.shape), np.zeros(row.size)],
        [nan, np.full(row.size, math.nan)],
    )
    vr = -params.v_min
    if vr > 0 and b / a < horizon:
        back = _reverse_length(horizon - b / a, vr, a)  # [m] backed off after the stop
        end = length - back  # arc length at the horizon (negative: behind the start)
        if abs(end) > 1e-9:
            v_b = np.full(row.size, end / horizon)
            vs.append(v_b)
            ws.append(kappa * v_b)
            cv.append(v[row])
            cw.append(w[row])
            bf.append(np.full(row.size, b))
            rt.append(np.full(row.size, vr))
            ah.append(np.full(row.size, length))
    return (
        np.concatenate(vs), np.concatenate(ws), np.concatenate(cv), np.concatenate(cw),
        BrakingPaths(np.concatenate(bf), np.concatenate(rt), np.concatenate(ah)),
    )  # fmt: skip


def _reverse_length(tau: np.ndarray | float, vr: np.ndarray | float, a: float) -> np.ndarray:
    """Distance [m] backed off ``tau`` [s] after a stop, accelerating at ``a`` to the speed ``vr``."""
    tau = np.maximum(np.asarray(tau, dtype=float), 0.0)
    vr = np.asarray(vr, dtype=float)
    ramp = vr / a
    return np.asarray(0.5 * a * np.minimum(tau, ramp) ** 2 + vr * np.maximum(tau - ramp, 0.0))


# ---------------------------------------------------------------------------------------------- critics
@dataclass(frozen=True)
class CriticContext:
    """What every critic may read in one control step.

    Attributes:
        state: The robot now.
        goal: ``(2,)`` world goal [m].
        v, w: ``(N,)`` candidate commands (as driven) [m/s], [rad/s].
        end_poses: ``(N, 3)`` predicted ``(x, y, yaw)`` at the end of the horizon.
        clearance: ``(N,)`` smallest predicted clearance robot surface to obstacle surface [m] (``inf``: none).
        params: The planner's parameters.
        trajectories: ``(N, T, 3)`` predicted poses when they were rolled out (logging, sampled clearance).
    """

    state: RobotState
    goal: np.ndarray
    v: np.ndarray
    w: np.ndarray
    end_poses: np.ndarray
    clearance: np.ndarray
    params: DWAParams
    trajectories: np.ndarray | None = None


class Critic(Protocol):
    """A named scoring term of Eq (9): higher raw scores are better."""

    @property
    def name(self) -> str:
        """The critic's name in logs and breakdowns."""
        ...

    def score(self, ctx: CriticContext) -> np.ndarray:
        """``(N,)`` raw scores of every candidate."""
        ...


@dataclass(frozen=True)
class HeadingCritic:
    """``P(v, w)`` of Eq (9): ``pi - |angle|`` between the trajectory's end heading and the goal [rad].

    The angle is between the heading at the trajectory's end and the bearing of the goal seen from there, as in
    the classic DWA; aligned scores ``pi``, facing away scores 0.
    """

    name: str = "heading"

    def score(self, ctx: CriticContext) -> np.ndarray:
        end = ctx.end_poses
        bearing = np.arctan2(ctx.goal[1] - end[:, 1], ctx.goal[0] - end[:, 0])
        return math.pi - np.abs(wrap_angle(bearing - end[:, 2]))


@dataclass(frozen=True)
class ClearanceCritic:
    """``Dist(v, w)`` of Eq (9): smallest predicted clearance [m], saturated at ``params.clearance_cap``."""

    name: str = "dist"

    def score(self, ctx: CriticContext) -> np.ndarray:
        return np.minimum(ctx.clearance, ctx.params.clearance_cap)


@dataclass(frozen=True)
class VelocityCritic:
    """``Vel(v, w)`` of Eq (9): the candidate's linear speed ``|v|`` [m/s].

    With ``params.velocity_score = "forward"`` it is ``max(v, 0)``: a window that reaches into reversing
    (``v_min < 0``) then offers backing off as a way out, never as progress.
    """

    name: str = "velocity"

    def score(self, ctx: CriticContext) -> np.ndarray:
        if ctx.params.velocity_score == "forward":
            return np.maximum(ctx.v, 0.0)
        return np.abs(ctx.v)


@dataclass(frozen=True)
class CriticScore:
    """One critic's breakdown over the candidate set.

    Attributes:
        name: The critic.
        weight: Its weight in Eq (9).
        raw: ``(N,)`` raw scores (NaN for rejected candidates).
        normalised: ``(N,)`` scores after ``delta`` (0 for rejected candidates).
    """

    name: str
    weight: float
    raw: np.ndarray
    normalised: np.ndarray


@dataclass(frozen=True)
class DWADecision:
    """The outcome of one control step.

    Attributes:
        v: Commanded linear speed [m/s].
        w: Commanded angular speed [rad/s] (after Eq (10) when it is on).
        admissible: False when no candidate was admissible (then ``v = 0`` and ``w`` turns in place).
        reason: ``"ok"`` or why nothing was admissible.
        trajectory: ``(T, 3)`` predicted poses of the command (world ``x, y, yaw``).
        candidates: ``(N, 2)`` candidate ``(v, w)`` as rolled out.
        admissible_mask: ``(N,)`` True for candidates that were scored.
        clearance: ``(N,)`` smallest predicted clearance of every candidate [m] (``inf``: no obstacle near).
        critics: Per-critic raw and normalised scores.
        total: ``(N,)`` Eq (9) totals, ``-inf`` for rejected candidates.
        chosen: Index of the chosen candidate, ``-1`` when nothing was admissible.
        trajectories: ``(N, T, 3)`` all candidate trajectories, or None unless asked for.
    """

    v: float
    w: float
    admissible: bool
    reason: str
    trajectory: np.ndarray
    candidates: np.ndarray
    admissible_mask: np.ndarray
    clearance: np.ndarray
    critics: tuple[CriticScore, ...]
    total: np.ndarray
    chosen: int
    trajectories: np.ndarray | None = None

    def critic(self, name: str) -> CriticScore:
        """The breakdown of the critic called ``name``."""
        for c in self.critics:
            if c.name == name:
                return c
        raise KeyError(name)


def _normalise(raw: np.ndarray, mask: np.ndarray, mode: str) -> np.ndarray:
    """``delta`` of Eq (9): every row of ``raw`` ``(K, N)`` over the admissible candidates (0 for the others)."""
    out = np.zeros_like(raw)
    if not mask.any():
        return out
    r = raw[:, mask]
    if mode == "sum":
        s = r.sum(axis=1, keepdims=True)
        out[:, mask] = np.divide(r, s, out=np.zeros_like(r), where=s > 0)
    else:
        lo, hi = r.min(axis=1, keepdims=True), r.max(axis=1, keepdims=True)
        out[:, mask] = np.divide(r - lo, hi - lo, out=np.zeros_like(r), where=hi > lo)
    return out


class DWAPlanner:
    """The dynamic window approach: window, candidates, rollout, admissibility, critics, choice."""

    def __init__(self, params: DWAParams | None = None) -> None:
        self.params = params or DWAParams()
        #: The three terms of Eq (9), in the order of the weights (alpha, beta, gamma).
        self.critics: tuple[Critic, Critic, Critic] = (HeadingCritic(), ClearanceCritic(), VelocityCritic())

    def plan(
        self,
        state: RobotState,
        goal_xy: Sequence[float] | np.ndarray,
        obstacles: Obstacles,
        weights: DWAWeights,
        angular_correction: bool = False,
        keep_trajectories: bool = False,
        moving: MovingPoints | None = None,
        v_cap: float = math.inf,
    ) -> DWADecision:
        """One control step; see the module docstring for the method.

        Args:
            state: The robot now (world frame).
            goal_xy: ``(2,)`` world goal [m].
            obstacles: What the robot knows of its surroundings.
            weights: ``alpha, beta, gamma`` of Eq (9).
            angular_correction: Apply Eq (10) to the candidates.
            keep_trajectories: Return every candidate's trajectory (for logs and plots).
            moving: Obstacles moving at constant velocity (not part of the paper): a candidate is admissible
                only if it also keeps clear of where they will be at every moment of the horizon
                (:func:`moving_clearance`), and its clearance is the smaller of the two. When then nothing
                is admissible, the planner evades instead of stopping: of the candidates clear of the still
                obstacles it drives the one whose first contact with a moving one comes latest (ties: the
                larger clearance), reported as ``admissible=False`` with reason ``"evade: ..."``.
            v_cap: A speed limit [m/s] for this tick (not part of the paper; e.g. near an occlusion):
                candidates whose command is faster than ``v_cap`` (or than the window's slowest, if that is
                faster: the robot brakes as hard as it can) are not admissible.

        Returns:
            The decision with its full breakdown. Deterministic: same inputs, same decision.
        """
        p = self.params
        goal = np.asarray(goal_xy, dtype=float).reshape(2)
        v, w = candidates(state, p, angular_correction)
        cmd_v, cmd_w, braking = v, w, None
        if moving is not None and len(moving):
            v, w, cmd_v, cmd_w, braking = braking_candidates(state, p, v, w)
        r = p.robot_radius
        traj = rollout(state, v, w, p) if keep_trajectories else None
        horizon = p.steps * p.dt
        geo = _arc_geometry(state, v, w, horizon)
        small = np.abs(w) * horizon < math.pi
        if small.all():
            # Exact clearance of the continuous arcs: no sampling error, cost independent of dt.
            clearance = obstacles._arc_distance(state, v, w, horizon, r + p.clearance_cap, geo) - r
            collision = clearance <= 0.0
        elif not small.any():
            traj = rollout(state, v, w, p) if traj is None else traj
            clearance, collision = self._sampled_clearance(traj, v, w, obstacles)
        else:
            # Mixed window (fast turns on a long horizon): exact arcs where they sweep less than pi, sampled
            # rollouts only for the others.
            clearance = np.empty(v.shape[0])
            collision = np.empty(v.shape[0], dtype=bool)
            geo_s = tuple(g[small] for g in geo)
            clearance[small] = (
                obstacles._arc_distance(state, v[small], w[small], horizon, r + p.clearance_cap, geo_s) - r
            )
            collision[small] = clearance[small] <= 0.0
            big = ~small
            tr_b = traj[big] if traj is not None else rollout(state, v[big], w[big], p)
            clearance[big], collision[big] = self._sampled_clearance(tr_b, v[big], w[big], obstacles)
        if braking is not None and np.isfinite(braking.ahead).any():
            # paths that stop and back off: their forward stretch too (the same circle)
            fw = np.flatnonzero(np.isfinite(braking.ahead))
            v_f = braking.ahead[fw] / horizon
            w_f = w[fw] / np.where(np.abs(v[fw]) > 1e-12, v[fw], 1e-12) * v_f
            wide = np.abs(w_f) * horizon >= math.pi  # (not with Eq (10)'s curvatures): dropped, not checked
            c_f = np.full(fw.size, -math.inf)
            c_f[~wide] = (
                obstacles.arc_distance(state, v_f[~wide], w_f[~wide], horizon, r + p.clearance_cap) - r
            )
            clearance[fw] = np.minimum(clearance[fw], c_f)
            collision[fw] |= c_f <= 0.0
        first_contact: np.ndarray | None = None
        berth_ok: np.ndarray | None = None
        static_ok = ~collision
        if moving is not None and len(moving):
            if (np.asarray(moving.berth) > 0).any():
                mc, first_contact, mb = moving_clearance(state, v, w, p, moving, braking, with_berth=True)
                berth_ok = mb > 0.0
            else:
                mc, first_contact = moving_clearance(state, v, w, p, moving, braking)
            clearance = np.minimum(clearance, mc)
            collision = collision | (mc <= 0.0)
        # Fox et al.'s braking condition: the robot must be able to stop within the checked free distance.
        # v^2 / (2 a) > |v| T  <=>  |v| > 2 a T
        brake = np.abs(v) > 2.0 * p.accel_v * horizon
        # paths that stop and back off are ways out (evasion below), not ways to drive: with them a robot
        # creeping at a carton could always promise to back off later
        retreat = np.isfinite(braking.ahead) if braking is not None else np.zeros(v.shape, dtype=bool)
        mask = ~(collision | brake | retreat)
        if math.isfinite(v_cap) and cmd_v.size:
            mask &= cmd_v <= max(v_cap, float(cmd_v.min())) + 1e-9
        if berth_ok is not None and (mask & berth_ok & (v >= p.berth_speed)).any():
            mask &= (
                berth_ok  # keep the berth while a candidate that keeps it also gets on (MovingPoints.berth)
            )
        end = np.stack([state.x + geo[4], state.y + geo[5], state.yaw + w * horizon], axis=1)
        ctx = CriticContext(state, goal, v, w, end, clearance, p, traj)
        wts = (weights.alpha, weights.beta, weights.gamma)
        raw = np.stack([critic.score(ctx) for critic in self.critics])  # (3, N)
        norm = _normalise(raw, mask, p.normalisation)
        total = np.asarray(wts) @ norm
        total[~mask] = -np.inf
        raw[:, ~mask] = np.nan
        scores = tuple(
            CriticScore(c.name, float(wt), raw[k], norm[k])
            for k, (c, wt) in enumerate(zip(self.critics, wts, strict=True))
        )
        cand = np.stack([v, w], axis=1)
        if mask.any():
            i = int(np.argmax(total))
            chosen = traj[i] if traj is not None else _single_arc(state, float(v[i]), float(w[i]), p)
            return DWADecision(
                float(cmd_v[i]),
                float(cmd_w[i]),
                True,
                "ok",
                chosen,
                cand,
                mask,
                clearance,
                scores,
                total,
                i,
                traj if keep_trajectories else None,
            )
        if first_contact is not None and (static_ok & ~brake).any():
            ok = static_ok & ~brake
            # contacts after the horizon (moving_rest) assumed the robot would stand still there; an evading
            # robot goes on evading, so they do not rank the ways out (they made head-on walkers worse)
            within = np.where(first_contact <= horizon + 1e-9, first_contact, math.inf)
            key = np.where(ok, within, -np.inf)
            best = np.flatnonzero(key == key.max())
            i = int(best[np.argmax(clearance[best])])
            return DWADecision(
                float(cmd_v[i]), float(cmd_w[i]), False,
                f"evade: every candidate meets a moving obstacle, the latest after {first_contact[i]:.2f} s",
                _single_arc(state, float(v[i]), float(w[i]), p), cand, mask, clearance, scores, total, i,
                traj if keep_trajectories else None,
            )  # fmt: skip
        w_rot = self._rotate_in_place(state, goal)
        stop = _single_arc(state, 0.0, w_rot, p)
        reason = "no admissible candidate (all collide or cannot brake): stop and turn in place"
        return DWADecision(
            0.0,
            w_rot,
            False,
            reason,
            stop,
            cand,
            mask,
            clearance,
            scores,
            total,
            -1,
            traj if keep_trajectories else None,
        )

    def _sampled_clearance(
        self, traj: np.ndarray, v: np.ndarray, w: np.ndarray, obstacles: Obstacles
    ) -> tuple[np.ndarray, np.ndarray]:
        """Clearance at every ``clearance_stride``-th rollout sample (KD-tree), for sweeps of pi or more."""
        p = self.params
        r = p.robot_radius
        pts = traj[:, p.clearance_stride - 1 :: p.clearance_stride, :2]
        if p.clearance_stride > 1 and (p.steps % p.clearance_stride):
            pts = np.concatenate([pts, traj[:, -1:, :2]], axis=1)
        clearance = obstacles.distance(pts, upper_bound=r + p.clearance_cap).min(axis=1) - r
        # Between two checked samples the path can come closer than both: a chord of length L dips up to
        # L^2 / (8 r) towards a point at distance r, and the arc of radius |v / w| bulges up to its sagitta
        # L |w| h / 8 (h = sample spacing in time) off the chord. Require that much more, so the whole swept path
        # stays out of every obstacle disc.
        h = p.dt * p.clearance_stride
        chord = np.abs(v) * h
        margin = chord * chord / (8.0 * max(r, 1e-3)) + chord * np.abs(w) * h / 8.0
        return clearance, clearance <= margin

    def _rotate_in_place(self, state: RobotState, goal: np.ndarray) -> float:
        """Turn towards the goal (counter-clockwise when it is straight ahead or behind), within the window."""
        p = self.params
        err = float(wrap_angle(math.atan2(goal[1] - state.y, goal[0] - state.x) - state.yaw))
        sign = -1.0 if err < 0 else 1.0
        _, _, w_lo, w_hi = dynamic_window(state, p)
        w = min(max(sign * p.w_max, w_lo), w_hi)
        if abs(w) < p.w_resolution:  # the window still carries an opposite turn: at least start turning
            w = sign * min(p.w_max, p.accel_w * p.dt)
        return w


# ---------------------------------------------------------------------------------------------- IDWA
@dataclass(frozen=True)
class IDWAStep:
    """One tick of :class:`IDWA`.

    Attributes:
        decision: The planner's decision (``decision.v``, ``decision.w`` are the command).
        weights: The weights used.
        fuzzy: The fuzzy controllers' outputs, None with fixed weights.
        gd: Distance to the goal [m].
        hd: Absolute heading error to the goal [rad].
        od: Clearance to the nearest obstacle, robot surface to obstacle surface [m] (``inf``: none).
    """

    decision: DWADecision
    weights: DWAWeights
    fuzzy: FuzzyOutput | None
    gd: float
    hd: float
    od: float


class IDWA:
    """The local controller of the paper: DWA with fixed weights, IDWA1 (fuzzy) or IDWA (fuzzy + Eq (10)).

    Args:
        params: Kinematic limits (Table 3).
        fuzzy: The fuzzy weight controllers (used unless ``fixed_weights`` is given).
        fixed_weights: Constant weights (Table 2's DWA cases); disables the fuzzy controllers.
        angular_correction: Apply Eq (10).
    """

    def __init__(
        self,
        params: DWAParams | None = None,
        fuzzy: FuzzyWeights | None = None,
        fixed_weights: DWAWeights | None = None,
        angular_correction: bool = True,
    ) -> None:
        self.params = params or DWAParams()
        self.planner = DWAPlanner(self.params)
        self.fuzzy = fuzzy or FuzzyWeights()
        self.fixed_weights = fixed_weights
        self.angular_correction = angular_correction

    @classmethod
    def dwa(cls, weights: DWAWeights, params: DWAParams | None = None) -> IDWA:
        """Classic DWA with constant weights and no Eq (10)."""
        return cls(params, fixed_weights=weights, angular_correction=False)

    @classmethod
    def idwa1(cls, params: DWAParams | None = None, fuzzy: FuzzyWeights | None = None) -> IDWA:
        """Fuzzy weights without the angular correction (the paper's IDWA1)."""
        return cls(params, fuzzy, angular_correction=False)

    def command(
        self,
        state: RobotState,
        goal_xy: Sequence[float] | np.ndarray,
        obstacles: Obstacles,
        keep_trajectories: bool = False,
        goal_distance: float | None = None,
        moving: MovingPoints | None = None,
        v_cap: float = math.inf,
    ) -> IDWAStep:
        """The command for this tick: fuzzy inputs, weights, one DWA step.

        Args:
            state: The robot's state.
            goal_xy: The target the DWA heads for (in the hybrid: the current sub-goal).
            obstacles: What the robot knows of its surroundings.
            keep_trajectories: Keep every candidate's trajectory in the decision (for logs).
            goal_distance: The fuzzy input Gd [m]; default the straight distance to ``goal_xy``. The hybrid
                passes the remaining path length to the final goal, so that the robot does not slow down as
                for a target at every intermediate sub-goal (section 3.2.1's phase 3 is about the target).
            moving: Obstacles moving at constant velocity (see :meth:`DWAPlanner.plan`); they count for the
                fuzzy input Od too.
            v_cap: Speed limit [m/s] for this tick (see :meth:`DWAPlanner.plan`).
        """
        gx, gy = float(goal_xy[0]), float(goal_xy[1])
        gd = math.hypot(gx - state.x, gy - state.y) if goal_distance is None else float(goal_distance)
        hd = abs(float(wrap_angle(math.atan2(gy - state.y, gx - state.x) - state.yaw))) if gd > 0 else 0.0
        near = obstacles.nearest_distance(state.x, state.y)
        if moving is not None:
            near = min(near, moving.nearest_distance(state.x, state.y))
        od = max(near - self.params.robot_radius, 0.0)
        fz: FuzzyOutput | None = None
        if self.fixed_weights is not None:
            weights = self.fixed_weights
        else:
            fz = self.fuzzy.evaluate(gd, hd, od)
            weights = DWAWeights(fz.alpha, fz.beta, fz.gamma)
        decision = self.planner.plan(
            state,
            (gx, gy),
            obstacles,
            weights,
            self.angular_correction,
            keep_trajectories=keep_trajectories,
            moving=moving,
            v_cap=v_cap,
        )
        return IDWAStep(decision, weights, fz, gd, hd, od)
