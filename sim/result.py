"""The outcome and measurements of one episode (:class:`EpisodeResult`), computed from its trajectory."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from iaco_dwa.metrics import count_turns, path_length
from sim.moving import MovingContact

__all__ = ["OUTCOMES", "EpisodeResult", "measure"]

OUTCOMES = ("reached", "collision", "stuck", "timeout", "no_path")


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
        behaviours: Control ticks per behaviour that drove (:attr:`sim.agents.Action.behaviour`), by name.
        profile: The robot profile the episode ran with (:mod:`sim.profiles`).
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
    behaviours: dict[str, int] = field(default_factory=dict)
    profile: str = ""

    @property
    def reached(self) -> bool:
        return self.outcome == "reached"

    def summary(self) -> dict[str, Any]:
        """Scalars, for tables and JSON; ``behaviours`` is a mapping (behaviour -> control ticks)."""
        return {
            "scenario": self.scenario,
            "planner": self.planner,
            "profile": self.profile,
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
            "behaviours": dict(sorted(self.behaviours.items())),
        }


def measure(
    scenario: str, planner: str, seed: int, outcome: str, traj: np.ndarray, cmds: np.ndarray,
    weights: np.ndarray, plan: Any, clear: float, collisions: int, switches: int, wall: float,
    control_dt: float,
) -> EpisodeResult:  # fmt: skip
    """The result of an episode from its trajectory ``traj`` ``(N, 6)`` and what the loop counted.

    Args:
        scenario: Scenario name.
        planner: Agent name.
        seed: Episode seed.
        outcome: One of :data:`OUTCOMES`.
        traj: ``(N, 6)`` t, x, y, yaw, v, w per control tick, and the final state.
        cmds: ``(N - 1, 2)`` the commands.
        weights: ``(N - 1, 3)`` the DWA weights (nan where none).
        plan: The global plan (a :class:`iaco_dwa.plan.PlanResult`) or None.
        clear: Smallest clearance [m] seen.
        collisions: Control ticks that ended in contact.
        switches: Sub-goal switches.
        wall: Wall-clock time of the loop [s].
        control_dt: Control period [s].
    """
    xy = traj[:, 1:3]
    length = path_length(xy) if len(xy) > 1 else 0.0
    # turns on the path resampled every 0.1 m, so standing-still jitter does not count
    turns = count_turns(_resample(xy, 0.1), tol=math.radians(10.0)) if length > 0.2 else 0
    yaw = np.unwrap(traj[:, 3])
    heading = float(np.abs(np.diff(yaw)).sum()) / length if length > 0 else 0.0
    w = traj[:, 5]
    acc = float(np.abs(np.diff(w)).max() / control_dt) if len(w) > 1 else 0.0
    plan_xy = np.asarray(plan.waypoints, float) if plan is not None and plan.success else np.zeros((0, 2))
    t_end = float(traj[-1, 0])
    return EpisodeResult(
        scenario=scenario, planner=planner, seed=seed, outcome=outcome, time=t_end,
        path_length=length, turns=turns, min_clearance=float(clear), max_angular_acceleration=acc,
        heading_change_per_metre=heading, collisions=collisions, subgoal_switches=switches,
        plan_length=path_length(plan_xy) if len(plan_xy) > 1 else math.nan, trajectory=traj, commands=cmds,
        weights=weights, plan=plan_xy, wall_time=wall, real_time_factor=t_end / wall if wall > 0 else math.inf,
    )  # fmt: skip


def _resample(xy: np.ndarray, step: float) -> np.ndarray:
    d = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(d)])
    if s[-1] <= 0:
        return xy[:1]
    q = np.arange(0.0, s[-1], step)
    return np.stack([np.interp(q, s, xy[:, 0]), np.interp(q, s, xy[:, 1])], axis=1)
