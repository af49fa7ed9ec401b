"""The range ring: distances to known boxes, no-hit rules, the two casting methods agree, noise by seed."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from sim.robot import QBot
from sim.scene import build_scene, carton_room_layout, compile_scene, load_carton_room
from sim.sensors import RangeRingParams, RangeScanner, ring_angles


def _one_box_scene(rangefinders: bool = True) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A 4 m x 4 m map of 0.1 m cells, one occupied cell whose west face is at x = 3.0 m, y in [2.0, 2.1]."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[40 - 21, 30] = True  # row 19 = y in [2.0, 2.1], col 30 = x in [3.0, 3.1]
    grid = GridMap(occ, resolution=0.1)
    m = compile_scene(build_scene(grid, (1.0, 2.05, 0.0), walls=False, rangefinders=rangefinders))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


def test_ring_angles() -> None:
    full = ring_angles(RangeRingParams(count=4))
    assert full == pytest.approx([-math.pi, -math.pi / 2, 0.0, math.pi / 2])
    part = ring_angles(RangeRingParams(count=3, fov=math.radians(58.5)))
    assert part == pytest.approx([-math.radians(29.25), 0.0, math.radians(29.25)])
    assert ring_angles(RangeRingParams(count=1, fov=1.0)).tolist() == [0.0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"count": 0}, "count"),
        ({"fov": 7.0}, "fov"),
        ({"min_range": -1.0}, "min_range"),
        ({"max_range": 0.4}, "max_range"),
        ({"noise_std": -0.1}, "noise_std"),
        ({"dropout": 1.0}, "dropout"),
    ],
)
def test_invalid_ring_params(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        RangeRingParams(**kwargs)


@pytest.mark.parametrize("method", ["multiray", "sensors"])
def test_distance_to_a_box_at_a_known_place(method: str) -> None:
    m, d = _one_box_scene()
    scan = RangeScanner(m, d, method=method).scan()  # type: ignore[arg-type]
    ahead = int(np.argmin(np.abs(scan.angles)))
    assert scan.angles[ahead] == 0.0
    assert scan.valid[ahead]
    # ray origin is on the robot's axis at x = 1.0: 2.0 m to the face at x = 3.0
    assert scan.ranges[ahead] == pytest.approx(2.0, abs=0.01)
    assert scan.points_world[np.flatnonzero(scan.valid).tolist().index(ahead)] == pytest.approx(
        [3.0, 2.05], abs=0.01
    )
    # nothing else within 6 m (no walls, the floor is parallel to the rays)
    assert int(scan.valid.sum()) == 1
    assert np.all(np.isinf(scan.ranges[~scan.valid]))


def test_the_reading_follows_the_robot() -> None:
    m, d = _one_box_scene(rangefinders=False)
    bot = QBot(m, d)
    bot.set_pose(2.3, 2.05, 0.0)
    scanner = RangeScanner(m, d)
    assert scanner.scan().ranges[36] == pytest.approx(0.7, abs=1e-9)
    bot.set_pose(3.05, 0.9, math.pi / 2)  # south of the box, facing north: face at y = 2.0
    scan = scanner.scan()
    assert scan.ranges[36] == pytest.approx(1.1, abs=1e-9)
    assert scan.yaw == pytest.approx(math.pi / 2)
    assert scan.origin == pytest.approx((3.05, 0.9))


def test_nothing_in_range_reads_as_no_hit() -> None:
    m, d = _one_box_scene(rangefinders=True)
    bot = QBot(m, d)
    bot.set_pose(2.75, 2.05, 0.0)  # the box 0.25 m ahead: closer than the Kinect's 0.5 m
    for method in ("multiray", "sensors"):
        scan = RangeScanner(m, d, method=method).scan()  # type: ignore[arg-type]
        assert not scan.valid.any(), method
        assert scan.points_world.shape == (0, 2)
    # beyond max_range: an 8 m cut-off would see it, a 1.5 m one does not
    bot.set_pose(1.0, 2.05, 0.0)
    assert not RangeScanner(m, d, RangeRingParams(max_range=1.5)).scan().valid.any()
    assert RangeScanner(m, d, RangeRingParams(max_range=8.0)).scan().valid.sum() == 1


def test_methods_agree_in_the_carton_room() -> None:
    m = load_carton_room((0.3, 0.8, 0.4))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    a = RangeScanner(m, d, method="multiray").scan()
    b = RangeScanner(m, d, method="sensors").scan()
    assert a.valid.all()  # a closed room: every ray hits a wall or carton between 0.5 and 6 m
    assert np.array_equal(a.valid, b.valid)
    assert np.allclose(a.ranges, b.ranges, atol=1e-9)
    # every point lies on the surface of a wall or carton
    for x, y in a.points_world:
        gaps = [
            max(box.xmin - x, x - box.xmax, box.ymin - y, y - box.ymax)
            for box in carton_room_layout().boxes()
        ]
        assert min(abs(g) for g in gaps) < 1e-6


def test_noise_and_dropout_come_from_the_seed() -> None:
    m = load_carton_room()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    clean = RangeScanner(m, d).scan()
    params = RangeRingParams(count=72, noise_std=0.02, dropout=0.2)
    a = RangeScanner(m, d, params, seed=11).scan()
    b = RangeScanner(m, d, params, seed=np.random.default_rng(11)).scan()
    c = RangeScanner(m, d, params, seed=12).scan()
    assert np.array_equal(a.ranges, b.ranges) and np.array_equal(a.valid, b.valid)
    assert not np.array_equal(a.valid, c.valid)
    assert 0 < int((~a.valid).sum()) < 72
    err = a.ranges[a.valid] - clean.ranges[a.valid]
    assert 0.005 < float(np.std(err)) < 0.04 and np.all(err != 0.0)
    with pytest.raises(ValueError):
        a.ranges[0] = 1.0  # scans are read-only


def test_sensor_method_needs_a_matching_ring() -> None:
    m, d = _one_box_scene(rangefinders=False)
    with pytest.raises(ParameterError, match="no rangefinder ring"):
        RangeScanner(m, d, method="sensors")
    room = load_carton_room()
    rd = mujoco.MjData(room)
    with pytest.raises(ParameterError, match="72 rangefinders"):
        RangeScanner(room, rd, RangeRingParams(count=36), method="sensors")
    with pytest.raises(ParameterError, match="angles"):
        RangeScanner(room, rd, RangeRingParams(fov=math.pi), method="sensors")
    with pytest.raises(ParameterError, match="cutoff"):
        RangeScanner(room, rd, RangeRingParams(max_range=8.0), method="sensors")
    with pytest.raises(ParameterError, match="method"):
        RangeScanner(room, rd, method="lidar")  # type: ignore[arg-type]
