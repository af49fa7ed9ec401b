"""The turn on the spot before a sharp turn (``AgentConfig.sharp_turn``): the rule, and BARN worlds it fixes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iaco_dwa.benchmarks import load_barn
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from sim.agents import AgentConfig, Observation, make_agent
from sim.episode import run_episode
from sim.scenarios import BARN_PARAMS, barn_scenario

START = (1.0, 2.0)
GOAL = (3.0, 2.0)  # straight east of the start on an empty map: the aim point lies due east
ENTER, EXIT = math.radians(60.0), math.radians(5.0)


def _agent(name: str, sharp_turn: float, crawl_speed: float = 0.0):  # type: ignore[no-untyped-def]
    cfg = AgentConfig(sharp_turn=sharp_turn, sharp_turn_exit=EXIT, crawl_speed=crawl_speed)
    ag = make_agent(name, cfg)
    grid = GridMap(np.zeros((40, 40), dtype=bool), 0.1)
    ag.reset(grid, (*START, 0.0), GOAL, 0.2, np.random.default_rng(0), None)
    return ag


def _obs(yaw_deg: float, w: float = 0.0, t: float = 0.0, v: float = 0.0) -> Observation:
    return Observation(t, (*START, math.radians(yaw_deg)), (v, w), np.zeros((0, 2)))


def test_aim_far_off_the_heading_stops_and_turns_towards_it() -> None:
    ag = _agent("astar-dwa", ENTER)
    a = ag.act(_obs(-120.0))  # the aim lies 120 deg to the left
    # v = 0; w = +min(w_max, 2 * err, w + accel_w dt): from rest the angular acceleration limit binds
    assert (a.v, a.w) == (0.0, pytest.approx(math.radians(180.0) * 0.1, abs=1e-12))
    # now 120 deg to the right while still turning left at 0.2 rad/s: w may drop by accel_w dt only
    a = ag.act(_obs(120.0, w=0.2, t=0.1))
    assert (a.v, a.w) == (0.0, pytest.approx(0.2 - math.pi / 10, abs=1e-12))


def test_without_the_option_the_dwa_barely_turns_from_rest() -> None:
    # Eq (10): from rest every candidate's turn rate is scaled by v / v_max <= 0.02 / 0.5
    a = _agent("astar-dwa", 0.0).act(_obs(-120.0))
    assert abs(a.w) <= 0.04 * math.radians(18.0) + 1e-9


def test_the_turn_ends_below_the_exit_angle_with_hysteresis() -> None:
    turning = _agent("astar-dwa", ENTER)
    turning.act(_obs(-120.0))
    # 30 deg off: between the exit and the entry angle, the turn goes on (w = 2 * err, within the window)
    a = turning.act(_obs(-30.0, w=0.5, t=0.1))
    assert (a.v, a.w) == (0.0, pytest.approx(min(2 * math.radians(30.0), 0.5 + math.pi / 10), abs=1e-12))
    # ... while an agent that was not turning leaves the same observation to the DWA
    fresh, plain = _agent("astar-dwa", ENTER), _agent("astar-dwa", 0.0)
    got, want = fresh.act(_obs(-30.0, w=0.5)), plain.act(_obs(-30.0, w=0.5))
    assert (got.v, got.w) == (want.v, want.w) and want.v > 0.0
    # 3 deg off: the turning agent hands back to the DWA
    got, want = turning.act(_obs(-3.0, t=0.2)), _agent("astar-dwa", 0.0).act(_obs(-3.0))
    assert (got.v, got.w) == (want.v, want.w)


def test_a_crawling_dwa_turns_on_the_spot_at_the_smaller_angle() -> None:
    # 30 deg off: below sharp_turn (60) but above crawl_turn (20 deg, the default)
    assert AgentConfig().crawl_turn == pytest.approx(math.radians(20.0))
    plain = _agent("astar-dwa", ENTER).act(_obs(-30.0))  # from rest the DWA crawls (v <= 0.02 m/s) ...
    assert 0.0 < plain.v <= 0.02 + 1e-12
    a = _agent("astar-dwa", ENTER, crawl_speed=0.1).act(_obs(-30.0))  # ... which now starts a turn
    assert (a.v, a.w) == (0.0, pytest.approx(math.pi / 10, abs=1e-12))
    # at speed the DWA keeps control: it can still steer there
    fast, want = (
        _agent("astar-dwa", ENTER, 0.1).act(_obs(-30.0, v=0.3)),
        _agent("astar-dwa", ENTER).act(_obs(-30.0, v=0.3)),
    )
    assert want.v >= 0.1 and (fast.v, fast.w) == (want.v, want.w)
    # 15 deg off: below crawl_turn, the crawl goes on
    got, want = _agent("astar-dwa", ENTER, 0.1).act(_obs(-15.0)), _agent("astar-dwa", ENTER).act(_obs(-15.0))
    assert (got.v, got.w) == (want.v, want.w)


def test_agents_without_a_global_path_never_turn_on_the_spot() -> None:
    for name in ("dwa", "dwa-fixed"):
        got, want = _agent(name, ENTER).act(_obs(-120.0)), _agent(name, 0.0).act(_obs(-120.0))
        assert (got.v, got.w) == (want.v, want.w)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"sharp_turn": -0.1}, "sharp_turn must lie in"),
        ({"sharp_turn": 4.0}, "sharp_turn must lie in"),
        ({"sharp_turn_exit": 0.0}, "sharp_turn_exit must be > 0"),
        ({"sharp_turn": 0.5, "sharp_turn_exit": 0.5}, "must be below sharp_turn"),
        ({"crawl_speed": -0.1}, "crawl_speed must be >= 0"),
        ({"sharp_turn": 1.0, "crawl_speed": 0.1, "crawl_turn": 0.05}, "must lie above sharp_turn_exit"),
        ({"sharp_turn": 1.0, "crawl_speed": 0.1, "crawl_turn": 1.1}, "not above sharp_turn"),
    ],
)
def test_bad_sharp_turn_angles_are_rejected(kw: dict[str, float], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        AgentConfig(**kw)


def test_barn_params_turn_on_the_spot() -> None:
    assert BARN_PARAMS["agent.sharp_turn"] == pytest.approx(ENTER)
    assert BARN_PARAMS["agent.crawl_speed"] == pytest.approx(0.1)
    # the paper's IDWA stays one override away
    AgentConfig(**{"sharp_turn": 0.0, "crawl_speed": BARN_PARAMS["agent.crawl_speed"]})


@pytest.mark.parametrize(
    ("world", "planner"), [(138, "iaco-dwa"), (192, "iaco-dwa"), (258, "iaco-dwa"), (294, "astar-dwa")]
)
def test_barn_world_with_a_sharp_key_node_is_reached(benchmarks, world: int, planner: str) -> None:
    # Without the turn on the spot the robot drifts past the key node (138, 192, 258) or crawls into a corner
    # (294) and ends stuck (seed 0).
    w = {x.id: x for x in load_barn(benchmarks / "barn")}[world]
    r = run_episode(barn_scenario(w, planner=planner), seed=0)
    assert r.outcome == "reached" and r.collisions == 0 and r.min_clearance > 0.0
