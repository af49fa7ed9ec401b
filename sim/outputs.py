"""What an episode writes besides its result: the MCAP log (:mod:`sim.log`) and the mp4 (:mod:`sim.render`).

:func:`sim.episode.run_episode` opens them (:func:`open_log`, :func:`open_video`), logs every control tick
(:func:`log_tick`) and closes them (:class:`Outputs`); this module knows the episode's data, not its physics.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from iaco_dwa.errors import IacoDwaError
from iaco_dwa.grid import GridMap
from sim.agents import Action, Observation
from sim.moving import MovingContact
from sim.scenarios import Scenario
from sim.sensors import RangeRingParams, Scan

__all__ = ["Outputs", "end_text", "log_tick", "metadata", "open_log", "open_video"]


@dataclass
class Outputs:
    """The episode's log and video, while they are open.

    Attributes:
        logger: The :class:`sim.log.EpisodeLog`, or None.
        recorder: The :class:`sim.render.VideoRecorder`, or None.
        video_error: Why no video is recorded although one was asked for, or "".
    """

    logger: Any = None
    recorder: Any = None
    video_error: str = ""

    def abort(self) -> None:
        """Close what is open after an error (the log says ``aborted``)."""
        if self.logger is not None:
            self.logger.close({"outcome": "aborted"})
        if self.recorder is not None:
            self.recorder.close()


def open_log(
    path: Path, meta: dict[str, str], plan_grid: GridMap, plan: Any, planner: str, scenario: str, seed: int
) -> Any:
    """The episode's MCAP log, with the planning grid, the global path and the start written."""
    from sim.log import EpisodeLog

    logger = EpisodeLog(path, meta)
    logger.grid(0.0, plan_grid)
    if plan is not None and plan.success:
        logger.path(0.0, plan.waypoints, topic="/plan/global")
    logger.event(0.0, "start", f"{planner} on {scenario}, seed {seed}", "info")
    if plan is not None and not plan.success:
        logger.event(0.0, "no_path", plan.reason, "error")
    return logger


def open_video(
    model: mujoco.MjModel, path: Path, camera: str, fps: float, physics_dt: float, physics: Any, plan: Any
) -> tuple[Any, str]:
    """Start recording ``physics`` (a :class:`sim.episode.NavigationPhysics`, through its frame hook) at
    ``fps`` [Hz]; return the recorder and "" (or None and why there is no video)."""
    from sim.render import VideoRecorder

    try:
        rec = VideoRecorder(model, path, camera=camera, fps=fps)
        rec.__enter__()
    except IacoDwaError as e:
        return None, str(e)
    overlay = []
    if plan is not None and plan.success and len(plan.waypoints) > 1:
        overlay = [np.asarray(plan.waypoints, dtype=float)]
    every = max(1, round(1.0 / (fps * physics_dt)))
    physics.hook = lambda m, d: rec.add_frame(d, overlay_paths=overlay)
    physics.hook_every = every
    return rec, ""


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
    logger: Any, t: float, obs: Observation, act: Action, scan: Scan, ring: RangeRingParams, before: str = ""
) -> None:
    """Log one control tick; ``before`` is the behaviour that drove the tick before (an event on a change)."""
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
    if act.behaviour != before:
        logger.event(
            t, "behaviour", f"{act.behaviour} drives" + (f" (was {before})" if before else ""), "debug"
        )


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
