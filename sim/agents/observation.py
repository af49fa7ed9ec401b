"""What an agent gets once (:class:`EpisodeStart`), what it sees at every tick (:class:`Observation`), what it
returns (:class:`Action`), and the :class:`Agent` protocol (``docs/agents.md``)."""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from iaco_dwa.dwa import Obstacles
from iaco_dwa.grid import GridMap
from iaco_dwa.plan import PlanResult

__all__ = ["Action", "Agent", "EpisodeStart", "Observation", "reset_agent"]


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


@dataclass(frozen=True, eq=False)
class EpisodeStart:
    """What an agent gets once, before the first tick, in ``reset(episode)``.

    Attributes:
        scenario: The :class:`sim.scenarios.Scenario` (name, true grid, params, time limit, ...).
        grid: The grid to plan on [m cells, row 0 at the top]: the scenario's, or the one scanned from the
            start when the scenario maps (``mapping = true``).
        start: Start pose ``(x [m], y [m], yaw [rad])``, world frame.
        goal: Goal ``(x, y)`` [m], world frame.
        goal_tolerance: Distance [m] to the goal that counts as reached.
        seed: The episode's seed.
        rng: The episode's random generator (seeded with ``seed``; shared with the sensor noise).
        truth: The true obstacles when the scenario gives ground truth (``ground_truth = true``), else None.
        params: The agent class's ``Params`` with the scenario's ``planner.*`` overrides, or None.
        robot: The :class:`sim.robot.RobotParams` (``radius`` [m], ``max_speed`` [m/s], ``max_yaw_rate``
            [rad/s], ...).
        scan: The :class:`sim.sensors.RangeRingParams` of the range ring (count, min/max range [m]).
        control_dt: Control period [s]: ``act`` is called every ``control_dt`` simulated seconds.
    """

    scenario: Any
    grid: GridMap
    start: tuple[float, float, float]
    goal: tuple[float, float]
    goal_tolerance: float
    seed: int
    rng: np.random.Generator
    truth: Obstacles | None
    params: Any
    robot: Any
    scan: Any
    control_dt: float


def reset_agent(agent: Any, episode: EpisodeStart) -> None:
    """Call ``agent.reset``: with the :class:`EpisodeStart` when it takes one argument, else the six arguments
    ``(grid, start, goal, goal_tolerance, rng, truth)`` of the built-in agents (still accepted)."""
    try:
        n = len(inspect.signature(agent.reset).parameters)
    except (TypeError, ValueError):
        n = 6
    if n == 1:
        agent.reset(episode)
    else:
        e = episode
        agent.reset(e.grid, e.start, e.goal, e.goal_tolerance, e.rng, e.truth)


class Agent(Protocol):
    """A policy for :func:`sim.episode.run_episode` (``docs/agents.md``).

    ``name`` labels its episodes (summary, log, ledger, figures); ``plan`` is its global path (None: none).
    ``reset`` takes an :class:`EpisodeStart` (or, as the built-in agents do, its six fields
    ``grid, start, goal, goal_tolerance, rng, truth``); ``act`` is called every control tick.
    """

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
