"""Closed-loop episodes in MuJoCo: a dm_control ``control.Environment`` with a navigation ``Task``.

Data flow of one episode (``docs/DESIGN.md``): scenario -> scene (grid -> MjSpec, robot at the start pose)
-> optional mapping scan -> global plan -> at 10 Hz: pose, velocity and range scan -> agent -> (v, w) ->
wheel speed set-points -> PID at 500 Hz -> torques. The episode ends as ``reached`` (within the goal
tolerance), ``collision`` (any contact between the robot and an obstacle), ``stuck`` (no progress for a while),
or ``timeout`` (the scenario's time limit); ``no_path`` if the global planner finds none.

The wheel PID runs inside :class:`NavigationPhysics.step`, at every physics step, the way the motor
controller of a real base runs below the navigation stack; the agent acts at control rate.
"""

from __future__ import annotations

import collections
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_env import specs

from iaco_dwa.dwa import Obstacles
from iaco_dwa.errors import IacoDwaError, ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.metrics import count_turns, path_length
from iaco_dwa.params import replace_checked, split_overrides
from sim.agents import Action, Agent, AgentConfig, Observation, make_agent
from sim.control import WheelPID
from sim.faults import EpisodeHook
from sim.mapping import grid_from_points
from sim.moving import MovingContact, MovingObstacles, moving_contact
from sim.robot import QBot, RobotParams
from sim.scenarios import Scenario
from sim.scene import build_scene, compile_scene
from sim.sensors import RangeRingParams, RangeScanner, Scan

__all__ = [
    "OUTCOMES",
    "EpisodeOptions",
    "EpisodeResult",
    "NavigationPhysics",
    "NavigationTask",
    "run_episode",
]

OUTCOMES = ("reached", "collision", "stuck", "timeout", "no_path")
#: The range ring an episode casts (mj_multiRay at control rate): 180 rays, every 2 degrees, 0.5-6 m. Denser
#: than the model's 72 rangefinders (every 5 degrees) so that box corners are seen within about 2 cm at 0.5 m;
#: the Kinect it stands in for resolves 640 columns over 58.5 degrees.
EPISODE_SCAN = RangeRingParams(count=180)
PARAM_GROUPS = frozenset(
    {"aco", "dwa", "subgoal", "follower", "robot", "scan", "agent", "episode", "fault", "moving"}
)


@dataclass(frozen=True)
class EpisodeOptions:
    """How an episode is run (not what is driven).

    Attributes:
        physics_dt: Physics time step [s] (500 Hz).
        control_dt: Control period [s] (10 Hz).
        stuck_window: Time [s] within which the robot must leave a disc of radius ``stuck_distance``
            centred where it was at the start of that time, or be ``stuck`` (0 disables both rules).
        stuck_distance: Radius [m] of that disc: 0.1 m in 15 s catches a robot standing still.
        confined_window: A longer time [s] for the second rule: the robot must leave a disc of radius
            ``confined_distance`` within it.
        confined_distance: Radius [m] of the second rule's disc. 0.3 m in 30 s catches a QBot 2e with a stalled
            wheel: pivoting about that wheel it is never still, yet never more than one track width (0.235 m)
            from where it was. 15 s at 0.3 m would cut short a BARN run (A*+DWA, world 228) that escapes a
            pocket after 15 s of turning in it.
        video_fps: Frames per second of the video, a divisor of the physics rate.
    """

    physics_dt: float = 0.002  # [s]
    control_dt: float = 0.1  # [s]
    stuck_window: float = 15.0  # [s]
    stuck_distance: float = 0.10  # [m]
    confined_window: float = 30.0  # [s]
    confined_distance: float = 0.30  # [m]
    video_fps: float = 20.0  # [Hz]

    def __post_init__(self) -> None:
        for name in ("physics_dt", "control_dt", "video_fps", "stuck_distance", "confined_distance"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"EpisodeOptions.{name} must be positive, got {v!r}")
        for name in ("stuck_window", "confined_window"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"EpisodeOptions.{name} must be >= 0, got {v!r}")
        ratio = self.control_dt / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-6:
            raise ParameterError("EpisodeOptions.control_dt must be a whole multiple of physics_dt")


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    """The outcome and measurements of one episode.

    Attributes:
        scenario: Scenario name.
        planner: Agent name.
        seed: Seed of the episode.
        outcome: One of :data:`OUTCOMES`.
        time: Simulated time at the end [s].
        path_length: Length of the driven path [m].
        turns: Heading changes of more than 10 degrees along the driven path (sampled every 0.1 m).
        min_clearance: Smallest distance [m] between the robot's body (a disc) and an obstacle.
        max_angular_acceleration: Largest |dw/dt| between control ticks [rad/s^2].
        heading_change_per_metre: Total |heading change| divided by the driven length [rad/m].
        collisions: Number of control ticks that ended in contact with an obstacle.
        subgoal_switches: How many times the sub-goal changed.
        plan_length: Length of the global path [m] (nan without one).
        trajectory: ``(N, 6)`` per control tick: t, x, y, yaw, v, w.
        commands: ``(N, 2)`` the commanded (v, w) per tick.
        weights: ``(N, 3)`` the DWA weights per tick (nan where none).
        plan: ``(M, 2)`` the global path's waypoints (empty without one).
        wall_time: Wall-clock seconds of the episode loop.
        real_time_factor: Simulated / wall-clock time.
        log_path: The MCAP file written, or None.
        video_path: The mp4 written, or None.
        video_error: Why no video was written although one was asked for, or "".
        contact: For a ``collision`` with a moving obstacle (``moving.*``): who moved into whom
            (:func:`sim.moving.moving_contact` over the last 0.5 s: the robot's and the obstacle's closing
            speeds, and whether the robot was closing in at all); None otherwise. The outcome stays
            ``collision`` either way: a scripted obstacle never yields, so the robot must keep clear.
    """

    scenario: str
    planner: str
    seed: int
    outcome: str
    time: float
    path_length: float
    turns: int
    min_clearance: float
    max_angular_acceleration: float
    heading_change_per_metre: float
    collisions: int
    subgoal_switches: int
    plan_length: float
    trajectory: np.ndarray
    commands: np.ndarray
    weights: np.ndarray
    plan: np.ndarray
    wall_time: float
    real_time_factor: float
    log_path: str | None = None
    video_path: str | None = None
    video_error: str = ""
    contact: MovingContact | None = None

    @property
    def reached(self) -> bool:
        return self.outcome == "reached"

    def summary(self) -> dict[str, Any]:
        """Scalars only, for tables and JSON."""
        return {
            "scenario": self.scenario,
            "planner": self.planner,
            "seed": self.seed,
            "outcome": self.outcome,
            "reached": self.reached,
            "time_s": round(self.time, 3),
            "path_length_m": round(self.path_length, 4),
            "turns": self.turns,
            "min_clearance_m": round(self.min_clearance, 4),
            "max_angular_acceleration": round(self.max_angular_acceleration, 4),
            "heading_change_per_m": round(self.heading_change_per_metre, 4),
            "collisions": self.collisions,
            "subgoal_switches": self.subgoal_switches,
            "plan_length_m": None if math.isnan(self.plan_length) else round(self.plan_length, 4),
            "wall_time_s": round(self.wall_time, 3),
            "real_time_factor": round(self.real_time_factor, 1),
            "log": self.log_path,
            "video": self.video_path,
            "contact_obstacle": None if self.contact is None else self.contact.obstacle,
            "contact_robot_closing_in": None if self.contact is None else not self.contact.robot_not_closing,
            "contact_robot_closing_mps": None
            if self.contact is None
            else round(self.contact.robot_closing, 4),
            "contact_obstacle_closing_mps": (
                None if self.contact is None else round(self.contact.obstacle_closing, 4)
            ),
        }


class NavigationPhysics(dm_mujoco.Physics):
    """A dm_control Physics whose ``step`` runs the wheel PID before every MuJoCo step.

    A frame hook (for video) may be called every ``hook_every`` steps.
    """

    wheels: WheelPID | None = None
    hook: Callable[[mujoco.MjModel, mujoco.MjData], object] | None = None
    hook_every: int = 0
    _count: int = 0
    #: Called after every MuJoCo step; True means the robot touches an obstacle (see ``first_contact``).
    contact_check: Callable[[], bool] | None = None
    #: Simulated time [s] of the first physics step at which ``contact_check`` held, or None. Checked on every
    #: step, not once a control tick: a graze shorter than a tick (0.1 s) would otherwise go unseen.
    first_contact: float | None = None

    def step(self, nstep: int = 1) -> None:
        m, d = self.model.ptr, self.data.ptr
        wheels, hook, every = self.wheels, self.hook, self.hook_every
        check = self.contact_check if self.first_contact is None else None
        with self.check_invalid_state():
            for _ in range(nstep):
                if wheels is not None:
                    wheels.update(m, d)
                mujoco.mj_step(m, d)
                self._count += 1
                if check is not None and check():
                    self.first_contact = float(d.time)
                    check = None
                if hook is not None and every and self._count % every == 0:
                    hook(m, d)


class NavigationTask(control.Task):
    """Start pose, termination (reached / collision / stuck), observations (pose, velocity, scan)."""

    def __init__(
        self,
        scenario: Scenario,
        robot: RobotParams,
        scan: RangeRingParams,
        options: EpisodeOptions,
        rng: np.random.Generator,
        hooks: Sequence[EpisodeHook] = (),
    ) -> None:
        self.scenario = scenario
        self.hooks = tuple(hooks)
        self.robot_params = robot
        self.scan_params = scan
        self.options = options
        self.rng = rng
        self.outcome: str | None = None
        self.collision_ticks = 0
        self._history: collections.deque[tuple[float, float, float]] = collections.deque()

    # -- dm_control Task API
    def initialize_episode(self, physics: dm_mujoco.Physics) -> None:
        m, d = physics.model.ptr, physics.data.ptr
        self.qbot = QBot(m, d)
        self.scanner = RangeScanner(m, d, self.scan_params, seed=self.rng)
        x, y, yaw = self.scenario.start
        self.qbot.set_pose(x, y, yaw)
        mujoco.mj_forward(m, d)
        self.wheels = WheelPID(m, self.robot_params)
        if isinstance(physics, NavigationPhysics):
            physics.wheels = self.wheels
            physics.contact_check = self.qbot.touching_obstacle
            physics.first_contact = None
        self.outcome = None
        self.collision_ticks = 0
        self._history.clear()
        for h in self.hooks:
            h.attach(physics, self)
        self.last_scan: Scan = self._scan()

    def _scan(self) -> Scan:
        scan = self.scanner.scan()
        for h in self.hooks:
            scan = h.filter_scan(scan)
        return scan

    def before_step(self, action: np.ndarray, physics: dm_mujoco.Physics) -> None:
        self.wheels.set_target(float(action[0]), float(action[1]))
        for h in self.hooks:
            h.before_step(physics)

    def after_step(self, physics: dm_mujoco.Physics) -> None:
        t = float(physics.data.time)
        x, y, _ = self.qbot.pose()
        # NavigationPhysics tests contacts after every physics step; any other Physics only here, once a tick
        if isinstance(physics, NavigationPhysics):
            touched = physics.first_contact is not None
        else:
            touched = self.qbot.touching_obstacle()
        if touched:
            self.collision_ticks += 1
            self.outcome = "collision"
        elif math.hypot(x - self.scenario.goal[0], y - self.scenario.goal[1]) <= self.scenario.goal_tolerance:
            self.outcome = "reached"
        elif self.options.stuck_window > 0:
            self._check_stuck(t, x, y)
        self.last_scan = self._scan()

    def _check_stuck(self, t: float, x: float, y: float) -> None:
        """Sample the position (once a control tick: dm_control calls ``after_step`` after all the physics steps
        of a tick); end the episode as ``stuck`` when every sample of the last
        ``stuck_window`` seconds lies within ``stuck_distance`` of the first of them, or every sample of the last
        ``confined_window`` seconds within ``confined_distance`` (see :class:`EpisodeOptions`)."""
        o = self.options
        h = self._history
        h.append((t, x, y))
        longest = max(o.stuck_window, o.confined_window)
        while len(h) > 1 and h[1][0] <= t - longest + 1e-9:
            h.popleft()
        for window, radius in ((o.stuck_window, o.stuck_distance), (o.confined_window, o.confined_distance)):
            if window <= 0 or t - h[0][0] < window - 1e-9:
                continue
            r2 = radius * radius
            first = None
            for ht, hx, hy in h:
                if first is None:
                    if ht < t - window - 1e-9:
                        continue
                    first = (hx, hy)
                elif (hx - first[0]) ** 2 + (hy - first[1]) ** 2 >= r2:
                    break
            else:
                self.outcome = "stuck"
                return

    def action_spec(self, physics: dm_mujoco.Physics) -> specs.BoundedArray:
        v, w = self.robot_params.max_speed, self.robot_params.max_yaw_rate
        return specs.BoundedArray((2,), np.float64, [-v, -w], [v, w], name="v_w")

    def get_observation(self, physics: dm_mujoco.Physics) -> collections.OrderedDict[str, np.ndarray]:
        x, y, yaw = self.qbot.pose()
        v, w = self.qbot.velocity()
        obs: collections.OrderedDict[str, np.ndarray] = collections.OrderedDict()
        obs["pose"] = np.array([x, y, yaw])
        obs["velocity"] = np.array([v, w])
        obs["scan_ranges"] = np.asarray(self.last_scan.ranges, dtype=float)
        obs["scan_points"] = np.asarray(self.last_scan.points_world, dtype=float)
        return obs

    def get_reward(self, physics: dm_mujoco.Physics) -> float:
        return 1.0 if self.outcome == "reached" else 0.0

    def get_termination(self, physics: dm_mujoco.Physics) -> float | None:
        return 0.0 if self.outcome is not None else None


def _configs(scenario: Scenario) -> tuple[AgentConfig, RobotParams, RangeRingParams, EpisodeOptions]:
    where = f"scenario {scenario.name}"
    try:
        groups = split_overrides(scenario.params, PARAM_GROUPS)
    except ParameterError as e:
        raise ParameterError(f"{where}: {e}") from None
    cfg = AgentConfig()
    cfg = replace_checked(
        cfg,
        {
            **groups["agent"],
            "aco": dict(groups["aco"]),
            "dwa": replace_checked(cfg.dwa, groups["dwa"], where),
            "subgoal": replace_checked(cfg.subgoal, groups["subgoal"], where),
            "follower": replace_checked(cfg.follower, groups["follower"], where),
        },
        where,
    )
    robot = replace_checked(RobotParams(), groups["robot"], where)
    scan = replace_checked(EPISODE_SCAN, groups["scan"], where)
    opts = replace_checked(EpisodeOptions(), groups["episode"], where)
    cfg = replace_checked(cfg, {"robot_radius": robot.radius}, where)
    return cfg, robot, scan, opts


def scenario_hooks(scenario: Scenario) -> list[Any]:
    """The faults (``fault.*``, :mod:`sim.faults`) and moving obstacles (``moving.*``, :mod:`sim.moving`) a
    scenario asks for, as task hooks (empty when it asks for none)."""
    where = f"scenario {scenario.name}"
    groups = split_overrides(scenario.params, PARAM_GROUPS)
    hooks: list[Any] = []
    if groups["fault"]:
        from sim.faults import FaultParams, FaultSchedule

        hooks.append(FaultSchedule(replace_checked(FaultParams(), groups["fault"], where)))
    if groups["moving"]:
        from sim.moving import MovingObstacles, MovingParams

        hooks.append(MovingObstacles(replace_checked(MovingParams(), groups["moving"], where)))
    return hooks


def _clearance(grid: GridMap, x: float, y: float, radius: float, walls: bool) -> float:
    return grid.segment_clearance((x, y), (x, y), limit=radius + 1.0, edges=walls) - radius


def run_episode(
    scenario: Scenario,
    planner: str | None = None,
    seed: int | None = None,
    log: str | Path | None = None,
    video: str | Path | None = None,
    camera: str = "top",
    progress: Callable[[float, float], None] | None = None,
    agent: Agent | None = None,
) -> EpisodeResult:
    """Run one closed-loop episode.

    Args:
        scenario: What to drive.
        planner: Agent name (default: the scenario's).
        seed: Seed (default: the scenario's).
        log: MCAP file to write (None: no log).
        video: mp4 file to write (None: no video). A missing GL backend does not stop the episode: the result
            says why there is no video.
        camera: Camera for the video.
        progress: Called as ``progress(t, time_limit)`` every control tick.
        agent: A ready-made agent (overrides ``planner``).

    Raises:
        IacoDwaError: for invalid scenarios or parameters (before anything is simulated or written).
    """
    planner = planner or scenario.planner
    seed = scenario.seed if seed is None else int(seed)
    cfg, robot, scan_params, opts = _configs(scenario)
    ag = agent if agent is not None else make_agent(planner, cfg)
    rng = np.random.default_rng(seed)
    hooks = scenario_hooks(scenario)
    for h in hooks:
        scan_params = h.scan_params(scan_params)

    spec = build_scene(scenario.grid, scenario.start, obstacle_height=scenario.obstacle_height, walls=scenario.walls,
                       robot=robot, name=scenario.name)  # fmt: skip
    for h in hooks:
        h.add_to_spec(spec)
    model = compile_scene(spec)
    model.opt.timestep = opts.physics_dt
    physics = NavigationPhysics.from_model(wrapper.MjModel(model))
    task = NavigationTask(scenario, robot, scan_params, opts, rng, hooks)
    env = control.Environment(
        physics, task, time_limit=scenario.time_limit, control_timestep=opts.control_dt, legacy_step=False
    )

    logger = None
    recorder = None
    video_error = ""
    wall0 = time.perf_counter()
    try:
        ts = env.reset()
        # --- the paper's mapping steps, optionally: plan on what the scan sees from the start
        plan_grid = scenario.grid
        if scenario.mapping:
            pts = task.scanner.scan().points_world
            plan_grid = grid_from_points(pts, scenario.grid, name=f"{scenario.name} (scanned)")
        truth = Obstacles.from_grid(scenario.grid) if scenario.ground_truth else None
        if hasattr(ag, "log_candidates"):
            ag.log_candidates = log is not None  # candidate trajectories are only kept for the log
        ag.reset(plan_grid, scenario.start, scenario.goal, scenario.goal_tolerance, rng, truth)
        plan = ag.plan

        if log is not None:
            from sim.log import EpisodeLog

            logger = EpisodeLog(Path(log), _metadata(scenario, planner, seed, cfg, robot, scan_params, opts))
            logger.grid(0.0, plan_grid)
            if plan is not None and plan.success:
                logger.path(0.0, plan.waypoints, topic="/plan/global")
            logger.event(0.0, "start", f"{planner} on {scenario.name}, seed {seed}", "info")
            if plan is not None and not plan.success:
                logger.event(0.0, "no_path", plan.reason, "error")
        if video is not None:
            recorder, video_error = _open_video(model, Path(video), camera, opts, physics, plan)

        rows: list[tuple[float, ...]] = []
        cmds: list[tuple[float, float]] = []
        weights: list[tuple[float, float, float]] = []
        clear = math.inf
        switches = 0
        outcome: str | None = None
        if plan is not None and not plan.success:
            outcome = "no_path"
        while outcome is None:
            t = float(physics.data.time)
            pose = tuple(float(v) for v in ts.observation["pose"])
            vel = tuple(float(v) for v in ts.observation["velocity"])
            obs = Observation(t, (pose[0], pose[1], pose[2]), (vel[0], vel[1]), ts.observation["scan_points"])
            act: Action = ag.act(obs)
            rows.append((t, *pose, *vel))
            cmds.append((act.v, act.w))
            weights.append(act.weights if act.weights is not None else (math.nan,) * 3)
            switches += int(act.switched)
            clear = min(clear, _clearance(scenario.grid, pose[0], pose[1], robot.radius, scenario.walls))
            if logger is not None:
                _log_tick(logger, t, obs, act, task.last_scan, scan_params)
                if act.replanned and ag.plan is not None and ag.plan.success:
                    logger.path(t, ag.plan.waypoints, topic="/plan/global")
            ts = env.step(np.array([act.v, act.w]))
            for h in hooks:
                for te, name, text in h.events:
                    if logger is not None:
                        logger.event(te, name, text, "warning")
                h.events.clear()
            if progress is not None:
                progress(float(physics.data.time), scenario.time_limit)
            if ts.last():
                outcome = task.outcome or "timeout"
        # the final state
        x, y, yaw = task.qbot.pose()
        v, w = task.qbot.velocity()
        rows.append((float(physics.data.time), x, y, yaw, v, w))
        clear = min(clear, _clearance(scenario.grid, x, y, robot.radius, scenario.walls))
        wall = time.perf_counter() - wall0
        contact = (
            _moving_contact(hooks, np.array(rows, dtype=float), robot.radius)
            if outcome == "collision"
            else None
        )
        if logger is not None:
            logger.pose(float(physics.data.time), x, y, yaw, v, w)
            logger.event(float(physics.data.time), outcome, _end_text(outcome, contact), "warning"
                         if outcome != "reached" else "info")  # fmt: skip
    except BaseException:
        if logger is not None:
            logger.close({"outcome": "aborted"})
        if recorder is not None:
            recorder.close()
        raise

    traj = np.array(rows, dtype=float)
    result = _result(scenario, planner, seed, outcome, traj, np.array(cmds, float).reshape(-1, 2),
                     np.array(weights, float).reshape(-1, 3), plan, clear, task.collision_ticks, switches,
                     wall, log, video if recorder is not None else None, video_error, opts)  # fmt: skip
    result = replace(result, contact=contact)
    if recorder is not None:
        try:
            recorder.close()
        except IacoDwaError as e:
            result = replace(result, video_path=None, video_error=str(e))
    if logger is not None:
        logger.close(result.summary())
    return result


def _open_video(
    model: mujoco.MjModel,
    path: Path,
    camera: str,
    opts: EpisodeOptions,
    physics: NavigationPhysics,
    plan: Any,
) -> tuple[Any, str]:
    from sim.render import VideoRecorder

    try:
        rec = VideoRecorder(model, path, camera=camera, fps=opts.video_fps)
        rec.__enter__()
    except IacoDwaError as e:
        return None, str(e)
    overlay = []
    if plan is not None and plan.success and len(plan.waypoints) > 1:
        overlay = [np.asarray(plan.waypoints, dtype=float)]
    every = max(1, round(1.0 / (opts.video_fps * opts.physics_dt)))
    physics.hook = lambda m, d: rec.add_frame(d, overlay_paths=overlay)
    physics.hook_every = every
    return rec, ""


def _moving_contact(hooks: Sequence[Any], traj: np.ndarray, radius: float) -> MovingContact | None:
    """Who moved into whom, if the episode's collision is with a moving obstacle (else None)."""
    for h in hooks:
        if isinstance(h, MovingObstacles):
            return moving_contact(h.params, traj, robot_radius=radius)
    return None


def _end_text(outcome: str, contact: MovingContact | None) -> str:
    """The text of the episode's last event: the outcome, and for a moving obstacle who moved into whom."""
    if contact is None:
        return f"episode ended: {outcome}"
    who = (
        "the robot drove into it"
        if not contact.robot_not_closing
        else "it ran into the robot, which was not closing in"
    )
    return (
        f"episode ended: {outcome} with moving obstacle {contact.obstacle}: {who} (closing speeds over the last "
        f"0.5 s: robot {contact.robot_closing:+.2f} m/s, obstacle {contact.obstacle_closing:+.2f} m/s)"
    )


def _log_tick(
    logger: Any, t: float, obs: Observation, act: Action, scan: Scan, ring: RangeRingParams
) -> None:
    x, y, yaw = obs.pose
    logger.pose(t, x, y, yaw, obs.velocity[0], obs.velocity[1])
    logger.scan(t, scan.angles, scan.ranges, ring.min_range, ring.max_range)
    if act.chosen is not None:
        logger.trajectories(t, act.chosen, act.candidates if act.candidates is not None else [])
    if act.weights is not None:
        a, b, g = act.weights
        logger.weights(t, a, b, g, **act.fuzzy)
    if act.switched:
        logger.event(t, "subgoal", f"sub-goal -> ({act.subgoal[0]:.2f}, {act.subgoal[1]:.2f})", "info")
        logger.subgoals(t, np.array([act.subgoal]))
    if act.replanned:
        logger.event(t, "replan", "the path ahead is blocked: global path planned anew", "warning")
    if not act.admissible:
        logger.event(t, "no_admissible", "no admissible DWA command: rotating in place", "warning")


def _metadata(
    scenario: Scenario, planner: str, seed: int, cfg: Any, robot: Any, scan: Any, opts: Any
) -> dict[str, str]:
    from sim.log import episode_metadata

    meta = episode_metadata(scenario.name, seed, agent=cfg, robot=robot, scan=scan, episode=opts,
                            overrides=dict(scenario.params))  # fmt: skip
    meta.update(
        planner=planner,
        scenario_source=scenario.source,
        start=",".join(f"{v:.4f}" for v in scenario.start),
        goal=f"{scenario.goal[0]:.4f},{scenario.goal[1]:.4f}",
        goal_tolerance=f"{scenario.goal_tolerance:g}",
        time_limit=f"{scenario.time_limit:g}",
    )
    return meta


def _result(
    scenario: Scenario, planner: str, seed: int, outcome: str, traj: np.ndarray, cmds: np.ndarray,
    weights: np.ndarray, plan: Any, clear: float, collisions: int, switches: int, wall: float,
    log: Any, video: Any, video_error: str, opts: EpisodeOptions,
) -> EpisodeResult:  # fmt: skip
    xy = traj[:, 1:3]
    length = path_length(xy) if len(xy) > 1 else 0.0
    # turns on the path resampled every 0.1 m, so standing-still jitter does not count
    turns = count_turns(_resample(xy, 0.1), tol=math.radians(10.0)) if length > 0.2 else 0
    yaw = np.unwrap(traj[:, 3])
    heading = float(np.abs(np.diff(yaw)).sum()) / length if length > 0 else 0.0
    w = traj[:, 5]
    acc = float(np.abs(np.diff(w)).max() / opts.control_dt) if len(w) > 1 else 0.0
    plan_xy = np.asarray(plan.waypoints, float) if plan is not None and plan.success else np.zeros((0, 2))
    t_end = float(traj[-1, 0])
    return EpisodeResult(
        scenario=scenario.name, planner=planner, seed=seed, outcome=outcome, time=t_end,
        path_length=length, turns=turns, min_clearance=float(clear), max_angular_acceleration=acc,
        heading_change_per_metre=heading, collisions=collisions, subgoal_switches=switches,
        plan_length=path_length(plan_xy) if len(plan_xy) > 1 else math.nan, trajectory=traj, commands=cmds,
        weights=weights, plan=plan_xy, wall_time=wall, real_time_factor=t_end / wall if wall > 0 else math.inf,
        log_path=None if log is None else str(log), video_path=None if video is None else str(video),
        video_error=video_error,
    )  # fmt: skip


def _resample(xy: np.ndarray, step: float) -> np.ndarray:
    d = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(d)])
    if s[-1] <= 0:
        return xy[:1]
    q = np.arange(0.0, s[-1], step)
    return np.stack([np.interp(q, s, xy[:, 0]), np.interp(q, s, xy[:, 1])], axis=1)
