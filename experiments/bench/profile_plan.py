"""The global planner of a robot profile on a bare grid: what ``iaco-dwa`` plans before it drives.

``iaco-dwa bench movingai --planners profile:qbot`` (or ``profile:NAME`` for any profile) plans every problem
as the agent of ``iaco-dwa`` does (:func:`sim.agents.planning.plan_global` with the profile's ``agent.*``
and ``aco.*`` values: the paper's IACO on the grid inflated by the robot radius plus the plan margin, then
the smaller door margin, then the radius alone, and the profile's ``agent.global_fallback`` where the colony
returns no path). Issue 14's target for the default profile: wherever A* finds a path on the inflated grid,
this planner finds one.
"""

from __future__ import annotations

import numpy as np

from iaco_dwa.grid import GridMap
from iaco_dwa.params import replace_checked, split_overrides
from iaco_dwa.plan import PlanResult
from sim.agents.config import AgentConfig

__all__ = ["PREFIX", "plan_with_profile", "profile_config"]

#: A planner name ``profile:NAME`` in ``bench movingai`` is the global planner of profile ``NAME``.
PREFIX = "profile:"


def profile_config(profile: str | None) -> AgentConfig:
    """The agent's configuration under ``profile`` (None: the default), as an episode builds it."""
    from sim.profiles import get_profile

    groups = split_overrides(dict(get_profile(profile).params), {"agent", "aco", "dwa", "subgoal", "follower",
                                                                  "robot", "scan"})  # fmt: skip
    return replace_checked(
        AgentConfig(), {**groups["agent"], "aco": dict(groups["aco"])}, f"profile {profile}"
    )


def plan_with_profile(
    grid: GridMap, start: tuple[int, int], goal: tuple[int, int], cfg: AgentConfig, seed: int,
    algo: str = "iaco",
) -> PlanResult:  # fmt: skip
    """Plan from cell ``start`` to cell ``goal`` as the agent with ``cfg`` does (``algo``: its global planner).

    The result's ``planner`` names the planner that found the path (the fallback's name where it stepped in).
    """
    from sim.agents.planning import plan_global

    s, g = (tuple(float(v) for v in grid.cell_to_world(np.array([c]))[0]) for c in (start, goal))
    return plan_global(algo, grid, (s[0], s[1]), (g[0], g[1]), cfg, np.random.default_rng(seed))
