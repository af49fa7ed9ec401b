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


def test_a_log_cut_mid_way_recovers_all_but_the_last_chunk(carton_run, tmp_path) -> None:
    from sim.log import LogError, recover

    r, log = carton_run
    raw = log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(raw[: len(raw) * 2 // 3])
    with pytest.raises(LogError, match="--recover"):
        read_log(cut)
    rep = recover(cut, tmp_path / "back.mcap")
    back = read_log(tmp_path / "back.mcap")
    n = back.poses.shape[0]
    # chunks are flushed every simulated second: at most ~1 s of poses (10 ticks) plus the cut chunk is lost
    assert rep.messages > 0 and n > 0.5 * r.trajectory.shape[0]
    np.testing.assert_allclose(back.poses[:, :4], r.trajectory[:n, :4], atol=1e-6)


def test_same_seed_same_log(tmp_path) -> None:
    s = get_scenario("u_trap").with_(params={"scan.noise_std": 0.01, "scan.dropout": 0.05})
    a = run_episode(s, seed=5, log=tmp_path / "a.mcap")
    b = run_episode(s, seed=5, log=tmp_path / "b.mcap")
    c = run_episode(s, seed=6)
    np.testing.assert_array_equal(read_log(tmp_path / "a.mcap").poses, read_log(tmp_path / "b.mcap").poses)
    assert a.summary()["path_length_m"] == b.summary()["path_length_m"]
    assert not np.array_equal(a.trajectory, c.trajectory)  # the noise does depend on the seed


def test_mapping_steps_plan_on_the_scanned_grid() -> None:
    s = get_scenario("carton_room").with_(mapping=True)
    r = run_episode(s)
    assert r.outcome == "reached" and r.collisions == 0


@pytest.mark.render
def test_short_episode_video_has_one_frame_per_20th_second(tmp_path) -> None:
    import imageio_ffmpeg

    from sim.render import probe_gl

    if not probe_gl().available:
        pytest.skip("no offscreen GL backend")
    s = get_scenario("carton_room").with_(time_limit=2.0)
    r = run_episode(s, video=tmp_path / "v.mp4")
    assert r.video_path is not None, r.video_error
    reader = imageio_ffmpeg.read_frames(str(tmp_path / "v.mp4"))
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8) for f in reader]
    assert meta["codec"] == "h264"
    assert len(frames) == round(r.time * 20) + 20  # and the outcome is held for one second (sim/overlay.py)
    assert all(f.std() > 5 for f in frames)  # not blank


def test_ground_truth_option_drives_on_the_true_map() -> None:
    r = run_episode(get_scenario("carton_room").with_(ground_truth=True))
    assert r.outcome == "reached" and r.collisions == 0


def test_a_contact_shorter_than_a_control_tick_is_a_collision(monkeypatch: pytest.MonkeyPatch) -> None:
    # contacts are checked after every physics step (2 ms), not once a control tick (0.1 s): a contact that
    # lasts two physics steps in the middle of a tick ends the episode as a collision at the end of that tick
    from sim.robot import QBot

    def graze(self: QBot) -> bool:
        return 1.2339 < float(self.data.time) < 1.2381  # the steps ending at 1.234 and 1.236 s

    monkeypatch.setattr(QBot, "touching_obstacle", graze)
    r = run_episode(get_scenario("carton_room"))
    assert r.outcome == "collision"
    assert r.time == pytest.approx(1.3)
