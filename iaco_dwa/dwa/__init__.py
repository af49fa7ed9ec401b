"""The dynamic window approach and its fuzzy improvement IDWA (paper section 3.2, Eqs (9)-(10)).

:class:`DWAPlanner` is a pipeline of small named parts, one interface per kind (:mod:`.parts`, after Nav2's
DWB); one control step runs them in the order of section 3.2:

1. trajectory generation (:mod:`.generators`, on :mod:`.trajectories`): the dynamic window, the velocities
   reachable within one control period under the acceleration limits, intersected with the robot's velocity
   limits (Table 3); the candidate set ``(v, w)`` sampled in it at the resolutions of Table 3; with the
   angular correction of Eq (10) each candidate's ``w`` becomes ``(v / v_max) * w`` *before* the rollout,
   so what is scored is what is driven (DESIGN.md);
2. the rollout of every candidate at once over the horizon: exact constant-``(v, w)`` arcs of the unicycle
   (:class:`~.parts.Rollouts`);
3. admissibility (:mod:`.checks`): a candidate whose predicted disc (robot radius) touches an obstacle
   anywhere along its continuous arc over the horizon (exact point-to-arc distances,
   :meth:`Obstacles.arc_distance`; sampled every ``clearance_stride`` steps with a KD-tree only when an arc
   sweeps pi or more), or whose braking distance exceeds the checked free distance, is rejected, not scored;
4. the named critics of Eq (9) (:mod:`.critics`): heading ``P``, clearance ``Dist``, velocity ``Vel``, each
   scoring all candidates in one call; ``delta`` is the classic DWA normalisation of each term over the
   admissible candidate set (each raw score divided by the sum over the set, as in the MATLAB DWA code the
   paper's Table 3 comes from; ``minmax`` is available as an option); total
   ``G = alpha*P + beta*Dist + gamma*Vel``; the best wins;
5. when no candidate is admissible, the fallbacks: the decision says so (``admissible=False``), stops
   (``v = 0``) and turns in place towards the goal; it never loops or raises.

:data:`PAPER_DWA` is that list of parts. With moving obstacles (not part of the paper) the planner adds
:data:`MOVING_OBSTACLE_PARTS` (:mod:`.moving`): braking and back-off paths, the check against the obstacles'
constant-velocity motion, a berth, and evasion before stopping.

:class:`IDWA` (:mod:`.idwa`) is the controller the episode calls every tick: fixed weights (the DWA cases of
Table 2), fuzzy weights without Eq (10) (IDWA1) or fuzzy weights with Eq (10) (IDWA).
"""

from iaco_dwa.dwa.checks import BackOffClearance, BrakingCondition, Retreat, SpeedCap, StaticClearance
from iaco_dwa.dwa.critics import ClearanceCritic, HeadingCritic, VelocityCritic
from iaco_dwa.dwa.generators import BrakingGenerator, DynamicWindow
from iaco_dwa.dwa.idwa import IDWA, IDWAStep
from iaco_dwa.dwa.moving import MOVING_OBSTACLE_PARTS, Berth, Evade, MovingClearance, moving_clearance
from iaco_dwa.dwa.obstacles import MovingPoints, Obstacles
from iaco_dwa.dwa.params import DWAParams, DWAWeights, RobotState, wrap_angle
from iaco_dwa.dwa.parts import (
    Admissibility,
    CandidateSet,
    Check,
    Critic,
    CriticContext,
    CriticScore,
    DWADecision,
    DWAParts,
    Evaluation,
    Fallback,
    PlanInputs,
    Rollouts,
    TrajectoryGenerator,
    Verdict,
)
from iaco_dwa.dwa.planner import PAPER_DWA, DWAPlanner, StopAndTurn
from iaco_dwa.dwa.trajectories import (
    BrakingPaths,
    braking_candidates,
    candidates,
    dynamic_window,
    rollout,
)
from iaco_dwa.dwa.trajectories import _arc_geometry as _arc_geometry  # the tests' (private)

__all__ = [
    "IDWA",
    "MOVING_OBSTACLE_PARTS",
    "PAPER_DWA",
    "Admissibility",
    "BackOffClearance",
    "Berth",
    "BrakingCondition",
    "BrakingGenerator",
    "BrakingPaths",
    "CandidateSet",
    "Check",
    "ClearanceCritic",
    "Critic",
    "CriticContext",
    "CriticScore",
    "DWADecision",
    "DWAParams",
    "DWAParts",
    "DWAPlanner",
    "DWAWeights",
    "DynamicWindow",
    "Evade",
    "Evaluation",
    "Fallback",
    "HeadingCritic",
    "IDWAStep",
    "MovingClearance",
    "MovingPoints",
    "Obstacles",
    "PlanInputs",
    "Retreat",
    "RobotState",
    "Rollouts",
    "SpeedCap",
    "StaticClearance",
    "StopAndTurn",
    "TrajectoryGenerator",
    "VelocityCritic",
    "Verdict",
    "braking_candidates",
    "candidates",
    "dynamic_window",
    "moving_clearance",
    "rollout",
    "wrap_angle",
]
