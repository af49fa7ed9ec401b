"""Moving obstacles (sim/moving.py): scripted paths, seen by the scan, counted as collisions; re-planning."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from sim.episode import run_episode
from sim.log import read_log
from sim.moving import (
    MotionPredictor,
    MovingObstacles,
    MovingParams,
    corridor_grid,
    moving_contact,
    positions_at,
)
from sim.robot import QBot
from sim.scenarios import get_scenario, moving_scenario
from sim.scene import build_scene, compile_scene
from sim.sensors import RangeRingParams, RangeScanner


def _gap_to_movers(scenario, result) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Per control tick: the smallest distance [m] between the robot's disc and a moving cylinder."""
    mp = MovingParams(
        **{k.split(".", 1)[1]: v for k, v in scenario.params.items() if k.startswith("moving.")}
    )
    radii = np.array([o[5] for o in mp.obstacles])
    tr = result.trajectory
    return np.array([np.min(np.hypot(*(positions_at(mp, t) - xy).T) - radii) - 0.175
                     for t, xy in zip(tr[:, 0], tr[:, 1:3], strict=True)])  # fmt: skip


def test_positions_on_scripted_paths() -> None:
    p = MovingParams(obstacles=((0.0, 0.0, 2.0, 0.0, 0.5, 0.2, 1.0), (1.0, 1.0, 1.0, 1.0, 0.0, 0.3, 0.0)))
    assert positions_at(p, 0.5).tolist() == [[0.0, 0.0], [1.0, 1.0]]  # waits for t0
    assert positions_at(p, 3.0).tolist() == [[1.0, 0.0], [1.0, 1.0]]
    assert positions_at(p, 10.0).tolist() == [[2.0, 0.0], [1.0, 1.0]]  # stops at the end
    back = MovingParams(obstacles=p.obstacles, pingpong=True)
    assert positions_at(back, 6.0)[0].tolist() == [1.5, 0.0]  # 2.5 m driven: to the end and 0.5 m back
    with pytest.raises(ParameterError, match="7 finite numbers"):
        MovingParams(obstacles=((0.0, 0.0, 1.0),))
    with pytest.raises(ParameterError, match="radius > 0"):
        MovingParams(obstacles=((0.0, 0.0, 1.0, 1.0, 0.3, 0.0, 0.0),))


def test_moving_obstacle_is_seen_and_touching_it_is_a_collision() -> None:
    grid = corridor_grid(4.0, 2.0)
    hook = MovingObstacles(MovingParams(obstacles=((2.0, 1.0, 0.5, 1.0, 1.0, 0.2, 0.0),)))
    spec = build_scene(grid, (0.5, 1.0, 0.0))
    hook.add_to_spec(spec)
    m = compile_scene(spec)
    d = mujoco.MjData(m)
    qbot = QBot(m, d)
    qbot.set_pose(0.5, 1.0, 0.0)
    hook.attach(SimpleNamespace(model=m, data=d), None)
    mujoco.mj_forward(m, d)
    scanner = RangeScanner(m, d, RangeRingParams(count=4, min_range=0.1))  # rays at -180, -90, 0, 90 deg
    scan = scanner.scan()
    # straight ahead: the cylinder's face at 2.0 - 0.2 m, seen from the scan origin on the robot's axis
    assert scan.ranges[2] == pytest.approx(1.3, abs=1e-6)
    assert not qbot.touching_obstacle()
    d.time = 1.2  # the obstacle has come 1.2 m closer: it stands where the robot is
    hook.before_step(None)
    for _ in range(5):
        mujoco.mj_step(m, d)
    assert qbot.touching_obstacle()
    assert [e[1] for e in hook.events] == ["moving_start"]


def test_motion_predictor_extrapolates_small_moving_clusters_only() -> None:
    pred = MotionPredictor(horizon=1.0, step=0.5, smoothing=1.0)
    blob = np.array([[2.0, 0.0], [2.0, 0.05], [2.0, 0.1]])
    wall = np.stack([np.full(30, 5.0), np.linspace(-1.5, 1.5, 30)], axis=1)
    assert len(pred.update(0.0, np.vstack([blob, wall]), (0.0, 0.0), keep_out=0.3)) == 0
    up, east = np.array([0.0, 0.04]), np.array([0.04, 0.0])  # 4 cm in 0.1 s
    out = pred.update(0.1, np.vstack([blob + up, wall + east]), (0.0, 0.0), keep_out=0.3)
    # the blob moves at 0.4 m/s in +y: copies 0.2 m and 0.4 m further on; the wall is too wide to move
    want = np.vstack([blob + 6 * up, blob + 11 * up])
    np.testing.assert_allclose(out, want, atol=1e-9)


def test_motion_predictor_marks_who_stands_and_could_move() -> None:
    pred = MotionPredictor(smoothing=1.0)
    person = np.array([[2.0, 0.0], [2.0, 0.05], [2.0, 0.1], [2.0, 0.15]])
    walker = np.array([[1.0, -1.0], [1.05, -1.0], [1.1, -1.0]])
    stray = np.array([[0.0, 2.0]])
    wall = np.stack([np.full(30, 5.0), np.linspace(-1.5, 1.5, 30)], axis=1)
    pred.moving_points(0.0, np.vstack([person, walker, stray, wall]))
    _, _, moving = pred.moving_points(0.1, np.vstack([person, walker + np.array([0.0, 0.05]), stray, wall]))
    want = np.zeros(len(moving), dtype=bool)
    want[:4] = True  # the person: compact and still; the walker moves, the stray hit is one, the wall is wide
    np.testing.assert_array_equal(pred.standing, want)
    np.testing.assert_array_equal(moving[4:7], True)


def test_standing_berth_is_checked() -> None:
    from sim.agents import AgentConfig

    with pytest.raises(ParameterError, match="standing_berth"):
        AgentConfig(standing_berth=-0.5)


def test_crossing_obstacle_is_avoided() -> None:
    s = moving_scenario("carton_crossing", 0.5)
    r = run_episode(s)
    gap = _gap_to_movers(s, r)
    assert r.outcome == "reached" and r.collisions == 0
    # it was in the way (came within 0.3 m of the robot), and was never touched
    assert 0.0 < gap.min() < 0.3


def test_blocked_corridor_replans_and_goes_the_other_way(tmp_path: Path) -> None:
    s = get_scenario("corridor_blocked")
    r = run_episode(s, log=tmp_path / "b.mcap")
    assert r.outcome == "reached"
    assert r.plan[:, 1].max() < 1.2  # the first plan ran through the south corridor
    assert r.trajectory[:, 2].max() > 2.8  # the robot went round by the north corridor
    events = [e.name for e in read_log(tmp_path / "b.mcap").events]
    assert "replan" in events


def test_blocked_corridor_without_replanning_stays_stuck() -> None:
    s = get_scenario("corridor_blocked")
    s = s.with_(params={**s.params, "agent.replan_after": 0.0}, time_limit=40.0)
    r = run_episode(s)
    assert r.outcome in ("stuck", "timeout") and r.trajectory[:, 2].max() < 1.2


def test_unavoidable_collision_is_reported() -> None:
    s = get_scenario("corridor_squeeze")
    r = run_episode(s)
    assert r.outcome == "collision" and r.collisions >= 1
    assert _gap_to_movers(s, r)[-1] < 0.02  # it is the moving obstacle the robot touches


#: The profile the moving scenes ran when each of their parts was added (the "before" runs below switch one part
#: off there); the "after" runs are the default profile's, which holds those parts (issue 14).
BEFORE = "moving"

#: The configuration of the moving scenes before ``agent.predict_mode = "velocity"`` (still strips, no reversing,
#: no occlusion-aware tracking or speed, no turn on the spot).
STRIP = {"agent.predict_mode": "strip", "dwa.v_min": 0.0, "dwa.velocity_score": "abs",
         "agent.predict_occlusion": False, "agent.occlusion_reaction": 0.0, "agent.sharp_turn": 0.0}  # fmt: skip


def _bench_case(name: str, speed: float, seed: int, **params: object):  # type: ignore[no-untyped-def]
    """The bench_robust episode: seed k starts every obstacle 0.5 k s later."""
    s = moving_scenario(name, speed)
    obs = [[*o[:6], o[6] + 0.5 * seed] for o in s.params["moving.obstacles"]]
    return s.with_(params={**s.params, "moving.obstacles": obs, **params})


def test_crossing_that_hit_a_waiting_robot_is_now_avoided() -> None:
    # carton_crossing at 0.35 m/s, bench seed 1: with still strips the robot waited inside the walker's sweep
    # and was hit; checked against the walker's motion it keeps clear and arrives
    old = _bench_case("carton_crossing", 0.35, 1, **STRIP).with_(profile=BEFORE)
    r_old = run_episode(old, seed=1)
    assert r_old.outcome == "collision"
    contact = moving_contact(MovingParams(old.params["moving.obstacles"], pingpong=True), r_old.trajectory)
    assert (
        contact is not None and contact.robot_not_closing
    )  # the walker ran into a robot that was not closing in
    s = _bench_case("carton_crossing", 0.35, 1)
    r = run_episode(s, seed=1)
    assert r.outcome == "reached" and r.collisions == 0


def test_corridor_head_on_the_robot_yields_and_arrives() -> None:
    # a walker down the middle of the corridor at 0.5 m/s: before, the robot stopped in its way and was hit
    s = _bench_case("corridor_headon", 0.5, 0)
    r = run_episode(s, seed=0)
    assert r.outcome == "reached" and r.collisions == 0
    gap = _gap_to_movers(s, r)
    assert gap.min() > 0.0
    # it stepped aside: at the moment of passing it was off the walker's line by more than the two radii
    t_pass = int(np.argmin(gap))
    assert abs(r.trajectory[t_pass, 2] - 1.0) > 0.2 + 0.175


@pytest.mark.parametrize(
    ("name", "speed", "delay"), [("corridor_headon", 0.35, 4.0), ("carton_headon", 0.2, 6.0)]
)
def test_head_on_walker_setting_off_later_is_passed_on_a_side(name: str, speed: float, delay: float) -> None:
    # the walker sets off later, so it meets the robot mid-way: without keeping to a side the robot drove on
    # in the walker's line, braked late and was run into (issue 19; corridor 0.35 m/s, 4 s: hit at 11.2 s)
    s = moving_scenario(name, speed).with_(params={**moving_scenario(name, speed).params,
                                                   "moving.start_delay": delay})  # fmt: skip
    r_old = run_episode(s.with_(params={**s.params, "agent.pass_side": "off"}, profile=BEFORE))
    assert r_old.outcome == "collision"
    r = run_episode(s)
    assert r.outcome == "reached" and r.collisions == 0 and r.behaviours.get("keep_side", 0) > 0
    gap = _gap_to_movers(s, r)
    assert gap.min() > 0.0


def test_start_delay_shifts_every_walker() -> None:
    p = MovingParams(((0.0, 0.0, 4.0, 0.0, 0.5, 0.2, 1.0),), start_delay=2.0)
    assert positions_at(p, 3.0)[0, 0] == 0.0 and positions_at(p, 4.0)[0, 0] == pytest.approx(0.5)
    with pytest.raises(ParameterError):
        MovingParams(start_delay=-1.0)


#: What the moving scenes had before the check past the horizon and the berth from people standing.
NO_REST = {"dwa.moving_rest": 0.0, "agent.standing_berth": 0.0}

#: What the moving scenes had before occlusion-aware tracking and speed (sim.scenarios.MOVING_PARAMS).
NO_OCCLUSION = {"agent.predict_occlusion": False, "agent.occlusion_reaction": 0.0, "agent.sharp_turn": 0.0,
                **NO_REST}  # fmt: skip


@pytest.mark.parametrize(
    ("name", "speed", "seed", "before"),
    [
        # before occlusion-aware tracking and speed: a walker steps out from behind a carton 1.1 m ahead of a
        # robot at 0.4 m/s; the robot passed just ahead of the walker and was pinned to the wall
        ("carton_crossing", 0.5, 5, NO_OCCLUSION),
        ("corridor_crossing", 0.2, 0, NO_OCCLUSION),
        # before the check past the horizon and the berth: a walker standing at the wall starts across as the
        # robot passes it; the robot stopped at the end of its horizon in the walker's way
        ("corridor_crossing", 0.5, 7, NO_REST),
        ("carton_crossing", 0.5, 9, NO_REST),
    ],
)
def test_crossings_that_hit_a_robot_not_closing_in_are_now_avoided(
    name: str, speed: float, seed: int, before: dict[str, object]
) -> None:
    old = _bench_case(name, speed, seed, **before).with_(profile=BEFORE)
    r_old = run_episode(old, seed=seed)
    assert r_old.outcome == "collision" and r_old.contact is not None and r_old.contact.robot_not_closing
    s = _bench_case(name, speed, seed)
    r = run_episode(s, seed=seed)
    assert r.outcome == "reached" and r.collisions == 0
    assert _gap_to_movers(s, r).min() > 0.0


@pytest.mark.parametrize("first_measured", [False, True])
def test_a_new_track_reads_its_first_measured_speed_not_half_of_it(first_measured: bool) -> None:
    # a blob at 1.2 m/s (12 cm a scan): the first scan takes it up (velocity unknown), the second measures the
    # shift. Averaged (smoothing 0.5) with the unknown's zero it read 0.6 m/s, then 0.9; measured: 1.2 at once.
    pred = MotionPredictor(smoothing=0.5, first_measured=first_measured)
    blob = np.array([[2.0, 0.0], [2.0, 0.05], [2.0, 0.1]])
    step = np.array([0.0, 0.12])
    speeds = []
    for k in range(4):
        _, vel, _ = pred.moving_points(0.1 * k, blob + k * step)
        speeds.append(float(np.hypot(*vel[0])) if len(vel) else 0.0)
    want = [0.0, 1.2, 1.2, 1.2] if first_measured else [0.0, 0.6, 0.9, 1.05]
    np.testing.assert_allclose(speeds, want, atol=1e-9)


def test_a_track_lost_for_a_scan_starts_again_from_its_measurement() -> None:
    pred = MotionPredictor(smoothing=0.5, first_measured=True)
    blob = np.array([[2.0, 0.0], [2.0, 0.05], [2.0, 0.1]])
    step = np.array([0.0, 0.12])
    pred.moving_points(0.0, blob)
    pred.moving_points(0.1, blob + step)  # measured: 1.2 m/s
    pred.moving_points(0.2, np.zeros((0, 2)))  # lost (hidden for a scan)
    pred.moving_points(0.3, blob + 3 * step)  # taken up again: unknown
    _, vel, _ = pred.moving_points(0.4, blob + 4 * step + np.array([0.05, 0.0]))  # now turning east a little
    np.testing.assert_allclose(vel[0], [0.5, 1.2], atol=1e-9)
