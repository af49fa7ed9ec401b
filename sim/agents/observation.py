"""What an agent sees (:class:`Observation`), what it returns (:class:`Action`), and the :class:`Agent` protocol."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from iaco_dwa.dwa import Obstacles
from iaco_dwa.grid import GridMap
from iaco_dwa.plan import PlanResult

__all__ = ["Action", "Agent", "Observation"]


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
        behaviour: The behaviour whose command this is (``follow_subgoals``, ``slow_for_occlusion``,
            ``turn_on_spot``, ``standstill_recovery``, ``replan``, ``follow_path``; ``agent`` for an agent
            that names none); counted in :meth:`sim.episode.EpisodeResult.summary`.
        reason: Why the local planner chose as it did (the DWA decision's ``reason``: ``"ok"``, ``"evade: ..."``,
            ``"no admissible candidate ..."``), or "" for an agent without one. Shown by the video's HUD.
        memory: ``(K, 2)`` the still obstacle points the DWA remembers, world [m], or None (logged on
            ``/dwa/memory``).
        movers: ``(points (M, 2) [m], velocities (M, 2) [m/s])`` of the tracked moving hits, world, or None
            (logged on ``/dwa/movers``, drawn as predicted paths in the video).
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
    behaviour: str = "agent"
    reason: str = ""
    memory: np.ndarray | None = None
    movers: tuple[np.ndarray, np.ndarray] | None = None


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
