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
from dataclasses import dataclass, field, replace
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
from iaco_dwa.params import replace_checked, split_overrides
from sim.agents import Action, Agent, AgentConfig, Observation, make_agent
from sim.control import WheelPID
from sim.faults import EpisodeHook
from sim.mapping import grid_from_points
from sim.moving import MovingContact, MovingObstacles, moving_contact
from sim.outputs import Outputs, end_text, log_tick, metadata, open_log, open_video
from sim.result import OUTCOMES, EpisodeResult, measure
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
    """The parameter sets of an episode: the robot profile's overrides, then the scenario's on top."""
    from sim.profiles import get_profile

    where = f"scenario {scenario.name}"
    try:
        groups = split_overrides({**get_profile(scenario.profile).params, **scenario.params}, PARAM_GROUPS)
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


@dataclass(eq=False)
class _Setup:
    """Everything an episode is built from, before anything is simulated or written."""

    scenario: Scenario
    planner: str
    seed: int
    cfg: AgentConfig
    robot: RobotParams
    scan: RangeRingParams
    opts: EpisodeOptions
    agent: Agent
    rng: np.random.Generator
    hooks: list[Any]
    model: mujoco.MjModel
    physics: NavigationPhysics
    task: NavigationTask
    env: control.Environment


def _setup(scenario: Scenario, planner: str, seed: int, agent: Agent | None) -> _Setup:
    """Parameters, agent, hooks, the compiled scene and the dm_control environment (raises on bad input)."""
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
    return _Setup(
        scenario, planner, seed, cfg, robot, scan_params, opts, ag, rng, hooks, model, physics, task, env
    )


@dataclass
class _Trace:
    """What the loop records per control tick."""

    rows: list[tuple[float, ...]] = field(default_factory=list)
    cmds: list[tuple[float, float]] = field(default_factory=list)
    weights: list[tuple[float, float, float]] = field(default_factory=list)
    clear: float = math.inf
    switches: int = 0
    behaviours: collections.Counter[str] = field(default_factory=collections.Counter)

    def add(
        self, t: float, pose: tuple[float, ...], vel: tuple[float, ...], act: Action, clear: float
    ) -> None:
        self.rows.append((t, *pose, *vel))
        self.cmds.append((act.v, act.w))
        self.weights.append(act.weights if act.weights is not None else (math.nan,) * 3)
        self.switches += int(act.switched)
        self.clear = min(self.clear, clear)
        self.behaviours[act.behaviour] += 1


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
    s = _setup(scenario, planner, seed, agent)
    out = Outputs()
    wall0 = time.perf_counter()
    try:
        ts = s.env.reset()
        plan_grid = _reset_agent(s, logging=log is not None)
        plan = s.agent.plan
        if log is not None:
            meta = metadata(s.scenario, planner, seed, s.cfg, s.robot, s.scan, s.opts)
            out.logger = open_log(Path(log), meta, plan_grid, plan, planner, s.scenario.name, seed)
        if video is not None:
            out.recorder, out.video_error = open_video(
                s.model, Path(video), camera, s.opts.video_fps, s.opts.physics_dt, s.physics, plan
            )
        trace = _Trace()
        outcome = (
            "no_path" if plan is not None and not plan.success else _loop(s, ts, trace, out.logger, progress)
        )
        contact, wall = _finish(s, trace, outcome, out.logger, wall0)
    except BaseException:
        out.abort()
        raise
    result = measure(s.scenario.name, planner, seed, outcome, np.array(trace.rows, dtype=float),
                     np.array(trace.cmds, float).reshape(-1, 2), np.array(trace.weights, float).reshape(-1, 3),
                     plan, trace.clear, s.task.collision_ticks, trace.switches, wall, s.opts.control_dt)  # fmt: skip
    result = replace(result, log_path=None if log is None else str(log), contact=contact,
                     video_path=None if out.recorder is None else str(video), video_error=out.video_error,
                     behaviours=dict(trace.behaviours), profile=_profile_name(s.scenario))  # fmt: skip
    return _close(result, out)


def _profile_name(scenario: Scenario) -> str:
    """The name of the robot profile the episode ran with."""
    from sim.profiles import get_profile

    return get_profile(scenario.profile).name


def _reset_agent(s: _Setup, logging: bool) -> GridMap:
    """Reset the agent on the planning grid (the paper's mapping steps, optionally: plan on what the scan
    sees from the start); return that grid."""
    scenario = s.scenario
    plan_grid = scenario.grid
    if scenario.mapping:
        pts = s.task.scanner.scan().points_world
        plan_grid = grid_from_points(pts, scenario.grid, name=f"{scenario.name} (scanned)")
    truth = Obstacles.from_grid(scenario.grid) if scenario.ground_truth else None
    if hasattr(s.agent, "log_candidates"):
        s.agent.log_candidates = logging  # candidate trajectories are only kept for the log
    s.agent.reset(plan_grid, scenario.start, scenario.goal, scenario.goal_tolerance, s.rng, truth)
    return plan_grid


def _loop(
    s: _Setup, ts: Any, trace: _Trace, logger: Any, progress: Callable[[float, float], None] | None
) -> str:
    """Run the control loop until the episode ends; return its outcome."""
    scenario, physics, ag = s.scenario, s.physics, s.agent
    behaviour = ""
    while True:
        t = float(physics.data.time)
        pose = tuple(float(v) for v in ts.observation["pose"])
        vel = tuple(float(v) for v in ts.observation["velocity"])
        obs = Observation(t, (pose[0], pose[1], pose[2]), (vel[0], vel[1]), ts.observation["scan_points"])
        act: Action = ag.act(obs)
        trace.add(
            t, pose, vel, act, _clearance(scenario.grid, pose[0], pose[1], s.robot.radius, scenario.walls)
        )
        if logger is not None:
            log_tick(logger, t, obs, act, s.task.last_scan, s.scan, behaviour)
            if act.replanned and ag.plan is not None and ag.plan.success:
                logger.path(t, ag.plan.waypoints, topic="/plan/global")
        behaviour = act.behaviour
        ts = s.env.step(np.array([act.v, act.w]))
        for h in s.hooks:
            for te, name, text in h.events:
                if logger is not None:
                    logger.event(te, name, text, "warning")
            h.events.clear()
        if progress is not None:
            progress(float(physics.data.time), scenario.time_limit)
        if ts.last():
            return s.task.outcome or "timeout"


def _finish(
    s: _Setup, trace: _Trace, outcome: str, logger: Any, wall0: float
) -> tuple[MovingContact | None, float]:
    """Record the final state, log the end; return who moved into whom (a collision) and the wall time [s]."""
    t = float(s.physics.data.time)
    x, y, yaw = s.task.qbot.pose()
    v, w = s.task.qbot.velocity()
    trace.rows.append((t, x, y, yaw, v, w))
    trace.clear = min(trace.clear, _clearance(s.scenario.grid, x, y, s.robot.radius, s.scenario.walls))
    wall = time.perf_counter() - wall0
    contact = (
        _moving_contact(s.hooks, np.array(trace.rows, dtype=float), s.robot.radius)
        if outcome == "collision"
        else None
    )
    if logger is not None:
        logger.pose(t, x, y, yaw, v, w)
        logger.event(t, outcome, end_text(outcome, contact), "warning" if outcome != "reached" else "info")
    return contact, wall


def _close(result: EpisodeResult, out: Outputs) -> EpisodeResult:
    """Finish the video and the log (with the result's summary)."""
    if out.recorder is not None:
        try:
            out.recorder.close()
        except IacoDwaError as e:
            result = replace(result, video_path=None, video_error=str(e))
    if out.logger is not None:
        out.logger.close(result.summary())
    return result


def _moving_contact(hooks: Sequence[Any], traj: np.ndarray, radius: float) -> MovingContact | None:
    """Who moved into whom, if the episode's collision is with a moving obstacle (else None)."""
    for h in hooks:
        if isinstance(h, MovingObstacles):
            return moving_contact(h.params, traj, robot_radius=radius)
    return None
