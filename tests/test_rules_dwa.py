"""Two DWA rules that the planner tests reach only in passing: the last resort's turn in place
(:func:`rotate_in_place`: which way, how fast, and the minimum turn when the window still carries the opposite
one) and the sampled clearance check for sweeps of pi or more (:func:`sampled_clearance`: which samples are
checked, and the chord/sagitta margin between them)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from iaco_dwa.dwa import DWAParams, Obstacles, RobotState
from iaco_dwa.dwa.checks import sampled_clearance
from iaco_dwa.dwa.planner import rotate_in_place

# window of one tick: accel_w * dt = 0.2 rad/s either way of the current w
P = DWAParams(w_max=1.0, accel_w=2.0, dt=0.1, w_resolution=0.01)


def _turn(state: RobotState, goal: tuple[float, float], p: DWAParams = P) -> float:
    return rotate_in_place(state, np.array(goal), p)


def test_turns_towards_the_goal_from_anywhere() -> None:
    # robot at (3, -2), goal at (4, -1): bearing pi/4
    assert (
        _turn(RobotState(3.0, -2.0, 0.5), (4.0, -1.0)) == 0.2
    )  # goal 0.285 rad to the left: CCW, window edge
    assert _turn(RobotState(3.0, -2.0, 1.0), (4.0, -1.0)) == -0.2  # goal 0.215 rad to the right: CW
    assert _turn(RobotState(0.0, 0.0, 0.0), (1.0, 0.0)) == 0.2  # straight ahead: counter-clockwise
    assert _turn(RobotState(0.0, 0.0, 0.0), (-1.0, -1e-9)) == -0.2  # just right of straight behind: CW
    assert _turn(RobotState(1.0, 1.0, 0.0), (2.0, 1.5)) == 0.2  # 0.46 rad left (under 1 rad)


def test_turns_at_w_max_when_the_window_allows() -> None:
    wide = DWAParams(w_max=2.0, accel_w=30.0, dt=0.1)  # window +/-3 rad/s around 0: clipped to w_max
    assert _turn(RobotState(0.0, 0.0, 0.0), (0.0, 1.0), wide) == 2.0
    assert _turn(RobotState(0.0, 0.0, 0.0), (0.0, -1.0), wide) == -2.0


def test_an_opposite_turn_in_the_window_still_starts_the_right_one() -> None:
    # turning right at 0.2 rad/s: the window is [-0.4, 0.0]; towards a goal on the left the best in it is 0,
    # so it starts turning left at one tick's worth (accel_w * dt = 0.2)
    assert _turn(RobotState(0.0, 0.0, 0.0, w=-0.2), (0.0, 1.0)) == pytest.approx(0.2, abs=1e-15)
    assert _turn(RobotState(0.0, 0.0, 0.0, w=0.2), (0.0, -1.0)) == pytest.approx(-0.2, abs=1e-15)
    slow = DWAParams(w_max=0.1, accel_w=2.0, dt=0.1, w_resolution=0.01)  # a tick's worth above w_max: w_max
    assert _turn(RobotState(0.0, 0.0, 0.0, w=-0.2), (0.0, 1.0), slow) == pytest.approx(0.1, abs=1e-15)
    # turning right fast: the window [-0.7, -0.3] holds no left turn yet; it slows the right turn all it can
    assert _turn(RobotState(0.0, 0.0, 0.0, w=-0.5), (0.0, 1.0)) == pytest.approx(-0.3, abs=1e-15)


# -- sampled clearance --------------------------------------------------------------------------------------

R = 0.175
# 5 steps (horizon 0.5 s, dt 0.1 s), every 2nd checked: samples 1 and 3, and the last one (4), not 0 and 2
S = DWAParams(dt=0.1, horizon=0.5, clearance_stride=2)


def _line(y: float) -> np.ndarray:
    """A rollout of 5 samples along y = const at x = 0, 1, 2, 3, 4 (x, y, yaw)."""
    return np.array([[k, y, 0.0] for k in range(5)], dtype=float)


def _clearance(obstacle: tuple[float, float], v: float = 0.0, w: float = 0.0) -> float:
    c, _ = sampled_clearance(
        _line(0.0)[None], np.array([v]), np.array([w]), Obstacles.from_points([obstacle]), S
    )
    return float(c[0])


def test_checks_every_stride_th_sample_and_the_last() -> None:
    # an obstacle 0.5 m beside each sample in turn: seen at 1, 3 and 4; not at 0 and 2 (1 m from 1 or 3 instead)
    assert _clearance((1.0, 0.5)) == pytest.approx(0.5 - R)
    assert _clearance((3.0, 0.5)) == pytest.approx(0.5 - R)
    assert _clearance((4.0, 0.5)) == pytest.approx(0.5 - R)
    assert _clearance((2.0, 0.5)) == pytest.approx(math.hypot(1.0, 0.5) - R)
    assert _clearance((0.25, 0.0)) == pytest.approx(0.75 - R)  # on sample 0's side: 0.75 m from sample 1
    far = _clearance(
        (0.0, 50.0)
    )  # beyond robot radius + clearance cap: reported as inf (or at least the cap)
    assert far >= S.clearance_cap


def test_with_stride_3_only_samples_2_and_the_last_are_checked() -> None:
    s3 = DWAParams(dt=0.1, horizon=0.5, clearance_stride=3)
    for x, near in ((2.0, True), (3.0, False), (4.0, True)):
        c, _ = sampled_clearance(
            _line(0.0)[None], np.zeros(1), np.zeros(1), Obstacles.from_points([(x, 0.5)]), s3
        )
        assert c[0] == pytest.approx((0.5 if near else math.hypot(1.0, 0.5)) - R), x


def test_clearance_is_per_candidate() -> None:
    obs = Obstacles.from_points([(2.0, 0.5), (3.0, 10.75)])
    traj = np.stack([_line(0.0), _line(10.0)])
    c, _ = sampled_clearance(traj, np.zeros(2), np.zeros(2), obs, S)
    assert c == pytest.approx([math.hypot(1.0, 0.5) - R, 0.75 - R])


def test_margin_is_the_chord_dip_plus_the_arc_sagitta() -> None:
    # v = 0.5 m/s, w = 2 rad/s, samples h = 0.2 s apart: chord L = 0.1 m,
    # margin = L^2 / (8 r) + L |w| h / 8 = 0.00714 + 0.005 = 0.01214 m
    v, w, h = 0.5, 2.0, 0.2
    margin = (v * h) ** 2 / (8 * R) + v * h * w * h / 8
    assert margin == pytest.approx(0.012142857)
    for gap, hit in ((margin - 4e-4, True), (margin - 1e-5, True), (margin + 1e-5, False), (0.015, False)):
        c, collision = sampled_clearance(_line(0.0)[None], np.array([v]), np.array([-w]),
                                         Obstacles.from_points([(3.0, R + gap)]), S)  # fmt: skip
        assert c[0] == pytest.approx(gap, abs=1e-12) and bool(collision[0]) is hit, gap
    # standing still (v = 0): no chord, no margin: only a touch collides
    c, collision = sampled_clearance(_line(0.0)[None], np.zeros(1), np.array([3.0]),
                                     Obstacles.from_points([(3.0, R + 1e-6)]), S)  # fmt: skip
    assert not collision[0]
    c, collision = sampled_clearance(_line(0.0)[None], np.zeros(1), np.array([3.0]),
                                     Obstacles.from_points([(3.0, R)]), S)  # fmt: skip
    assert c[0] == 0.0 and collision[0]  # touching is a collision


# -- back-off paths: the forward stretch is checked too; the retreat check rejects them -----------------------


def _back_off(
    obstacles: list[tuple[float, float]], v: list[float], w: list[float], ahead: list[float]
) -> Any:
    """BackOffClearance and Retreat on candidates ``(v, w)`` (the backward arcs) whose forward stretches run
    ``ahead`` metres first (NaN: a path that does not back off), from the origin facing +x over 3 s."""
    from iaco_dwa.dwa import BackOffClearance, Retreat
    from iaco_dwa.dwa.parts import Admissibility, CandidateSet, PlanInputs, Rollouts
    from iaco_dwa.dwa.trajectories import BrakingPaths

    n = len(v)
    va, wa = np.array(v, dtype=float), np.array(w, dtype=float)
    braking = BrakingPaths(np.full(n, np.nan), np.zeros(n), np.array(ahead, dtype=float))
    inputs = PlanInputs(
        RobotState(0.0, 0.0, 0.0), np.array([5.0, 0.0]), Obstacles.from_points(obstacles), DWAParams()
    )
    rollouts = Rollouts.of(inputs, CandidateSet(va, wa, va, wa, braking))
    plain = Rollouts.of(inputs, CandidateSet(va, wa, va, wa))
    start = Admissibility.start(n)
    return (BackOffClearance().check(rollouts, start), Retreat().check(rollouts, start),
            BackOffClearance().check(plain, start), Retreat().check(plain, start))  # fmt: skip


def test_back_off_paths_are_checked_forwards_and_then_rejected_as_retreats() -> None:
    nan = math.nan
    # 0: does not back off; 1: 1 m straight on into the point at (0.9, 0); 2: 0.3 m straight on, 0.5 m from
    # (0, -0.5) at its start; 3: a right turn of radius 0.5 m (curvature w / v = -2 /m), 0.5 m along, around the point at its
    # centre (0, -0.5): 0.5 m from the whole arc; 4: the same circle for 2 m, sweeping 4 rad >= pi: rejected
    # unchecked; 5: turning on the spot (v = 0) before backing off: an unbounded curvature, rejected unchecked
    obstacles = [(0.9, 0.0), (0.0, -0.5)]
    v = [-0.2, -0.2, -0.2, -0.2, -0.2, 0.0]
    w = [0.0, 0.0, 0.0, 0.4, 0.4, 0.5]
    ahead = [nan, 1.0, 0.3, 0.5, 2.0, 0.3]
    back, retreat, back_plain, retreat_plain = _back_off(obstacles, v, w, ahead)
    assert back.name == "back-off clearance" and retreat.name == "retreat"
    assert back.ok.tolist() == [True, False, True, True, False, False]
    assert back.clearance is not None
    assert back.clearance[0] == math.inf and back.clearance[1] <= 0.0
    assert back.clearance[2] == pytest.approx(0.5 - R) and back.clearance[3] == pytest.approx(0.5 - R)
    assert back.clearance[4] == back.clearance[5] == -math.inf
    assert retreat.ok.tolist() == [True, False, False, False, False, False]  # every back-off path
    # without braking paths both pass everything
    assert back_plain.ok.all() and np.all(back_plain.clearance == math.inf) and retreat_plain.ok.all()
    assert retreat_plain.name == "retreat"


def test_a_forward_stretch_that_touches_is_a_collision() -> None:
    # 0.5 m straight on past a point 0.175 m (the robot radius) beside it: touching
    back, *_ = _back_off([(0.25, R)], [-0.2], [0.0], [0.5])
    assert back.clearance[0] == 0.0 and not back.ok[0]
    back, *_ = _back_off([(0.25, R + 1e-6)], [-0.2], [0.0], [0.5])
    assert back.ok[0] and back.clearance[0] == pytest.approx(1e-6, abs=1e-9)


# -- the speed cap of a tick ----------------------------------------------------------------------------------


def _cap(cmd_v: list[float], v_cap: float) -> Any:
    from iaco_dwa.dwa import SpeedCap
    from iaco_dwa.dwa.parts import Admissibility, CandidateSet, PlanInputs, Rollouts

    v = np.array(cmd_v, dtype=float)
    inputs = PlanInputs(RobotState(0.0, 0.0, 0.0), np.array([5.0, 0.0]), Obstacles.from_points([]), DWAParams(),
                        v_cap=v_cap)  # fmt: skip
    return SpeedCap().check(
        Rollouts.of(inputs, CandidateSet(v, 0 * v, v, 0 * v)), Admissibility.start(len(v))
    )


def test_speed_cap_rejects_what_is_faster_than_the_cap_or_the_slowest() -> None:
    verdict = _cap([0.1, 0.2, 0.2 + 5e-10, 0.2 + 1e-6, 0.3], 0.2)
    assert verdict.name == "speed cap" and verdict.ok.tolist() == [
        True,
        True,
        True,
        False,
        False,
    ]  # 1e-9 slack
    # the window's slowest is above the cap (braking as hard as it can): the slowest passes, nothing faster
    assert _cap([0.25, 0.3, 0.35], 0.2).ok.tolist() == [True, False, False]
    none = _cap([0.25, 0.3], math.inf)  # no cap: all pass
    assert none.name == "speed cap" and none.ok.tolist() == [True, True]
    assert _cap([], 0.2).ok.tolist() == [] and _cap([], math.inf).ok.shape == (0,)


# -- the static clearance check: exact arcs under pi, sampled rollouts from pi on, touching collides ----------


def _static(v: list[float], w: list[float], obstacles: list[tuple[float, float]]) -> Any:
    from iaco_dwa.dwa import StaticClearance
    from iaco_dwa.dwa.parts import Admissibility, CandidateSet, PlanInputs, Rollouts

    va, wa = np.array(v, dtype=float), np.array(w, dtype=float)
    inputs = PlanInputs(
        RobotState(0.0, 0.0, 0.0), np.array([5.0, 0.0]), Obstacles.from_points(obstacles), DWAParams()
    )
    return StaticClearance().check(
        Rollouts.of(inputs, CandidateSet(va, wa, va, wa)), Admissibility.start(len(va))
    )


def test_each_candidate_is_judged_as_if_alone() -> None:
    # 3 s horizon: w = 0 and 0.5 rad/s sweep under pi (exact arcs); 1.5 rad/s sweeps 4.5 rad (sampled)
    obstacles = [(0.255, 0.2), (0.3, 0.5), (-0.2, 0.35)]
    v, w = [0.1, 0.1, 0.1, 0.2], [0.0, 0.5, 1.5, -1.5]
    mixed = _static(v, w, obstacles)
    assert mixed.name == "static clearance"
    alone = [_static([vi], [wi], obstacles) for vi, wi in zip(v, w, strict=True)]
    assert mixed.clearance is not None
    assert mixed.clearance.tolist() == [float(a.clearance[0]) for a in alone]  # type: ignore[index]
    assert mixed.ok.tolist() == [bool(a.ok[0]) for a in alone]
    # w = 0 is checked exactly: 0.2 m beside (0.255, 0.2), which lies between two samples 0.01 m apart
    # (sampled, it would be hypot(0.005, 0.2) - r)
    assert mixed.clearance[0] == pytest.approx(0.2 - R, abs=1e-12)


def test_touching_is_a_collision_in_every_branch() -> None:
    # straight on 0.3 m past a point exactly the robot radius beside the path: clearance 0, a collision
    touch = [(0.15, R)]
    assert _static([0.1], [0.0], touch).clearance.tolist() == [0.0]  # type: ignore[union-attr]
    assert _static([0.1], [0.0], touch).ok.tolist() == [False]
    mixed = _static([0.1, 0.1], [0.0, 1.5], touch)
    assert mixed.clearance[0] == 0.0 and not mixed.ok[0]  # type: ignore[index]
    assert _static([0.1], [0.0], [(0.15, R + 1e-6)]).ok.tolist() == [True]


# -- delta of Eq (9), the planner's own arguments -------------------------------------------------------------


def test_normalise_over_the_admissible_only_and_zero_for_a_flat_row() -> None:
    from iaco_dwa.dwa.critics import normalise

    raw = np.array([[0.0, 0.0, 0.0, 5.0], [1.0, 2.0, 3.0, 4.0], [2.0, 2.0, 2.0, 9.0]])
    mask = np.array([True, True, True, False])
    for _ in range(3):  # fresh arrays each time: nothing may come from memory that was not written
        s = normalise(raw.copy(), mask, "sum")
        assert s.tolist() == [[0.0, 0.0, 0.0, 0.0], [1 / 6, 2 / 6, 3 / 6, 0.0], [1 / 3, 1 / 3, 1 / 3, 0.0]]
        m = normalise(raw.copy(), mask, "minmax")
        assert m.tolist() == [[0.0, 0.0, 0.0, 0.0], [0.0, 0.5, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0]]
    assert normalise(raw, np.zeros(4, dtype=bool), "sum").tolist() == [[0.0] * 4] * 3


def test_planner_arguments_reach_the_step() -> None:
    from iaco_dwa.dwa import DWAPlanner, DWAWeights

    planner, wts = DWAPlanner(), DWAWeights(0.8, 0.1, 0.1)
    s, goal, free = RobotState(0.0, 0.0, 0.0, v=0.2), [5.0, 0.0], Obstacles.from_points([])
    d = planner.plan(s, goal, free, wts)
    assert d.trajectories is None and d.v > 0.05  # defaults: no trajectories kept
    assert planner.plan(s, goal, free, wts, keep_trajectories=True).trajectories is not None
    # the tick's cap is applied: below the window, the slowest the robot can brake to (0.2 - accel_v dt)
    slowest = 0.2 - planner.params.accel_v * planner.params.dt
    assert planner.plan(s, goal, free, wts, v_cap=0.05).v == pytest.approx(slowest) and d.v > slowest + 0.01
    plain = planner.plan(s, goal, free, wts, angular_correction=False)
    assert (d.v, d.w, d.candidates.tolist()) == (plain.v, plain.w, plain.candidates.tolist())
    mine = DWAPlanner(moving_parts=planner.parts)
    assert mine.moving_parts is planner.parts and DWAPlanner().moving_parts is not planner.parts


def test_braking_parts_name_themselves_and_mark_their_paths() -> None:
    from iaco_dwa.dwa import BrakingCondition, BrakingGenerator, DynamicWindow, Retreat
    from iaco_dwa.dwa.parts import Admissibility, CandidateSet, PlanInputs, Rollouts

    inputs = PlanInputs(RobotState(0.0, 0.0, 0.0, v=0.3), np.array([5.0, 0.0]), Obstacles.from_points([]),
                        DWAParams())  # fmt: skip
    window = DynamicWindow().generate(inputs, CandidateSet.empty())
    out = BrakingGenerator().generate(inputs, window)
    assert out.braking is not None and len(out) > len(window)
    assert np.isfinite(out.braking.brake_from).sum() == len(out) - len(window)  # the added ones brake
    rollouts = Rollouts.of(inputs, window)
    start = Admissibility.start(len(window))
    assert BrakingCondition().check(rollouts, start).name == "braking condition"
    plain = Retreat().check(rollouts, start)  # no braking paths: all pass, as a boolean mask
    assert plain.ok.dtype == np.bool_ and plain.ok.all() and len(plain.ok) == len(window)
