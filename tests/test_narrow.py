"""Waiting before a narrow passage a standing person could walk into (sim.agents.narrow, issue 19)."""

from __future__ import annotations

import numpy as np
import pytest

from iaco_dwa.dwa import MovingPoints, RobotState
from sim.agents.narrow import HoldBeforeNarrow, NarrowConfig

#: The carton room's person (r 0.2 m) standing east of the 1 m gap between the cartons and the north wall.
PERSON = np.array([[3.0, 0.9], [3.05, 0.75], [3.05, 1.05]])


def _standing(pts: np.ndarray = PERSON) -> MovingPoints:
    return MovingPoints(pts, np.zeros((len(pts), 2)), 0.05, berth=np.full(len(pts), 0.9))


def _part(**kw: object) -> HoldBeforeNarrow:
    from sim.scene import carton_room_grid

    grid = carton_room_grid(0.05)
    free = lambda p, q: grid.line_of_sight(p, q, clearance=0.175)  # noqa: E731
    return HoldBeforeNarrow(NarrowConfig(**{"on": True, "v_max": 0.4, **kw}), free)  # type: ignore[arg-type]


def _aim(
    part: HoldBeforeNarrow, xy: tuple[float, float], aim: tuple[float, float], **kw: object
) -> np.ndarray:
    state = RobotState(xy[0], xy[1], 0.5, 0.15, 0.0)
    part.aim(0.0, state, aim, _standing(), 0.15)  # the tracker needs two ticks to call them still
    return np.asarray(part.aim(0.1, state, aim, _standing(), float(kw.get("v_cap", 0.15))))


def test_robot_waits_beside_the_way_out_of_the_persons_line_before_the_gap() -> None:
    part = _part()
    state = RobotState(0.7, 0.45, 0.5, 0.15, 0.0)
    assert part.aim(0.0, state, (1.5, 0.9), _standing(), 0.15) == (1.5, 0.9)  # first sight: not yet still
    w = np.asarray(part.aim(0.1, state, (1.5, 0.9), _standing(), 0.15))
    assert part.holding
    # before the cartons (x from 1.25 m), and off the line from the person through the gap by body + gap +
    # person, on the right of the way (south)
    assert w[0] < 1.25 - 0.175 and w[1] < 0.9 - (0.175 + 0.15 + 0.2) + 0.1
    assert part.free(np.array([0.7, 0.45]), w)


def test_no_wait_when_off_in_time_or_already_in_the_passage() -> None:
    assert not _part(on=False).holding and tuple(_aim(_part(on=False), (0.7, 0.45), (1.5, 0.9))) == (
        1.5,
        0.9,
    )
    # a slow person: the robot is through the passage before they reach its end (at 0.5 m/s it is not)
    slow = _part(person_speed=0.05)
    assert tuple(_aim(slow, (0.7, 0.45), (2.3, 0.9))) == (2.3, 0.9) and not slow.holding
    assert tuple(_aim(_part(), (0.7, 0.45), (2.3, 0.9))) != (2.3, 0.9)
    # nor when the passage runs on past the aim point (its end unseen)
    assert tuple(_aim(slow, (0.7, 0.45), (1.5, 0.9))) != (1.5, 0.9)
    # in the passage it goes on
    inside = _part()
    assert tuple(_aim(inside, (1.5, 1.0), (2.5, 0.5))) == (2.5, 0.5) and not inside.holding
    # in open space (the room beside the way) there is no passage
    open_ = _part()
    assert tuple(_aim(open_, (2.2, -0.8), (2.9, -0.1))) == (2.9, -0.1) and not open_.holding


def test_wait_point_is_kept_hold_after_the_last_standing_sight_then_released() -> None:
    part = _part()
    state = RobotState(0.7, 0.45, 0.5, 0.15, 0.0)
    part.aim(0.0, state, (1.5, 0.9), _standing(), 0.15)
    w = part.aim(0.1, state, (1.5, 0.9), _standing(), 0.15)
    assert part.aim(0.2, state, (1.5, 0.9), None, 0.15) == w  # lost for a scan: still waiting
    walking = MovingPoints(PERSON, np.tile([-0.35, 0.0], (3, 1)), 0.05, berth=np.zeros(3))
    assert part.aim(0.3, state, (1.5, 0.9), walking, 0.15) == w  # set off: waiting ``hold`` more
    assert part.aim(1.2, state, (1.5, 0.9), walking, 0.15) == (1.5, 0.9) and not part.holding


@pytest.mark.parametrize("speed,delay", [(0.35, 10.0)])
def test_carton_room_walker_setting_off_while_the_robot_nears_the_gap_is_not_run_into(
    speed: float, delay: float
) -> None:
    """The traced case of issue 19: without the part the robot enters the gap as the walker sets off, backs
    off slower than they walk and is run into; with it, it waits beside the way and reaches."""
    from sim.episode import run_episode
    from sim.scenarios import moving_scenario

    s = moving_scenario("carton_headon", speed)
    s = s.with_(params={**s.params, "moving.start_delay": delay})
    old = run_episode(s.with_(params={**s.params, "agent.pass_narrow": False}))
    assert old.outcome == "collision"
    r = run_episode(s)
    assert r.outcome == "reached" and r.collisions == 0
    assert r.behaviours.get("hold_before_narrow", 0) > 0


#: The carton room's route on from the key node before the gap (its north-west corner), through it, to the goal.
ROUTE = np.array([[1.28, 0.83], [1.8, 0.9], [3.0, 0.0]])


def _aim_on(
    part: HoldBeforeNarrow, xy: tuple[float, float], aim: tuple[float, float], **kw: object
) -> np.ndarray:
    """As :func:`_aim`, with no speed cap this tick (no corner in view) and the way on along ``route``."""
    state = RobotState(xy[0], xy[1], 0.5, 0.15, 0.0)
    pts = kw.get("people", PERSON)
    route = kw.get("route", ROUTE)
    part.aim(0.0, state, aim, _standing(pts), np.inf, route)  # type: ignore[arg-type]
    return np.asarray(part.aim(0.1, state, aim, _standing(pts), np.inf, route))  # type: ignore[arg-type]


def test_the_way_goes_on_along_the_route_beyond_an_aim_point_short_of_the_passage() -> None:
    """Issue 19's late walker (0.5 m/s, 18 s): waiting at (1.0, 0.61), the aim point (the key node at the
    cartons' corner, 0.36 m away) lay short of the gap, the part saw no passage and let the robot go."""
    w = _aim_on(_part(v_max=0.5, v_sure=0.15), (0.995, 0.606), (1.28, 0.83))
    assert w[0] < 1.25 - 0.175 and w[1] < 0.9 - (0.175 + 0.15 + 0.2) + 0.1  # beside the way, south
    gone = _aim_on(_part(v_max=0.5, v_sure=0.15), (0.995, 0.606), (1.28, 0.83), route=None)
    assert tuple(gone) == (1.28, 0.83)  # the way to the aim point alone: no passage seen


def test_the_go_decision_counts_on_the_speed_the_robot_is_sure_of_through_the_passage() -> None:
    """No corner in view this tick (no cap): at ``v_max`` 0.5 m/s the robot would be through in time, but the
    occlusion slowdown holds it at its floor (0.15 m/s) in the gap; it waits."""
    assert tuple(_aim_on(_part(v_max=0.5), (0.7, 0.45), (2.3, 0.9))) == (2.3, 0.9)
    part = _part(v_max=0.5, v_sure=0.15)
    assert tuple(_aim_on(part, (0.7, 0.45), (2.3, 0.9))) != (2.3, 0.9) and part.holding


def test_a_person_on_the_robots_side_of_the_passage_is_not_waited_for() -> None:
    """The walker who has come through and stands at the far end of their way, behind the robot (the 0.5 m/s,
    18 s run at 25.5 s): they cannot come through the passage head-on."""
    behind = np.array([[-0.11, 0.97], [-0.1, 0.87], [-0.13, 0.79], [-0.2, 0.72], [-0.29, 0.7]])
    part = _part(v_max=0.5, v_sure=0.15)
    assert tuple(_aim_on(part, (1.003, 0.369), (1.05, 0.77), people=behind)) == (1.05, 0.77)
    assert not part.holding
    ahead = _part(v_max=0.5, v_sure=0.15)  # the same place, the person beyond the gap: it waits
    assert tuple(_aim_on(ahead, (1.003, 0.369), (1.05, 0.77))) != (1.05, 0.77) and ahead.holding


@pytest.mark.parametrize("speed,delay", [(0.5, 18.0), (0.2, 18.0)])
def test_carton_room_walker_setting_off_while_the_robot_waits_before_the_gap_is_not_run_into(
    speed: float, delay: float
) -> None:
    """Issue 19's late set (``bench late``): the walker sets off 18 s late, when the robot of the part before
    (the way seen only to the aim point, at the tick's speed cap) had crept into the gap; it was run into
    there. Now it waits beside the way until they have come through, and reaches."""
    from sim.episode import run_episode
    from sim.scenarios import moving_scenario

    s = moving_scenario("carton_headon", speed)
    r = run_episode(s.with_(params={**s.params, "moving.start_delay": delay}), seed=0)
    assert r.outcome == "reached" and r.collisions == 0
    assert r.behaviours.get("hold_before_narrow", 0) > 0
