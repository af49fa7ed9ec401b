"""The sub-goal rules of section 3.3, each at its edge: the switching radius and its quarter (switch unseen),
pass-by (beyond, within twice the radius, nearer the next), the goal tolerance, the look-ahead target with
its bisection, and the parameter checks with their exact messages.

Coordinates are binary fractions (or 3-4-5 triangles of them) so that every distance at an edge is exact.
"""

from __future__ import annotations

import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from iaco_dwa.hybrid import SubgoalParams, SubgoalTracker


def _tracker(points: list[tuple[float, float]], **kw: float | bool) -> SubgoalTracker:
    return SubgoalTracker(np.array(points, dtype=float), SubgoalParams(**kw))  # type: ignore[arg-type]


def _blind(p: np.ndarray, q: np.ndarray) -> bool:
    """Sees nothing (and checks that it is asked about two real points)."""
    assert np.shape(p) == (2,) and np.shape(q) == (2,)
    return False


# -- parameters -------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(switch_radius=float("inf")), "switch_radius must be a positive number of metres, got inf"),
        (dict(switch_radius=-1.0), "switch_radius must be a positive number of metres, got -1.0"),
        (dict(goal_tolerance=0.0), "goal_tolerance must be a positive number of metres, got 0.0"),
        (dict(lookahead=-1.0), "lookahead must be >= 0 m, got -1.0"),
        (dict(lookahead=float("nan")), "lookahead must be >= 0 m, got nan"),
    ],
)
def test_subgoal_params_reject_each_bad_value(kw: dict[str, float], message: str) -> None:
    with pytest.raises(ParameterError, match=f"^SubgoalParams\\.{message}$"):
        SubgoalParams(**kw)


def test_a_path_needs_a_finite_waypoint() -> None:
    for bad in ([], [[0.0, float("nan")]]):
        with pytest.raises(ParameterError, match="^a sub-goal path needs at least one finite waypoint$"):
            SubgoalTracker(np.array(bad, dtype=float))


def test_the_start_is_no_subgoal_and_a_one_point_path_is_its_own_goal() -> None:
    t = _tracker([(0.0, 0.0), (2.0, 0.0)])
    assert t.current == (2.0, 0.0) and t.goal == (2.0, 0.0) and len(t.subgoals) == 1
    one = _tracker([(1.0, 1.0)])
    assert one.current == one.goal == (1.0, 1.0)
    u = one.update((1.0, 1.125))
    assert (u.index, u.is_final, u.reached, u.switched) == (0, True, True, False)


# -- switching --------------------------------------------------------------------------------------------


def test_switching_radius_and_goal_tolerance_include_their_edge() -> None:
    t = _tracker([(0.0, 0.0), (1.0, 0.0), (1.0, 2.0)], switch_radius=0.5, goal_tolerance=0.25, pass_by=False)
    assert t.update((1.0, 0.5 + 2**-20)).index == 0  # just outside the radius of (1, 0)
    u = t.update((1.0, 0.5))  # exactly 0.5 m from (1, 0)
    assert (u.index, u.switched, u.subgoal) == (1, True, (1.0, 2.0))
    u = t.update((1.0, 1.75))  # exactly the goal tolerance from the goal
    assert (u.index, u.is_final, u.reached, u.switched) == (1, True, True, False)
    assert not t.update((1.0, 1.75 - 2**-20)).reached


def test_unseen_next_subgoal_blocks_the_switch_except_within_a_quarter_radius() -> None:
    pts = [(0.0, 0.0), (1.0, 0.0), (1.0, 2.0)]
    t = _tracker(pts, switch_radius=0.5, pass_by=False)
    assert t.update((1.0, 0.25), can_see=_blind).index == 0  # inside the radius, next unseen: waits
    assert t.update((1.0, 0.125), can_see=_blind).index == 1  # exactly a quarter radius: switches regardless
    t = _tracker(pts, switch_radius=0.5, pass_by=False)
    assert t.update((1.0, 0.25), can_see=lambda p, q: bool(q[1] - p[1] > 1.0)).index == 1  # it sees (1, 2)


def _pass_by(p: tuple[float, float], radius: float, shift: tuple[float, float] = (1.0, -5.0)) -> int:
    """Index after one update at ``p`` on the path start -> (0, 0) -> (0, 4) -> (0, 8), all moved by ``shift``
    (far from the origin, so that a sum where a difference belongs shows)."""
    sx, sy = shift
    t = _tracker([(sx - 2.0, sy), (sx, sy), (sx, sy + 4.0), (sx, sy + 8.0)], switch_radius=radius)
    return t.update((sx + p[0], sy + p[1])).index


def test_pass_by_needs_beyond_within_twice_the_radius_and_nearer_the_next() -> None:
    assert _pass_by((0.75, 1.0), 0.625) == 1  # d = 1.25 = 2 r exactly, beyond, nearer (0, 4): passed
    assert _pass_by((0.75, 1.0), 0.625, shift=(0.0, 0.0)) == 1
    assert _pass_by((0.75, 1.0), 0.5) == 0  # d = 1.25 > 2 r: not passed
    assert _pass_by((0.75, -0.25), 0.5) == 0  # behind it along the next leg
    # 2.5 m from (0, 4), exactly as far as (0, 1.5) is: not nearer, not passed
    assert _tracker([(0.0, 0.0), (0.0, 1.5), (0.0, 4.0)], switch_radius=1.0).update((1.5, 2.0)).index == 0
    assert _tracker([(0.0, 0.0), (0.0, 1.5), (0.0, 4.0)], switch_radius=1.0).update((1.5, 2.125)).index == 1
    assert (
        _tracker([(0.0, 0.0), (0.0, 1.5), (0.0, 4.0)], switch_radius=1.0, pass_by=False)
        .update((1.5, 2.125))
        .index
        == 0
    )  # pass_by off


def test_pass_by_moves_on_by_one_and_keeps_looking() -> None:
    t = _tracker([(-2.0, 0.0), (0.0, 0.0), (0.0, 1.0), (0.0, 5.0), (4.0, 5.0)], switch_radius=0.5)
    # passes (0, 0) by, and is then within the radius of (0, 1): both in one update
    u = t.update((0.375, 0.75))
    assert (u.index, u.subgoal, u.switched) == (2, (0.0, 5.0), True)
    # from index 2, passes (0, 5) by: index 3, the goal (never back to an earlier one)
    u = t.update((0.375, 5.75))
    assert (u.index, u.subgoal, u.is_final, u.reached) == (3, (4.0, 5.0), True, False)


def test_pass_by_judges_the_next_subgoal_not_the_last() -> None:
    # the next sub-goal (0, 4) is ahead; the last (-8, 0) lies back the other way
    t = _tracker([(-2.0, 0.0), (0.0, 0.0), (0.0, 4.0), (-8.0, 4.0), (-8.0, 0.0)], switch_radius=0.5)
    assert t.update((0.25, 0.75)).index == 1


# -- the look-ahead target ----------------------------------------------------------------------------------


def test_target_is_lookahead_along_the_path() -> None:
    t = _tracker([(0.0, 0.0), (0.5, 0.0), (0.5, 2.0), (2.5, 2.0)], lookahead=1.5)
    assert t.target((0.0, 0.0)) == (
        0.5,
        1.0,
    )  # 0.5 m to the sub-goal, 1 m up the next leg (a short leg first)
    t = _tracker([(0.0, 0.0), (0.5, 0.0), (0.5, 0.75), (1.25, 0.75)], lookahead=1.5)
    assert t.target((0.0, 0.0)) == pytest.approx((0.75, 0.75), abs=1e-12)  # legs under 1 m: 0.5 + 0.75 + 0.25
    t = _tracker([(0.0, 0.0), (2.0, 0.0)], lookahead=0.5)
    assert t.target((0.0, 0.0)) == (2.0, 0.0)  # under the distance to the sub-goal: the sub-goal itself


def test_target_is_exactly_the_goal_when_the_path_is_shorter_than_the_lookahead() -> None:
    t = _tracker([(0.0, 0.0), (0.2, 0.0), (0.2, 0.9)], lookahead=5.0)
    assert t.target((0.0, 0.0)) == pytest.approx((0.2, 0.9), abs=1e-12)
    t.update((0.2, 0.0))  # at the last leg: the goal, exactly (0.2 + 1.0 * (0.9 - 0.2) would not be)
    assert t.target((0.2, 0.2)) == (0.2, 0.9)
    t = _tracker([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (1.0, 1.0)], lookahead=5.0)  # a repeated last point
    assert t.target((0.0, 0.0)) == (1.0, 1.0)


def test_target_bisects_back_to_the_last_visible_point() -> None:
    path = [(0.0, 0.0), (0.5, 0.0), (3.0, 0.0)]
    # visible while less than 1.2 m ahead of the robot (robot at the origin: arc length = x)
    sees = lambda p, q: bool(q[0] - p[0] < 1.2)  # noqa: E731
    t = _tracker(path, lookahead=1.5)
    # between 0.5 and 1.5: 1.0 yes, 1.25 no, 1.125 yes, 1.1875 yes; 0.0625 <= 0.1 (the default step)
    assert t.target((0.0, 0.0), can_see=sees) == pytest.approx((1.1875, 0.0), abs=1e-12)
    # stops at a width of step
    assert t.target((0.0, 0.0), can_see=sees, step=0.125) == pytest.approx((1.125, 0.0), abs=1e-12)
    assert t.target((0.0, 0.0), can_see=_blind) == (0.5, 0.0)  # nothing visible: the sub-goal
    assert t.target((0.0, 0.0), can_see=lambda p, q: True) == pytest.approx((1.5, 0.0), abs=1e-12)


def test_zero_lookahead_aims_at_the_subgoal() -> None:
    t = _tracker([(0.0, 0.0), (0.5, 0.0), (3.0, 0.0)], lookahead=0.0)
    assert t.target((0.0, 0.0)) == (0.5, 0.0)
    t = _tracker([(0.0, 0.0), (0.5, 0.0), (3.0, 0.0)], lookahead=0.75)
    assert t.target((0.0, 0.0)) == (0.75, 0.0)


def test_integer_waypoints_become_float_subgoals() -> None:
    t = SubgoalTracker(np.array([[0, 0], [3, 4]]))  # e.g. a path of whole metres
    assert t.subgoals.dtype == np.float64 and t.goal == (3.0, 4.0)
    assert t.remaining((0, 0)) == 5.0 and t.target((0, 0)) == (3.0, 4.0)
