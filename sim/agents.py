"""Agents (policies) that drive the robot in an episode: IACO-DWA and its baselines.

An agent gets the scenario and the planning grid once (:meth:`Agent.reset`) and then, at every control tick,
an :class:`Observation` (pose, velocity, range scan); it returns an :class:`Action` with the command and what
it wants logged. The local planner sees obstacles only through the scan, unless the scenario asks for ground
truth.

| name        | global path                | local motion                                   |
|-------------|----------------------------|------------------------------------------------|
| `iaco-dwa`  | IACO (key nodes)           | IDWA (fuzzy weights + Eq 10) through sub-goals |
| `astar-dwa` | A* grid path, key nodes    | the same IDWA through sub-goals                |
| `iaco-pid`  | IACO (key nodes)           | pure path follower with a heading PID          |
| `dwa`       | none                       | the same IDWA, aimed at the final goal only    |
| `dwa-fixed` | none                       | classic DWA, Table 2 Case3 weights, no Eq (10)  |
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from iaco_dwa.aco import ACOParams
from iaco_dwa.dwa import IDWA, DWAParams, DWAWeights, MovingPoints, Obstacles, RobotState, wrap_angle
from iaco_dwa.errors import ParameterError, ScenarioError
from iaco_dwa.follower import FollowerParams, PathFollower
from iaco_dwa.grid import GridMap
from iaco_dwa.hybrid import SubgoalParams, SubgoalTracker
from iaco_dwa.metrics import count_turns, path_length
from iaco_dwa.params import replace_checked
from iaco_dwa.plan import PlanResult, get_planner
from iaco_dwa.smoothing import optimise_path

__all__ = ["AGENTS", "Action", "Agent", "AgentConfig", "Observation", "make_agent"]


@dataclass(frozen=True)
class Observation:
    """What the agent sees at a control tick.

    Attributes:
        t: Simulated time [s].
        pose: ``(x, y, yaw)`` world [m, rad].
        velocity: ``(v, w)`` body frame [m/s, rad/s].
        scan_points: ``(K, 2)`` world hit points of the range scan [m].
    """

    t: float
    pose: tuple[float, float, float]
    velocity: tuple[float, float]
    scan_points: np.ndarray


@dataclass(frozen=True)
class Action:
    """The agent's command and what it chose it from.

    Attributes:
        v: Linear speed command [m/s].
        w: Turn-rate command [rad/s].
        subgoal: Current sub-goal ``(x, y)`` [m] (the goal for agents without sub-goals).
        switched: True if the sub-goal changed at this tick.
        weights: ``(alpha, beta, gamma)`` used by the DWA, or None.
        fuzzy: Extra fuzzy quantities to log (inputs and intermediate outputs), possibly empty.
        chosen: ``(T, 2)`` predicted trajectory of the chosen command, or None.
        candidates: ``(K, T, 2)`` predicted candidate trajectories (subsampled), or None.
        admissible: False if the local planner found no admissible command this tick.
        replanned: True if the global path was planned anew at this tick (``agent.replan_after``).
    """

    v: float
    w: float
    subgoal: tuple[float, float]
    switched: bool = False
    weights: tuple[float, float, float] | None = None
    fuzzy: dict[str, float] = field(default_factory=dict)
    chosen: np.ndarray | None = None
    candidates: np.ndarray | None = None
    admissible: bool = True
    replanned: bool = False


#: The DWA limits used on the simulated QBot 2e: Table 3's, but for the turn rate. With Table 3's
#: w_max = 20 deg/s, Eq (10) (w' = v / v_max * w) makes every turn at least v_max / w_max = 1.43 m in radius,
#: wider than the carton room's passages; the Kobuki base turns at up to 180 deg/s. 90 deg/s and
#: 180 deg/s^2 give a tightest turn of 0.32 m and keep the candidate set small (5 x 37). The DWA's collision
#: radius is the body's 0.175 m plus 2 cm (carton room, 6 seeds each): without the margin a robot skidding on
#: a slip patch (friction 0.05) hits a carton (0/6 reached, 6 collisions; with it 6/6 reached), while any
#: margin lets heavy range noise (5 cm, 30 % dropout) silt up the passage (6/6 reached without, 2/6 with, the
#: rest stuck, none colliding). Safety first: the margin stays; moving scenes drop it (sim/scenarios.py).
QBOT_DWA = DWAParams(w_max=math.radians(90.0), accel_w=math.radians(180.0), robot_radius=0.175 + 0.02)


@dataclass(frozen=True)
class AgentConfig:
    """Parameters of every agent (overridable from a scenario as ``group.field``).

    Attributes:
        aco: Overrides of :class:`iaco_dwa.aco.ACOParams` (a mapping, applied by the planner).
        dwa: Local planner limits and resolutions.
        subgoal: Sub-goal switching.
        follower: The pure follower's gains.
        robot_radius: Radius [m] the global planner inflates obstacles by.
        safety_margin: Extra inflation [m] on top of the radius for the global path.
        max_candidates_logged: Candidate trajectories kept per tick for the log.
        shortcut_slack: Share of ``safety_margin`` that key-node shortcuts may give up [-]: the grid path keeps
            the full margin, shortcuts ``radius + (1 - slack) * margin`` (see :func:`_plan_global`).
        memory_s: How long scan hits are remembered [s] (see :class:`ObstacleMemory`); 10 s: long enough to
            cover the 0.5 m blind zone while passing an obstacle, short enough that range noise (5 cm, 30 %
            dropout) does not silt up a passage with phantom hits (30 s: 0 of 10 noisy carton-room runs reached,
            10 s: 10 of 10).
        memory_blind: Remembered hits this close to the robot [m] are kept whatever their age (the sensor's
            0.5 m blind zone plus 0.1 m): forgetting them made the DWA drive into walls it sat next to.
        recovery_after: Standing still this long [s] away from the goal starts a rotate-in-place recovery.
        recovery_heading: The recovery turns until the sub-goal lies within this angle [rad] of the heading.
        replan_after: Re-plan the global path when the robot has come no nearer its goal along the path for
            this long [s] and scan hits lie on the path ahead (0: never). The re-plan is on the grid plus the
            remembered hits; see :meth:`IdwaAgent._replan_if_blocked`.
        replan_progress: Getting this much nearer [m] (path distance to the goal) counts as progress.
        replan_near: Hits within robot radius plus this [m] of the path ahead block it.
        predict_s: Predict where moving clusters of scan hits go this far ahead [s] and show the DWA the
            strip they sweep (:class:`sim.moving.MotionPredictor`; 0: off).
        sharp_turn: Turn on the spot when the point the DWA aims at lies more than this angle [rad] off the
            heading (0: off, the default). A departure from the paper, whose IDWA never turns in place: Eq
            (10) scales every candidate's turn rate by ``v / v_max`` and the window is centred on the turn
            rate just driven, so below full speed the turn rate cannot build up (the tightest reachable
            circle is about ``v_max (1 - v / v_max) / (accel_w dt)`` in radius: 1.3 m at 0.1 m/s), and near
            obstacles the fuzzy weights give the heading almost no weight; after a key node that needs a
            sharp turn the robot then drifts on into a pocket (BARN worlds 138, 192, 258). Only agents with a
            global path use it: their aim point is on a line of sight with the robot (free for its body on
            the map), so facing it is safe; an agent aimed at the final goal (``dwa``, ``dwa-fixed``) would
            turn back into the obstacle it goes round. See :meth:`IdwaAgent._sharp_turn`. Off by default
            (on in ``sim.scenarios.BARN_PARAMS``): switched on everywhere (60 deg, ``crawl_speed`` 0.1), the
            carton room with a slip patch went from 20/20 reached to 20/20 collisions (the robot, turned on the
            spot at the start, enters the patch straight at 0.39 m/s instead of 0.14 and cannot stop on it),
            and corridor_blocked's smallest clearance fell from 0.20 m to 0.01 m.
        sharp_turn_exit: The turn on the spot ends, and the DWA takes over again, once the aim point lies
            within this angle [rad] of the heading (must be below ``sharp_turn``). Small, because the DWA
            starts from rest where Eq (10) allows almost no turn: what is left of the error is driven as a
            straight line for the first metre. 5 deg (9 cm off after 1 m); with 15 deg BARN world 228 ended
            stuck, its straight line after the turn grazing an obstacle.
        crawl_speed: With ``sharp_turn`` on, the turn on the spot also starts at the smaller angle
            ``crawl_turn`` while the DWA's chosen speed is below this [m/s] (0: never). Below 0.1 m/s Eq (10)
            leaves at most a fifth of the window's turn rate (about 4 deg/s at the fixed point), so a DWA
            that crawls because every faster arc would collide cannot steer out of the heading it is in
            (BARN world 294: 20-40 deg off the aim, crawling for 15 s into a corner).
        crawl_turn: The angle [rad] between the aim point and the heading that starts a turn on the spot
            while crawling (between ``sharp_turn_exit`` and ``sharp_turn``).
        sharp_turn_moving_gap: No turn on the spot (``sharp_turn``) while a moving hit lies within this
            distance [m] of the robot (0: no such check): it ignores the moving obstacles, and a robot turning
            on the spot in a walker's way is run into (carton_crossing, 0.35 m/s).
        predict_mode: How the DWA sees moving clusters (with ``predict_s > 0``): ``"strip"`` as still copies
            of their hits along the predicted path up to ``predict_s``; ``"velocity"`` as points moving at
            their estimated constant velocity, checked against every candidate at every moment of the DWA's
            horizon (:func:`iaco_dwa.dwa.moving_clearance`, not part of the paper); their hits are then kept
            out of the still obstacles' memory, and when no candidate keeps clear the DWA evades (see
            :meth:`iaco_dwa.dwa.DWAPlanner.plan`).
        predict_margin: Radius [m] of every moving hit in ``"velocity"`` mode (a margin for the error of the
            velocity estimate).
        predict_map_margin: In ``"velocity"`` mode, hits within this distance [m] of an obstacle of the map
            (or of its edge, or off it) are still obstacles and never tracked: as the robot moves, the visible
            part of a carton shifts and its cluster seems to move.
        predict_occlusion: In ``"velocity"`` mode, a cluster partly hidden behind something nearer (an end of
            it next to a nearer hit, :func:`sim.moving.occluded_ends`) is tracked by its free end instead of
            its centroid: a walker stepping out from behind a carton shows more of itself every scan, and its
            centroid runs towards the robot (carton_crossing at 0.5 m/s: first estimates of (-0.4, +0.25)
            m/s for a walker going (0, +0.5)).
        occlusion_reaction: Occlusion-aware speed (the "phantom obstacle"; 0: off): where the scan jumps by
            more than ``occlusion_jump`` [m] between adjacent rays, something may stand hidden behind the
            nearer hit (a carton's corner). A phantom walker of ``phantom_radius`` [m] stepping out from it at
            ``phantom_speed`` [m/s] must not meet the robot: unless the robot at ``dwa.v_max`` would be past
            the corner before the phantom reaches its way, its speed is capped so that, after a reaction
            time of ``occlusion_reaction`` [s] (the tracker needs a few scans), it can stop before the corner
            (``v t_r + v^2 / (2 a) <= x - r``, ``x`` the corner's distance ahead, ``r`` the two radii), but
            never below ``occlusion_floor`` [m/s]. See :meth:`IdwaAgent._occlusion_cap`.
        occlusion_floor: The occlusion cap never goes below this [m/s] (a robot stopped at every corner would
            never get round it).
        occlusion_jump: Smallest range jump [m] between adjacent rays that counts as an occlusion (room for a
            walker behind).
        phantom_speed: Walking speed [m/s] of the phantom behind an occlusion.
        phantom_radius: Radius [m] of the phantom.
        occlusion_by_movers: A moving cluster (a walker) hides what is behind it too, so the robot also
            slows next to a walker; off, only still things count as occluders.
        standing_berth: In ``"velocity"`` mode, keep this much further [m] from the still clusters off the map
            that could move (:attr:`sim.moving.MotionPredictor.standing`: a person standing) while some
            candidate that keeps it drives on at ``dwa.berth_speed`` or faster (0: off; not part of the
            paper; :attr:`iaco_dwa.dwa.MovingPoints.berth`). Someone who starts to walk is seen moving a scan
            or two later; a robot passing close by is then already in their way and, at the paper's
            0.2 m/s^2, cannot get out of it (corridor_crossing at 0.5 m/s, walker starting at 9.5 s: the
            robot passed 0.75 m from the standing walker and was hit).

    With ``dwa.moving_rest`` > 0, walkers that come head-on down the robot's way (within 45 deg of the
    direction from its sub-goal to it) are left out of the check past the horizon
    (:attr:`iaco_dwa.dwa.MovingPoints.rest_check`): in a corridor they would reach the robot wherever it
    stood, so that check refused every path (head-on, seeds 0..14: 22 collisions in 90 runs with it, 14 without;
    18 before either).
    """

    aco: dict[str, Any] = field(default_factory=dict)
    dwa: DWAParams = field(default_factory=lambda: QBOT_DWA)
    subgoal: SubgoalParams = field(default_factory=SubgoalParams)
    follower: FollowerParams = field(default_factory=FollowerParams)
    robot_radius: float = 0.175  # [m]
    safety_margin: float = 0.10  # [m]
    max_candidates_logged: int = 40
    shortcut_slack: float = 0.5  # [-]
    memory_s: float = 10.0  # [s]
    memory_blind: float = 0.6  # [m]
    recovery_after: float = 1.5  # [s]
    recovery_heading: float = math.radians(15.0)  # [rad]
    replan_after: float = 0.0  # [s]
    replan_progress: float = 0.3  # [m]
    replan_near: float = 0.1  # [m]
    predict_s: float = 0.0  # [s]
    sharp_turn: float = 0.0  # [rad]
    sharp_turn_exit: float = math.radians(5.0)  # [rad]
    crawl_speed: float = 0.0  # [m/s]
    crawl_turn: float = math.radians(20.0)  # [rad]
    sharp_turn_moving_gap: float = 0.0  # [m]
    predict_mode: str = "strip"
    predict_margin: float = 0.05  # [m]
    predict_map_margin: float = 0.1  # [m]
    predict_occlusion: bool = False
    occlusion_reaction: float = 0.0  # [s]
    occlusion_floor: float = 0.15  # [m/s]
    occlusion_jump: float = 0.6  # [m]
    phantom_speed: float = 0.5  # [m/s]
    phantom_radius: float = 0.2  # [m]
    occlusion_by_movers: bool = True
    standing_berth: float = 0.0  # [m]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sharp_turn) and 0.0 <= self.sharp_turn <= math.pi):
            raise ParameterError(f"AgentConfig.sharp_turn must lie in [0, pi] rad, got {self.sharp_turn!r}")
        if not (math.isfinite(self.sharp_turn_exit) and self.sharp_turn_exit > 0.0):
            raise ParameterError(f"AgentConfig.sharp_turn_exit must be > 0 rad, got {self.sharp_turn_exit!r}")
        if self.sharp_turn > 0.0 and self.sharp_turn_exit >= self.sharp_turn:
            raise ParameterError(
                f"AgentConfig.sharp_turn_exit ({self.sharp_turn_exit!r} rad) must be below sharp_turn "
                f"({self.sharp_turn!r} rad)"
            )
        if not (math.isfinite(self.crawl_speed) and self.crawl_speed >= 0.0):
            raise ParameterError(f"AgentConfig.crawl_speed must be >= 0 m/s, got {self.crawl_speed!r}")
        crawling = self.sharp_turn > 0.0 and self.crawl_speed > 0.0
        if crawling and not (self.sharp_turn_exit < self.crawl_turn <= self.sharp_turn):
            raise ParameterError(
                f"AgentConfig.crawl_turn ({self.crawl_turn!r} rad) must lie above sharp_turn_exit "
                f"({self.sharp_turn_exit!r} rad) and not above sharp_turn ({self.sharp_turn!r} rad)"
            )
        if self.predict_mode not in ("strip", "velocity"):
            raise ParameterError(
                f"AgentConfig.predict_mode must be 'strip' or 'velocity', got {self.predict_mode!r}"
            )
        for name in (
            "predict_margin", "predict_map_margin", "occlusion_reaction", "occlusion_floor",
            "occlusion_jump", "phantom_speed", "phantom_radius", "sharp_turn_moving_gap", "standing_berth",
        ):  # fmt: skip
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"AgentConfig.{name} must be a finite number >= 0 m, got {v!r}")
        if not (math.isfinite(self.memory_blind) and self.memory_blind >= 0):
            raise ParameterError(f"memory_blind must be >= 0 m, got {self.memory_blind!r}")
        if not (math.isfinite(self.shortcut_slack) and 0.0 <= self.shortcut_slack <= 1.0):
            raise ParameterError(f"shortcut_slack must lie in [0, 1], got {self.shortcut_slack!r}")
        for name in ("memory_s", "replan_after", "replan_progress", "replan_near", "predict_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"AgentConfig.{name} must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.robot_radius) and self.robot_radius > 0):
            raise ParameterError(f"robot_radius must be positive, got {self.robot_radius!r}")
        if not (math.isfinite(self.safety_margin) and self.safety_margin >= 0):
            raise ParameterError(f"safety_margin must be >= 0, got {self.safety_margin!r}")


class Agent(Protocol):
    """A policy for :func:`sim.episode.run_episode`."""

    name: str
    plan: PlanResult | None

    def reset(
        self,
        grid: GridMap,
        start: tuple[float, float, float],
        goal: tuple[float, float],
        goal_tolerance: float,
        rng: np.random.Generator,
        truth: Obstacles | None,
    ) -> None: ...

    def act(self, obs: Observation) -> Action: ...


def _plan_global(
    algo: str, grid: GridMap, start: tuple[float, float], goal: tuple[float, float], cfg: AgentConfig,
    rng: np.random.Generator,
) -> PlanResult:  # fmt: skip
    """Plan a grid path on the map inflated by the robot radius plus margin, then key-node optimise it.

    The grid search needs free *cells* (the inflated map); the key-node optimisation then checks every
    shortcut against the true map with the exact clearance ``radius + margin`` (section 3.1.3 with the robot's
    size). With no path at the full margin, the radius alone is tried.
    """
    planner = get_planner(algo)
    result: PlanResult | None = None
    for margin in (cfg.safety_margin, 0.0):
        clearance = cfg.robot_radius + margin
        inflated = grid.inflate(clearance)
        sc = tuple(int(v) for v in inflated.world_to_cell(start))
        gc = tuple(int(v) for v in inflated.world_to_cell(goal))
        if not (inflated.in_bounds(sc) and inflated.in_bounds(gc)):
            break
        # the start and goal cells may lie within the margin of an obstacle: free them for the search
        occ = inflated.occupancy.copy()
        occ[sc] = occ[gc] = False
        inflated = inflated.with_occupancy(occ)
        params: Any = None
        if algo in ("iaco", "aco", "sim1"):
            base = {"iaco": ACOParams.iaco, "aco": ACOParams.classic, "sim1": ACOParams.simulation1}[algo]()
            params = replace_checked(base, {**cfg.aco, "optimise_path": False}, where="aco")
        result = planner(inflated, (sc[0], sc[1]), (gc[0], gc[1]), params, rng)
        if result.success:
            optimise = algo in ("iaco", "astar") and (algo != "iaco" or cfg.aco.get("optimise_path", True))
            wp = (
                optimise_path(
                    grid,
                    result.cells,
                    clearance=cfg.robot_radius + margin * (1.0 - cfg.shortcut_slack) - 1e-6,
                )
                if optimise
                else grid.cell_to_world(result.cells)
            )
            return replace(result, waypoints=wp, length=path_length(wp), turns=count_turns(wp))
    if result is None:
        raise ScenarioError("the start or the goal lies outside the map: no room to plan")
    return result


def _route(
    plan: PlanResult | None, start: tuple[float, float, float], goal: tuple[float, float]
) -> np.ndarray:
    """The waypoints to drive ``(M, 2)`` [m]: the plan's key nodes between the true start and goal.

    The plan begins at the start cell's centre and ends at the goal cell's; without a plan (or with a failed
    one) the route is the straight line.
    """
    if plan is None or not plan.success:
        return np.array([start[:2], goal], dtype=float)
    return np.vstack([start[:2], np.asarray(plan.waypoints, dtype=float)[1:-1], goal])


@dataclass
class IdwaAgent:
    """IDWA through the key nodes of a global path (``iaco-dwa``, ``astar-dwa``) or to the goal (``dwa``)."""

    name: str
    global_algo: str | None
    cfg: AgentConfig = field(default_factory=AgentConfig)
    plan: PlanResult | None = field(default=None, init=False)
    log_candidates: bool = field(default=False, init=False)  # set by the episode when it logs

    def reset(
        self,
        grid: GridMap,
        start: tuple[float, float, float],
        goal: tuple[float, float],
        goal_tolerance: float,
        rng: np.random.Generator,
        truth: Obstacles | None,
    ) -> None:
        self._truth = truth
        self._grid = grid
        self._rng = rng
        self._goal = (float(goal[0]), float(goal[1]))
        self._best: tuple[float, float] | None = None  # (time [s], path distance to the goal [m])
        self._turn_to_path = False
        self._predictor: Any = None
        if self.cfg.predict_s > 0:
            from sim.moving import MotionPredictor

            self._predictor = MotionPredictor(horizon=self.cfg.predict_s)
            self._mapped = grid.inflate(self.cfg.predict_map_margin).occupancy
        self._memory = ObstacleMemory(keep_s=self.cfg.memory_s, blind=self.cfg.memory_blind)
        self._still_since: float | None = None
        self._turning = False  # turning on the spot towards the aim point (cfg.sharp_turn)
        self._idwa = IDWA(self.cfg.dwa)
        sub = replace(self.cfg.subgoal, goal_tolerance=goal_tolerance)
        self.plan = (
            None
            if self.global_algo is None
            else _plan_global(self.global_algo, grid, start[:2], goal, self.cfg, rng)
        )
        self._tracker = SubgoalTracker(_route(self.plan, start, goal), sub)

    def _on_map(self, pts: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: which world points lie off the map or within ``predict_map_margin`` of its obstacles."""
        cells = self._grid.world_to_cell(pts).reshape(-1, 2)
        h, w = self._mapped.shape
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
        out = np.ones(len(cells), dtype=bool)
        out[inside] = self._mapped[cells[inside, 0], cells[inside, 1]]
        return out

    def _stop_at_map(self, hits: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """``(K,)`` time [s] at which each moving hit's straight path first meets the map's obstacles (within
        ``predict_map_margin``; ``inf``: not within the DWA's horizon): people do not walk through walls, they
        stop or turn there, so the DWA lets them stand there rather than vanish into the wall."""
        p = self.cfg.dwa
        times = p.dt * np.arange(p.steps + 1)
        if not len(hits):
            return np.zeros(0)
        path = hits[:, None, :] + vel[:, None, :] * times[None, :, None]  # (K, T+1, 2)
        blocked = self._on_map(path.reshape(-1, 2)).reshape(len(hits), -1)
        return np.where(blocked.any(axis=1), times[np.argmax(blocked, axis=1)], math.inf)

    def _can_see(self, p: np.ndarray, g: np.ndarray) -> bool:
        return self._grid.line_of_sight(p, g, clearance=self.cfg.robot_radius)

    def act(self, obs: Observation) -> Action:
        x, y, yaw = obs.pose
        upd = self._tracker.update((x, y), can_see=self._can_see)
        replanned = False
        moving: MovingPoints | None = None
        mover_hits: np.ndarray | None = None  # (N,) bool: which scan hits belong to moving clusters
        if self._truth is not None:
            obstacles = self._truth
        else:
            if self._predictor is not None and self.cfg.predict_mode == "velocity":
                pts = np.asarray(obs.scan_points, dtype=float).reshape(-1, 2)
                off = ~self._on_map(pts)
                from sim.moving import occluded_ends

                occl = occluded_ends(pts, (x, y))[off] if self.cfg.predict_occlusion else None
                hits, vel, is_moving = self._predictor.moving_points(obs.t, pts[off], occl)
                keep = np.ones(len(pts), dtype=bool)
                keep[np.flatnonzero(off)[is_moving]] = False
                mover_hits = ~keep
                remembered = self._memory.update(obs.t, pts[keep], (x, y))
                stop = self._stop_at_map(hits, vel)
                # at a wall a walker stops or turns back: check the candidates against both
                # (a point that meets no wall within the horizon needs no turning-back copy: it is the same)
                wall = np.isfinite(stop)
                # walkers coming head-on down the robot's way to its sub-goal are left out of the check past the
                # horizon: anywhere the robot stood in a corridor they would reach it, so every path was refused
                way = math.atan2(upd.subgoal[1] - y, upd.subgoal[0] - x)
                along = vel @ np.array([math.cos(way), math.sin(way)])
                not_head_on = along > -math.cos(math.radians(45.0)) * np.hypot(vel[:, 0], vel[:, 1])
                # (points, velocities, stop_after, turn_back, berth, rest_check) of each part
                parts = [(hits, vel, stop, False, 0.0, not_head_on),
                         (hits[wall], vel[wall], stop[wall], True, 0.0, not_head_on[wall])]  # fmt: skip
                if self.cfg.standing_berth > 0:
                    # whoever stands off the map may start to walk: keep a berth from them where we can
                    still = pts[off][self._predictor.standing]
                    parts.append((still, np.zeros_like(still), np.full(len(still), math.inf), False,
                                  self.cfg.standing_berth, True))  # fmt: skip

                def joined(k: int) -> np.ndarray:
                    return np.concatenate(
                        [np.broadcast_to(q[k], (len(q[0]), *np.shape(q[k])[1:])) for q in parts]
                    )

                moving = MovingPoints(joined(0), joined(1), self.cfg.predict_margin, joined(2), joined(3),
                                      joined(4), joined(5))  # fmt: skip
                obstacles = Obstacles.from_points(remembered)
            else:
                remembered = self._memory.update(obs.t, obs.scan_points, (x, y))
                seen = remembered
                if self._predictor is not None:
                    keep_out = self.cfg.robot_radius + 0.05
                    ahead = self._predictor.update(obs.t, obs.scan_points, (x, y), keep_out)
                    seen = np.concatenate([remembered, ahead]) if len(ahead) else remembered
                obstacles = Obstacles.from_points(seen)
            replanned = self._replan_if_blocked(obs.t, (x, y), remembered)
            if replanned:
                upd = replace(self._tracker.update((x, y), can_see=self._can_see), switched=True)
        state = RobotState(x, y, yaw, obs.velocity[0], obs.velocity[1])
        aim = self._tracker.target((x, y), can_see=self._can_see)
        v_cap = self._occlusion_cap(obs, mover_hits) if self._truth is None else math.inf
        step = self._idwa.command(
            state, aim, obstacles, keep_trajectories=self.log_candidates and self.cfg.max_candidates_logged > 0,
            goal_distance=self._tracker.remaining((x, y)), moving=moving, v_cap=v_cap,
        )  # fmt: skip
        d = step.decision
        v_cmd, w_cmd = float(d.v), float(d.w)
        near_mover = moving is not None and moving.nearest_distance(x, y) < self.cfg.sharp_turn_moving_gap
        sharp = None if near_mover else self._sharp_turn(state, aim, float(d.v))
        if sharp is not None:
            v_cmd, w_cmd = sharp
        # Recovery: Eq (10) scales w with v, so a robot that has come to a stop facing away from its sub-goal
        # can never turn back by DWA alone. After standing still for a while, rotate in place towards the
        # sub-goal (a disc cannot hit anything by turning on the spot), then hand back to the DWA.
        still = abs(obs.velocity[0]) < 0.02 and abs(v_cmd) < 0.02
        self._still_since = (self._still_since if self._still_since is not None else obs.t) if still else None
        heading_err = math.atan2(upd.subgoal[1] - y, upd.subgoal[0] - x) - yaw
        heading_err = (heading_err + math.pi) % (2 * math.pi) - math.pi
        recovering = self._still_since is not None and obs.t - self._still_since >= self.cfg.recovery_after
        # after a re-plan, turn on the spot towards the new path first (it often leads back the way we came)
        self._turn_to_path = self._turn_to_path and abs(heading_err) > self.cfg.recovery_heading
        if (recovering or self._turn_to_path) and abs(heading_err) > self.cfg.recovery_heading:
            v_cmd = 0.0
            w_cmd = math.copysign(min(self.cfg.dwa.w_max, 2.0 * abs(heading_err)), heading_err)
        cands = None
        if d.trajectories is not None:
            ok = np.flatnonzero(d.admissible_mask)
            if ok.size:
                idx = ok[
                    np.linspace(0, ok.size - 1, min(ok.size, self.cfg.max_candidates_logged)).astype(int)
                ]
                cands = d.trajectories[idx, :, :2]
        fuzzy = {"gd": step.gd, "hd": step.hd, "od": step.od}
        if step.fuzzy is not None:
            fz = step.fuzzy
            fuzzy.update(alpha1=fz.alpha1, gamma1=fz.gamma1, beta2=fz.beta2, gamma2=fz.gamma2, c=fz.c)
        return Action(
            v=v_cmd,
            w=w_cmd,
            subgoal=upd.subgoal,
            switched=upd.switched,
            weights=(float(step.weights.alpha), float(step.weights.beta), float(step.weights.gamma)),
            fuzzy={k: float(v) for k, v in fuzzy.items()},
            chosen=np.asarray(d.trajectory)[:, :2],
            candidates=cands,
            admissible=bool(d.admissible),
            replanned=replanned,
        )

    def _occlusion_cap(self, obs: Observation, mover_hits: np.ndarray | None = None) -> float:
        """Speed limit [m/s] for this tick from the occlusions of the scan (``cfg.occlusion_reaction``).

        An occlusion is a pair of adjacent rays (bearings within 0.1 rad) whose ranges differ by more than
        ``occlusion_jump``; its nearer hit ``E`` is a corner something may stand behind. In the robot frame
        (``x`` ahead, ``y`` left), a corner ahead (``x > 0``) is a threat when a phantom stepping out of it at
        ``phantom_speed`` reaches the robot's way (``|y| - r``, ``r`` = robot plus phantom radius) before the
        robot, at ``dwa.v_max``, is past it (``(x + r) / v_max``). For each threat the robot must be able to
        stop short of it after the reaction time ``t_r``: ``v t_r + v^2 / (2 a) <= x - r`` (``a`` =
        ``dwa.accel_v``). Returns the smallest such speed, at least ``occlusion_floor`` (``inf``: no threat).
        With ``occlusion_by_movers`` off, occlusions whose nearer hit belongs to a moving cluster
        (``mover_hits``, ``(N,)`` bool over the scan's hits) do not count.
        """
        cfg = self.cfg
        if cfg.occlusion_reaction <= 0:
            return math.inf
        x, y, yaw = obs.pose
        pts = np.asarray(obs.scan_points, dtype=float).reshape(-1, 2)
        if len(pts) < 2:
            return math.inf
        rel = pts - (x, y)
        rng = np.hypot(rel[:, 0], rel[:, 1])
        bearing = np.arctan2(rel[:, 1], rel[:, 0])
        adjacent = np.abs(wrap_angle(np.diff(bearing))) <= 0.1
        jump = adjacent & (np.abs(np.diff(rng)) > cfg.occlusion_jump)
        i = np.flatnonzero(jump)
        if not i.size:
            return math.inf
        near = np.where(rng[i] < rng[i + 1], i, i + 1)
        if not cfg.occlusion_by_movers and mover_hits is not None and len(mover_hits) == len(pts):
            near = near[~mover_hits[near]]
            if not near.size:
                return math.inf
        c, s_ = math.cos(yaw), math.sin(yaw)
        ex = rel[near, 0] * c + rel[near, 1] * s_
        ey = -rel[near, 0] * s_ + rel[near, 1] * c
        r = cfg.robot_radius + cfg.phantom_radius
        p = cfg.dwa
        t_w = np.maximum(np.abs(ey) - r, 0.0) / max(cfg.phantom_speed, 1e-9)
        threat = (ex > 0) & ((ex + r) / p.v_max > t_w)
        if not threat.any():
            return math.inf
        room = np.maximum(ex[threat] - r, 0.0)
        a, tr = p.accel_v, cfg.occlusion_reaction
        v_stop = a * (np.sqrt(tr * tr + 2.0 * room / a) - tr)
        return max(float(v_stop.min()), cfg.occlusion_floor)

    def _sharp_turn(
        self, state: RobotState, aim: tuple[float, float], v_dwa: float
    ) -> tuple[float, float] | None:
        """The command ``(v, w)`` [m/s, rad/s] of a turn on the spot towards ``aim``, or None to let the DWA drive.

        With ``cfg.sharp_turn`` > 0 and a global path: once the bearing of ``aim`` (world [m]) lies more than
        ``sharp_turn`` off the heading (or more than ``crawl_turn`` while the DWA's speed ``v_dwa`` [m/s] is
        below ``crawl_speed``), the robot stops (``v = 0``) and turns towards it at up to ``w_max`` (twice
        the heading error per second, and within the dynamic window's angular acceleration) until the error
        has dropped below ``sharp_turn_exit``. A disc turning on the spot sweeps no new ground.
        """
        cfg = self.cfg
        if cfg.sharp_turn <= 0.0 or self.global_algo is None:
            return None
        err = float(wrap_angle(math.atan2(aim[1] - state.y, aim[0] - state.x) - state.yaw))
        if self._turning:
            limit = cfg.sharp_turn_exit
        else:
            limit = cfg.crawl_turn if abs(v_dwa) < cfg.crawl_speed else cfg.sharp_turn
        self._turning = abs(err) > limit
        if not self._turning:
            return None
        p = cfg.dwa
        w = math.copysign(min(p.w_max, 2.0 * abs(err)), err)
        w = min(max(w, state.w - p.accel_w * p.dt), state.w + p.accel_w * p.dt)
        return 0.0, w

    def _replan_if_blocked(self, t: float, xy: tuple[float, float], points: np.ndarray) -> bool:
        """Re-plan when the path ahead is blocked by what the scan sees (``cfg.replan_after``).

        No progress (the path distance to the goal has not dropped by ``replan_progress`` for
        ``replan_after`` seconds) and remembered hits within ``robot_radius + replan_near`` of the path ahead
        mean the path is blocked by something the map does not hold: those hits are added to the planning
        grid (kept for later re-plans) and the global planner runs again from the robot's position.
        """
        cfg = self.cfg
        if cfg.replan_after <= 0 or self.global_algo is None or self.plan is None or not self.plan.success:
            return False
        rem = self._tracker.remaining(xy)
        if self._best is None or rem < self._best[1] - cfg.replan_progress:
            self._best = (t, rem)
            return False
        if t - self._best[0] < cfg.replan_after:
            return False
        self._best = (t, rem)  # wait a full period before the next attempt
        ahead = np.vstack([xy, self._tracker.subgoals[self._tracker.index :]])
        near = _near_polyline(points, ahead, cfg.robot_radius + cfg.replan_near)
        if not near.any():
            return False
        cells = self._grid.world_to_cell(points[near]).reshape(-1, 2)
        h, w = self._grid.occupancy.shape
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
        occ = self._grid.occupancy.copy()
        occ[cells[inside, 0], cells[inside, 1]] = True
        grid = self._grid.with_occupancy(occ)
        plan = _plan_global(self.global_algo, grid, xy, self._goal, cfg, self._rng)
        if not plan.success:
            return False
        self._grid, self.plan = grid, plan
        self._tracker = SubgoalTracker(_route(plan, (xy[0], xy[1], 0.0), self._goal), self._tracker.params)
        # the new path usually starts with a turn on the spot (recovery_after + up to pi / w_max): give it
        # a second period before judging its progress
        self._best = (t + cfg.replan_after, self._tracker.remaining(xy))
        self._turn_to_path = True
        return True


def _near_polyline(points: np.ndarray, line: np.ndarray, radius: float) -> np.ndarray:
    """``(K,)`` bool: which of ``points`` ``(K, 2)`` lie within ``radius`` [m] of the polyline ``(M, 2)``."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(p) == 0 or len(line) < 2:
        return np.zeros(len(p), dtype=bool)
    a, b = line[:-1], line[1:]
    ab = b - a
    L2 = np.maximum((ab**2).sum(axis=1), 1e-12)
    s = np.clip(((p[:, None, :] - a[None]) * ab[None]).sum(axis=2) / L2[None], 0.0, 1.0)
    closest = a[None] + s[..., None] * ab[None]
    dist = np.hypot(p[:, None, 0] - closest[..., 0], p[:, None, 1] - closest[..., 1])
    return np.asarray((dist <= radius).any(axis=1), dtype=bool)


@dataclass
class ObstacleMemory:
    """Scan hits remembered in the world frame, so obstacles inside the sensor's minimum range stay known.

    The QBot's depth sensor sees nothing nearer than 0.5 m: an obstacle the robot passes closely would vanish
    from a single scan just when it matters. Hits are kept on a grid of ``voxel`` [m] cells (the newest per
    cell), forgotten after ``keep_s`` seconds or beyond ``keep_range`` of the robot — but never while they lie
    within ``blind`` [m] of the robot, where the sensor could not see them again.
    """

    voxel: float = 0.05  # [m]
    keep_s: float = 30.0  # [s]
    keep_range: float = 4.0  # [m]
    blind: float = 0.6  # [m]
    _pts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    _t: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def update(self, t: float, points: np.ndarray, robot_xy: tuple[float, float]) -> np.ndarray:
        """Add a scan's hits at time ``t`` [s]; return the remembered points ``(K, 2)``."""
        new = np.asarray(points, dtype=float).reshape(-1, 2)
        pts = np.concatenate([new, self._pts])
        ts = np.concatenate([np.full(len(new), t), self._t])
        dist = np.hypot(pts[:, 0] - robot_xy[0], pts[:, 1] - robot_xy[1])
        keep = ((ts >= t - self.keep_s) | (dist <= self.blind)) & (dist <= self.keep_range)
        pts, ts = pts[keep], ts[keep]
        if len(pts):
            ij = np.floor(pts / self.voxel).astype(np.int64)
            keys = ij[:, 0] * 1_000_003 + ij[:, 1]  # one int per voxel (maps up to ~50 km at 5 cm)
            _, first = np.unique(keys, return_index=True)  # the first occurrence is the newest
            first.sort()
            pts, ts = pts[first], ts[first]
        self._pts, self._t = pts, ts
        return pts


@dataclass
class FollowerAgent:
    """IACO's key-node path followed by the pure path follower (``iaco-pid``); blind to obstacles."""

    name: str = "iaco-pid"
    cfg: AgentConfig = field(default_factory=AgentConfig)
    plan: PlanResult | None = field(default=None, init=False)

    def reset(
        self,
        grid: GridMap,
        start: tuple[float, float, float],
        goal: tuple[float, float],
        goal_tolerance: float,
        rng: np.random.Generator,
        truth: Obstacles | None,
    ) -> None:
        self.plan = _plan_global("iaco", grid, start[:2], goal, self.cfg, rng)
        wp = _route(self.plan, start, goal)
        fp = self.cfg.follower
        self._goal = goal
        self._follower = PathFollower(
            wp,
            replace(fp, v_max=min(fp.v_max, self.cfg.dwa.v_max), goal_tolerance=min(fp.goal_tolerance, goal_tolerance)),
        )  # fmt: skip

    def act(self, obs: Observation) -> Action:
        v, w, _ = self._follower.command(*obs.pose)
        return Action(v=v, w=w, subgoal=self._goal)


AGENTS: dict[str, str] = {
    "iaco-dwa": "IACO global path, IDWA through its key nodes (the paper's IACO-DWA)",
    "astar-dwa": "A* grid path reduced to key nodes, the same IDWA (a fusion like the paper's references)",
    "iaco-pid": "IACO global path, pure path follower with a heading PID (the paper's QBot step 3)",
    "dwa": "IDWA alone, aimed at the final goal (no global path)",
    "dwa-fixed": "classic DWA, Table 2's Case3 weights, no Eq (10), aimed at the final goal (no global path)",
}


def make_agent(name: str, cfg: AgentConfig | None = None) -> Agent:
    """The agent called ``name`` (one of :data:`AGENTS`)."""
    c = cfg or AgentConfig()
    if name == "iaco-dwa":
        return IdwaAgent("iaco-dwa", "iaco", c)
    if name == "astar-dwa":
        return IdwaAgent("astar-dwa", "astar", c)
    if name == "dwa":
        return IdwaAgent("dwa", None, c)
    if name == "iaco-pid":
        return FollowerAgent(cfg=c)
    if name == "dwa-fixed":
        return FixedWeightDwaAgent("dwa-fixed", None, c)
    raise ScenarioError(f"unknown planner {name!r} (known: {', '.join(AGENTS)})")


#: Table 2's Case3 weights (alpha, beta, gamma): the only fixed-weight case that reaches the target in
#: Table 4 (``experiments/table4.py``).
TABLE2_CASE3 = DWAWeights(0.1, 0.1, 0.1)


@dataclass
class FixedWeightDwaAgent(IdwaAgent):
    """Classic DWA (``dwa-fixed``): constant weights, no fuzzy controllers, no Eq (10); else as ``dwa``."""

    weights: DWAWeights = TABLE2_CASE3

    def reset(
        self,
        grid: GridMap,
        start: tuple[float, float, float],
        goal: tuple[float, float],
        goal_tolerance: float,
        rng: np.random.Generator,
        truth: Obstacles | None,
    ) -> None:
        super().reset(grid, start, goal, goal_tolerance, rng, truth)
        self._idwa = IDWA.dwa(self.weights, self.cfg.dwa)
