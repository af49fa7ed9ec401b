"""Moving obstacles: upright cylinders on mocap bodies that follow scripted straight-line paths.

A scenario asks for them through the parameter group ``moving``::

    "moving.obstacles" = [[x0, y0, x1, y1, speed, radius, t0], ...]   # world [m], [m/s], [m], [s]
    "moving.pingpong" = true                                           # back and forth instead of once
    "moving.start_delay" = 4.0                                         # every t0 this much later [s]

Each obstacle stands at ``(x0, y0)`` until ``t0``, then moves towards ``(x1, y1)`` at ``speed``; it stops
there, or with ``pingpong`` turns back and forth for ever. A speed of 0 parks it at ``(x0, y0)``: an obstacle
the planning grid does not know (a blocked corridor).

Keyframed movers (``moving.keyframed``, :mod:`sim.keyframes`) follow time-stamped waypoints (Catmull-Rom
spline or linear, looping), as DynaBARN's obstacles do; they come after the scripted ones in every index
(bodies ``moving_k``, :func:`positions_at`, :attr:`MovingContact.obstacle`).

The cylinders are ordinary collision geoms of mocap bodies (group :data:`sim.scene.OBSTACLE_GROUP`), so the
robot touching one is a collision (:meth:`sim.robot.QBot.touching_obstacle`) and the range ring sees them.
Positions are set at control rate (10 Hz; at 0.5 m/s a step of 5 cm), before the physics steps of the tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from iaco_dwa.dots import vdot
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.limits import check_limits, limited
from sim.keyframes import KeyframedMover, keyframed_positions, parse_keyframed
from sim.robot import element_id, raw_mujoco
from sim.scene import OBSTACLE_GROUP
from sim.sensors import RangeRingParams, Scan

__all__ = [
    "MotionPredictor",
    "MovingContact",
    "MovingObstacles",
    "MovingParams",
    "corridor_grid",
    "moving_contact",
    "occluded_ends",
    "positions_at",
    "two_route_grid",
]

_RGBA = [0.85, 0.25, 0.2, 1.0]
#: At most this many moving obstacles: each is a mocap body moved every physics step and a cluster the
#: tracker follows; a hundred people fill any indoor scene the testbed builds.
MAX_MOVING = 100


@dataclass(frozen=True)
class MovingParams:
    """Moving obstacles of one episode (group ``moving``).

    Attributes:
        obstacles: One ``(x0, y0, x1, y1, speed, radius, t0)`` per obstacle: path ends world [m], speed [m/s],
            cylinder radius [m], start time [s].
        pingpong: Move back and forth between the ends instead of stopping at ``(x1, y1)``.
        height: Cylinder height [m].
        start_delay: Added to every scripted obstacle's ``t0`` [s]: the same scene with the walkers setting
            off later (``iaco-dwa run corridor_headon --set moving.start_delay=4``).
        keyframed: Movers on time-stamped waypoints (:class:`sim.keyframes.KeyframedMover`, or tables
            ``{waypoints = [[t s, x m, y m], ...], radius, loop, interpolation}``), after ``obstacles``.
    """

    obstacles: tuple[tuple[float, ...], ...] = ()  # [m, m, m, m, m/s, m, s]
    pingpong: bool = False
    height: float = limited(1.0, 0, 10, "m", "taller than any indoor ceiling", open_lo=True)  # [m]
    start_delay: float = limited(0.0, 0, 3600, "s", "an hour's wait is no scene")  # [s]
    keyframed: tuple[KeyframedMover, ...] = ()

    def __post_init__(self) -> None:
        if len(self.obstacles) > MAX_MOVING:
            raise ParameterError(
                f"MovingParams.obstacles: at most {MAX_MOVING} moving obstacles (each is a mocap body moved every "
                f"physics step), got {len(self.obstacles)}"
            )
        obs = tuple(tuple(float(v) for v in o) for o in self.obstacles)
        for k, o in enumerate(obs):
            if len(o) != 7 or not all(math.isfinite(v) for v in o):
                raise ParameterError(
                    f"MovingParams.obstacles[{k}] must be 7 finite numbers (x0, y0, x1, y1, speed, radius, t0), got {o!r}"
                )
            if o[4] < 0 or o[5] <= 0 or o[6] < 0:
                raise ParameterError(
                    f"MovingParams.obstacles[{k}]: speed and t0 must be >= 0 and radius > 0, got {o!r}"
                )
        if not (math.isfinite(self.height) and self.height > 0):
            raise ParameterError(f"MovingParams.height must be positive, got {self.height!r}")
        check_limits(self)
        object.__setattr__(self, "obstacles", obs)
        object.__setattr__(self, "keyframed", parse_keyframed(self.keyframed))

    @property
    def radii(self) -> np.ndarray:
        """``(K,)`` cylinder radii [m], scripted obstacles first, then the keyframed ones."""
        return np.array([o[5] for o in self.obstacles] + [k.radius for k in self.keyframed])

    @property
    def moving_indices(self) -> list[int]:
        """Indices of the obstacles that move (speed > 0, or keyframes that are not all one point)."""
        n = len(self.obstacles)
        scripted = [k for k, o in enumerate(self.obstacles) if o[4] > 0]
        return scripted + [n + j for j, m in enumerate(self.keyframed) if m.moves]


def positions_at(params: MovingParams, t: float) -> np.ndarray:
    """``(K, 2)`` world positions [m] of the obstacles at time ``t`` [s] (scripted, then keyframed)."""
    if params.keyframed:
        return np.concatenate([_scripted_at(params, t), keyframed_positions(params.keyframed, t)])
    return _scripted_at(params, t)


def _scripted_at(params: MovingParams, t: float) -> np.ndarray:
    """``(K, 2)`` world positions [m] of the scripted (straight-line) obstacles at time ``t`` [s]."""
    out = np.zeros((len(params.obstacles), 2))
    for k, (x0, y0, x1, y1, v, _, t0) in enumerate(params.obstacles):
        length = math.hypot(x1 - x0, y1 - y0)
        s = max(0.0, t - t0 - params.start_delay) * v
        if length <= 0:
            s = 0.0
        elif params.pingpong:
            s = s % (2 * length)
            s = s if s <= length else 2 * length - s
        else:
            s = min(s, length)
        f = s / length if length > 0 else 0.0
        out[k] = (x0 + f * (x1 - x0), y0 + f * (y1 - y0))
    return out


@dataclass
class MovingObstacles:
    """Adds the obstacles to the scene and moves them during the episode (an :class:`sim.faults.EpisodeHook`)."""

    params: MovingParams
    events: list[tuple[float, str, str]] = field(default_factory=list)

    def scan_params(self, ring: RangeRingParams) -> RangeRingParams:
        return ring

    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        """One mocap body with a cylinder per obstacle, at its start."""
        h = self.params.height
        for k, (x0, y0, _, _, _, r, _) in enumerate(self.params.obstacles):
            body = spec.worldbody.add_body(name=f"moving_{k}", mocap=True, pos=[x0, y0, h / 2 + 0.002])
            body.add_geom(
                name=f"obstacle_moving_{k}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[r, h / 2, 0.0],
                group=OBSTACLE_GROUP, rgba=_RGBA,
            )  # fmt: skip
        n = len(self.params.obstacles)
        for j, mv in enumerate(self.params.keyframed):
            x0, y0 = mv.position(0.0)
            body = spec.worldbody.add_body(name=f"moving_{n + j}", mocap=True, pos=[x0, y0, h / 2 + 0.002])
            body.add_geom(
                name=f"obstacle_moving_{n + j}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[mv.radius, h / 2, 0.0],
                group=OBSTACLE_GROUP, rgba=_RGBA,
            )  # fmt: skip

    def attach(self, physics: Any, task: Any) -> None:
        m = raw_mujoco(physics.model)
        self._d = raw_mujoco(physics.data)
        count = len(self.params.obstacles) + len(self.params.keyframed)
        ids = [element_id(m, mujoco.mjtObj.mjOBJ_BODY, f"moving_{k}") for k in range(count)]
        self._mocap = np.array([m.body_mocapid[b] for b in ids], dtype=np.int64)
        self._moving = np.zeros(len(ids), dtype=bool)
        self.events.clear()
        self.before_step(physics)

    def before_step(self, physics: Any) -> None:
        t = float(self._d.time)
        if not len(self._mocap):
            return
        self._d.mocap_pos[self._mocap, :2] = positions_at(self.params, t)
        for k, (x0, y0, x1, y1, v, _, t0) in enumerate(self.params.obstacles):
            started = v > 0 and t >= t0 + self.params.start_delay
            if started and not self._moving[k]:
                self._moving[k] = True
                self.events.append((t, "moving_start", f"obstacle {k} moves from ({x0:.2f}, {y0:.2f}) "
                                    f"towards ({x1:.2f}, {y1:.2f}) m at {v:g} m/s"))  # fmt: skip
        self._keyframed_events(t)

    def _keyframed_events(self, t: float) -> None:
        """One ``moving_start`` event per keyframed mover, at its first tick."""
        n = len(self.params.obstacles)
        for j, mv in enumerate(self.params.keyframed):
            if mv.moves and not self._moving[n + j]:
                self._moving[n + j] = True
                self.events.append((t, "moving_start", f"obstacle {n + j} follows {len(mv.waypoints)} keyframes "
                                    f"({mv.interpolation}, {'looping every ' if mv.loop else 'once, '}"
                                    f"{mv.period:g} s)"))  # fmt: skip

    def filter_scan(self, scan: Scan) -> Scan:
        return scan


def corridor_grid(length: float = 8.0, width: float = 2.0, resolution: float = 0.05) -> GridMap:
    """An empty straight corridor ``length`` x ``width`` [m], south-west corner at the origin (walls: the
    scene's outer walls)."""
    h, w = round(width / resolution), round(length / resolution)
    return GridMap(np.zeros((h, w), dtype=bool), resolution=resolution, origin=(0.0, 0.0), name="corridor")


def two_route_grid(resolution: float = 0.05) -> GridMap:
    """An 8 m x 4 m hall split by a block (x 2-6 m, y 1.2-2.8 m): a south corridor 1.2 m wide and a north one.

    From (0.7, 0.6) to (7.3, 0.6) the south corridor is the shorter way.
    """
    h, w = round(4.0 / resolution), round(8.0 / resolution)
    occ = np.zeros((h, w), dtype=bool)
    r0, r1 = h - round(2.8 / resolution), h - round(1.2 / resolution)
    occ[r0:r1, round(2.0 / resolution) : round(6.0 / resolution)] = True
    return GridMap(occ, resolution=resolution, origin=(0.0, 0.0), name="two_routes")


@dataclass
class MotionPredictor:
    """Predicts where moving things the scan sees will be, so that a local planner that treats obstacles as
    still (the DWA) keeps out of their way.

    Each scan's hits are split into clusters (consecutive hits more than ``gap`` apart start a new one);
    a cluster no wider than ``max_extent`` is matched to the nearest cluster of the previous scan (centroids
    within ``match``), and its velocity is the smoothed change of the centroid. For clusters faster than
    ``min_speed``, copies of the cluster's hits shifted along the velocity every ``step`` seconds up to
    ``horizon`` are returned: the DWA sees the strip the obstacle is about to sweep.

    Attributes:
        horizon: How far ahead to predict [s] (0: off).
        step: Time between predicted copies [s].
        gap: Distance [m] between consecutive hits that separates clusters.
        max_extent: Widest cluster [m] that may move (walls do not).
        match: Largest centroid shift [m] between scans that counts as the same cluster.
        min_speed: Slower clusters count as standing still [m/s].
        smoothing: Weight of the newest velocity estimate [-].
        min_hits: A still cluster of fewer hits (a stray hit) is not counted in :attr:`standing`.
        speed_max: The fastest mover expected [m/s] (0: off). With it, the gate is what such a mover covers
            in the scan interval plus ``gap`` (a hit gained or lost at a cluster's end moves its centroid by
            less than the hits' spacing, at most ``gap``) instead of ``match``.
        first_measured: A track's first velocity is its first measured shift over the scan interval, not that
            shift averaged (``smoothing``) with the zero of the scan before, when the cluster was new and
            its velocity unknown: the zero is no estimate, and the average showed every mover the scan had
            just begun to follow (or had lost for a scan and taken up again) at half its speed, then at
            three quarters.
        standing: After each :meth:`moving_points`: ``(N,)`` bool over its points, the hits of clusters that
            could move (no wider than ``max_extent``, at least ``min_hits`` hits) but stand still: a person
            standing, say, who may start to walk.
    """

    horizon: float = 1.5  # [s]
    step: float = 0.25  # [s]
    gap: float = 0.15  # [m]
    max_extent: float = 0.8  # [m]
    match: float = 0.3  # [m]
    min_speed: float = 0.1  # [m/s]
    smoothing: float = 0.5  # [-]
    min_hits: int = 3
    speed_max: float = 0.0  # [m/s]
    first_measured: bool = False
    standing: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    # (centroid, velocity, whether that velocity was measured) of the last scan's clusters
    _prev: list[tuple[np.ndarray, np.ndarray, bool]] = field(default_factory=list)
    _t: float = -math.inf

    _ends: list[tuple[np.ndarray, np.ndarray, bool, bool]] = field(default_factory=list)

    def _track(
        self, t: float, pts: np.ndarray, occluded: np.ndarray | None = None
    ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Clusters of this scan no wider than ``max_extent``: ``(hit indices, hits, velocity)`` each.

        ``occluded`` ``(N, 2)`` bool (None: all False) says for each hit whether the ray before / after it (in
        ray order) is blocked by something nearer: a cluster whose end is occluded may be only part of the
        thing, and its centroid moves as more of it comes into view. Its displacement is then taken from its
        other, free end (the silhouette's edge), if that end was free in the previous scan too.
        """
        dt = t - self._t
        self._t = t
        groups: list[np.ndarray] = []
        if len(pts):
            cut = np.flatnonzero(np.hypot(*np.diff(pts, axis=0).T) > self.gap) + 1
            groups = [g for g in np.split(np.arange(len(pts)), cut) if len(g)]
        occ = np.zeros((len(pts), 2), dtype=bool) if occluded is None else np.asarray(occluded, dtype=bool)
        current: list[tuple[np.ndarray, np.ndarray, bool]] = []
        ends: list[tuple[np.ndarray, np.ndarray, bool, bool]] = []
        out: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        gate = self.match if self.speed_max <= 0 else self.speed_max * dt + self.gap
        for g in groups:
            c = pts[g]
            extent = float(np.hypot(*(c.max(axis=0) - c.min(axis=0))))
            if extent > self.max_extent:
                continue
            centre = c.mean(axis=0)
            vel = np.zeros(2)
            known = False
            if self._prev and 0 < dt <= 0.5:
                d = [float(np.hypot(*(centre - pc))) for pc, _, _ in self._prev]
                k = int(np.argmin(d))
                if d[k] <= gate:
                    shift = centre - self._prev[k][0]
                    o0, o1 = bool(occ[g[0], 0]), bool(occ[g[-1], 1])
                    if (o0 or o1) and k < len(self._ends):
                        p0, p1, q0, q1 = self._ends[k]
                        if not o0 and not q0:
                            shift = c[0] - p0
                        elif not o1 and not q1:
                            shift = c[-1] - p1
                    a = self.smoothing if not (self.first_measured and not self._prev[k][2]) else 1.0
                    vel = a * shift / dt + (1 - a) * self._prev[k][1]
                    known = True
            current.append((centre, vel, known))
            ends.append((c[0], c[-1], bool(occ[g[0], 0]), bool(occ[g[-1], 1])))
            out.append((g, c, vel))
        self._prev = current
        self._ends = ends
        return out

    def update(
        self, t: float, points: np.ndarray, robot_xy: tuple[float, float], keep_out: float
    ) -> np.ndarray:
        """Predicted hit points ``(K, 2)`` world [m] from a scan's hits ``(N, 2)`` (in ray order) at ``t`` [s].

        Predicted points within ``keep_out`` [m] of the robot are left out: a planner that finds its own
        position blocked could not move out of the way.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        out: list[np.ndarray] = []
        for _, c, vel in self._track(t, pts):
            if self.horizon > 0 and float(np.hypot(*vel)) >= self.min_speed:
                for s in np.arange(self.step, self.horizon + 1e-9, self.step):
                    out.append(c + s * vel)
        if not out:
            return np.zeros((0, 2))
        pred = np.concatenate(out)
        far = np.hypot(pred[:, 0] - robot_xy[0], pred[:, 1] - robot_xy[1]) > keep_out
        return pred[far]

    def moving_points(
        self, t: float, points: np.ndarray, occluded: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The hits of clusters moving faster than ``min_speed``, with their velocity (``agent.predict_mode =
        "velocity"``): the DWA checks its candidates against where they will be (constant velocity) instead
        of against a still strip.

        Args:
            t: Scan time [s].
            points: ``(N, 2)`` the scan's hits (in ray order), world [m].
            occluded: ``(N, 2)`` bool or None: is the ray before / after each hit blocked nearer (see
                :meth:`_track` and :func:`occluded_ends`).

        Returns:
            ``(hits (K, 2) [m], velocities (K, 2) [m/s], moving (N,) bool)``: ``moving`` marks which of
            ``points`` belong to a moving cluster (the rest are still obstacles). Sets :attr:`standing`.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        mask = np.zeros(len(pts), dtype=bool)
        standing = np.zeros(len(pts), dtype=bool)
        hits: list[np.ndarray] = []
        vels: list[np.ndarray] = []
        for g, c, vel in self._track(t, pts, occluded):
            if float(np.hypot(*vel)) >= self.min_speed:
                mask[g] = True
                hits.append(c)
                vels.append(np.broadcast_to(vel, c.shape))
            elif len(g) >= self.min_hits:
                standing[g] = True
        self.standing = standing
        if not hits:
            return np.zeros((0, 2)), np.zeros((0, 2)), mask
        return np.concatenate(hits), np.concatenate(vels), mask


def occluded_ends(
    points: np.ndarray, origin: tuple[float, float], nearer: float = 0.1, max_angle: float = 0.1
) -> np.ndarray:
    """``(N, 2)`` bool: for each hit of a scan ``points`` ``(N, 2)`` (world [m], in ray order, misses left
    out), whether its previous / next hit is on an adjacent ray (bearings from ``origin`` within
    ``max_angle`` [rad]) and at least ``nearer`` [m] nearer ``origin``: something in front hides what lies
    beyond that side of it."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.zeros((len(p), 2), dtype=bool)
    if len(p) < 2:
        return out
    rel = p - np.asarray(origin, dtype=float)
    r = np.hypot(rel[:, 0], rel[:, 1])
    a = np.arctan2(rel[:, 1], rel[:, 0])
    da = np.abs((np.diff(a) + math.pi) % (2 * math.pi) - math.pi)
    adj = da <= max_angle
    out[1:, 0] = adj & (r[:-1] < r[1:] - nearer)
    out[:-1, 1] = adj & (r[1:] < r[:-1] - nearer)
    return out


@dataclass(frozen=True)
class MovingContact:
    """Who moved into whom when an episode ended in a collision with a moving obstacle.

    Attributes:
        obstacle: Index of the moving obstacle nearest the robot at the end.
        gap: Distance [m] from the robot's disc (radius ``robot_radius``) to that cylinder at the end.
        robot_closing: Mean speed [m/s] at which the robot moved towards the obstacle over the ``window``
            seconds before the last tick (negative: away from it).
        obstacle_closing: The same for the obstacle moving towards the robot [m/s].
        robot_not_closing: True when the robot was not closing in (standing still, backing away or moving
            across: ``robot_closing <= still``): the obstacle (scripted, it never yields) ran into it.
    """

    obstacle: int
    gap: float
    robot_closing: float
    obstacle_closing: float
    robot_not_closing: bool


def moving_contact(
    params: MovingParams,
    trajectory: np.ndarray,
    robot_radius: float = 0.175,
    window: float = 0.5,
    still: float = 0.05,
) -> MovingContact | None:
    """The contact at the end of an episode's ``trajectory`` ``(N, 6)`` (t, x, y, yaw, v, w) with a moving
    obstacle of ``params``, or None when no moving obstacle is within 2 cm of the robot's disc at the end.

    Closing speeds are averaged over the ticks in ``[t_end - window, t_end)`` (the last tick is left out: the
    impact itself pushes the robot).
    """
    tr = np.asarray(trajectory, dtype=float)
    moving = params.moving_indices
    if len(tr) < 2 or not moving:
        return None
    t_end = float(tr[-1, 0])
    radii = params.radii
    end = positions_at(params, t_end)
    gaps = np.hypot(end[:, 0] - tr[-1, 1], end[:, 1] - tr[-1, 2]) - radii - robot_radius
    k = min(moving, key=lambda j: gaps[j])
    if gaps[k] > 0.02:
        return None
    rows = tr[(tr[:, 0] >= t_end - window - 1e-9) & (tr[:, 0] < t_end - 1e-9)]
    if len(rows) == 0:
        rows = tr[-2:-1]
    rc, oc = [], []
    for t, x, y, yaw, v, _ in rows:
        p = positions_at(params, float(t))[k]
        u = (p - (x, y)) / max(float(np.hypot(*(p - (x, y)))), 1e-9)  # robot -> obstacle
        rc.append(v * (math.cos(yaw) * u[0] + math.sin(yaw) * u[1]))
        vel = (positions_at(params, float(t) + 0.05)[k] - positions_at(params, float(t) - 0.05)[k]) / 0.1
        oc.append(-vdot(vel, u))
    robot_closing, obstacle_closing = float(np.mean(rc)), float(np.mean(oc))
    return MovingContact(k, float(gaps[k]), robot_closing, obstacle_closing, robot_closing <= still)
