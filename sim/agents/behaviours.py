"""The IDWA agent's behaviours, each a small part with its own config group (:mod:`sim.agents.config`).

At every tick the agent (:class:`sim.agents.idwa.IdwaAgent`) perceives, then:

1. :class:`FollowSubgoals` (the paper's hybrid, 3.3) gets the IDWA's command towards the aim point on the
   sub-goal path (moved onto a lane beside walkers coming head-on by :class:`sim.agents.passing.KeepSide`:
   ``keep_side``), its speed capped by :class:`OcclusionSlowdown` (``slow_for_occlusion`` when the cap cut the
   dynamic window, else ``follow_subgoals``);
2. the overriding behaviours, in this order, may each take the command over (the last that does drives):
   :class:`SharpTurn` (``turn_on_spot``), :class:`StandstillRecovery` (``standstill_recovery``) and
   :class:`Replan` (``replan``: the turn towards a new global path).

:class:`Replan` also checks, before the DWA runs, whether the path ahead is blocked and plans a new one.
The turning behaviours stop (``v = 0``) and turn on the spot: a disc turning in place sweeps no new ground.
Their order and their state updates are those of the agent before the split (the fingerprint is unchanged).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from iaco_dwa.dwa import IDWA, DWAParams, IDWAStep, MovingPoints, Obstacles, RobotState, wrap_angle
from iaco_dwa.dwa.params import wrap_angle_float
from iaco_dwa.grid import GridMap
from iaco_dwa.hybrid import SubgoalTracker
from iaco_dwa.plan import PlanResult
from sim.agents.config import AgentConfig, OcclusionConfig, RecoveryConfig, ReplanConfig, SharpTurnConfig
from sim.agents.observation import Observation
from sim.agents.occlusion import MoversSeen
from sim.agents.perception import Percept, mapped_occupancy, on_map
from sim.agents.planning import near_polyline, route_waypoints

__all__ = [
    "BEHAVIOURS",
    "Behaviour",
    "Command",
    "FollowSubgoals",
    "OcclusionSlowdown",
    "Replan",
    "Route",
    "SharpTurn",
    "StandstillRecovery",
    "Tick",
]

#: The name of every behaviour an IDWA agent reports in :attr:`sim.agents.Action.behaviour`.
BEHAVIOURS = (
    "follow_subgoals", "keep_side", "slow_for_occlusion", "turn_on_spot", "standstill_recovery", "replan",
    "hold_before_narrow",
)  # fmt: skip


@dataclass(frozen=True)
class Command:
    """A command and the behaviour it comes from.

    Attributes:
        v: Linear speed [m/s].
        w: Turn rate [rad/s].
        behaviour: The behaviour's name (one of :data:`BEHAVIOURS`).
    """

    v: float
    w: float
    behaviour: str


@dataclass(frozen=True, eq=False)
class Tick:
    """What the behaviours decide on at one control tick.

    Attributes:
        t: Simulated time [s].
        state: The robot's pose and velocity (world [m, rad], body [m/s, rad/s]).
        aim: The point the DWA aims at, world [m] (:meth:`iaco_dwa.hybrid.SubgoalTracker.target`).
        subgoal: The current sub-goal, world [m].
        moving: The tracked moving hits (``agent.predict_mode = "velocity"``), or None.
    """

    t: float
    state: RobotState
    aim: tuple[float, float]
    subgoal: tuple[float, float]
    moving: MovingPoints | None = None

    @property
    def subgoal_error(self) -> float:
        """Bearing of the sub-goal off the heading [rad], in [-pi, pi)."""
        s = self.state
        heading_err = math.atan2(self.subgoal[1] - s.y, self.subgoal[0] - s.x) - s.yaw
        return (heading_err + math.pi) % (2 * math.pi) - math.pi

    @property
    def aim_error(self) -> float:
        """Bearing of the aim point off the heading [rad], in [-pi, pi)."""
        s = self.state
        return wrap_angle_float(math.atan2(self.aim[1] - s.y, self.aim[0] - s.x) - s.yaw)


class Behaviour(Protocol):
    """A behaviour that may take the command over: it sees the tick and the command so far."""

    name: str

    def drive(self, tick: Tick, cmd: Command) -> Command | None:
        """Its command for this tick, or None to leave ``cmd`` as it is (it updates its state either way)."""
        ...


def _turn_rate(err: float, w_max: float) -> float:
    """Turn rate [rad/s] of a turn on the spot towards a bearing ``err`` [rad] off: twice the error a second,
    at most ``w_max``."""
    return math.copysign(min(w_max, 2.0 * abs(err)), err)


@dataclass
class FollowSubgoals:
    """The paper's hybrid (3.3): the IDWA (fuzzy weights, Eqs 9-10) aimed along the sub-goal path.

    Attributes:
        idwa: The local planner.
    """

    idwa: IDWA
    name: str = "follow_subgoals"

    def step(
        self, tick: Tick, obstacles: Obstacles, goal_distance: float, v_cap: float = math.inf,
        keep_trajectories: bool = False,
    ) -> IDWAStep:  # fmt: skip
        """One IDWA step towards ``tick.aim`` at most ``v_cap`` [m/s] fast; ``goal_distance`` [m] along the
        path is the fuzzy Gd; ``keep_trajectories`` keeps the candidates' trajectories (for the log)."""
        return self.idwa.command(
            tick.state, tick.aim, obstacles, keep_trajectories=keep_trajectories,
            goal_distance=goal_distance, moving=tick.moving, v_cap=v_cap,
        )  # fmt: skip


@dataclass
class OcclusionSlowdown:
    """Slow down where something may step out from behind a corner (the "phantom obstacle").

    Attributes:
        config: Its parameters (``agent.occlusion_*``, ``agent.phantom_*``).
        robot_radius: The robot's radius [m].
        dwa: The local planner's limits (``v_max``, ``accel_v``, ``dt``).
    """

    config: OcclusionConfig
    robot_radius: float
    dwa: DWAParams
    name: str = "slow_for_occlusion"
    movers: MoversSeen = field(default_factory=MoversSeen)  # with ``movers_seen``: has anything walked yet

    @classmethod
    def from_config(cls, cfg: AgentConfig) -> OcclusionSlowdown:
        return cls(cfg.occlusion_config, cfg.robot_radius, cfg.dwa)

    def cap(
        self, obs: Observation, mover_hits: np.ndarray | None = None, moving: MovingPoints | None = None
    ) -> float:
        """Speed limit [m/s] for this tick from the occlusions of the scan (``agent.occlusion_reaction``).

        An occlusion is a pair of adjacent rays (bearings within 0.1 rad) whose ranges differ by more than
        ``occlusion_jump``; its nearer hit ``E`` is a corner something may stand behind. In the robot frame
        (``x`` ahead, ``y`` left), a corner ahead (``x > 0``) is a threat when a phantom stepping out of it at
        ``phantom_speed`` reaches the robot's way (``|y| - r``, ``r`` = robot plus phantom radius) before the
        robot, at ``dwa.v_max``, is past it (``(x + r) / v_max``). For each threat the robot must be able to
        stop short of it after the reaction time ``t_r``: ``v t_r + v^2 / (2 a) <= x - r`` (``a`` =
        ``dwa.accel_v``). Returns the smallest such speed, at least ``occlusion_floor`` (``inf``: no threat).
        With ``occlusion_by_movers`` off, occlusions whose nearer hit belongs to a moving cluster
        (``mover_hits``, ``(N,)`` bool over the scan's hits) do not count. With ``movers_seen`` there is no
        limit until this tick's tracked hits (``moving``) or earlier ones held something walking
        (:class:`sim.agents.occlusion.MoversSeen`).
        """
        cfg = self.config
        if cfg.movers_seen and not self.movers.update(moving):
            return math.inf
        if cfg.reaction <= 0:
            return math.inf
        x, y, yaw = obs.pose
        pts = np.asarray(obs.scan_points, dtype=float).reshape(-1, 2)
        if len(pts) < 2:
            return math.inf
        rel = pts - (x, y)
        rng = np.hypot(rel[:, 0], rel[:, 1])
        bearing = np.arctan2(rel[:, 1], rel[:, 0])
        adjacent = np.abs(wrap_angle(np.diff(bearing))) <= 0.1
        jump = adjacent & (np.abs(np.diff(rng)) > cfg.jump)
        i = np.flatnonzero(jump)
        if not i.size:
            return math.inf
        near = np.where(rng[i] < rng[i + 1], i, i + 1)
        if not cfg.by_movers and mover_hits is not None and len(mover_hits) == len(pts):
            near = near[~mover_hits[near]]
            if not near.size:
                return math.inf
        return self._stop_speed(rel[near], yaw)

    def _stop_speed(self, corners: np.ndarray, yaw: float) -> float:
        """The cap [m/s] for the corners ``(K, 2)`` (relative to the robot, world axes [m])."""
        cfg = self.config
        c, s_ = math.cos(yaw), math.sin(yaw)
        ex = corners[:, 0] * c + corners[:, 1] * s_
        ey = -corners[:, 0] * s_ + corners[:, 1] * c
        r = self.robot_radius + cfg.phantom_radius
        p = self.dwa
        t_w = np.maximum(np.abs(ey) - r, 0.0) / max(cfg.phantom_speed, 1e-9)
        threat = (ex > 0) & ((ex + r) / p.v_max > t_w)
        if not threat.any():
            return math.inf
        room = np.maximum(ex[threat] - r, 0.0)
        a, tr = p.accel_v, cfg.reaction
        v_stop = a * (np.sqrt(tr * tr + 2.0 * room / a) - tr)
        return max(float(v_stop.min()), cfg.floor)

    def binds(self, state: RobotState, cap: float) -> bool:
        """True if ``cap`` [m/s] lies below the top of the dynamic window (it limits the DWA this tick)."""
        p = self.dwa
        return cap < min(p.v_max, state.v + p.accel_v * p.dt)


@dataclass
class SharpTurn:
    """Turn on the spot towards the aim point when it lies far off the heading (``agent.sharp_turn``).

    Once the bearing of the aim point lies more than ``sharp_turn`` off the heading (or more than
    ``crawl_turn`` while the DWA's speed is below ``crawl_speed``), the robot stops (``v = 0``) and turns
    towards it at up to ``w_max`` (twice the heading error per second, and within the dynamic window's angular
    acceleration) until the error has dropped below ``sharp_turn_exit``. Only with a global path
    (``has_path``), and never while a moving hit lies within ``sharp_turn_moving_gap``.

    Attributes:
        config: Its parameters.
        dwa: The local planner's limits (``w_max``, ``accel_w``, ``dt``).
        has_path: The agent follows a global path (agents aimed at the final goal never turn on the spot).
    """

    config: SharpTurnConfig
    dwa: DWAParams
    has_path: bool
    name: str = "turn_on_spot"
    turning: bool = False

    def drive(self, tick: Tick, cmd: Command) -> Command | None:
        m = tick.moving
        if m is not None and m.nearest_distance(tick.state.x, tick.state.y) < self.config.moving_gap:
            return None
        vw = self._turn(tick.state, tick.aim, cmd.v)
        return None if vw is None else Command(vw[0], vw[1], self.name)

    def _turn(self, state: RobotState, aim: tuple[float, float], v_dwa: float) -> tuple[float, float] | None:
        """The command ``(v, w)`` [m/s, rad/s] of a turn on the spot towards ``aim``, or None."""
        cfg = self.config
        if cfg.angle <= 0.0 or not self.has_path:
            return None
        err = wrap_angle_float(math.atan2(aim[1] - state.y, aim[0] - state.x) - state.yaw)
        if self.turning:
            limit = cfg.exit
        else:
            limit = cfg.crawl_turn if abs(v_dwa) < cfg.crawl_speed else cfg.angle
        self.turning = abs(err) > limit
        if not self.turning:
            return None
        p = self.dwa
        w = _turn_rate(err, p.w_max)
        w = min(max(w, state.w - p.accel_w * p.dt), state.w + p.accel_w * p.dt)
        return 0.0, w


@dataclass
class StandstillRecovery:
    """Rotate in place towards the sub-goal after standing still (``agent.recovery_after``).

    Eq (10) scales w with v, so a robot that has come to a stop facing away from its sub-goal can never turn
    back by DWA alone. After standing still (observed and commanded speed below 0.02 m/s) for
    ``recovery_after``, it turns on the spot until the sub-goal lies within ``recovery_heading``, then hands
    back to the DWA.

    Attributes:
        config: Its parameters.
        w_max: Largest turn rate [rad/s].
    """

    config: RecoveryConfig
    w_max: float
    name: str = "standstill_recovery"
    still_since: float | None = None

    def drive(self, tick: Tick, cmd: Command) -> Command | None:
        still = abs(tick.state.v) < 0.02 and abs(cmd.v) < 0.02
        self.still_since = (self.still_since if self.still_since is not None else tick.t) if still else None
        recovering = self.still_since is not None and tick.t - self.still_since >= self.config.after
        err = tick.subgoal_error if self.config.target == "subgoal" else tick.aim_error
        if recovering and abs(err) > self.config.heading:
            return Command(0.0, _turn_rate(err, self.w_max), self.name)
        return None


@dataclass
class Route:
    """The path an agent drives: its planning grid, its global plan and the sub-goal tracker along it."""

    grid: GridMap
    plan: PlanResult | None
    tracker: SubgoalTracker


@dataclass
class Replan:
    """Re-plan when the path ahead is blocked by what the scan sees, then turn towards the new path.

    No progress (the path distance to the goal has not dropped by ``replan_progress`` for ``replan_after``
    seconds) and remembered hits within ``robot_radius + replan_near`` of the path ahead mean the path is
    blocked by something the map does not hold. With ``replan_unmapped`` only the hits this scan sees now
    (confirmed, not in a moving cluster) off the map's obstacles count: a door frame's hits would give the
    same path on the same map, and a person who stood in the way and walked off stays remembered for the
    memory's 10 s where they stood (corridor head-on, 0.35 m/s, start delay 5 s: the re-plan walled in the
    goal there, and the robot ended stuck beside it); nor hits on the goal (within ``robot_radius +
    replan_near`` of it), which no path leads round (the late walker standing on the goal, issue 19: the
    re-plan walled them in, and the robot ended stuck beside the goal after they had left). Those hits are added to the planning grid (kept for
    later re-plans) and the global planner runs again from the robot's position (:meth:`update`). The new path
    usually leads back the way the robot came: it first turns on the spot towards it (:meth:`drive`) until
    the sub-goal lies within ``recovery_heading``.

    Attributes:
        config: Its parameters.
        robot_radius: The robot's radius [m].
        planner: ``planner(grid, xy)``: a global plan from ``xy`` (world [m]) to the goal on ``grid``, or None
            for an agent without a global path (it never re-plans).
        goal: The goal, world [m].
        w_max: Largest turn rate [rad/s].
    """

    config: ReplanConfig
    robot_radius: float
    planner: Callable[[GridMap, tuple[float, float]], PlanResult] | None
    goal: tuple[float, float]
    w_max: float
    name: str = "replan"
    best: tuple[float, float] | None = None  # (time [s], path distance to the goal [m])
    turn_to_path: bool = False

    def update(self, t: float, xy: tuple[float, float], route: Route, percept: Percept) -> Route | None:
        """The new route if the path ahead of ``xy`` is blocked by what ``percept`` shows, else None: its
        remembered hits, or with ``unmapped`` the hits this scan sees now (:meth:`_blocking`)."""
        cfg = self.config
        if cfg.after <= 0 or self.planner is None or route.plan is None or not route.plan.success:
            return None
        tracker = route.tracker
        rem = tracker.remaining(xy)
        if self.best is None or rem < self.best[1] - cfg.progress:
            self.best = (t, rem)
            return None
        if t - self.best[0] < cfg.after:
            return None
        self.best = (t, rem)  # wait a full period before the next attempt
        points = percept.seen if cfg.unmapped else percept.remembered
        near = self._blocking(xy, route, points)
        if not near.any():
            return None
        cells = route.grid.world_to_cell(points[near]).reshape(-1, 2)
        h, w = route.grid.occupancy.shape
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
        occ = route.grid.occupancy.copy()
        occ[cells[inside, 0], cells[inside, 1]] = True
        grid = route.grid.with_occupancy(occ)
        plan = self.planner(grid, xy)
        if not plan.success:
            return None
        new = Route(
            grid, plan, SubgoalTracker(route_waypoints(plan, (xy[0], xy[1], 0.0), self.goal), tracker.params)
        )
        # the new path usually starts with a turn on the spot (recovery_after + up to pi / w_max): give it
        # a second period before judging its progress
        self.best = (t + cfg.after, new.tracker.remaining(xy))
        self.turn_to_path = True
        return new

    def _blocking(self, xy: tuple[float, float], route: Route, points: np.ndarray) -> np.ndarray:
        """``(K,)`` bool: which ``points`` lie within ``robot_radius + near`` of the path ahead, and with
        ``unmapped`` off the map's obstacles (a door frame's hits: the same map gives the same path) and not
        on the goal (within ``robot_radius + near`` of it: no path leads round what stands on the goal; the
        robot waits, outside the berth of a person standing there, :class:`sim.agents.passing.KeepSide`)."""
        tracker = route.tracker
        ahead = np.vstack([xy, tracker.subgoals[tracker.index :]])
        reach = self.robot_radius + self.config.near
        near = near_polyline(points, ahead, reach)
        if self.config.unmapped and near.any():
            near &= ~on_map(route.grid, mapped_occupancy(route.grid, self.config.map_margin), points)
            near &= np.hypot(points[:, 0] - self.goal[0], points[:, 1] - self.goal[1]) > reach
        return near

    def drive(self, tick: Tick, cmd: Command) -> Command | None:
        err = tick.subgoal_error
        self.turn_to_path = self.turn_to_path and abs(err) > self.config.heading
        return Command(0.0, _turn_rate(err, self.w_max), self.name) if self.turn_to_path else None
