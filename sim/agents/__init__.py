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
:mod:`~sim.agents.follower` (the agents); :func:`make_agent` here.
"""

from __future__ import annotations

from iaco_dwa.errors import ScenarioError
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
from sim.agents.observation import Action, Agent, Observation

__all__ = [
    "AGENTS",
    "BEHAVIOURS",
    "QBOT_DWA",
    "TABLE2_CASE3",
    "Action",
    "Agent",
    "AgentConfig",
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
]

AGENTS: dict[str, str] = {
    "iaco-dwa": "IACO global path, IDWA through its key nodes (the paper's IACO-DWA)",
    "astar-dwa": "A* grid path reduced to key nodes, the same IDWA (a fusion like the paper's references)",
    "iaco-pid": "IACO global path, pure path follower with a heading PID (the paper's QBot step 3)",
    "dwa": "IDWA alone, aimed at the final goal (no global path)",
    "dwa-fixed": "classic DWA, Table 2's Case3 weights, no Eq (10), aimed at the final goal (no global path)",
}


def make_agent(name: str, cfg: AgentConfig | None = None) -> Agent:
    """The agent called ``name`` (one of :data:`AGENTS`)."""
    c = cfg or AgentConfig()
    if name == "iaco-dwa":
        return IdwaAgent("iaco-dwa", "iaco", c)
    if name == "astar-dwa":
        return IdwaAgent("astar-dwa", "astar", c)
    if name == "dwa":
        return IdwaAgent("dwa", None, c)
    if name == "iaco-pid":
        return FollowerAgent(cfg=c)
    if name == "dwa-fixed":
        return FixedWeightDwaAgent("dwa-fixed", None, c)
    raise ScenarioError(f"unknown planner {name!r} (known: {', '.join(AGENTS)})")
