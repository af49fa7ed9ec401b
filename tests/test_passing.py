"""KeepSide (sim/agents/passing.py): the aim point moves onto a free lane beside walkers coming head-on."""

from __future__ import annotations

import numpy as np
import pytest

from iaco_dwa.dwa import MovingPoints, RobotState
from iaco_dwa.errors import ParameterError
from sim.agents.passing import KeepSide, PassingConfig

ROBOT = RobotState(0.0, 0.0, 0.0, 0.3, 0.0)
AIM = (5.0, 0.0)


def _walker(x: float, y: float, vx: float, vy: float = 0.0) -> MovingPoints:
    """Three hits of a walker's front at (x, y), 0.15 m apart across, all moving at (vx, vy)."""
    pts = np.array([[x, y - 0.15], [x - 0.05, y], [x, y + 0.15]])
    return MovingPoints(pts, np.tile([vx, vy], (3, 1)), 0.05)


def _keep(side: str = "right", free: bool | None = None) -> KeepSide:
    cfg = PassingConfig(side=side, gap=0.15, reach=1.5, robot_radius=0.175)
    return KeepSide(cfg, (lambda p, q: True) if free is None else (lambda p, q: free or q[1] > 0))


def test_head_on_walker_moves_the_aim_to_the_right() -> None:
    k = _keep()
    aim = k.aim(0.0, ROBOT, AIM, _walker(4.0, 0.0, -0.4))
    # the lane: 0.15 (outermost hit) + 0.175 + 0.15 + 0.05 to the right, halfway to the nearest hit (3.95 m)
    assert k.side == -1 and aim[0] == pytest.approx(3.95 / 2) and aim[1] == pytest.approx(-0.525)


def test_the_other_side_where_the_preferred_lane_is_not_free() -> None:
    k = _keep(free=False)  # only lanes to the left (y > 0) are free
    aim = k.aim(0.0, ROBOT, AIM, _walker(4.0, 0.0, -0.4))
    assert k.side == 1 and aim[1] == pytest.approx(0.525)


def test_no_shift_for_walkers_going_the_same_way_across_or_behind() -> None:
    for w in (_walker(4.0, 0.0, 0.4), _walker(4.0, 0.0, 0.0, 0.4), _walker(-2.0, 0.0, -0.4)):
        k = _keep()
        assert k.aim(0.0, ROBOT, AIM, w) == AIM and k.side == 0
    assert _keep("off").aim(0.0, ROBOT, AIM, _walker(4.0, 0.0, -0.4)) == AIM


def test_side_is_kept_then_released_after_hold() -> None:
    k = _keep()
    k.aim(0.0, ROBOT, AIM, _walker(4.0, 0.0, -0.4))
    # beyond the lane already: straight on, the side kept
    moved = RobotState(1.0, -0.8, 0.0, 0.3, 0.0)
    assert k.aim(0.1, moved, (6.0, -0.8), _walker(3.0, 0.0, -0.4))[1] == pytest.approx(-0.8) and k.side == -1
    k.aim(0.5, moved, (6.0, -0.8), None)
    assert k.side == -1  # lost for a scan: kept
    k.aim(1.6, moved, (6.0, -0.8), None)
    assert k.side == 0


def test_bad_side_is_refused() -> None:
    with pytest.raises(ParameterError, match="pass_side"):
        PassingConfig(side="middle")


def _standing(x: float, y: float, berth: float = 0.9) -> MovingPoints:
    """Three still hits of a person's front at (x, y) that ask for ``berth`` (the perception's standing)."""
    pts = np.array([[x, y - 0.15], [x - 0.05, y], [x, y + 0.15]])
    return MovingPoints(pts, np.zeros((3, 2)), 0.05, berth=np.full(3, berth))


def _keep_standing(goal: tuple[float, float] | None = None) -> KeepSide:
    cfg = PassingConfig(side="right", gap=0.15, reach=1.5, robot_radius=0.175, standing=True)
    return KeepSide(cfg, lambda p, q: True, goal=goal)


def test_person_standing_in_the_way_moves_the_aim_to_the_lane() -> None:
    k = _keep_standing()
    # seen still for the first time: a new cluster has no velocity yet, so not counted as standing
    assert k.aim(0.0, ROBOT, AIM, _standing(4.0, 0.0)) == AIM
    aim = k.aim(0.1, ROBOT, AIM, _standing(4.0, 0.0))
    # the lane as for a walker, as far ahead as the person (3.95 m)
    assert k.side == -1 and aim[0] == pytest.approx(3.95) and aim[1] == pytest.approx(-0.525)
    # not for a person standing beside the way, nor without the part, nor for still hits asking no berth
    for k, m in ((_keep_standing(), _standing(4.0, 1.2)), (_keep(), _standing(4.0, 0.0)),
                 (_keep_standing(), _standing(4.0, 0.0, berth=0.0))):  # fmt: skip
        assert k.aim(0.0, ROBOT, AIM, m) == AIM and k.aim(0.1, ROBOT, AIM, m) == AIM and k.side == 0


def test_person_standing_on_the_goal_the_robot_waits_outside_their_berth() -> None:
    person = _standing(5.0, 0.0)
    # on a waypoint they are passed: the lane as far ahead as the person
    k = _keep_standing(goal=(9.0, 0.0))
    k.aim(0.0, ROBOT, (5.1, 0.0), person)
    assert k.aim(0.1, ROBOT, (5.1, 0.0), person) == pytest.approx((4.95, -0.525))
    k = _keep_standing(goal=(5.1, 0.0))
    k.aim(0.0, ROBOT, (5.1, 0.0), person)
    aim = k.aim(0.1, ROBOT, (5.1, 0.0), person)
    # on the lane (-0.525), where the nearest hit is the berth 0.9 + 0.175 + 0.05 m away
    assert aim[1] == pytest.approx(-0.525)
    gaps = np.hypot(*(person.points - np.array(aim)).T)
    assert gaps.min() == pytest.approx(0.9 + 0.175 + 0.05)
    # the way is kept while the robot comes to the lane (the direction to the goal turns towards the person)
    moved = RobotState(3.0, -0.525, 0.0, 0.3, 0.0)
    assert k.aim(0.5, moved, (5.1, 0.0), person) == pytest.approx(aim)


def test_walker_standing_on_the_goal_and_setting_off_late_is_not_run_into() -> None:
    # issue 19's late walker (bench robust's seed offset 40): the walker stands on the robot's goal until 20 s;
    # before, the robot crept up to 0.17 m of them in their line and they walked into it
    from sim.episode import run_episode
    from sim.moving import MovingParams, positions_at
    from sim.scenarios import moving_scenario

    s = moving_scenario("corridor_headon", 0.35)
    s = s.with_(params={**s.params, "moving.start_delay": 20.0})
    old = run_episode(s.with_(params={**s.params, "agent.pass_standing": False}))
    assert old.outcome == "collision"
    r = run_episode(s)
    assert r.outcome == "reached" and r.collisions == 0 and r.time > 20.0
    tr = r.trajectory
    mp = MovingParams(**{k.split(".", 1)[1]: v for k, v in s.params.items() if k.startswith("moving.")})
    walker = np.array([positions_at(mp, t)[0] for t in tr[:, 0]])
    gap = np.hypot(*(walker - tr[:, 1:3]).T) - 0.2 - 0.175
    assert gap.min() > 0.0
    # when the walker set off the robot waited off their line, outside the berth of people standing
    at = int(np.searchsorted(tr[:, 0], 20.0))
    assert abs(tr[at, 2] - 1.0) > 0.2 + 0.175 and gap[at] > 0.5
