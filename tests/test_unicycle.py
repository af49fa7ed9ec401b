"""The kinematic unicycle simulator."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pytest

from iaco_dwa.dwa import IDWA, DWAParams, DWAPlanner, DWAWeights, IDWAStep, Obstacles, RobotState
from iaco_dwa.errors import ParameterError
from iaco_dwa.unicycle import simulate

EMPTY = Obstacles.from_points(np.zeros((0, 2)))


@dataclass
class Constant:
    """A controller that always commands (v, w), wrapped as an IDWA step."""

    v: float
    w: float
    params: DWAParams = field(default_factory=DWAParams)

    def command(
        self, state: RobotState, goal_xy: Sequence[float] | np.ndarray, obstacles: Obstacles
    ) -> IDWAStep:
        d = DWAPlanner(self.params).plan(state, goal_xy, EMPTY, DWAWeights(1, 1, 1))
        d = type(d)(**{**d.__dict__, "v": self.v, "w": self.w})
        return IDWAStep(d, DWAWeights(1, 1, 1), None, 0.0, 0.0, math.inf)


def test_constant_straight_drive_times_out_with_exact_length() -> None:
    tr = simulate(Constant(0.5, 0.0), RobotState(0, 0, 0), (100.0, 50.0), EMPTY, max_time=4.0)
    assert tr.timeout and not tr.reached and not tr.collision
    assert tr.states.shape == (41, 5) and tr.commands.shape == (40, 2)
    np.testing.assert_allclose(tr.states[:, 0], 0.5 * tr.times, atol=1e-12)
    assert tr.path_length == pytest.approx(2.0)
    assert tr.time == pytest.approx(4.0)


def test_circle_returns_to_start() -> None:
    w = 2 * math.pi / 10.0  # one turn in 10 s
    tr = simulate(Constant(0.3, w), RobotState(0, 0, 0), (100.0, 0.0), EMPTY, max_time=10.0)
    np.testing.assert_allclose(tr.states[-1, :2], [0.0, 0.0], atol=1e-9)
    assert tr.path_length == pytest.approx(3.0, rel=1e-3)  # 100 chords x 5 sub-steps of the circle


def test_driving_into_an_obstacle_is_a_collision() -> None:
    obs = Obstacles.from_points([[1.0, 0.0]])
    tr = simulate(Constant(0.5, 0.0), RobotState(0, 0, 0), (5.0, 0.0), obs, max_time=10.0)
    assert tr.collision and tr.min_clearance < 0
    # Contact at x = 1 - 0.175; the run ends with the first tick (0.05 m) that gets there.
    assert 0.825 <= tr.states[-1, 0] < 0.825 + 0.05
    assert tr.states[-2, 0] < 0.825


def test_idwa_reaches_goal_in_open_space() -> None:
    tr = simulate(IDWA(), RobotState(0, 0, math.pi / 2), (8.0, 8.0), EMPTY)
    assert tr.reached
    assert np.hypot(*(tr.states[-1, :2] - 8.0)) < 0.5
    assert 8 * math.sqrt(2) - 0.5 <= tr.path_length < 12.0
    assert np.isfinite(tr.fuzzy_c).all() and tr.admissible.all()


def test_simulation_is_deterministic() -> None:
    obs = Obstacles.from_points(np.random.default_rng(0).uniform(1, 7, (40, 2)), radius=0.1)
    a = simulate(IDWA(), RobotState(0, 0, 0), (8.0, 8.0), obs, max_time=20.0)
    b = simulate(IDWA(), RobotState(0, 0, 0), (8.0, 8.0), obs, max_time=20.0)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.weights, b.weights)
    assert a.outcome == b.outcome


def test_arguments_validated() -> None:
    with pytest.raises(ParameterError, match="goal_tolerance"):
        simulate(IDWA(), RobotState(0, 0, 0), (1.0, 1.0), EMPTY, goal_tolerance=0.0)
    with pytest.raises(ParameterError, match="max_time"):
        simulate(IDWA(), RobotState(0, 0, 0), (1.0, 1.0), EMPTY, max_time=-1.0)
