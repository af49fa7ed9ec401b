"""PythonRobotics' DWA demo field as a kinematic scenario (iaco_dwa/pythonrobotics.py)."""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa.pythonrobotics import (
    PR_GOAL,
    PR_OBSTACLES,
    PR_START,
    longest_standstill,
    pythonrobotics_params,
)
from iaco_dwa.unicycle import UnicycleTrace


def test_field_is_the_demos() -> None:
    assert PR_OBSTACLES.shape == (15, 2)
    assert PR_GOAL == (10.0, 10.0)
    assert PR_START.yaw == math.pi / 8
    p = pythonrobotics_params()
    assert (p.v_max, p.v_min, p.accel_v, p.robot_radius, p.horizon) == (1.0, -0.5, 0.2, 1.0, 3.0)
    assert p.w_max == p.accel_w == math.radians(40.0)


def _trace(cmds: list[tuple[float, float]], xs: list[float], adm: list[bool]) -> UnicycleTrace:
    k = len(cmds)
    states = np.zeros((k + 1, 5))
    states[:k, 0] = xs
    return UnicycleTrace(0.1 * np.arange(k + 1), states, np.array(cmds, float), np.zeros((k, 3)), np.zeros(k),
                         np.zeros((k, 3)), np.array(adm), "timeout", 0.0, 1.0, 0.1 * k)  # fmt: skip


def test_longest_standstill_counts_admissible_zero_commands_away_from_goal() -> None:
    cmds = [(0.0, 0.0)] * 5 + [(0.1, 0.0)] + [(0.0, 0.0)] * 3
    # 5 still ticks away from the goal, a move, then 3 still ticks of which the last 2 are within the tolerance
    tr = _trace(cmds, [0.0] * 6 + [0.0, 9.5, 9.5], [True] * 9)
    assert math.isclose(longest_standstill(tr, (10.0, 0.0), 1.0), 0.5)
    not_adm = _trace([(0.0, 0.0)] * 4, [0.0] * 4, [False] * 4)
    assert longest_standstill(not_adm, (10.0, 0.0), 1.0) == 0.0


def test_deadlock_escape_reaches_the_demo_goal_with_the_demos_limits() -> None:
    from iaco_dwa.dwa import IDWA
    from iaco_dwa.pythonrobotics import run_field

    paper = run_field(IDWA(pythonrobotics_params(0.0)))
    assert (
        paper.outcome == "timeout" and longest_standstill(paper, PR_GOAL, 1.0) > 2.0
    )  # the deadlock
    ctl = IDWA(pythonrobotics_params(deadlock_s=1.0, velocity_score="forward"))
    tr = run_field(ctl)
    assert tr.reached
    assert longest_standstill(tr, PR_GOAL, 1.0) <= 2.0
