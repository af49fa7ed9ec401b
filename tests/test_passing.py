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
