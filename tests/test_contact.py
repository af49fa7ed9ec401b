"""The episode's outcome says who moved into whom when it collides with a moving obstacle (sim/episode.py)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.agents import Action, Observation
from sim.episode import run_episode
from sim.log import read_log
from sim.moving import corridor_grid
from sim.scenarios import MOVING_PARAMS, Scenario, get_scenario


@dataclass
class _Straight:
    """Drives straight ahead at ``v`` whatever it sees (an agent that cannot avoid anything)."""

    v: float = 0.4
    name: str = "straight"
    plan: None = None

    def reset(self, grid, start, goal, goal_tolerance, rng, truth) -> None:  # type: ignore[no-untyped-def]
        self._goal = goal

    def act(self, obs: Observation) -> Action:
        return Action(v=self.v, w=0.0, subgoal=self._goal)


def test_squeeze_collision_says_the_obstacle_ran_into_a_robot_not_closing_in(tmp_path: Path) -> None:
    r = run_episode(get_scenario("corridor_squeeze"), log=tmp_path / "s.mcap")
    assert r.outcome == "collision"
    c = r.contact
    # the walker comes head-on at 0.5 m/s down a 0.7 m corridor; the robot has stopped or backs off
    assert c is not None and c.obstacle == 0 and c.robot_not_closing
    assert c.robot_closing <= 0.05 and abs(c.obstacle_closing - 0.5) < 0.05
    s = r.summary()
    assert (
        s["outcome"] == "collision" and s["contact_robot_closing_in"] is False and s["contact_obstacle"] == 0
    )
    end = read_log(tmp_path / "s.mcap").events[-1]
    assert end.name == "collision" and "ran into the robot, which was not closing in" in end.text


def test_robot_driving_into_a_slower_obstacle_is_closing_in(tmp_path: Path) -> None:
    # a walker 1.5 m ahead going the same way at 0.1 m/s, the robot straight on at 0.4 m/s: it drives into it
    s = Scenario(
        name="rear_end", description="test", grid=corridor_grid(8.0, 2.0), start=(0.5, 1.0, 0.0), goal=(7.5, 1.0),
        goal_tolerance=0.2, time_limit=20.0,
        params={**MOVING_PARAMS, "moving.obstacles": [[2.0, 1.0, 7.0, 1.0, 0.1, 0.2, 0.0]]},
    )  # fmt: skip
    r = run_episode(s, agent=_Straight(), log=tmp_path / "r.mcap")  # type: ignore[arg-type]
    assert r.outcome == "collision"
    c = r.contact
    assert c is not None and not c.robot_not_closing
    # closing speeds: the robot at about its 0.4 m/s, the obstacle walks away at 0.1 m/s
    assert 0.3 < c.robot_closing < 0.45 and abs(c.obstacle_closing + 0.1) < 0.02
    assert r.summary()["contact_robot_closing_in"] is True
    end = read_log(tmp_path / "r.mcap").events[-1]
    assert end.name == "collision" and "the robot drove into it" in end.text


def test_no_contact_without_a_moving_collision() -> None:
    r = run_episode(get_scenario("corridor_crossing").with_(time_limit=1.0))
    assert r.outcome == "timeout" and r.contact is None
    assert r.summary()["contact_robot_closing_in"] is None
    assert np.isfinite(r.time)
