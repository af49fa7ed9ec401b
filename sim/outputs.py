"""What an episode writes besides its result: the MCAP log (:mod:`sim.log`) and the mp4 (:mod:`sim.render`).

:func:`sim.episode.run_episode` opens them (:func:`open_log`, :func:`open_video`), logs every control tick
(:func:`log_tick`) and closes them (:class:`Outputs`); this module knows the episode's data, not its physics.
"""

from __future__ import annotations

import signal
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from iaco_dwa.errors import IacoDwaError
from iaco_dwa.grid import GridMap
from sim.agents import Action, Observation
from sim.agents.planning import route_waypoints
from sim.moving import MovingContact
from sim.overlay import PREDICT_S
from sim.scenarios import Scenario
from sim.sensors import RangeRingParams, Scan

__all__ = [
    "Outputs",
    "end_text",
    "log_tick",
    "metadata",
    "open_log",
    "open_video",
    "robot_frames",
    "scan_hits",
]


@dataclass
class Outputs:
    """The episode's log and video, while they are open.

    Attributes:
        logger: The :class:`sim.log.EpisodeLog`, or None.
        recorder: The :class:`sim.render.VideoRecorder`, or None.
        video_error: Why no video is recorded although one was asked for, or "".
        overlay: The video's :class:`sim.overlay.OverlayState` (what the frames draw), or None.
    """

    logger: Any = None
    recorder: Any = None
    video_error: str = ""
    overlay: Any = None

    def end_video(
        self, data: Any, t: float, pose: tuple[float, ...], outcome: str, hold_s: float = 1.0
    ) -> None:
        """Show the outcome: the last state, with the outcome in the HUD, for ``hold_s`` seconds of video."""
        rec, ov = self.recorder, self.overlay
        if rec is None or ov is None:
            return
        ov.finish(t, pose, outcome)
        for _ in range(max(1, round(hold_s * rec.fps))):
            rec.add_frame(data, scene_hook=_scene_hook(ov), image_hook=ov.draw_hud)

    def abort(self) -> None:
        """Close what is open after an error or an interrupt: the log is finished with the outcome
        ``aborted``, the partial video is removed (an earlier video of that name stays)."""
        try:
            if self.logger is not None:
                self.logger.close({"outcome": "aborted"})
        finally:
            if self.recorder is not None:
                self.recorder.discard()


def open_log(
    path: Path, meta: dict[str, str], plan_grid: GridMap, plan: Any, planner: str, scenario: str, seed: int,
    goal: tuple[float, float] | None = None, tolerance: float = 0.0, model: Any = None, robot: Any = None,
    start: tuple[float, float, float] | None = None,
) -> Any:  # fmt: skip
    """The episode's MCAP log, with what is known at t = 0 written: the planning grid, the global path, every
    sub-goal (the first one highlighted), the goal with its tolerance, the robot's footprint and its fixed
    frames (``base_link -> laser``, ``base_link -> head_camera``, read from ``model``), and the start event."""
    from sim.log import EpisodeLog
    from sim.log.common import BASE_FRAME

    logger = EpisodeLog(path, meta)
    logger.grid(0.0, plan_grid)
    if plan is not None and plan.success:
        logger.path(0.0, plan.waypoints, topic="/plan/global")
    if goal is not None and start is not None:
        subgoals = route_waypoints(plan if plan is not None and plan.success else None, start, goal)[1:]
        logger.subgoals(0.0, subgoals, current=0)
        logger.goal(0.0, goal, tolerance)
    if robot is not None:
        logger.footprint(0.0, robot.radius)
    frames = robot_frames(model) if model is not None else []
    logger.robot_frames = frames  # type: ignore[attr-defined]  # written again every tick by log_tick
    for child, xyz, quat in frames:
        logger.frame(0.0, BASE_FRAME, child, xyz, quat)
    logger.event(0.0, "start", f"{planner} on {scenario}, seed {seed}", "info")
    if plan is not None and not plan.success:
        logger.event(0.0, "no_path", plan.reason, "error")
    return logger


def robot_frames(model: Any) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The robot's fixed frames in ``base_link``, ``(child, xyz [m], quaternion w, x, y, z)``, from the compiled
    model: ``laser`` at the site ``scan_origin`` (where the range ring casts, axes as base_link's, so the
    scan's bearings hold), ``head_camera`` at the camera ``head`` in the optical convention (z forward, x
    right, y down: MuJoCo's camera looks along -z with y up, hence a half turn about its x axis)."""
    from sim.log.scene import LASER_FRAME
    from sim.robot import robot_prefix

    prefix = robot_prefix(model)
    out: list[tuple[str, np.ndarray, np.ndarray]] = []
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, prefix + "scan_origin")
    if sid >= 0:
        out.append((LASER_FRAME, np.array(model.site_pos[sid], dtype=float), np.array([1.0, 0.0, 0.0, 0.0])))
    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, prefix + "head")
    if cid >= 0:
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, np.array(model.cam_quat[cid], dtype=float), np.array([0.0, 1.0, 0.0, 0.0]))
        out.append(("head_camera", np.array(model.cam_pos[cid], dtype=float), quat))
    return out


def _scene_hook(ov: Any) -> Any:
    import mujoco as mj

    return lambda scene: ov.draw_scene(mj, scene)


def open_video(
    model: mujoco.MjModel, path: Path, camera: str, fps: float, physics_dt: float, physics: Any, plan: Any,
    overlay: Any = None, extent: tuple[float, float, float, float] | None = None,
) -> tuple[Any, str]:  # fmt: skip
    """Start recording ``physics`` (a :class:`sim.episode.NavigationPhysics`, through its frame hook) at
    ``fps`` [Hz]; return the recorder and "" (or None and why there is no video).

    With an ``overlay`` (:class:`sim.overlay.OverlayState`) every frame draws it (its layers, the HUD) and
    the trail follows the robot's base between control ticks; without one, only the global path is drawn.
    ``extent`` (x0, x1, y0, y1) [m] is what the ``top`` camera shows, and sets the frame's aspect ratio.
    """
    from sim.render import VideoRecorder

    size = (640, 480)
    if camera == "top" and extent is not None:
        from sim.cameras import top_view_size

        size = top_view_size(extent)
    # Ctrl-C / SIGTERM / SIGHUP are held while ffmpeg starts (a signal inside its fork was lost: the run ended
    # 0, not 130) and raised again once the recorder exists; an interruption before the caller holds the
    # recorder discards it, so no partial file stays.
    rec = None
    try:
        held = _HeldSignals()
        try:
            with held:
                rec = VideoRecorder(
                    model, path, camera=camera, fps=fps, width=size[0], height=size[1], extent=extent
                )
                rec.__enter__()
        except IacoDwaError as e:
            return None, str(e)
        _hook_video(rec, model, fps, physics_dt, physics, plan, overlay, size)
    except BaseException:
        if rec is not None:
            rec.discard()
        raise
    return rec, ""


class _HeldSignals:
    """While inside, SIGINT, SIGTERM and SIGHUP only are noted; on leaving, the handlers are restored and a noted
    signal is raised again, so the handler the process had acts on it then. Python runs signal handlers in the
    main thread only, so elsewhere this holds nothing (and blocking the signal in one thread would not help: any
    other thread may take it)."""

    SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))

    def __init__(self) -> None:
        self.noted: list[int] = []
        self._old: dict[int, Any] = {}

    def __enter__(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in self.SIGNALS:
            self._old[sig] = signal.signal(sig, lambda signum, frame: self.noted.append(signum))

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        for sig in dict.fromkeys(self.noted):
            signal.raise_signal(sig)


def _hook_video(
    rec: Any, model: mujoco.MjModel, fps: float, physics_dt: float, physics: Any, plan: Any, overlay: Any,
    size: tuple[int, int],
) -> None:  # fmt: skip
    """Give ``physics`` the frame hook that records into ``rec`` (see :func:`open_video`)."""
    paths = []
    if overlay is None and plan is not None and plan.success and len(plan.waypoints) > 1:
        paths = [np.asarray(plan.waypoints, dtype=float)]
    every = max(1, round(1.0 / (fps * physics_dt)))
    if overlay is None:
        physics.hook = lambda m, d: rec.add_frame(d, overlay_paths=paths)
    else:
        overlay.line_px = float(max(1, min(size) // 240))
        base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "qbot/base")
        draw, hud = _scene_hook(overlay), overlay.draw_hud

        def frame(m: Any, d: Any) -> None:
            if base >= 0:
                overlay.add_trail(float(d.xpos[base][0]), float(d.xpos[base][1]))
            rec.add_frame(d, scene_hook=draw, image_hook=hud)

        physics.hook = frame
    physics.hook_every = every


def end_text(outcome: str, contact: MovingContact | None) -> str:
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


def log_tick(
    logger: Any, t: float, obs: Observation, act: Action, scan: Scan, ring: RangeRingParams, before: str = "",
    route: np.ndarray | None = None,
) -> None:  # fmt: skip
    """Log one control tick; ``before`` is the behaviour that drove the tick before (an event on a change);
    ``route`` the waypoints driven (start, key nodes, goal), whose sub-goals are logged again on a switch."""
    from sim.log.common import BASE_FRAME, WORLD_FRAME  # here: an episode without a log imports no MCAP
    from sim.log.scene import LASER_FRAME

    x, y, yaw = obs.pose
    logger.pose(t, x, y, yaw, obs.velocity[0], obs.velocity[1])
    for child, xyz, quat in getattr(logger, "robot_frames", []):
        logger.frame(t, BASE_FRAME, child, xyz, quat)
    logger.scan(t, scan.angles, scan.ranges, ring.min_range, ring.max_range)
    logger.points(t, "/scan/points", LASER_FRAME, scan_hits(scan, ring))
    if act.chosen is not None:
        logger.trajectories(t, act.chosen, act.candidates if act.candidates is not None else [])
    if act.weights is not None:
        a, b, g = act.weights
        logger.weights(t, a, b, g, **act.fuzzy)
    if act.memory is not None:
        logger.points(t, "/dwa/memory", WORLD_FRAME, act.memory)
    if act.movers is not None or act.memory is not None:
        pts, vel = act.movers if act.movers is not None else (np.zeros((0, 2)), np.zeros((0, 2)))
        logger.movers(t, pts, vel, PREDICT_S)
    if act.switched:
        logger.event(t, "subgoal", f"sub-goal -> ({act.subgoal[0]:.2f}, {act.subgoal[1]:.2f})", "info")
        _log_subgoals(logger, t, act.subgoal, route)
    if act.replanned:
        logger.event(t, "replan", "the path ahead is blocked: global path planned anew", "warning")
    if not act.admissible:
        logger.event(t, "no_admissible", "no admissible DWA command: rotating in place", "warning")
    if act.behaviour != before:
        logger.event(
            t, "behaviour", f"{act.behaviour} drives" + (f" (was {before})" if before else ""), "debug"
        )


def _log_subgoals(logger: Any, t: float, subgoal: tuple[float, float], route: np.ndarray | None) -> None:
    """Every sub-goal of the route again, the current one highlighted (only it, without a route)."""
    if route is None or len(route) < 2:
        logger.subgoals(t, np.array([subgoal]), current=0)
        return
    pts = np.asarray(route, dtype=float)[1:]
    current = int(np.argmin(np.hypot(pts[:, 0] - subgoal[0], pts[:, 1] - subgoal[1])))
    logger.subgoals(t, pts, current=current)


def scan_hits(scan: Scan, ring: RangeRingParams) -> np.ndarray:
    """``(K, 3)`` the beams with a reading within the ring's range, in the ``laser`` frame [m]."""
    r = np.asarray(scan.ranges, dtype=float)
    a = np.asarray(scan.angles, dtype=float)
    ok = np.isfinite(r) & (r >= ring.min_range) & (r <= ring.max_range)  # (NaN compares False, silently)
    r, a = r[ok], a[ok]
    out = np.zeros((len(r), 3))
    out[:, 0], out[:, 1] = r * np.cos(a), r * np.sin(a)
    return out


def metadata(
    scenario: Scenario, planner: str, seed: int, cfg: Any, robot: Any, scan: Any, opts: Any
) -> dict[str, str]:
    """The log's ``episode`` metadata: the scenario, the parameter sets, the robot profile (its name,
    ``profile``, and overrides, ``parameters.profile``) and the scenario's overrides."""
    from sim.log import episode_metadata
    from sim.profiles import get_profile

    prof = get_profile(scenario.profile)
    meta = episode_metadata(scenario.name, seed, agent=cfg, robot=robot, scan=scan, episode=opts,
                            overrides=dict(scenario.params), profile=dict(prof.params))  # fmt: skip
    meta.update(
        planner=planner,
        profile=prof.name,
        profile_source=prof.source,
        scenario_source=scenario.source,
        start=",".join(f"{v:.4f}" for v in scenario.start),
        goal=f"{scenario.goal[0]:.4f},{scenario.goal[1]:.4f}",
        goal_tolerance=f"{scenario.goal_tolerance:g}",
        time_limit=f"{scenario.time_limit:g}",
    )
    return meta
