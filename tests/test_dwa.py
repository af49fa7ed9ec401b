"""The dynamic window: window, Eq (10), rollout, critics with exact scores, admissibility, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iaco_dwa.dwa import (
    IDWA,
    ClearanceCritic,
    CriticContext,
    DWAParams,
    DWAPlanner,
    DWAWeights,
    HeadingCritic,
    Obstacles,
    RobotState,
    VelocityCritic,
    candidates,
    dynamic_window,
    rollout,
)
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap

P = DWAParams()
W = DWAWeights(0.2, 0.1, 0.1)
EMPTY = Obstacles.from_points(np.zeros((0, 2)))


def test_table3_defaults() -> None:
    assert (P.v_max, P.accel_v, P.v_resolution, P.dt, P.horizon) == (0.5, 0.2, 0.01, 0.1, 3.0)
    assert math.degrees(P.w_max) == pytest.approx(20.0)
    assert math.degrees(P.accel_w) == pytest.approx(50.0)
    assert math.degrees(P.w_resolution) == pytest.approx(1.0)
    assert P.steps == 30


@pytest.mark.parametrize(
    ("kw", "word"),
    [
        ({"v_max": -1.0}, "v_max"),
        ({"dt": 0.0}, "dt"),
        ({"normalisation": "l2"}, "normalisation"),
        ({"v_min": 0.6}, "v_min"),
        ({"horizon": 0.05}, "horizon"),
        ({"clearance_stride": 0}, "clearance_stride"),
    ],
)
def test_params_validated(kw: dict[str, object], word: str) -> None:
    with pytest.raises(ParameterError, match=word):
        DWAParams(**kw)  # type: ignore[arg-type]


def test_weights_and_state_validated() -> None:
    with pytest.raises(ParameterError, match="beta"):
        DWAWeights(0.1, -0.1, 0.1)
    with pytest.raises(ParameterError, match="yaw"):
        RobotState(0.0, 0.0, math.nan)


def test_paper_resolution_gives_55_candidates_at_cruise() -> None:
    v, w = candidates(RobotState(0, 0, 0, 0.3, 0.0), P, angular_correction=False)
    assert v.size == 55  # 5 speeds x 11 turn rates
    assert np.unique(v).size == 5 and np.unique(w).size == 11


@given(v0=st.floats(0.0, 0.5), w0=st.floats(-math.radians(20), math.radians(20)), corr=st.booleans())
def test_window_respects_both_accelerations(v0: float, w0: float, corr: bool) -> None:
    v, w = candidates(RobotState(0, 0, 0, v0, w0), P, angular_correction=corr)
    assert np.all(np.abs(v - v0) <= P.accel_v * P.dt + 1e-12)
    assert np.all(np.abs(w - w0) <= P.accel_w * P.dt + 1e-12)
    assert np.all((v >= P.v_min - 1e-12) & (v <= P.v_max + 1e-12))
    assert np.all(np.abs(w) <= P.w_max + 1e-12)


def test_window_limits() -> None:
    lo, hi, wlo, whi = dynamic_window(RobotState(0, 0, 0, 0.49, math.radians(18)), P)
    assert (lo, hi) == pytest.approx((0.47, 0.5))
    assert (wlo, whi) == pytest.approx((math.radians(13), math.radians(20)))


def test_eq10_scales_w_by_speed() -> None:
    s = RobotState(0, 0, 0, 0.25, 0.0)
    v, w_raw = candidates(s, P, angular_correction=False)
    _, w = candidates(s, P, angular_correction=True)
    np.testing.assert_allclose(w, v / P.v_max * w_raw)


def test_rollout_straight_and_arc() -> None:
    s = RobotState(1.0, 2.0, 0.0)
    tr = rollout(s, np.array([0.5, 0.5]), np.array([0.0, 0.1]), P)
    assert tr.shape == (2, 30, 3)
    np.testing.assert_allclose(tr[0, -1], [1.0 + 1.5, 2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(
        tr[1, -1], [1.0 + 5 * math.sin(0.3), 2.0 + 5 * (1 - math.cos(0.3)), 0.3], atol=1e-12
    )


def _ctx(traj: np.ndarray, goal: tuple[float, float], v: np.ndarray, clearance: np.ndarray) -> CriticContext:
    return CriticContext(
        RobotState(0, 0, 0), np.array(goal, float), v, np.zeros_like(v), traj[:, -1], clearance, P
    )


def test_heading_critic_exact() -> None:
    # Three trajectories ending at the origin facing +x, +y and -x; goal at (1, 0).
    traj = np.zeros((3, 2, 3))
    traj[:, -1, 2] = [0.0, math.pi / 2, math.pi]
    s = HeadingCritic().score(_ctx(traj, (1.0, 0.0), np.zeros(3), np.zeros(3)))
    np.testing.assert_allclose(s, [math.pi, math.pi / 2, 0.0], atol=1e-12)
    # End at (1, 1) facing +x, goal at (1, 2): 90 degrees off.
    traj2 = np.zeros((1, 1, 3))
    traj2[0, 0] = [1.0, 1.0, 0.0]
    assert HeadingCritic().score(_ctx(traj2, (1.0, 2.0), np.zeros(1), np.zeros(1)))[0] == pytest.approx(
        math.pi / 2
    )


def test_clearance_and_velocity_critics_exact() -> None:
    traj = np.zeros((3, 1, 3))
    c = ClearanceCritic().score(_ctx(traj, (1, 0), np.zeros(3), np.array([0.3, 2.0, np.inf])))
    np.testing.assert_allclose(c, [0.3, 1.0, 1.0])
    vel = VelocityCritic().score(_ctx(traj, (1, 0), np.array([-0.1, 0.0, 0.2]), np.zeros(3)))
    np.testing.assert_allclose(vel, [0.1, 0.0, 0.2])


def test_clearance_is_min_over_trajectory() -> None:
    # Straight ahead along +x from the origin; a point obstacle at (1, 0.5): closest at (1, 0) -> 0.5 - r.
    obs = Obstacles.from_points([[1.0, 0.5]])
    d = DWAPlanner().plan(RobotState(0, 0, 0, 0.5, 0.0), (5.0, 0.0), obs, W)
    i = int(np.flatnonzero((d.candidates[:, 0] == 0.5) & (np.abs(d.candidates[:, 1]) < 1e-12))[0])
    assert d.clearance[i] == pytest.approx(0.5 - P.robot_radius)
    assert d.critic("dist").raw[i] == pytest.approx(0.5 - P.robot_radius)


def test_sum_normalisation_and_totals() -> None:
    d = DWAPlanner().plan(RobotState(0, 0, 0.3, 0.2, 0.05), (4.0, 3.0), EMPTY, W)
    assert d.admissible and d.admissible_mask.all()
    for c in d.critics:
        assert c.normalised.sum() == pytest.approx(1.0)
        np.testing.assert_allclose(c.normalised, c.raw / c.raw.sum())
    expected = sum(c.weight * c.normalised for c in d.critics)
    np.testing.assert_allclose(d.total, expected)
    assert d.chosen == int(np.argmax(expected))
    assert (d.v, d.w) == (d.candidates[d.chosen, 0], d.candidates[d.chosen, 1])


def test_scaling_weights_picks_same_command() -> None:
    s = RobotState(0, 0, 0.3, 0.2, 0.05)
    obs = Obstacles.from_points([[1.0, 0.6], [1.2, 0.2]])
    a = DWAPlanner().plan(s, (4.0, 3.0), obs, DWAWeights(0.2, 0.1, 0.1))
    b = DWAPlanner().plan(s, (4.0, 3.0), obs, DWAWeights(2.0, 1.0, 1.0))
    assert a.chosen == b.chosen


def test_obstacle_ahead_rejects_forward_candidates() -> None:
    obs = Obstacles.from_points([[0.6, 0.0]])
    d = DWAPlanner().plan(RobotState(0, 0, 0, 0.3, 0.0), (5.0, 0.0), obs, W)
    straight = np.abs(d.candidates[:, 1]) < 1e-12
    assert not d.admissible_mask[straight].any()  # 0.9 m ahead within 3 s: a hit
    assert np.isneginf(d.total[straight]).all()
    assert np.isnan(d.critic("heading").raw[straight]).all()


def test_nothing_admissible_stops_and_turns() -> None:
    ring = 0.17 * np.stack([np.cos(np.linspace(0, 2 * np.pi, 24)), np.sin(np.linspace(0, 2 * np.pi, 24))], 1)
    d = DWAPlanner().plan(RobotState(0, 0, 0, 0.0, 0.0), (0.0, 5.0), Obstacles.from_points(ring), W)
    assert not d.admissible and d.chosen == -1 and d.v == 0.0
    assert d.w > 0  # the goal is to the left: turn counter-clockwise
    assert "no admissible" in d.reason
    np.testing.assert_allclose(d.trajectory[:, :2], 0.0, atol=1e-12)


def test_cannot_brake_within_horizon_rejected() -> None:
    p = DWAParams(horizon=1.0)  # stopping from v needs v^2/(2*0.2) <= v*1 s: v <= 0.4 m/s
    d = DWAPlanner(p).plan(RobotState(0, 0, 0, 0.45, 0.0), (5.0, 0.0), EMPTY, W)
    assert not d.admissible
    d2 = DWAPlanner(p).plan(RobotState(0, 0, 0, 0.39, 0.0), (5.0, 0.0), EMPTY, W)
    assert d2.admissible and np.all(d2.candidates[d2.admissible_mask, 0] <= 0.4 + 1e-12)
    assert not d2.admissible_mask[d2.candidates[:, 0] > 0.4 + 1e-12].any()


@given(
    seed=st.integers(0, 10_000),
    v0=st.floats(0.0, 0.5),
    w0=st.floats(-0.3, 0.3),
    corr=st.booleans(),
    stride=st.sampled_from([1, 3]),
    fast_turns=st.booleans(),
)
def test_chosen_trajectory_never_within_robot_radius(
    seed: int, v0: float, w0: float, corr: bool, stride: int, fast_turns: bool
) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-2.5, 2.5, (60, 2))
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) > 0.3]
    obs = Obstacles.from_points(pts)
    # fast_turns: arcs sweep more than pi over the horizon, so the sampled (KD-tree) clearance is used.
    if fast_turns:
        p = DWAParams(clearance_stride=stride, w_max=1.5, accel_w=3.0)
        w0 *= 5
    else:
        p = DWAParams(clearance_stride=stride)
    d = DWAPlanner(p).plan(RobotState(0, 0, rng.uniform(-3, 3), v0, w0), (3.0, 3.0), obs, W, corr)
    if d.admissible:
        fine = rollout(
            RobotState(0, 0, d.trajectory[0, 2] - d.w * p.dt),
            np.array([d.v]),
            np.array([d.w]),
            DWAParams(dt=p.dt / 20, horizon=p.horizon),
        )[0]
        assert obs.distance(fine[:, :2]).min() > p.robot_radius


def test_same_inputs_same_command() -> None:
    rng = np.random.default_rng(3)
    obs = Obstacles.from_points(rng.uniform(-3, 3, (200, 2)))
    s = RobotState(0.1, -0.2, 0.7, 0.3, 0.1)
    a = IDWA().command(s, (4.0, 4.0), obs)
    b = IDWA().command(s, (4.0, 4.0), obs)
    assert (a.decision.v, a.decision.w) == (b.decision.v, b.decision.w)
    np.testing.assert_array_equal(a.decision.total, b.decision.total)
    assert a.weights == b.weights


def test_idwa_modes() -> None:
    s = RobotState(0, 0, 0, 0.3, 0.1)
    fixed = IDWA.dwa(W).command(s, (4.0, 1.0), EMPTY)
    assert fixed.weights == W and fixed.fuzzy is None
    fz = IDWA().command(s, (4.0, 1.0), EMPTY)
    assert fz.fuzzy is not None and fz.weights.alpha == pytest.approx(fz.fuzzy.alpha)
    assert fz.gd == pytest.approx(math.hypot(4, 1)) and fz.hd == pytest.approx(math.atan2(1, 4))
    assert fz.od == math.inf
    # Eq (10) on: every candidate's w is at most (v / v_max) of the window's largest |w|.
    _, _, wlo, whi = dynamic_window(s, P)
    c = fz.decision.candidates
    assert np.all(np.abs(c[:, 1]) <= c[:, 0] / P.v_max * max(abs(wlo), abs(whi)) + 1e-12)
    one = IDWA.idwa1().command(s, (4.0, 1.0), EMPTY)
    assert np.unique(one.decision.candidates[:, 1]).size == 11


def test_obstacles_from_points_and_grid() -> None:
    assert EMPTY.nearest_distance(0, 0) == math.inf
    pill = Obstacles.from_points([[1.0, 0.0]], radius=0.3)
    assert pill.nearest_distance(0.0, 0.0) == pytest.approx(0.7)
    with pytest.raises(ParameterError, match="shape"):
        Obstacles.from_points(np.zeros((3, 3)))
    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    grid = GridMap(occ, resolution=1.0)
    g = Obstacles.from_grid(grid, edges=False)
    assert len(g) == 1  # one boundary cell, centre (2.5, 2.5)
    assert g.nearest_distance(4.5, 2.5) == pytest.approx(2.0 - 1 / math.sqrt(2))  # <= true 1.5
    ge = Obstacles.from_grid(grid, edges=True)
    assert ge.nearest_distance(0.5, 2.5) == pytest.approx(1.0 - 1 / math.sqrt(2))  # the west wall ring


@settings(max_examples=60)  # ~0.3 s an example: the count it had before the ci profile's 200
@given(seed=st.integers(0, 10_000), v_min=st.sampled_from([0.0, -0.2]), corr=st.booleans())
def test_arc_distance_equals_finely_sampled_path(seed: int, v_min: float, corr: bool) -> None:
    rng = np.random.default_rng(seed)
    obs = Obstacles.from_points(
        rng.uniform(-3, 3, (int(rng.integers(1, 80)), 2)), radius=float(rng.choice([0, 0.2]))
    )
    p = DWAParams(v_min=v_min)
    s = RobotState(0.3, -0.2, rng.uniform(-3, 3), rng.uniform(v_min, 0.5), rng.uniform(-0.3, 0.3))
    v, w = candidates(s, p, corr)
    limit = float(rng.choice([0.3, 0.6, 10.0]))  # the broad phase drops points beyond the limit
    exact = obs.arc_distance(s, v, w, p.horizon, limit=limit)
    fine = rollout(s, v, w, DWAParams(dt=0.0005, horizon=p.horizon))
    sampled = np.minimum(obs.distance(fine[:, :, :2]).min(axis=1), obs.nearest_distance(s.x, s.y))
    near = sampled < limit
    np.testing.assert_allclose(exact[near], sampled[near], atol=2e-4)  # 0.25 mm samples; float32 terms
    assert np.all(exact[~near] >= limit - 2e-4)
    # Where decisions are made (around the robot radius) it is never more optimistic than the path's own samples;
    # float32 expansion only blurs distances near 0 (deep inside an obstacle, rejected anyway).
    far = near & (sampled >= 0.05)
    assert np.all(exact[far] <= sampled[far] + 1e-5)


def test_arc_distance_nearly_straight_arcs() -> None:
    obs = Obstacles.from_points([[1.0, 0.3], [2.0, -0.25], [0.5, 0.0001]])
    v = np.array([0.5, 0.5, 0.5, 0.5, 0.2])
    w = np.array([2e-6, -2e-6, 1e-5, 0.0, 1e-4])  # turning radii up to 250 km
    d = obs.arc_distance(RobotState(0, 0, 0), v, w, 3.0)
    # At x = 0.5 m the arc has risen v * w * t^2 / 2 (t = 0.5 m / v): 0.0001 m minus that.
    np.testing.assert_allclose(d, [9.95e-5, 1.005e-4, 9.75e-5, 1e-4, 3.75e-5], atol=1e-8)


def test_grid_obstacles_keep_the_robot_off_the_cells() -> None:
    rows = ["........", "........", "...@@...", "...@@...", "........", "........"]
    grid = GridMap.from_strings(rows, resolution=0.25)  # 2 m x 1.5 m, a 0.5 m block in the middle
    obs = Obstacles.from_grid(grid)
    planner = DWAPlanner()
    admissible = 0
    for yaw in np.linspace(-np.pi, np.pi, 13):
        s = RobotState(0.4, 0.4, float(yaw), 0.2, 0.0)
        d = planner.plan(s, (1.6, 1.1), obs, W)
        if d.admissible:
            admissible += 1
            path = np.vstack([[s.x, s.y], d.trajectory[:, :2]])
            assert grid.path_clearance(path) > P.robot_radius  # exact distance to the squares and map edges
    assert admissible > 0


@pytest.mark.parametrize("w0", [0.0, 0.05])
def test_decision_trajectory_is_the_rollout_of_the_command(w0: float) -> None:
    s = RobotState(0.5, -0.3, 0.4, 0.2, w0)
    d = DWAPlanner().plan(s, (4.0, 0.0), Obstacles.from_points([[1.5, 0.4]]), W, keep_trajectories=False)
    np.testing.assert_allclose(d.trajectory, rollout(s, np.array([d.v]), np.array([d.w]), P)[0], atol=1e-12)
    full = DWAPlanner().plan(s, (4.0, 0.0), Obstacles.from_points([[1.5, 0.4]]), W, keep_trajectories=True)
    assert full.trajectories is not None and full.trajectories.shape == (d.candidates.shape[0], 30, 3)
    np.testing.assert_array_equal(full.trajectory, full.trajectories[full.chosen])
    assert (full.v, full.w) == (d.v, d.w)


def test_normalisation_over_admissible_only_and_minmax() -> None:
    s = RobotState(0, 0, 0, 0.3, 0.0)
    obs = Obstacles.from_points([[1.0, 0.2]])  # ahead, a little left: the left-turning candidates hit it
    d = DWAPlanner().plan(s, (5.0, 0.0), obs, W)
    m = d.admissible_mask
    assert 0 < m.sum() < m.size
    for c in d.critics:
        assert c.normalised[m].sum() == pytest.approx(1.0)
        assert np.all(c.normalised[~m] == 0.0)
    mm = DWAPlanner(DWAParams(normalisation="minmax")).plan(s, (5.0, 0.0), obs, W)
    h = mm.critic("heading")
    r = h.raw[m]
    np.testing.assert_allclose(h.normalised[m], (r - r.min()) / (r.max() - r.min()))
    assert mm.critic("velocity").normalised[m].max() == pytest.approx(1.0)


def test_compiled_arc_distance_equals_the_numpy_one(monkeypatch) -> None:
    import iaco_dwa.dwa.obstacles as dwa_mod
    from iaco_dwa.dwa import DWAParams, Obstacles, RobotState, _arc_geometry, candidates

    rng = np.random.default_rng(11)
    pts = rng.uniform(-2, 2, (300, 2))
    obs = Obstacles.from_points(pts, radius=0.05)
    for _ in range(20):
        st = RobotState(
            *rng.uniform(-0.5, 0.5, 2), rng.uniform(-3, 3), rng.uniform(0, 0.5), rng.uniform(-0.3, 0.3)
        )
        v, w = candidates(st, DWAParams(), False)
        geo = _arc_geometry(st, v, w, 3.0)
        fast = obs._arc_distance(st, v, w, 3.0, 1.2, geo)
        monkeypatch.setattr(dwa_mod, "HAVE_NUMBA", False)
        ref = obs._arc_distance(st, v, w, 3.0, 1.2, geo)
        monkeypatch.setattr(dwa_mod, "HAVE_NUMBA", True)
        finite = np.isfinite(ref)
        assert (np.isfinite(fast) == finite).all()
        np.testing.assert_allclose(fast[finite], ref[finite], atol=2e-5)  # the numpy path computes in float32
