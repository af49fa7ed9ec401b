"""The kinds of part of the DWA pipeline, one interface each, and the values passed from stage to stage.

The model is Nav2's DWB: a local planner is trajectory generators, checks that reject, named critics that
score, and ways out when nothing is admissible. :meth:`DWAPlanner.plan <iaco_dwa.dwa.DWAPlanner.plan>` runs
them in the order of section 3.2:

1. every :class:`TrajectoryGenerator` in turn builds the :class:`CandidateSet` (the dynamic window and its
   samples, Eq (10); braking paths);
2. :meth:`Rollouts.of` rolls the set out over the horizon (exact constant-``(v, w)`` arcs);
3. every :class:`Check` in turn gives its :class:`Verdict`; the :class:`Admissibility` is their conjunction
   and the smallest clearance any of them found;
4. every :class:`Critic` scores all candidates (Eq (9)); the :class:`Evaluation` holds the breakdown;
5. the best admissible candidate is driven; when there is none, the first :class:`Fallback` that decides
   does.

A new behaviour is a new part in a :class:`DWAParts` list, never a new branch inside the planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from iaco_dwa.dwa.obstacles import MovingPoints, Obstacles
from iaco_dwa.dwa.params import DWAParams, DWAWeights, RobotState
from iaco_dwa.dwa.trajectories import BrakingPaths, _arc_geometry_end, rollout

__all__ = [
    "Admissibility",
    "CandidateSet",
    "Check",
    "Critic",
    "CriticContext",
    "CriticScore",
    "DWADecision",
    "DWAParts",
    "Evaluation",
    "Fallback",
    "PlanInputs",
    "Rollouts",
    "TrajectoryGenerator",
    "Verdict",
]


# ---------------------------------------------------------------------------------------------- values
@dataclass(frozen=True, eq=False)
class PlanInputs:
    """What one call of :meth:`DWAPlanner.plan <iaco_dwa.dwa.DWAPlanner.plan>` was given.

    Attributes:
        state: The robot now (world frame).
        goal: ``(2,)`` world goal [m].
        obstacles: The still obstacles.
        params: The planner's parameters.
        angular_correction: Eq (10) is on.
        keep_trajectories: Every candidate's trajectory is rolled out and returned.
        moving: Obstacles moving at constant velocity, or None.
        v_cap: Speed limit of this tick [m/s] (``inf``: none).
    """

    state: RobotState
    goal: np.ndarray
    obstacles: Obstacles
    params: DWAParams
    angular_correction: bool = False
    keep_trajectories: bool = False
    moving: MovingPoints | None = None
    v_cap: float = math.inf


@dataclass(frozen=True, eq=False)
class CandidateSet:
    """The candidates of one step, each ``(N,)``.

    Attributes:
        v, w: The constant-``(v, w)`` arcs that are checked and scored [m/s], [rad/s].
        cmd_v, cmd_w: The commands sent when a candidate wins (the arc's own, except for braking paths).
        braking: Which candidates are braking paths (None: none is).
    """

    v: np.ndarray
    w: np.ndarray
    cmd_v: np.ndarray
    cmd_w: np.ndarray
    braking: BrakingPaths | None = None

    @classmethod
    def empty(cls) -> CandidateSet:
        """No candidate: what the first generator starts from."""
        return cls(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0))

    def __len__(self) -> int:
        return int(self.v.shape[0])


@dataclass(frozen=True, eq=False)
class Rollouts:
    """The candidate set rolled out over the horizon.

    Attributes:
        inputs: What the step was given.
        candidates: The candidate set.
        horizon: ``T dt`` [s], the length of every path in time.
        geo: ``(curved, rad, cx, cy, ex, ey)`` of every arc relative to the start (``_arc_geometry``).
        end_poses: ``(N, 3)`` world ``(x, y, yaw)`` at the end of the horizon.
    """

    inputs: PlanInputs
    candidates: CandidateSet
    horizon: float
    geo: tuple[np.ndarray, ...]
    end_poses: np.ndarray
    _trajectories: list[np.ndarray] = field(default_factory=list, repr=False)

    @classmethod
    def of(cls, inputs: PlanInputs, candidates: CandidateSet) -> Rollouts:
        """Roll ``candidates`` out: the arcs' geometry and end poses, and every sampled pose when
        ``inputs.keep_trajectories`` asks for them (else only on demand, :meth:`trajectories`)."""
        state, p, v, w = inputs.state, inputs.params, candidates.v, candidates.w
        traj = [rollout(state, v, w, p)] if inputs.keep_trajectories else []
        horizon = p.steps * p.dt
        geo, end = _arc_geometry_end(state, v, w, horizon)
        return cls(inputs, candidates, horizon, geo, end, traj)

    @property
    def params(self) -> DWAParams:
        return self.inputs.params

    @property
    def state(self) -> RobotState:
        return self.inputs.state

    @property
    def v(self) -> np.ndarray:
        """``(N,)`` the arcs' linear speeds [m/s]."""
        return self.candidates.v

    @property
    def w(self) -> np.ndarray:
        """``(N,)`` the arcs' angular speeds [rad/s]."""
        return self.candidates.w

    def trajectories(self) -> np.ndarray:
        """``(N, T, 3)`` every candidate's sampled poses (:func:`rollout`), rolled out once when first asked."""
        if not self._trajectories:
            self._trajectories.append(rollout(self.state, self.v, self.w, self.params))
        return self._trajectories[0]

    @property
    def known_trajectories(self) -> np.ndarray | None:
        """The sampled poses if they were rolled out so far, else None."""
        return self._trajectories[0] if self._trajectories else None


@dataclass(frozen=True, eq=False)
class Verdict:
    """One check's answer for every candidate.

    Attributes:
        name: The check.
        ok: ``(N,)`` True where the candidate passes.
        clearance: ``(N,)`` the clearance [m] the check found (``inf``: none near), or None if it measures none.
    """

    name: str
    ok: np.ndarray
    clearance: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Admissibility:
    """The verdicts so far and what they add up to.

    Attributes:
        verdicts: The verdicts, in the order of the checks.
        mask: ``(N,)`` True where every verdict so far is ok.
        clearance: ``(N,)`` smallest clearance over the verdicts so far [m] (``inf``: none).
    """

    verdicts: tuple[Verdict, ...]
    mask: np.ndarray
    clearance: np.ndarray

    @classmethod
    def start(cls, n: int) -> Admissibility:
        """Before any check: all ``n`` candidates pass, nothing is near."""
        return cls((), np.ones(n, dtype=bool), np.full(n, math.inf))

    def add(self, verdict: Verdict) -> Admissibility:
        """These verdicts and ``verdict``."""
        clearance = (
            self.clearance if verdict.clearance is None else np.minimum(self.clearance, verdict.clearance)
        )
        return Admissibility((*self.verdicts, verdict), self.mask & verdict.ok, clearance)

    def passed(self, names: tuple[str, ...]) -> np.ndarray:
        """``(N,)`` True where every verdict called one of ``names`` is ok."""
        ok = np.ones(self.mask.shape, dtype=bool)
        for v in self.verdicts:
            if v.name in names:
                ok &= v.ok
        return ok


@dataclass(frozen=True)
class CriticContext:
    """What every critic may read in one control step.

    Attributes:
        state: The robot now.
        goal: ``(2,)`` world goal [m].
        v, w: ``(N,)`` candidate commands (as driven) [m/s], [rad/s].
        end_poses: ``(N, 3)`` predicted ``(x, y, yaw)`` at the end of the horizon.
        clearance: ``(N,)`` smallest predicted clearance robot surface to obstacle surface [m] (``inf``: none).
        params: The planner's parameters.
        trajectories: ``(N, T, 3)`` predicted poses when they were rolled out (logging, sampled clearance).
    """

    state: RobotState
    goal: np.ndarray
    v: np.ndarray
    w: np.ndarray
    end_poses: np.ndarray
    clearance: np.ndarray
    params: DWAParams
    trajectories: np.ndarray | None = None


@dataclass(frozen=True)
class CriticScore:
    """One critic's breakdown over the candidate set.

    Attributes:
        name: The critic.
        weight: Its weight in Eq (9).
        raw: ``(N,)`` raw scores (NaN for rejected candidates).
        normalised: ``(N,)`` scores after ``delta`` (0 for rejected candidates).
    """

    name: str
    weight: float
    raw: np.ndarray
    normalised: np.ndarray


@dataclass(frozen=True)
class DWADecision:
    """The outcome of one control step.

    Attributes:
        v: Commanded linear speed [m/s].
        w: Commanded angular speed [rad/s] (after Eq (10) when it is on).
        admissible: False when no candidate was admissible (then ``v = 0`` and ``w`` turns in place).
        reason: ``"ok"`` or why nothing was admissible.
        trajectory: ``(T, 3)`` predicted poses of the command (world ``x, y, yaw``).
        candidates: ``(N, 2)`` candidate ``(v, w)`` as rolled out.
        admissible_mask: ``(N,)`` True for candidates that were scored.
        clearance: ``(N,)`` smallest predicted clearance of every candidate [m] (``inf``: no obstacle near).
        critics: Per-critic raw and normalised scores.
        total: ``(N,)`` Eq (9) totals, ``-inf`` for rejected candidates.
        chosen: Index of the chosen candidate, ``-1`` when nothing was admissible.
        trajectories: ``(N, T, 3)`` all candidate trajectories, or None unless asked for.
    """

    v: float
    w: float
    admissible: bool
    reason: str
    trajectory: np.ndarray
    candidates: np.ndarray
    admissible_mask: np.ndarray
    clearance: np.ndarray
    critics: tuple[CriticScore, ...]
    total: np.ndarray
    chosen: int
    trajectories: np.ndarray | None = None

    def critic(self, name: str) -> CriticScore:
        """The breakdown of the critic called ``name``."""
        for c in self.critics:
            if c.name == name:
                return c
        raise KeyError(name)


@dataclass(frozen=True, eq=False)
class Evaluation:
    """A scored step: the rollouts, their admissibility and the critics' breakdown (Eq (9)).

    Attributes:
        rollouts: The candidate set rolled out.
        admissibility: The checks' verdicts.
        scores: Per-critic raw and normalised scores.
        total: ``(N,)`` Eq (9) totals, ``-inf`` for rejected candidates.
    """

    rollouts: Rollouts
    admissibility: Admissibility
    scores: tuple[CriticScore, ...]
    total: np.ndarray

    def decision(
        self, chosen: int, v: float, w: float, admissible: bool, reason: str, trajectory: np.ndarray
    ) -> DWADecision:
        """The decision to drive ``(v, w)`` (candidate ``chosen``, -1 for none) with this breakdown."""
        r = self.rollouts
        return DWADecision(
            v,
            w,
            admissible,
            reason,
            trajectory,
            np.stack([r.v, r.w], axis=1),
            self.admissibility.mask,
            self.admissibility.clearance,
            self.scores,
            self.total,
            chosen,
            r.known_trajectories if r.inputs.keep_trajectories else None,
        )


# ---------------------------------------------------------------------------------------------- interfaces
class TrajectoryGenerator(Protocol):
    """Builds the candidate set: each generator maps the set so far to the next one."""

    @property
    def name(self) -> str: ...

    def generate(self, inputs: PlanInputs, current: CandidateSet) -> CandidateSet:
        """The candidate set after this generator."""
        ...


class Check(Protocol):
    """An admissibility check: a candidate that fails any check is rejected, not scored."""

    @property
    def name(self) -> str: ...

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        """This check's verdict on every candidate; ``so_far`` holds the verdicts of the checks before it."""
        ...


class Critic(Protocol):
    """A named scoring term of Eq (9): higher raw scores are better."""

    @property
    def name(self) -> str:
        """The critic's name in logs and breakdowns."""
        ...

    def weight(self, weights: DWAWeights) -> float:
        """The critic's weight in Eq (9) this step."""
        ...

    def score(self, ctx: CriticContext) -> np.ndarray:
        """``(N,)`` raw scores of every candidate."""
        ...


class Fallback(Protocol):
    """A way out when no candidate is admissible."""

    @property
    def name(self) -> str: ...

    def decide(self, evaluation: Evaluation) -> DWADecision | None:
        """The decision, or None when this way out does not apply (the next fallback is asked)."""
        ...


@dataclass(frozen=True)
class DWAParts:
    """The parts of a planner, each list in the order it runs.

    Attributes:
        generators: Build the candidate set.
        checks: Reject candidates.
        critics: Score the candidates (Eq (9)).
        fallbacks: Decide when no candidate is admissible; the first that decides wins.
    """

    generators: tuple[TrajectoryGenerator, ...] = ()
    checks: tuple[Check, ...] = ()
    critics: tuple[Critic, ...] = ()
    fallbacks: tuple[Fallback, ...] = ()

    def __add__(self, addition: DWAParts) -> DWAParts:
        """These parts with an addition's: its generators, checks and critics run after these, its fallbacks
        are asked before these (a specific way out before the last resort)."""
        return DWAParts(
            self.generators + addition.generators,
            self.checks + addition.checks,
            self.critics + addition.critics,
            addition.fallbacks + self.fallbacks,
        )

    def names(self) -> dict[str, tuple[str, ...]]:
        """The parts' names by kind (``"generators"``, ``"checks"``, ``"critics"``, ``"fallbacks"``)."""
        return {
            "generators": tuple(p.name for p in self.generators),
            "checks": tuple(p.name for p in self.checks),
            "critics": tuple(p.name for p in self.critics),
            "fallbacks": tuple(p.name for p in self.fallbacks),
        }
