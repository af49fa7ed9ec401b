"""The pure path follower agent (``iaco-pid``): IACO's key-node path, no obstacle avoidance."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from iaco_dwa.dwa import Obstacles
from iaco_dwa.follower import PathFollower
from iaco_dwa.grid import GridMap
from iaco_dwa.plan import PlanResult
from sim.agents.config import AgentConfig
from sim.agents.observation import Action, Observation
from sim.agents.planning import plan_global, route_waypoints

__all__ = ["FollowerAgent"]


@dataclass
class FollowerAgent:
    """IACO's key-node path followed by the pure path follower (``iaco-pid``); blind to obstacles.

    Its one behaviour is ``follow_path``.
    """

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
        self.plan = plan_global("iaco", grid, start[:2], goal, self.cfg, rng)
        wp = route_waypoints(self.plan, start, goal)
        fp = self.cfg.follower
        self._goal = goal
        self._follower = PathFollower(
            wp,
            replace(fp, v_max=min(fp.v_max, self.cfg.dwa.v_max), goal_tolerance=min(fp.goal_tolerance, goal_tolerance)),
        )  # fmt: skip

    def act(self, obs: Observation) -> Action:
        v, w, _ = self._follower.command(*obs.pose)
        return Action(v=v, w=w, subgoal=self._goal, behaviour="follow_path")
