"""Occlusions and moving obstacles: tracking a walker that steps out from behind a carton, the phantom-walker
speed cap, the DWA's speed limit, no turn on the spot next to a walker."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iaco_dwa.dwa import DWAParams, DWAPlanner, DWAWeights, Obstacles, RobotState
from iaco_dwa.errors import ParameterError
from sim.agents import AgentConfig, Observation
from sim.agents.behaviours import OcclusionSlowdown
from sim.moving import MotionPredictor, occluded_ends


def test_occluded_ends_marks_the_side_next_to_a_nearer_hit() -> None:
    # from the origin: a far wall at 3 m on rays at -4..0 deg, then a near box edge at 1 m on rays 2..4 deg
    ang = np.radians([-4.0, -2.0, 0.0, 2.0, 4.0])
    r = np.array([3.0, 3.0, 3.0, 1.0, 1.0])
    pts = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    occ = occluded_ends(pts, (0.0, 0.0))
    # the wall hit at 0 deg has a nearer neighbour after it: its "after" side is hidden; nothing else is
    expected = np.zeros((5, 2), dtype=bool)
    expected[2, 1] = True
    assert np.array_equal(occ, expected)
    # neighbours on rays further apart than max_angle do not hide each other
    assert not occluded_ends(pts, (0.0, 0.0), max_angle=math.radians(1.0)).any()


def _emerging(k: int) -> tuple[np.ndarray, np.ndarray]:
    """Scan ``k`` (0.1 s apart) of a 0.4 m wide thing moving +y at 0.5 m/s out from behind an occluder that
    hides y < 0: hits every 1 cm of its visible part (ray order: increasing y), and the occlusion flags."""
    top = 0.1 + 0.05 * k  # its free (leading) edge [m]
    ys = np.arange(max(0.0, top - 0.4), top + 1e-9, 0.01)
    pts = np.stack([np.full(len(ys), 2.0), ys], axis=1)
    occ = np.zeros((len(ys), 2), dtype=bool)
    occ[0, 0] = top - 0.4 < 0.0  # its trailing end is cut by the occluder while it is still coming out
    return pts, occ


def test_partly_hidden_cluster_is_tracked_by_its_free_end() -> None:
    plain, aware = MotionPredictor(smoothing=1.0), MotionPredictor(smoothing=1.0)
    for k in range(3):
        pts, occ = _emerging(k)
        _, v_plain, _ = plain.moving_points(0.1 * k, pts)
        _, v_aware, _ = aware.moving_points(0.1 * k, pts, occ)
    # the centroid of the visible part moves at half the speed (its hidden end stays at y = 0) ...
    assert v_plain[0] == pytest.approx([0.0, 0.25], abs=1e-6)
    # ... its free edge at the thing's own speed
    assert v_aware[0] == pytest.approx([0.0, 0.5], abs=1e-6)


def test_planner_speed_cap() -> None:
    p = DWAParams(w_max=math.radians(90.0), accel_w=math.radians(180.0))
    planner = DWAPlanner(p)
    empty = Obstacles.from_points(np.zeros((0, 2)))
    wts = DWAWeights(0.1, 0.1, 0.1)
    s = RobotState(0.0, 0.0, 0.0, 0.3, 0.0)
    free = planner.plan(s, (5.0, 0.0), empty, wts)
    assert free.v == pytest.approx(0.32)  # full acceleration: 0.3 + 0.2 * 0.1
    capped = planner.plan(s, (5.0, 0.0), empty, wts, v_cap=0.25)
    # the window holds 0.28..0.32 m/s: nothing at or below the cap, so it brakes as hard as it can
    assert capped.admissible and capped.v == pytest.approx(0.28)
    mid = planner.plan(s, (5.0, 0.0), empty, wts, v_cap=0.3)
    assert mid.v == pytest.approx(0.3)


def _corner_obs(pose: tuple[float, float, float]) -> Observation:
    # a box corner at (1.0, -0.5): rays up to it hit the box at 1.1 m or less, the next ray the far wall at 4 m
    return Observation(0.0, pose, (0.0, 0.0), np.array([[0.9, -0.7], [1.0, -0.5], [3.6, -1.5], [3.7, -1.0]]))


def test_phantom_behind_a_corner_caps_the_speed() -> None:
    cfg = AgentConfig(occlusion_reaction=0.3, occlusion_floor=0.05)
    agent = OcclusionSlowdown.from_config(cfg)
    cap = agent.cap(_corner_obs((0.0, 0.0, 0.0)))
    # the corner is 1.0 m ahead, 0.5 m to the right: a phantom needs (0.5 - 0.375) / 0.5 = 0.25 s to the
    # robot's way, the robot at 0.5 m/s 2.75 s to get past: a threat. Stop within 1.0 - 0.375 m after 0.3 s.
    room, a, tr = 1.0 - 0.375, 0.2, 0.3
    assert cap == pytest.approx(a * (math.sqrt(tr * tr + 2 * room / a) - tr))
    assert cap * tr + cap * cap / (2 * a) == pytest.approx(room)
    # the floor (0.24 m/s with a 2 s reaction time)
    floor = OcclusionSlowdown.from_config(AgentConfig(occlusion_reaction=2.0, occlusion_floor=0.3))
    assert floor.cap(_corner_obs((0.0, 0.0, 0.0))) == pytest.approx(0.3)
    # a corner behind the robot is no threat; nor is anything with the cap off
    assert agent.cap(_corner_obs((0.0, 0.0, math.pi))) == math.inf
    off = OcclusionSlowdown.from_config(AgentConfig())
    assert off.cap(_corner_obs((0.0, 0.0, 0.0))) == math.inf


def test_occlusion_fields_are_checked() -> None:
    with pytest.raises(ParameterError, match="occlusion_reaction"):
        AgentConfig(occlusion_reaction=-1.0)
    with pytest.raises(ParameterError, match="sharp_turn_moving_gap"):
        AgentConfig(sharp_turn_moving_gap=math.nan)


def test_a_walker_as_occluder_counts_unless_switched_off() -> None:
    walker = np.array([False, True, False, False])  # the corner's hit belongs to a moving cluster
    on = OcclusionSlowdown.from_config(AgentConfig(occlusion_reaction=0.3, occlusion_floor=0.05))
    off = OcclusionSlowdown.from_config(
        AgentConfig(occlusion_reaction=0.3, occlusion_floor=0.05, occlusion_by_movers=False)
    )
    obs = _corner_obs((0.0, 0.0, 0.0))
    assert on.cap(obs, walker) < 0.5
    assert off.cap(obs, walker) == math.inf
    assert off.cap(obs, ~walker) < 0.5
