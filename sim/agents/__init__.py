"""Agents (policies) that drive the robot in an episode: IACO-DWA and its baselines.

An agent gets the scenario and the planning grid once (:meth:`Agent.reset`) and then, at every control tick,
an :class:`Observation` (pose, velocity, range scan); it returns an :class:`Action` with the command, what
it wants logged and the behaviour that drove. The local planner sees obstacles only through the scan, unless
the scenario asks for ground truth.

| name        | global path                | local motion                                   |
|-------------|----------------------------|------------------------------------------------|
| `iaco-dwa`  | IACO (key nodes)           | IDWA (fuzzy weights + Eq 10) through sub-goals |
| `astar-dwa` | A* grid path, key nodes    | the same IDWA through sub-goals                |
| `iaco-pid`  | IACO (key nodes)           | pure path follower with a heading PID          |
| `dwa`       | none                       | the same IDWA, aimed at the final goal only    |
| `dwa-fixed` | none                       | classic DWA, Table 2 Case3 weights, no Eq (10)  |

Modules, one concept each: :mod:`~sim.agents.config` (:class:`AgentConfig` and the behaviours' config
groups), :mod:`~sim.agents.observation` (:class:`Observation`, :class:`Action`, :class:`Agent`),
:mod:`~sim.agents.memory`, :mod:`~sim.agents.perception` (still and moving obstacles from the scan),
:mod:`~sim.agents.planning` (the global path), :mod:`~sim.agents.behaviours` (follow sub-goals, slow for
occlusions, turn on the spot, standstill recovery, re-plan), :mod:`~sim.agents.idwa` and
:mod:`~sim.agents.follower` (the agents). The names are resolved by the planner registry,
:mod:`sim.planners`; :data:`AGENTS` and :func:`make_agent` here are views of it. The protocol a planner of
your own implements is in ``docs/agents.md``.
"""

from __future__ import annotations

from sim.agents.behaviours import BEHAVIOURS
from sim.agents.config import (
    QBOT_DWA,
    AgentConfig,
    OcclusionConfig,
    PredictionConfig,
    RecoveryConfig,
    ReplanConfig,
    SharpTurnConfig,
)
from sim.agents.follower import FollowerAgent
from sim.agents.idwa import TABLE2_CASE3, FixedWeightDwaAgent, IdwaAgent
from sim.agents.memory import ObstacleMemory
from sim.agents.observation import Action, Agent, EpisodeStart, Observation, reset_agent

__all__ = [
    "AGENTS",
    "BEHAVIOURS",
    "QBOT_DWA",
    "TABLE2_CASE3",
    "Action",
    "Agent",
    "AgentConfig",
    "EpisodeStart",
    "FixedWeightDwaAgent",
    "FollowerAgent",
    "IdwaAgent",
    "Observation",
    "ObstacleMemory",
    "OcclusionConfig",
    "PredictionConfig",
    "RecoveryConfig",
    "ReplanConfig",
    "SharpTurnConfig",
    "make_agent",
    "reset_agent",
]


def __getattr__(name: str) -> object:
    """``AGENTS``: the built-in planners' descriptions by name, a view of :data:`sim.planners.BUILTIN` (kept for
    compatibility; :mod:`sim.planners` also resolves entry points and ``module:Name``/``file.py:Name``)."""
    if name == "AGENTS":
        from sim.planners import BUILTIN

        return {n: e.description for n, e in BUILTIN.items()}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_agent(name: str, cfg: AgentConfig | None = None) -> Agent:
    """The agent ``name`` resolves to in the planner registry (:func:`sim.planners.make_planner`).

    Raises:
        ScenarioError: (a :class:`sim.planners.PlannerError`) for a name that resolves to no agent.
    """
    from sim.planners import make_planner

    agent: Agent = make_planner(name, cfg or AgentConfig())
    return agent
