"""The trajectory generators (:class:`~iaco_dwa.dwa.parts.TrajectoryGenerator`): the dynamic window's
candidates with Eq (10) (section 3.2), and the braking and back-off paths added with moving obstacles."""

from __future__ import annotations

from dataclasses import dataclass

from iaco_dwa.dwa.parts import CandidateSet, PlanInputs
from iaco_dwa.dwa.trajectories import braking_candidates, candidates

__all__ = ["BrakingGenerator", "DynamicWindow"]


@dataclass(frozen=True)
class DynamicWindow:
    """The candidates of the dynamic window (:func:`~iaco_dwa.dwa.trajectories.candidates`), with Eq (10)'s
    ``w' = (v / v_max) w`` when ``inputs.angular_correction`` is on; each is sent as it is checked.

    It starts the candidate set: the set so far is not kept (it is the first generator).
    """

    name: str = "dynamic window"

    def generate(self, inputs: PlanInputs, current: CandidateSet) -> CandidateSet:
        v, w = candidates(inputs.state, inputs.params, inputs.angular_correction)
        return CandidateSet(v, w, v, w)


@dataclass(frozen=True)
class BrakingGenerator:
    """Adds braking paths, and with ``v_min < 0`` paths that stop and back off, to the set so far
    (:func:`~iaco_dwa.dwa.trajectories.braking_candidates`; not part of the paper).

    The set so far must hold constant arcs only (each sent as it is checked), as the window's do.
    """

    name: str = "braking paths"

    def generate(self, inputs: PlanInputs, current: CandidateSet) -> CandidateSet:
        v, w, cmd_v, cmd_w, braking = braking_candidates(inputs.state, inputs.params, current.v, current.w)
        return CandidateSet(v, w, cmd_v, cmd_w, braking)
