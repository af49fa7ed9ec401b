"""End-to-end episodes in MuJoCo: reaching, not colliding, failing cleanly, logging, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from sim.episode import run_episode
from sim.log import read_log
from sim.scenarios import get_scenario


@pytest.fixture(scope="module")
def carton_run(tmp_path_factory):
    log = tmp_path_factory.mktemp("ep") / "carton.mcap"
    return run_episode(get_scenario("carton_room"), log=log), log


def test_carton_room_reached_without_touching_a_carton(carton_run) -> None:
    r, _ = carton_run
    assert r.outcome == "reached"
    assert r.collisions == 0
    assert r.min_clearance > 0.0
    goal = np.array(get_scenario("carton_room").goal)
    assert np.hypot(*(r.trajectory[-1, 1:3] - goal)) <= 0.15
    # the driven path is no shorter than the straight line and not absurdly longer than the plan
    assert np.hypot(*goal) < r.path_length < 1.3 * r.plan_length


def test_u_trap_dwa_alone_fails_where_iaco_dwa_goes_round() -> None:
    s = get_scenario("u_trap")
    alone = run_episode(s, planner="dwa")
    hybrid = run_episode(s, planner="iaco-dwa")
    assert alone.outcome in ("stuck", "timeout")
    assert hybrid.outcome == "reached" and hybrid.collisions == 0


def test_blind_robot_collides_and_stops_at_once() -> None:
    # no range sensing: the DWA sees nothing and the straight line runs into the U
    s = get_scenario("u_trap").with_(params={"scan.max_range": 0.51, "scan.min_range": 0.5})
    r = run_episode(s, planner="dwa")
    assert r.outcome == "collision"
    assert r.time < 15.0


def test_timeout_ends_the_episode_at_the_limit() -> None:
    s = get_scenario("carton_room").with_(time_limit=3.0)
    r = run_episode(s)
    assert r.outcome == "timeout"
    assert r.time == pytest.approx(3.0, abs=0.11)


def test_log_reads_back_one_pose_per_tick(carton_run) -> None:
    r, log = carton_run
    data = read_log(log)
    for topic in (
        "/robot/pose",
        "/tf",
        "/scan",
        "/map",
        "/plan/global",
        "/dwa/trajectories",
        "/fuzzy/weights",
        "/events",
    ):
        assert data.topics.get(topic, 0) > 0, topic
    assert data.poses.shape[0] == r.trajectory.shape[0]
    np.testing.assert_allclose(data.poses[:, :4], r.trajectory[:, :4], atol=1e-6)
    assert data.outcome is not None and data.outcome["outcome"] == "reached"


def test_same_seed_same_episode() -> None:
    s = get_scenario("u_trap")
    a = run_episode(s, seed=3)
    b = run_episode(s, seed=3)
    assert a.outcome == b.outcome
    np.testing.assert_array_equal(a.trajectory, b.trajectory)
    np.testing.assert_array_equal(a.commands, b.commands)
