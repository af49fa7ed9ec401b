"""The default profile (qbot) on the static maps, issue 14's targets that are cheap enough to run in the suite:
the start-heading sweep of iaco-dwa over every registered static scenario, the carton room's clearance with
the aim margin, phantom range returns with the hit confirmation, a stalled wheel on the other side.
(The whole sweep with astar-dwa, the faults over 20 seeds, rooms and BARN are in ``make bench`` and the
``iaco-dwa bench`` commands.)"""

from __future__ import annotations

import math

import pytest

from experiments.bench.bench_heading import HEADINGS_DEG, MAX_RATIO, _run, static_scenarios
from sim.episode import run_episode
from sim.profiles import DEFAULT_PROFILE, get_profile
from sim.scenarios import get_scenario

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("scenario", static_scenarios())
def test_every_start_heading_reaches_without_detour(scenario: str) -> None:
    # issue 14: every run reaches, driven / plan <= 1.5 (seed 0, iaco-dwa, the default profile)
    rows = [_run((scenario, "iaco-dwa", deg, None)) for deg in HEADINGS_DEG]
    assert {r["profile"] for r in rows} == {DEFAULT_PROFILE}
    bad = [(r["heading_deg"], r["outcome"], r["driven_per_plan"]) for r in rows
           if r["outcome"] != "reached" or not r["driven_per_plan"] <= MAX_RATIO or r["collisions"]]  # fmt: skip
    assert not bad


def test_the_aim_line_keeps_the_margin_round_a_carton() -> None:
    # the default profile's aim margin keeps the robot off the carton corner it used to graze at the DWA's own
    # collision radius (0.028 m with the body alone as the aim line's clearance; 0.062 m with 0.05 m)
    s = get_scenario("carton_room")
    assert get_profile(DEFAULT_PROFILE).params["agent.aim_margin"] == 0.05
    r = run_episode(s, planner="iaco-dwa")
    bare = run_episode(s.with_(params={**s.params, "agent.aim_margin": 0.0}), planner="iaco-dwa")
    assert r.outcome == bare.outcome == "reached"
    assert r.min_clearance > 0.05 > bare.min_clearance > 0.02


def test_phantom_returns_are_filtered_out_of_the_memory() -> None:
    # 1 % of the rays return a phantom hit short of the truth: remembered for 10 s, they silt up the carton
    # room (bench noise: 20 of 20 seeds stuck); confirmed in 3 of 5 scans first, the robot gets through (20 of 20).
    # The free-space clearing (agent.memory_clear) forgets a phantom too once a ray returns from beyond it, so the
    # memory without either protection is the one that silts up
    s = get_scenario("carton_room")
    spurious = {**s.params, "fault.range_spurious": 0.01}
    r = run_episode(s.with_(params=spurious, time_limit=40.0))
    bare = {**spurious, "agent.confirm_k": 1, "agent.memory_clear": False}
    unfiltered = run_episode(s.with_(params=bare, time_limit=40.0))
    cleared = run_episode(s.with_(params={**bare, "agent.memory_clear": True}, time_limit=40.0))
    assert r.outcome == "reached" and r.collisions == 0
    assert unfiltered.outcome == "stuck"
    assert cleared.outcome == "reached" and cleared.collisions == 0


def test_a_stalled_right_wheel_ends_stuck_without_a_collision() -> None:
    # bench robust's odd seeds: the right wheel stalls at 5 s; the robot pivots about it and is ended by the stuck
    # rule (20 of 20 seeds stuck, none colliding, the longest 19.7 s)
    s = get_scenario("carton_room")
    s = s.with_(params={"fault.stall_wheel": "right", "fault.stall_at": 5.0}, time_limit=40.0)
    r = run_episode(s, seed=1)
    assert r.outcome == "stuck" and r.collisions == 0 and 15.0 < r.time < 25.0
    assert math.isfinite(r.min_clearance) and r.min_clearance > 0.0
