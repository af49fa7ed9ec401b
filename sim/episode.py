"""Closed-loop episodes in MuJoCo: a dm_control ``control.Environment`` with a navigation ``Task``.

Data flow of one episode (``docs/DESIGN.md``): scenario -> scene (grid -> MjSpec, robot at the start pose)
-> optional mapping scan -> global plan -> at 10 Hz: pose, velocity and range scan -> agent -> (v, w) ->
wheel speed set-points -> PID at 500 Hz -> torques. The episode ends as ``reached`` (within the goal
tolerance), ``collision`` (any contact between the robot and an obstacle), ``stuck`` (no progress for a while),
or ``timeout`` (the scenario's time limit); ``no_path`` if the global planner finds none.

The wheel PID runs inside :class:`NavigationPhysics.step` (:mod:`sim.task`, with the navigation Task and the
episode's options), at every physics step, the way the motor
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
from dm_control.mujoco import wrapper
from dm_control.rl import control

from iaco_dwa.aco import ACOParams
from iaco_dwa.dwa import Obstacles
from iaco_dwa.errors import IacoDwaError, ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.params import replace_checked, split_overrides
from sim.agents import Action, Agent, AgentConfig, EpisodeStart, Observation, reset_agent
from sim.cameras import check_camera, check_video_path
from sim.mapping import grid_from_points
from sim.moving import MovingContact, MovingObstacles, moving_contact
from sim.outputs import Outputs, end_text, log_tick, metadata, open_log, open_video
from sim.overlay import OverlayState, parse_layers
from sim.planners import agent_name, build_params, resolve_planner
from sim.result import OUTCOMES, EpisodeResult, measure
from sim.robot import RobotParams
from sim.scenarios import Scenario
from sim.scene import build_scene, compile_scene
from sim.sensors import RangeRingParams
from sim.task import EPISODE_SCAN, PARAM_GROUPS, EpisodeOptions, NavigationPhysics, NavigationTask
from sim.work import check_episode_work

__all__ = [
    "EPISODE_SCAN",
    "OUTCOMES",
    "PARAM_GROUPS",
    "EpisodeOptions",
    "EpisodeResult",
    "EpisodeWorld",
    "NavigationPhysics",
    "NavigationTask",
    "build_world",
    "planning_grid",
    "run_episode",
]


def _configs(scenario: Scenario) -> tuple[AgentConfig, RobotParams, RangeRingParams, EpisodeOptions]:
    """The parameter sets of an episode: the robot profile's overrides, then the scenario's on top."""
    from sim.profiles import get_profile

    where = f"scenario {scenario.name}"
    try:
        groups = split_overrides({**get_profile(scenario.profile).params, **scenario.params}, PARAM_GROUPS)
    except ParameterError as e:
        raise ParameterError(f"{where}: {e}") from None
    replace_checked(ACOParams(), groups["aco"], where)  # the planner applies them later: check them now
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
    cfg = replace_checked(cfg, {"robot_radius": robot.radius, "sensor_min_range": scan.min_range}, where)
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
class EpisodeWorld:
    """Everything an episode simulates, built from a scenario before anything is simulated or written:
    the parameter groups, the random generator, the hooks (faults, moving obstacles), the compiled scene,
    and the dm_control environment around :class:`NavigationPhysics` and :class:`NavigationTask`.

    :func:`run_episode` drives one with an agent; :func:`sim.env.make_env` wraps one as a dm_env
    environment. The task's observations exist only after ``env.reset()``.
    """

    scenario: Scenario
    seed: int
    cfg: AgentConfig
    robot: RobotParams
    scan: RangeRingParams
    opts: EpisodeOptions
    rng: np.random.Generator
    hooks: list[Any]
    model: mujoco.MjModel
    physics: NavigationPhysics
    task: NavigationTask
    env: control.Environment


def build_world(scenario: Scenario, seed: int, planner: str = "") -> EpisodeWorld:
    """Parameters, hooks, the compiled scene and the dm_control environment of ``scenario`` (raises
    :class:`~iaco_dwa.errors.IacoDwaError` on bad input, or when the episode would exceed a work limit of
    :func:`sim.work.check_episode_work`; ``planner`` says whether the colony's work counts)."""
    cfg, robot, scan_params, opts = _configs(scenario)
    check_episode_work(scenario, planner, cfg, opts)  # before anything is built: a bound is one line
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
    return EpisodeWorld(scenario, seed, cfg, robot, scan_params, opts, rng, hooks, model, physics, task, env)


@dataclass(eq=False)
class _Setup:
    """Everything an episode is built from, before anything is simulated or written."""

    scenario: Scenario
    planner: str  # the agent's name: what the summary, the log and the ledger say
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
    planner_params: Any = None  # the agent's Params with the scenario's planner.* overrides (or None)


def _agent(scenario: Scenario, planner: str, cfg: AgentConfig, agent: Agent | None) -> tuple[Agent, Any]:
    """The agent (``agent``, else a new one from the planner registry) and its checked ``planner.*`` Params."""
    overrides = split_overrides(scenario.params, PARAM_GROUPS)["planner"]
    where = f"scenario {scenario.name}"
    if agent is not None:
        return agent, build_params(getattr(agent, "Params", None), agent_name(agent), overrides, where)
    entry = resolve_planner(planner)
    params = entry.params(overrides, where)  # before the agent is made: a bad value stops nothing half-built
    return entry.make(cfg), params


def _setup(scenario: Scenario, planner: str, seed: int, agent: Agent | None) -> _Setup:
    """The agent (checked first: a bad planner stops nothing half-built), then the world (:func:`build_world`)."""
    cfg = _configs(scenario)[0]
    ag, planner_params = _agent(scenario, planner, cfg, agent)
    w = build_world(scenario, seed, planner)
    return _Setup(w.scenario, agent_name(ag), seed, w.cfg, w.robot, w.scan, w.opts, ag, w.rng, w.hooks, w.model,
                  w.physics, w.task, w.env, planner_params)  # fmt: skip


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
    overlay: str | None = None,
) -> EpisodeResult:
    """Run one closed-loop episode.

    Args:
        scenario: What to drive.
        planner: A planner the registry resolves (:mod:`sim.planners`; default: the scenario's). The
            result, the log and the summary carry the agent's own ``name``.
        seed: Seed (default: the scenario's).
        log: MCAP file to write (None: no log).
        video: mp4 file to write (None: no video). A missing GL backend does not stop the episode: the result
            says why there is no video.
        camera: Camera for the video (:mod:`sim.cameras`: ``top``, ``follow``, ``chase``, ``head`` or a camera
            of the model); an unknown one raises before anything is simulated.
        progress: Called as ``progress(t, time_limit)`` every control tick.
        agent: A ready-made agent (overrides ``planner``; labelled with its ``name``).
        overlay: The video's overlay layers, comma-separated (:func:`sim.overlay.parse_layers`; None: the
            defaults, ``"none"``: only the global path). Overlays never change what is driven.

    Raises:
        IacoDwaError: for invalid scenarios or parameters (before anything is simulated or written).
    """
    planner = planner or scenario.planner
    seed = scenario.seed if seed is None else int(seed)
    if seed < 0:
        raise ParameterError(f"seed must be a whole number >= 0, got {seed}")
    layers = _check_video(video, camera, overlay)
    s = _setup(scenario, planner, seed, agent)
    if video is not None:
        check_camera(camera, s.model)
    out = Outputs()
    wall0 = time.perf_counter()
    try:
        ts = s.env.reset()
        plan_grid = _reset_agent(s, logging=log is not None or "candidates" in layers)
        plan = getattr(s.agent, "plan", None)
        if log is not None:
            meta = metadata(s.scenario, s.planner, seed, s.cfg, s.robot, s.scan, s.opts)
            out.logger = open_log(Path(log), meta, plan_grid, plan, s.planner, s.scenario.name, seed,
                                  goal=s.scenario.goal, tolerance=s.scenario.goal_tolerance, model=s.model,
                                  robot=s.robot, start=s.scenario.start)  # fmt: skip
        if video is not None:
            out.overlay = _overlay_state(s, layers, plan, s.planner)
            out.recorder, out.video_error = open_video(
                s.model,
                Path(video),
                camera,
                s.opts.video_fps,
                s.opts.physics_dt,
                s.physics,
                plan,
                out.overlay,
                s.scenario.grid.extent,
            )
        trace = _Trace()
        outcome = (
            "no_path"
            if plan is not None and not plan.success
            else _loop(s, ts, trace, out.logger, progress, out.overlay)
        )
        contact, wall = _finish(s, trace, outcome, out.logger, wall0)
        out.end_video(s.physics.data.ptr, trace.rows[-1][0], trace.rows[-1][1:4], outcome)
    except BaseException:
        out.abort()
        raise
    result = measure(s.scenario.name, s.planner, seed, outcome, np.array(trace.rows, dtype=float),
                     np.array(trace.cmds, float).reshape(-1, 2), np.array(trace.weights, float).reshape(-1, 3),
                     plan, trace.clear, s.task.collision_ticks, trace.switches, wall, s.opts.control_dt)  # fmt: skip
    result = replace(result, log_path=None if log is None else str(log), contact=contact,
                     video_path=None if out.recorder is None else str(video), video_error=out.video_error,
                     behaviours=dict(trace.behaviours), profile=_profile_name(s.scenario))  # fmt: skip
    return _close(result, out)


def _check_video(video: str | Path | None, camera: str, overlay: str | None) -> frozenset[str]:
    """The overlay layers of the video (empty without a video); a bad path, camera or layer raises now."""
    if video is None:
        return frozenset()
    check_video_path(video)
    check_camera(camera)  # against the robot's cameras; the scene's are checked once it is built
    return parse_layers(overlay)


def _overlay_state(s: _Setup, layers: frozenset[str], plan: Any, planner: str) -> OverlayState | None:
    """What the video's overlays draw (None without layers: the plain video with the global path)."""
    if not layers:
        return None
    sc = s.scenario
    key = np.asarray(plan.waypoints, dtype=float) if plan is not None and plan.success else None
    ov = OverlayState(layers, sc.goal, sc.goal_tolerance, key, planner)
    ov.add_trail(sc.start[0], sc.start[1])
    return ov


def _profile_name(scenario: Scenario) -> str:
    """The name of the robot profile the episode ran with."""
    from sim.profiles import get_profile

    return get_profile(scenario.profile).name


def _reset_agent(s: _Setup, logging: bool) -> GridMap:
    """Reset the agent on the planning grid (the paper's mapping steps, optionally: plan on what the scan
    sees from the start); return that grid."""
    scenario = s.scenario
    plan_grid = planning_grid(scenario, s.task)
    truth = Obstacles.from_grid(scenario.grid) if scenario.ground_truth else None
    if hasattr(s.agent, "log_candidates"):
        s.agent.log_candidates = logging  # candidate trajectories are only kept for the log
    start = EpisodeStart(scenario, plan_grid, scenario.start, scenario.goal, scenario.goal_tolerance, s.seed,
                         s.rng, truth, s.planner_params, s.robot, s.scan, s.opts.control_dt)  # fmt: skip
    reset_agent(s.agent, start)
    return plan_grid


def planning_grid(scenario: Scenario, task: NavigationTask) -> GridMap:
    """The grid the global plan is made on: the scenario's, or with ``scenario.mapping`` the paper's mapping
    steps (one scan from the start, drawn into a grid; this draws from the task's random generator)."""
    if not scenario.mapping:
        return scenario.grid
    pts = task.scanner.scan().points_world
    return grid_from_points(pts, scenario.grid, name=f"{scenario.name} (scanned)")


def _loop(
    s: _Setup, ts: Any, trace: _Trace, logger: Any, progress: Callable[[float, float], None] | None,
    overlay: OverlayState | None = None,
) -> str:  # fmt: skip
    """Run the control loop until the episode ends; return its outcome."""
    scenario, physics, ag = s.scenario, s.physics, s.agent
    behaviour = ""
    while True:
        t = float(physics.data.time)
        pose = tuple(ts.observation["pose"].tolist())  # (the same floats as float() of each)
        vel = tuple(ts.observation["velocity"].tolist())
        obs = Observation(t, (pose[0], pose[1], pose[2]), (vel[0], vel[1]), ts.observation["scan_points"])
        act: Action = ag.act(obs)
        trace.add(
            t, pose, vel, act, _clearance(scenario.grid, pose[0], pose[1], s.robot.radius, scenario.walls)
        )
        if logger is not None:
            route = _route(s, ag) if act.switched else None
            log_tick(logger, t, obs, act, s.task.last_scan, s.scan, behaviour, route)
            plan = getattr(ag, "plan", None)
            if act.replanned and plan is not None and plan.success:
                logger.path(t, plan.waypoints, topic="/plan/global")
        if overlay is not None:
            plan = getattr(ag, "plan", None)
            new = plan.waypoints if act.replanned and plan is not None and plan.success else None
            overlay.update(t, pose, vel, act, obs.scan_points, new)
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


def _route(s: _Setup, ag: Agent) -> np.ndarray:
    """The waypoints the agent drives (start, key nodes, goal) for the log's sub-goals."""
    from sim.agents.planning import route_waypoints

    plan = getattr(ag, "plan", None)
    return route_waypoints(
        plan if plan is not None and plan.success else None, s.scenario.start, s.scenario.goal
    )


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
