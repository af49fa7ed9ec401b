"""The DWA against moving obstacles: constant-velocity check, braking paths, reversing arcs, evasion."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iaco_dwa.dwa import (
    BrakingPaths,
    DWAParams,
    DWAPlanner,
    DWAWeights,
    MovingPoints,
    Obstacles,
    RobotState,
    braking_candidates,
    moving_clearance,
    rollout,
)
from iaco_dwa.errors import ParameterError

P = DWAParams()  # horizon 3 s, radius 0.175 m, moving_step 0.05 s
R = P.robot_radius
W = DWAWeights(0.2, 0.2, 0.2)


def test_head_on_clearance_and_first_contact_by_hand() -> None:
    s = RobotState(0.0, 0.0, 0.0)
    v, w = np.array([0.3]), np.array([0.0])
    # a point 2 m ahead walking towards the robot at 0.2 m/s: the gap closes at 0.5 m/s, 1.5 m in 3 s
    c, first = moving_clearance(s, v, w, P, MovingPoints([[2.0, 0.0]], [[-0.2, 0.0]]))
    assert c[0] == pytest.approx(2.0 - 1.5 - R) and first[0] == math.inf
    # 1 m ahead at 0.5 m/s: d(t) = 1 - 0.8 t reaches R at t = 1.03125 s, in the interval [1.0, 1.05]
    c, first = moving_clearance(s, v, w, P, MovingPoints([[1.0, 0.0]], [[-0.5, 0.0]]))
    assert first[0] == pytest.approx(1.0)
    # the centres meet at t = 1.25 s (a sample; in between the bound is exact head-on): clearance -R
    assert c[0] == pytest.approx(-R)
    # the disc radius and stop_after: at 0.1 m/s the robot ends at 0.3 m, the point stopped at 0.8 m after 1 s
    slow = np.array([0.1])
    c, _ = moving_clearance(s, slow, w, P, MovingPoints([[2.0, 0.0]], [[-1.2, 0.0]], 0.05, stop_after=[1.0]))
    assert c[0] == pytest.approx(0.5 - R - 0.05)
    # turn_back: after 1 s (gap 2 - 1.5 t = 0.5) it walks back at 1.2 m/s, the gap grows at 0.9 m/s; in
    # [1, 1.05] s the bound (S = 1.5 m/s) is up to S h / 2 below the true 0.5
    c, _ = moving_clearance(
        s, v, w, P, MovingPoints([[2.0, 0.0]], [[-1.2, 0.0]], stop_after=[1.0], turn_back=[True])
    )
    assert 0.5 - 1.5 * 0.05 / 2 - 1e-9 <= c[0] + R <= 0.5 + 1e-9


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_moving_clearance_is_a_tight_lower_bound(seed: int) -> None:
    rng = np.random.default_rng(seed)
    s = RobotState(0.0, 0.0, rng.uniform(-3, 3))
    v = rng.uniform(-0.2, 0.5, 6)
    w = rng.uniform(-1.0, 1.0, 6)
    pts, vel = rng.uniform(-2, 2, (3, 2)), rng.uniform(-0.5, 0.5, (3, 2))
    mp = MovingPoints(pts, vel, 0.03)
    c, _ = moving_clearance(s, v, w, P, mp)
    t = np.linspace(0.0, 3.0, 6001)
    poses = rollout(s, v, w, DWAParams(dt=0.0005, horizon=3.0))[..., :2]  # (N, 6000, 2) at 0.5 ms
    robot = np.concatenate([np.zeros((len(v), 1, 2)), poses], axis=1)  # t = 0 included
    obs = pts[:, None, :] + vel[:, None, :] * t[None, :, None]
    d = np.hypot(robot[:, None, :, 0] - obs[None, :, :, 0], robot[:, None, :, 1] - obs[None, :, :, 1])
    true = d.min(axis=(1, 2)) - R - 0.03
    slack = (np.abs(v) + np.hypot(*vel.T).max()) * P.moving_step / 2
    assert np.all(c <= true + 1e-9)  # never optimistic
    assert np.all(c >= true - slack - 1e-9)  # at most S h / 2 pessimistic


def test_reversing_arc_by_hand() -> None:
    # v = -0.2 m/s, w = 0.5 rad/s from the origin facing +x: a circle of radius 0.4 about (0, -0.4), run
    # backwards: position (-0.4 sin(wt), -0.4 + 0.4 cos(wt))
    s = RobotState(0.0, 0.0, 0.0)
    tr = rollout(s, np.array([-0.2]), np.array([0.5]), P)[0]
    t = 2.0
    assert tr[19, 0] == pytest.approx(-0.4 * math.sin(0.5 * t), abs=1e-12)
    assert tr[19, 1] == pytest.approx(-0.4 + 0.4 * math.cos(0.5 * t), abs=1e-12)
    assert tr[19, 2] == pytest.approx(0.5 * t)
    obs = Obstacles.from_points([[0.0, -0.4]])  # the centre: 0.4 m from every point of the arc
    assert obs.arc_distance(s, np.array([-0.2]), np.array([0.5]), 3.0)[0] == pytest.approx(0.4, abs=1e-6)
    # 0.1 m outwards from the arc's middle (yaw 0.75 rad)
    mid = np.array([-0.5 * math.sin(0.75), -0.4 + 0.5 * math.cos(0.75)])
    assert Obstacles.from_points([mid]).arc_distance(s, np.array([-0.2]), np.array([0.5]), 3.0)[0] == (
        pytest.approx(0.1, abs=1e-6)
    )
    # straight back: a segment from 0 to (-0.6, 0)
    back = Obstacles.from_points([[-0.3, 0.25], [0.5, 0.0], [-1.0, 0.0]])
    assert back.arc_distance(s, np.array([-0.2]), np.array([0.0]), 3.0)[0] == pytest.approx(0.25)
    for pt, want in (([0.5, 0.0], 0.5), ([-1.0, 0.0], 0.4)):
        one = Obstacles.from_points([pt])
        assert one.arc_distance(s, np.array([-0.2]), np.array([0.0]), 3.0)[0] == pytest.approx(want)


def test_braking_candidates_by_hand() -> None:
    s = RobotState(0.0, 0.0, 0.0, v=0.5)
    p = DWAParams(w_max=math.radians(90.0), accel_w=math.radians(180.0))
    v0, w0 = np.array([0.48, 0.48, 0.5]), np.array([-0.1, 0.1, 0.0])
    v, w, cv, cw, b = braking_candidates(s, p, v0, w0)
    # from 0.5 m/s at 0.2 m/s^2: stops after 2.5 s and 0.625 m; as a 3 s arc that is v = 0.625 / 3
    np.testing.assert_allclose(v[3:], [0.625 / 3] * 2)
    np.testing.assert_allclose(w[3:], np.array([-0.1, 0.1]) / 0.48 * 0.625 / 3)  # same curvature
    np.testing.assert_allclose(cv[3:], [0.48, 0.48])  # the first command is the slowest row's
    np.testing.assert_allclose(cw[3:], [-0.1, 0.1])
    assert np.isnan(b.brake_from[:3]).all() and (b.brake_from[3:] == 0.5).all()
    # straight braking towards a point that walks in at 0.1 m/s: x_r(t) = 0.5 t - 0.1 t^2 (to 0.625 at
    # 2.5 s), x_o(t) = 1.2 - 0.1 t: the gap 1.2 - 0.6 t + 0.1 t^2 to 2.5 s, then 0.575 - 0.1 t, is smallest
    # at t = 3: 0.275 (it shrinks slower than the bound's rate S = 0.6 m/s: at most S h / 2 below)
    mp = MovingPoints([[1.2, 0.0]], [[-0.1, 0.0]])
    one = BrakingPaths(np.array([0.5]), np.array([0.0]), np.array([math.nan]))
    c, _ = moving_clearance(s, np.array([0.625 / 3]), np.array([0.0]), p, mp, one)
    assert 0.275 - R - 0.6 * 0.05 / 2 - 1e-9 <= c[0] <= 0.275 - R + 1e-9
    # with reversing (v_min = -0.2): stop after 2.5 s at 0.625 m, then back off for 0.5 s at 0.2 m/s^2: 2.5 cm
    pr = DWAParams(w_max=math.radians(90.0), accel_w=math.radians(180.0), v_min=-0.2)
    v, w, cv, cw, b = braking_candidates(s, pr, v0, w0)
    assert len(v) == 7
    np.testing.assert_allclose(v[5:], [(0.625 - 0.025) / 3] * 2)
    np.testing.assert_allclose(w[5:], np.array([-0.1, 0.1]) / 0.48 * 0.6 / 3)
    np.testing.assert_allclose(b.ahead[5:], [0.625, 0.625])
    assert (b.reverse_to[5:] == 0.2).all() and (b.reverse_to[:5] == 0.0).all()
    # at rest: no braking paths
    assert len(braking_candidates(RobotState(0.0, 0.0, 0.0), p, v0, w0)[0]) == 3


def test_stop_and_back_off_timing_by_hand() -> None:
    # from 0.2 m/s: stop after 1 s at 0.1 m, back off: 0.1 m in the next 1 s, then 0.2 m/s: at 3 s, -0.2 m.
    # A still point at (-0.5, 0) is nearest at the end, 0.3 m (reached at the full 0.2 m/s: the bound is
    # exact); one at (0.4, 0) at the stop, 0.3 m (approached slowly: the bound up to S h / 2 = 5 mm below)
    p = DWAParams(v_min=-0.2)
    s = RobotState(0.0, 0.0, 0.0, v=0.2)
    bp = BrakingPaths(np.array([0.2]), np.array([0.2]), np.array([0.1]))
    for pt, slack in (([-0.5, 0.0], 1e-9), ([0.4, 0.0], 0.2 * 0.05 / 2 + 1e-9)):
        c, _ = moving_clearance(s, np.array([-0.1]), np.array([0.0]), p, MovingPoints([pt], [[0.0, 0.0]]), bp)
        assert 0.3 - R - slack <= c[0] <= 0.3 - R + 1e-9


def test_stopped_robot_in_the_way_evades_backwards_or_aside() -> None:
    # robot at rest facing +x; a walker 1 m ahead comes at 0.5 m/s: standing still is hit after ~1.3 s
    p = DWAParams(v_min=-0.2, velocity_score="forward")
    s = RobotState(0.0, 0.0, 0.0)
    mp = MovingPoints([[1.0, 0.0]], [[-0.5, 0.0]])
    d = DWAPlanner(p).plan(s, (5.0, 0.0), Obstacles.from_points(np.zeros((0, 2))), W, moving=mp)
    assert not d.admissible and d.reason.startswith("evade")
    assert d.v < 0.0  # it backs off (the slowest contact)
    # without the moving obstacle the same window drives forwards
    d0 = DWAPlanner(p).plan(s, (5.0, 0.0), Obstacles.from_points(np.zeros((0, 2))), W)
    assert d0.admissible and d0.v > 0.0


def test_forward_velocity_score_and_validation() -> None:
    p = DWAParams(v_min=-0.2, velocity_score="forward")
    d = DWAPlanner(p).plan(RobotState(0, 0, 0), (5.0, 0.0), Obstacles.from_points(np.zeros((0, 2))), W)
    vel = d.critic("velocity").raw
    np.testing.assert_allclose(vel, np.maximum(d.candidates[:, 0], 0.0))
    with pytest.raises(ParameterError, match="velocity_score"):
        DWAParams(velocity_score="up")
    with pytest.raises(ParameterError, match="moving_step"):
        DWAParams(moving_step=0.0)
    with pytest.raises(ParameterError, match="velocities"):
        MovingPoints([[0.0, 0.0]], np.zeros((2, 2)))
    with pytest.raises(ParameterError, match="stop_after"):
        MovingPoints([[0.0, 0.0]], [[0.0, 0.0]], stop_after=[-1.0])


def test_rest_past_the_horizon_by_hand() -> None:
    # the robot stays put (v = w = 0); a point 3.5 m ahead walks in at 1 m/s. Within the 3 s horizon it gets
    # to 0.5 m (closing at the full rate S = 1 m/s: the bound is exact); standing there 1 s longer, the robot
    # is reached at 3.5 s, and the first interval whose bound reaches the robot's radius starts at 3.3 s
    s = RobotState(0.0, 0.0, 0.0)
    v, w = np.array([0.0]), np.array([0.0])
    mp = MovingPoints([[3.5, 0.0]], [[-1.0, 0.0]])
    c, first = moving_clearance(s, v, w, P, mp)
    assert c[0] == pytest.approx(0.5 - R) and math.isinf(first[0])
    c, first = moving_clearance(s, v, w, DWAParams(moving_rest=1.0), mp)
    assert c[0] == pytest.approx(-R) and first[0] == pytest.approx(3.3)
    # a point left out of the check past the horizon (rest_check False) counts within the horizon only
    c, first = moving_clearance(s, v, w, DWAParams(moving_rest=1.0), replace(mp, rest_check=[False]))
    assert c[0] == pytest.approx(0.5 - R) and math.isinf(first[0])
    # a path across a walker's way that is out of it (0.9 m on) before the walker (on x = 0.3 m) comes by at
    # 3 s stays clear however long it then stands; one that stops in the way (0.3 m on) does not
    lane = MovingPoints([[0.3, 3.0]], [[0.0, -1.0]])
    c, _ = moving_clearance(s, np.array([0.3, 0.1]), np.array([0.0, 0.0]), DWAParams(moving_rest=5.0), lane)
    tt = np.linspace(0.0, 8.0, 80001)
    true = float(np.hypot(np.minimum(0.3 * tt, 0.9) - 0.3, 3.0 - tt).min()) - R  # 0.576 m at 2.84 s, less R
    assert true - 1.3 * 0.05 / 2 - 1e-9 <= c[0] <= true + 1e-9 and c[1] < 0.0


def test_berth_is_kept_while_a_candidate_can_keep_it() -> None:
    # a person stands 0.6 m right of the way, 1.2 m ahead; at 0.3 m/s straight on the robot would pass 0.6 m
    # from them. With a 0.6 m berth the planner keeps 0.175 + 0.6 m away; with a berth nobody can keep it
    # drives as if there were none
    p = DWAParams(w_max=math.radians(90.0), accel_w=math.radians(180.0))
    s = RobotState(0.0, 0.0, 0.0, v=0.3)
    none = Obstacles.from_points(np.zeros((0, 2)))
    person = [[1.2, -0.6]]
    wt = DWAWeights(0.8, 0.0, 0.2)  # heading and speed only: the clearance critic would turn away by itself

    def nearest(d) -> float:  # type: ignore[no-untyped-def]
        return float(np.hypot(*(np.asarray(d.trajectory)[:, :2] - person[0]).T).min())

    free = DWAPlanner(p).plan(s, (5.0, 0.0), none, wt, moving=MovingPoints(person, [[0.0, 0.0]]))
    assert free.admissible and nearest(free) < R + 0.6
    kept = DWAPlanner(p).plan(s, (5.0, 0.0), none, wt, moving=MovingPoints(person, [[0.0, 0.0]], berth=[0.6]))
    assert kept.admissible and nearest(kept) >= R + 0.6 - 1e-9 and kept.v >= p.berth_speed
    huge = DWAPlanner(p).plan(s, (5.0, 0.0), none, wt, moving=MovingPoints(person, [[0.0, 0.0]], berth=[5.0]))
    assert huge.admissible and (huge.v, huge.w) == (free.v, free.w)


def test_rest_and_berth_validation() -> None:
    with pytest.raises(ParameterError, match="moving_rest"):
        DWAParams(moving_rest=-1.0)
    with pytest.raises(ParameterError, match="berth_speed"):
        DWAParams(berth_speed=math.nan)
    with pytest.raises(ParameterError, match="berth"):
        MovingPoints([[0.0, 0.0]], [[0.0, 0.0]], berth=[-0.1])
    with pytest.raises(ParameterError, match="berth"):
        MovingPoints([[0.0, 0.0]], [[0.0, 0.0]], berth=[0.1, 0.2])
    with pytest.raises(ParameterError, match="rest_check"):
        MovingPoints([[0.0, 0.0]], [[0.0, 0.0]], rest_check=[True, False])
