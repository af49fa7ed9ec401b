"""The IDWA agent's behaviours (sim/agents/behaviours.py): which one drives a tick, their config groups, and
the episode's count of the ticks each drove."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from iaco_dwa.dwa import RobotState
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from sim.agents import (
    BEHAVIOURS,
    QBOT_DWA,
    AgentConfig,
    Observation,
    OcclusionConfig,
    PredictionConfig,
    RecoveryConfig,
    ReplanConfig,
    SharpTurnConfig,
    make_agent,
)
from sim.agents.behaviours import Command, OcclusionSlowdown, Replan, StandstillRecovery, Tick
from sim.episode import run_episode
from sim.log import read_log
from sim.scenarios import get_scenario

START, GOAL = (1.0, 2.0), (3.0, 2.0)  # the goal due east of the start on an empty map
W_MAX = QBOT_DWA.w_max


def _agent(name: str, **cfg: float):  # type: ignore[no-untyped-def]
    ag = make_agent(name, AgentConfig(**cfg))
    ag.reset(
        GridMap(np.zeros((40, 40), dtype=bool), 0.1), (*START, 0.0), GOAL, 0.2, np.random.default_rng(0), None
    )
    return ag


def _obs(yaw_deg: float, t: float = 0.0) -> Observation:
    return Observation(t, (*START, math.radians(yaw_deg)), (0.0, 0.0), np.zeros((0, 2)))


def _tick(yaw_deg: float, t: float = 0.0, v: float = 0.0) -> Tick:
    state = RobotState(*START, math.radians(yaw_deg), v, 0.0)
    return Tick(t, state, aim=GOAL, subgoal=GOAL)


DWA = Command(0.01, 0.0, "follow_subgoals")


def test_aim_behind_the_robot_turns_on_the_spot_else_the_subgoals_are_followed() -> None:
    sharp = _agent("astar-dwa", sharp_turn=math.radians(60.0))
    a = sharp.act(_obs(-120.0))  # the aim point lies 120 deg to the left
    assert a.behaviour == "turn_on_spot" and a.v == 0.0 and a.w > 0.0
    assert _agent("astar-dwa", sharp_turn=math.radians(60.0)).act(_obs(0.0)).behaviour == "follow_subgoals"
    # the paper's IDWA (sharp_turn off) and an agent without a global path follow the sub-goals
    assert _agent("astar-dwa").act(_obs(-120.0)).behaviour == "follow_subgoals"
    assert _agent("dwa", sharp_turn=math.radians(60.0)).act(_obs(-120.0)).behaviour == "follow_subgoals"
    assert _agent("iaco-pid").act(_obs(0.0)).behaviour == "follow_path"


def test_standstill_recovery_turns_after_standing_still_long_enough() -> None:
    rec = StandstillRecovery(RecoveryConfig(after=1.5, heading=math.radians(15.0)), W_MAX)
    assert rec.drive(_tick(180.0, t=0.0), DWA) is None  # still since t = 0
    assert rec.drive(_tick(180.0, t=1.4), DWA) is None
    got = rec.drive(_tick(90.0, t=1.5), DWA)  # the sub-goal lies 90 deg to the right
    assert got == Command(0.0, -min(W_MAX, 2.0 * math.pi / 2), "standstill_recovery")
    # within recovery_heading of the sub-goal it hands back; moving (or commanded to move) resets the clock
    assert rec.drive(_tick(10.0, t=1.6), DWA) is None
    assert rec.drive(_tick(180.0, t=1.7, v=0.1), DWA) is None and rec.still_since is None
    assert rec.drive(_tick(180.0, t=1.8), Command(0.3, 0.0, "follow_subgoals")) is None


def test_replan_turns_towards_the_new_path_until_it_faces_it() -> None:
    rp = Replan(ReplanConfig(after=3.0, heading=math.radians(15.0)), 0.175, None, GOAL, W_MAX)
    assert rp.drive(_tick(180.0), DWA) is None  # no re-plan yet
    rp.turn_to_path = True  # what update() sets after a new path
    got = rp.drive(_tick(-30.0), DWA)
    assert got is not None and (got.v, got.behaviour) == (0.0, "replan")
    assert got.w == pytest.approx(min(W_MAX, 2.0 * math.radians(30.0)), abs=1e-12)
    assert rp.drive(_tick(-10.0), DWA) is None and not rp.turn_to_path
    assert rp.drive(_tick(-30.0), DWA) is None  # done: it does not start again by itself


def test_occlusion_cap_binds_only_below_the_top_of_the_window() -> None:
    occ = OcclusionSlowdown.from_config(AgentConfig(occlusion_reaction=0.3))
    # at 0.3 m/s the window reaches 0.3 + 0.2 * 0.1 = 0.32 m/s
    assert occ.binds(RobotState(0.0, 0.0, 0.0, 0.3, 0.0), 0.31)
    assert not occ.binds(RobotState(0.0, 0.0, 0.0, 0.3, 0.0), 0.33)
    assert not occ.binds(RobotState(0.0, 0.0, 0.0, 0.5, 0.0), QBOT_DWA.v_max)


def test_agent_config_builds_each_group_from_its_flat_fields() -> None:
    cfg = AgentConfig(sharp_turn=1.0, sharp_turn_exit=0.1, crawl_speed=0.1, crawl_turn=0.3,
                      sharp_turn_moving_gap=0.5, replan_after=2.0, recovery_heading=0.2, occlusion_jump=0.7,
                      predict_s=1.0, predict_mode="velocity", standing_berth=0.9)  # fmt: skip
    assert cfg.sharp_turn_config == SharpTurnConfig(1.0, 0.1, 0.1, 0.3, 0.5)
    assert cfg.replan_config == ReplanConfig(2.0, 0.3, 0.1, 0.2)
    assert cfg.recovery_config == RecoveryConfig(1.5, 0.2)
    assert cfg.occlusion_config.jump == 0.7 and cfg.occlusion_config == OcclusionConfig(jump=0.7)
    assert cfg.prediction_config.velocity and cfg.prediction_config.standing_berth == 0.9
    assert not AgentConfig().prediction_config.velocity


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: SharpTurnConfig(angle=-0.1), "AgentConfig.sharp_turn must lie in"),
        (lambda: SharpTurnConfig(angle=0.5, exit=0.5), "must be below sharp_turn"),
        (lambda: SharpTurnConfig(moving_gap=math.nan), "sharp_turn_moving_gap"),
        (lambda: PredictionConfig(mode="teleport"), "predict_mode must be 'strip' or 'velocity'"),
        (lambda: PredictionConfig(horizon=-1.0), "predict_s must be a finite number >= 0"),
        (lambda: OcclusionConfig(reaction=-1.0), "occlusion_reaction"),
        (lambda: OcclusionConfig(phantom_speed=math.inf), "phantom_speed"),
        (lambda: ReplanConfig(after=math.nan), "replan_after"),
        (lambda: RecoveryConfig(after=-1.0), "recovery_after must be >= 0"),
        (lambda: RecoveryConfig(heading=4.0), r"recovery_heading must lie in \[0, pi\]"),
        (lambda: AgentConfig(recovery_heading=-0.1), "recovery_heading"),  # through the flat surface
        (lambda: AgentConfig(replan_near=-0.1), "AgentConfig.replan_near must be a finite number >= 0"),
    ],
)
def test_each_group_validates(make, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ParameterError, match=match):
        make()


def test_the_summary_counts_the_behaviours_and_the_log_names_them(tmp_path: Path) -> None:
    # BARN's turn on the spot in the carton room: the robot starts facing away from its first sub-goal
    s = get_scenario("carton_room")
    s = s.with_(params={**s.params, "agent.sharp_turn": math.radians(60.0), "agent.crawl_speed": 0.1},
                time_limit=3.0)  # fmt: skip
    r = run_episode(s, seed=0, log=tmp_path / "b.mcap")
    counts = r.summary()["behaviours"]
    assert sum(counts.values()) == len(r.commands) and set(counts) <= set(BEHAVIOURS)
    assert counts == r.behaviours and counts["follow_subgoals"] > 0 and counts["turn_on_spot"] > 0
    changes = [e for e in read_log(tmp_path / "b.mcap").events if e.name == "behaviour"]
    assert changes[0].t == 0.0 and changes[0].level == "debug"
    assert len(changes) >= len(counts)  # every behaviour that drove was announced when it took over
    assert {e.text.split()[0] for e in changes} == set(counts)


def test_replan_counts_only_hits_the_map_does_not_hold() -> None:
    from sim.agents.perception import mapped_occupancy, on_map

    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 10] = True  # a wall at x = 1.0-1.1 m on a 0.1 m grid
    grid = GridMap(occ, 0.1)
    # on the wall's face, 5 cm off it, on the free floor, off the grid
    pts = np.array([[0.99, 0.5], [0.95, 0.5], [0.5, 0.5], [5.0, 5.0]])
    assert on_map(grid, mapped_occupancy(grid, 0.1), pts).tolist() == [True, True, False, True]
    # the same hits, once in the re-plan's config: a door frame's hits never start a re-plan on the same map
    assert AgentConfig(replan_after=3.0, replan_unmapped=True).replan_config.unmapped
    assert not AgentConfig(replan_after=3.0).replan_config.unmapped
