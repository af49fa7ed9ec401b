"""One default profile for every map (issue 14): the moving scenes and DynaBARN run it; the rooms worlds that
ended stuck with its moving parts reach; the occlusion-aware speed waits until something was seen walking."""

from __future__ import annotations

import numpy as np
import pytest

from iaco_dwa.dwa import MovingPoints
from sim.agents.occlusion import MoversSeen
from sim.episode import run_episode
from sim.profiles import DEFAULT_PROFILE, get_profile
from sim.scenarios import Scenario, get_scenario, moving_scenario, scenario_names

pytestmark = pytest.mark.slow


def test_every_registered_scene_runs_the_default_profile() -> None:
    # a robot does not know which scenario it is in: no registered scene names a profile of its own
    assert all(get_scenario(n).profile is None for n in scenario_names())
    qbot = get_profile(DEFAULT_PROFILE).params
    moving = get_profile("moving").params
    # what acts on tracked movers and occlusions is the moving profile's (chosen on the moving scenes)
    for key in ("agent.predict_s", "agent.predict_mode", "agent.predict_occlusion", "agent.occlusion_reaction",
                "agent.sharp_turn_moving_gap", "dwa.moving_rest", "agent.standing_berth", "agent.pass_side",
                "dwa.v_min", "agent.pass_standing", "agent.pass_narrow"):  # fmt: skip
        assert qbot[key] == moving[key], key
    # 0.2 m from still obstacles (the static maps' margin), the moving profile's 0.175 m from movers
    assert qbot["dwa.robot_radius"] == 0.2
    assert qbot["dwa.moving_radius"] == moving["dwa.robot_radius"] == 0.175


#: The parameter groups of the robot's behaviour (its planners and their parts): a scene or a benchmark sets none
#: of them. (``scan.*`` and ``robot.*`` are sensor and body facts; ``moving.*`` and ``fault.*`` the world.)
BEHAVIOUR_GROUPS = ("agent", "dwa", "aco", "subgoal", "follower")


def _behaviour_keys(s: Scenario) -> list[str]:
    return sorted(k for k in s.params if k.partition(".")[0] in BEHAVIOUR_GROUPS)


def test_no_scene_or_benchmark_turns_a_robot_behaviour_on() -> None:
    from sim.dynabarn import DYNABARN_PARAMS, QBOT_LIMITS

    # the check catches a scene that turns a behaviour on (corridor_blocked's re-plan before issue 14 closed)
    blocked = get_scenario("corridor_blocked")
    assert _behaviour_keys(blocked.with_(params={**blocked.params, "agent.replan_after": 3.0})) == [
        "agent.replan_after"
    ]
    for name in (*scenario_names(), "rooms:0", "barn:0"):
        assert _behaviour_keys(get_scenario(name)) == [], name
    # DynaBARN's rule (the QBot at its real limits) and nothing else: not the tracked-cluster width
    assert (
        set(DYNABARN_PARAMS) == set(QBOT_LIMITS) == {"dwa.v_max", "dwa.accel_v", "dwa.w_max", "dwa.accel_w"}
    )
    assert _behaviour_keys(get_scenario("dynabarn:0")) == sorted(QBOT_LIMITS)
    # what they were: in the one profile
    qbot = get_profile(DEFAULT_PROFILE).params
    assert qbot["agent.replan_after"] == 3.0 and qbot["agent.replan_unmapped"] is True
    assert qbot["agent.predict_extent"] == 1.2


def test_a_person_who_stood_in_the_corridor_starts_no_replan() -> None:
    # corridor head-on, walker at 0.35 m/s setting off 5 s late (+ 2 s, seed 4): the robot waits in its lane while
    # the walker passes (no progress for 3 s); the memory still holds the hits where the walker stood, on the
    # goal (unless the free-space clearing has forgotten them). Counting remembered hits, with the clearing off,
    # the re-plan walled the goal in and the robot ended stuck beside it; counting only what the scan sees now,
    # nothing blocks the path and it reaches.
    s = moving_scenario("corridor_headon", 0.35)
    obs = [[*o[:6], o[6] + 0.5 * 4] for o in s.params["moving.obstacles"]]
    s = s.with_(params={**s.params, "moving.obstacles": obs, "moving.start_delay": 5.0})
    r = run_episode(s, seed=4)
    assert r.outcome == "reached" and r.collisions == 0 and "replan" not in r.behaviours
    old = run_episode(
        s.with_(params={**s.params, "agent.replan_unmapped": False, "agent.memory_clear": False}), seed=4
    )
    assert old.outcome == "stuck" and old.behaviours.get("replan", 0) > 0


def test_memory_keeps_old_hits_only_where_the_sensor_cannot_see_again() -> None:
    from sim.agents.memory import ObstacleMemory
    from sim.episode import _configs

    # the Kinect's 0.5 m blind zone: 0.6 m as the static maps always had it (bit for bit); the moving scenes'
    # laser ring sees from 0.15 m: 0.25 m, so a walker's hits 0.3 m away do not stay for ever
    static, _, scan_s, _ = _configs(get_scenario("carton_room"))
    walking, _, scan_w, _ = _configs(get_scenario("corridor_headon"))
    assert (scan_s.min_range, static.memory_blind_radius) == (0.5, 0.6)
    assert (scan_w.min_range, walking.memory_blind_radius) == (0.15, 0.25)
    for blind, kept in ((static.memory_blind_radius, 1), (walking.memory_blind_radius, 0)):
        mem = ObstacleMemory(keep_s=10.0, blind=blind)
        mem.update(0.0, np.array([[0.3, 0.0]]), (0.0, 0.0))
        assert len(mem.update(20.0, np.zeros((0, 2)), (0.0, 0.0))) == kept


def test_movers_seen_latches_on_a_walk_not_on_still_things() -> None:
    m = MoversSeen()
    still = MovingPoints(np.array([[1.0, 0.0]]), np.array([[0.05, 0.0]]), 0.05)
    assert not m.update(None) and not m.update(still)  # tracker noise on a still thing (< 0.1 m/s)
    walker = MovingPoints(np.array([[1.0, 0.0], [2.0, 0.0]]), np.array([[0.0, 0.0], [0.0, 0.2]]), 0.05)
    assert m.update(walker) and m.update(None)  # and from then on for the rest of the run


def test_rooms_world_that_crept_into_a_door_jamb_reaches() -> None:
    # rooms world 11 with the moving parts and no aim margin ended stuck (the issue-14 candidate "q1" measured
    # before qbot had its aim margin): slowed at the door, the robot turned on the spot 0.205 m from the jamb's
    # corner towards an aim point whose line cleared the body (0.175 m) but not the DWA's 0.2 m, and crept at
    # Eq (10)'s ever smaller admissible speeds (the deadlock escape's "forward" candidates at 0.008 m/s) until
    # the stuck rule ended it. With the aim margin (the aim line keeps 0.225 m) and the occlusion-aware speed
    # waiting for a walker it reaches.
    # That trace was taken where numpy's BLAS ran its SkylakeX kernels; since no result goes through BLAS
    # (iaco_dwa/dots.py) world 11 reaches without the two parts as well (56.0 s), and of the 20 rooms worlds
    # world 18 is the one that ends stuck without them (turning in place, 0.3 m in its last 15 s)
    # while each part alone, and the default profile, reach.
    r = run_episode(get_scenario("rooms:11"))
    assert r.profile == DEFAULT_PROFILE and r.outcome == "reached" and r.collisions == 0
    s = get_scenario("rooms:18")
    assert run_episode(s).outcome == "reached"
    old = run_episode(s.with_(params={"agent.aim_margin": 0.0, "agent.occlusion_movers_seen": False}))
    assert old.outcome == "stuck"


def test_a_static_map_is_not_slowed_for_phantoms_until_something_walks() -> None:
    s = get_scenario("carton_room")
    r = run_episode(s)
    assert r.outcome == "reached" and "slow_for_occlusion" not in r.behaviours
    always = run_episode(s.with_(params={"agent.occlusion_movers_seen": False}))
    assert always.outcome == "reached" and always.behaviours.get("slow_for_occlusion", 0) > 0
    assert always.time > r.time
    # a walker in the room: slowed at the carton corners it could step out from, and never touched
    walk = moving_scenario("carton_crossing", 0.5)
    w = run_episode(walk)
    assert w.profile == DEFAULT_PROFILE and w.outcome == "reached" and w.collisions == 0
    assert w.behaviours.get("slow_for_occlusion", 0) > 0


def test_hits_on_a_coarse_maps_wall_faces_count_as_on_the_map() -> None:
    # classic20 and table5 are 1 m grids: a 0.1 m map margin marked no cell, so the scan's hits on a wall's face
    # (in the free cell beside it) were tracked as movers and the default profile ended stuck on both maps
    from iaco_dwa.grid import GridMap
    from sim.agents import AgentConfig
    from sim.agents.perception import Perception

    occ = np.zeros((5, 5), dtype=bool)
    occ[2, 2] = True  # the square x, y in [2, 3] m
    grid = GridMap(occ, resolution=1.0)
    p = Perception(AgentConfig(predict_s=2.0, predict_mode="velocity"), grid)
    face = np.array([[1.9999, 2.5], [2.5, 3.0001], [3.0, 2.2]])
    assert p._on_map(face).all()
    # free floor diagonally beside it stays off the map
    assert not p._on_map(np.array([[1.5, 3.5], [3.5, 1.5]])).any()
    for name in ("classic20", "table5"):
        r = run_episode(get_scenario(name))
        assert r.outcome == "reached" and r.collisions == 0, name
