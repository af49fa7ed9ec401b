"""The DWA's parts through their interfaces: the default lists, and custom parts plugged into a planner."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from iaco_dwa.dwa import (
    MOVING_OBSTACLE_PARTS,
    PAPER_DWA,
    Admissibility,
    CandidateSet,
    CriticContext,
    DWADecision,
    DWAParams,
    DWAParts,
    DWAPlanner,
    DWAWeights,
    Evade,
    Evaluation,
    HeadingCritic,
    MovingPoints,
    Obstacles,
    PlanInputs,
    RobotState,
    Rollouts,
    StaticClearance,
    Verdict,
)
from iaco_dwa.errors import PlanningError

W = DWAWeights(0.2, 0.2, 0.2)
EMPTY = Obstacles.from_points(np.zeros((0, 2)))
S = RobotState(0.0, 0.0, 0.0, 0.2, 0.0)
GOAL_LEFT = (3.0, 3.0)  # ahead and to the left: the paper's DWA turns left


@dataclass(frozen=True)
class NoLeftTurns:
    """Rejects every candidate turning counter-clockwise."""

    name: str = "no left turns"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        return Verdict(self.name, rollouts.w <= 0.0)


@dataclass(frozen=True)
class RejectAll:
    name: str = "reject all"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        return Verdict(self.name, np.zeros(len(rollouts.candidates), dtype=bool))


@dataclass(frozen=True)
class RightTurns:
    """Scores clockwise turns, with a fixed weight far above Eq (9)'s."""

    name: str = "right turns"
    scale: float = 10.0

    def weight(self, weights: DWAWeights) -> float:
        return self.scale

    def score(self, ctx: CriticContext) -> np.ndarray:
        return np.maximum(-ctx.w, 0.0)


@dataclass(frozen=True)
class Reverse:
    name: str = "reverse"

    def decide(self, evaluation: Evaluation) -> DWADecision:
        traj = np.zeros((evaluation.rollouts.params.steps, 3))
        return evaluation.decision(-1, -0.1, 0.0, False, "reverse", traj)


@dataclass(frozen=True)
class Straight:
    """The one candidate ``(v, 0)`` at the current speed."""

    name: str = "straight"

    def generate(self, inputs: PlanInputs, current: CandidateSet) -> CandidateSet:
        v, w = np.array([inputs.state.v]), np.zeros(1)
        return CandidateSet(v, w, v, w)


def test_the_default_parts_are_the_papers_and_the_moving_ones_an_addition() -> None:
    planner = DWAPlanner()
    assert planner.parts is PAPER_DWA and planner.moving_parts is MOVING_OBSTACLE_PARTS
    assert PAPER_DWA.names() == {
        "generators": ("dynamic window",),
        "checks": ("static clearance", "braking condition", "speed cap"),
        "critics": ("heading", "dist", "velocity"),
        "fallbacks": ("stop and turn",),
    }
    assert [c.name for c in planner.critics] == ["heading", "dist", "velocity"]
    assert planner.parts_for(None) is PAPER_DWA
    assert planner.parts_for(MovingPoints(np.zeros((0, 2)), np.zeros((0, 2)))) is PAPER_DWA
    both = planner.parts_for(MovingPoints([[3.0, 0.0]], [[-0.2, 0.0]])).names()
    assert both == {
        "generators": ("dynamic window", "braking paths"),
        "checks": (
            "static clearance", "braking condition", "speed cap",
            "back-off clearance", "moving clearance", "retreat", "berth",
        ),
        "critics": ("heading", "dist", "velocity"),
        "fallbacks": ("evade", "stop and turn"),
    }  # fmt: skip
    # the evasion honours checks that exist
    assert set(Evade().honours) <= set(both["checks"])


def test_each_critic_takes_its_weight_of_eq_9() -> None:
    wt = DWAWeights(0.3, 0.5, 0.7)
    assert [c.weight(wt) for c in PAPER_DWA.critics] == [0.3, 0.5, 0.7]
    d = DWAPlanner().plan(S, GOAL_LEFT, EMPTY, wt)
    assert [(c.name, c.weight) for c in d.critics] == [("heading", 0.3), ("dist", 0.5), ("velocity", 0.7)]


def test_a_check_plugged_in_rejects_what_it_says() -> None:
    free = DWAPlanner().plan(S, GOAL_LEFT, EMPTY, W)
    assert free.admissible and free.w > 0.0
    parts = replace(PAPER_DWA, checks=(*PAPER_DWA.checks, NoLeftTurns()))
    d = DWAPlanner(parts=parts).plan(S, GOAL_LEFT, EMPTY, W)
    assert d.admissible and d.reason == "ok" and d.w <= 0.0
    assert not d.admissible_mask[d.candidates[:, 1] > 0.0].any()
    assert np.isneginf(d.total[d.candidates[:, 1] > 0.0]).all()
    # the same candidates, the others scored as before
    np.testing.assert_array_equal(d.candidates, free.candidates)


def test_a_critic_plugged_in_is_weighted_and_broken_down() -> None:
    parts = replace(PAPER_DWA, critics=(*PAPER_DWA.critics, RightTurns()))
    d = DWAPlanner(parts=parts).plan(S, GOAL_LEFT, EMPTY, W)
    assert d.admissible and d.w < 0.0  # its weight outvotes the heading
    right = d.critic("right turns")
    assert right.weight == 10.0
    np.testing.assert_allclose(d.total, sum(c.weight * c.normalised for c in d.critics))
    only_heading = DWAPlanner(parts=replace(PAPER_DWA, critics=(HeadingCritic(),))).plan(
        S, GOAL_LEFT, EMPTY, W
    )
    assert [c.name for c in only_heading.critics] == ["heading"] and only_heading.w > 0.0


def test_a_fallback_plugged_in_is_asked_before_the_last_resort() -> None:
    rejecting = replace(PAPER_DWA, checks=(*PAPER_DWA.checks, RejectAll()))
    d = DWAPlanner(parts=rejecting).plan(S, GOAL_LEFT, EMPTY, W)
    assert not d.admissible and d.chosen == -1 and d.v == 0.0
    assert d.reason == "no admissible candidate (all collide or cannot brake): stop and turn in place"
    with_reverse = rejecting + DWAParts(fallbacks=(Reverse(),))
    assert with_reverse.names()["fallbacks"] == ("reverse", "stop and turn")
    d = DWAPlanner(parts=with_reverse).plan(S, GOAL_LEFT, EMPTY, W)
    assert (d.v, d.w, d.reason, d.admissible) == (-0.1, 0.0, "reverse", False)
    with pytest.raises(PlanningError, match="no fallback decided"):
        DWAPlanner(parts=replace(rejecting, fallbacks=())).plan(S, GOAL_LEFT, EMPTY, W)


def test_a_generator_plugged_in_makes_the_candidates() -> None:
    d = DWAPlanner(parts=replace(PAPER_DWA, generators=(Straight(),))).plan(S, GOAL_LEFT, EMPTY, W)
    assert d.candidates.tolist() == [[0.2, 0.0]] and (d.v, d.w, d.chosen) == (0.2, 0.0, 0)


def test_admissibility_is_the_conjunction_and_the_smallest_clearance() -> None:
    a = Admissibility.start(3)
    assert a.mask.all() and np.isinf(a.clearance).all()
    a = a.add(Verdict("one", np.array([True, True, False]), np.array([0.5, 2.0, 1.0])))
    a = a.add(Verdict("two", np.array([True, False, True])))
    a = a.add(Verdict("three", np.array([True, True, True]), np.array([1.0, 0.25, math.inf])))
    assert a.mask.tolist() == [True, False, False]
    assert a.clearance.tolist() == [0.5, 0.25, 1.0]
    assert a.passed(("one", "three")).tolist() == [True, True, False]
    assert [v.name for v in a.verdicts] == ["one", "two", "three"]


def test_the_static_clearance_check_rejects_a_wall_ahead() -> None:
    wall = Obstacles.from_points([[0.6, y] for y in np.linspace(-2, 2, 81)])
    inputs = PlanInputs(S, np.array([5.0, 0.0]), wall, DWAParams())
    cands = PAPER_DWA.generators[0].generate(inputs, CandidateSet.empty())
    rollouts = Rollouts.of(inputs, cands)
    verdict = StaticClearance().check(rollouts, Admissibility.start(len(cands)))
    assert verdict.clearance is not None
    straight = np.flatnonzero(np.abs(cands.w) < 0.01)
    # every nearly straight path of the window (v >= 0.18 m/s: 0.54 m in 3 s) comes within the robot radius of the wall
    fast = straight[cands.v[straight] * 3.0 > 0.6 - 0.175]
    assert fast.size and not verdict.ok[fast].any()
    assert (verdict.clearance[fast] <= 0.0).all()
    assert rollouts.known_trajectories is None  # exact arcs: nothing was sampled
