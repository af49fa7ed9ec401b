"""Sub-goal switching of the hybrid (section 3.3)."""

from __future__ import annotations

import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from iaco_dwa.hybrid import SubgoalParams, SubgoalTracker

PATH = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [4.0, 2.0]])


def test_switches_inside_the_radius_and_reaches_with_goal_tolerance() -> None:
    tr = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.3, goal_tolerance=0.1, pass_by=False))
    u = tr.update((0.0, 0.0))
    assert (u.index, u.subgoal, u.switched, u.is_final, u.reached) == (0, (2.0, 0.0), False, False, False)
    u = tr.update((1.75, 0.0))  # 0.25 m from (2, 0): switch
    assert (u.index, u.subgoal, u.switched) == (1, (2.0, 2.0), True)
    u = tr.update((2.0, 1.8))
    assert (u.index, u.is_final, u.reached) == (2, True, False)
    assert not tr.update((3.85, 2.0)).reached  # 0.15 m: inside the switching radius, outside the tolerance
    assert tr.update((3.95, 2.0)).reached


def test_several_subgoals_can_pass_in_one_update() -> None:
    tr = SubgoalTracker(
        np.array([[0, 0], [1, 0], [1.1, 0], [1.2, 0], [5, 0]], float), SubgoalParams(0.5, 0.1)
    )
    u = tr.update((1.0, 0.0))
    assert u.index == 3 and u.switched


def test_pass_by_switches_a_skirted_subgoal() -> None:
    tr = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.3, goal_tolerance=0.1, pass_by=True))
    # beside (2, 0) at 0.45 m, beyond it along the next segment: passed
    assert tr.update((2.3, 0.33)).index == 1
    strict = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.3, goal_tolerance=0.1, pass_by=False))
    assert strict.update((2.3, 0.33)).index == 0
    # far from it, pass_by does not fire even if "beyond"
    far = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.3, goal_tolerance=0.1, pass_by=True))
    assert far.update((3.0, 1.0)).index == 0


def test_bad_parameters() -> None:
    with pytest.raises(ParameterError, match="switch_radius"):
        SubgoalParams(switch_radius=-1.0)
    with pytest.raises(ParameterError, match="goal_tolerance"):
        SubgoalParams(goal_tolerance=float("nan"))
    with pytest.raises(ParameterError, match="waypoint"):
        SubgoalTracker(np.zeros((0, 2)))


def test_switch_waits_until_the_next_subgoal_is_in_sight() -> None:
    tr = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.4, goal_tolerance=0.1, pass_by=False))
    blind = lambda p, g: False  # noqa: E731
    assert tr.update((1.7, 0.0), can_see=blind).index == 0  # inside the radius but the corner hides (2, 2)
    assert tr.update((1.95, 0.0), can_see=blind).index == 1  # within a quarter of the radius: switch anyway
    seen = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.4, goal_tolerance=0.1, pass_by=False))
    assert seen.update((1.7, 0.0), can_see=lambda p, g: True).index == 1


def test_remaining_distance_follows_the_path() -> None:
    tr = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.3, goal_tolerance=0.1))
    assert tr.remaining((0.0, 0.0)) == pytest.approx(6.0)
    tr.update((1.9, 0.0))
    assert tr.remaining((2.0, 1.0)) == pytest.approx(1.0 + 2.0)


def test_target_looks_ahead_but_not_round_a_hidden_corner() -> None:
    tr = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.3, goal_tolerance=0.1, lookahead=1.5))
    assert tr.target((0.0, 0.0)) == (2.0, 0.0)  # on the first leg: the sub-goal itself lies further
    assert tr.target((1.0, 0.0)) == pytest.approx((2.0, 0.5))  # past the corner: 1.0 + 0.5 along
    # the corner hides the next leg: the target is pulled back to the key node itself
    hidden = lambda p, g: g[1] <= 0.0  # noqa: E731
    assert tr.target((1.0, 0.0), can_see=hidden) == pytest.approx((2.0, 0.0))
    off = SubgoalTracker(PATH, SubgoalParams(lookahead=0.0))
    assert off.target((0.0, 0.0)) == (2.0, 0.0)


def test_a_subgoal_out_of_sight_pulls_the_aim_back_onto_its_leg() -> None:
    """Pushed off the first leg to (1, -1), behind a wall along y = -0.5 for x in [1.3, 3] that hides (2, 0): the
    aim is the furthest visible point of the leg from the robot's foot on it forwards (not the hidden key
    node, which the robot would steer at through the wall; not a point behind the foot)."""
    tr = SubgoalTracker(
        PATH, SubgoalParams(switch_radius=0.3, goal_tolerance=0.1, lookahead=1.5, reacquire=True)
    )

    def sees(p: np.ndarray, g: np.ndarray) -> bool:  # the segment p-g does not cross y = -0.5 at x >= 1.3
        if (p[1] + 0.5) * (g[1] + 0.5) >= 0:
            return True
        t = (-0.5 - p[1]) / (g[1] - p[1])
        return float(p[0] + t * (g[0] - p[0])) < 1.3

    aim = tr.target((1.0, -1.0), can_see=sees)
    assert aim[1] == 0.0 and 1.0 <= aim[0] < 2.0  # on the leg, ahead of the foot (1, 0), short of (2, 0)
    assert sees(np.array([1.0, -1.0]), np.array(aim))
    assert aim[0] == pytest.approx(1.6, abs=0.1)  # the line to (1.6, 0) passes x = 1.3 at y = -0.5
    # the foot itself out of sight: nothing better is known than the sub-goal
    assert tr.target((1.0, -1.0), can_see=lambda p, g: False) == (2.0, 0.0)
    # in sight: the look-ahead as before (1.5 m along robot -> (2, 0) -> (2, 2))
    assert tr.target((1.0, -1.0), can_see=lambda p, g: True) == tr.target((1.0, -1.0))
    # off (the paper's reading): the hidden sub-goal itself
    paper = SubgoalTracker(PATH, SubgoalParams(switch_radius=0.3, goal_tolerance=0.1, lookahead=1.5))
    assert paper.target((1.0, -1.0), can_see=sees) == (2.0, 0.0)
