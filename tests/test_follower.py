"""The pure path follower (the iaco-pid baseline)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from iaco_dwa.follower import FollowerParams, PathFollower


def _drive(f: PathFollower, pose: tuple[float, float, float], steps: int = 600) -> tuple[np.ndarray, bool]:
    x, y, yaw = pose
    trace = [(x, y)]
    dt = f.params.dt
    for _ in range(steps):
        v, w, done = f.command(x, y, yaw)
        if done:
            return np.array(trace), True
        # exact unicycle step over dt
        if abs(w) > 1e-9:
            x += v / w * (math.sin(yaw + w * dt) - math.sin(yaw))
            y -= v / w * (math.cos(yaw + w * dt) - math.cos(yaw))
        else:
            x += v * dt * math.cos(yaw)
            y += v * dt * math.sin(yaw)
        yaw += w * dt
        trace.append((x, y))
    return np.array(trace), False


def test_follows_an_l_shaped_path_closely() -> None:
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]])
    trace, done = _drive(PathFollower(path), (0.0, 0.0, 0.0))
    assert done
    assert np.hypot(*(trace[-1] - path[-1])) <= 0.05
    # never strays far from the polyline: distance to the nearer leg
    d = np.minimum(np.abs(trace[:, 1]) + np.maximum(trace[:, 0] - 3.0, 0), np.abs(trace[:, 0] - 3.0))
    assert d.max() < 0.2


def test_turns_on_the_spot_when_facing_away() -> None:
    f = PathFollower(np.array([[0.0, 0.0], [2.0, 0.0]]))
    v, w, done = f.command(0.0, 0.0, math.pi)
    assert not done and v == pytest.approx(0.0, abs=1e-9)
    # full turn rate, reached within the acceleration limit of one control period
    assert abs(w) == pytest.approx(min(f.params.w_max, f.params.accel_w * f.params.dt))


def test_commands_respect_the_acceleration_limits() -> None:
    f = PathFollower(np.array([[0.0, 0.0], [5.0, 0.0]]))
    v1, _, _ = f.command(0.0, 0.0, 0.0)
    v2, _, _ = f.command(0.0, 0.0, 0.0)
    assert v1 == pytest.approx(f.params.accel_v * f.params.dt)
    assert v2 == pytest.approx(2 * f.params.accel_v * f.params.dt)


def test_done_at_the_end_and_bad_params() -> None:
    f = PathFollower(np.array([[0.0, 0.0], [1.0, 0.0]]))
    assert f.command(1.0, 0.01, 0.0) == (0.0, 0.0, True)
    with pytest.raises(ParameterError, match="lookahead"):
        FollowerParams(lookahead=0.0)
    with pytest.raises(ParameterError, match="kp"):
        FollowerParams(kp=-1.0)
    with pytest.raises(ParameterError, match="finite point"):
        PathFollower(np.zeros((0, 2)))
