"""Scenes from grids: boxes exactly on the occupied cells, the carton room's XML agrees with its data, bad input."""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from iaco_dwa.benchmarks import classic_20x20
from iaco_dwa.errors import MapError, ParameterError
from iaco_dwa.grid import GridMap
from sim.robot import ROBOT_PREFIX, QBot, RobotParams
from sim.scene import (
    OBSTACLE_GROUP,
    Box,
    apply_robot_params,
    build_scene,
    carton_room_grid,
    carton_room_layout,
    compile_scene,
    load_carton_room,
    occupied_rectangles,
    rasterise_boxes,
)


def _obstacle_boxes(m: mujoco.MjModel, walls: bool = False) -> list[Box]:
    """Every ``obstacle_*`` box of a model, as world extents (walls included only if asked)."""
    out = []
    for g in range(m.ngeom):
        name = m.geom(g).name
        if not name.startswith("obstacle_") or (name.startswith("obstacle_wall") and not walls):
            continue
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        assert m.geom_group[g] == OBSTACLE_GROUP
        (x, y, z), (sx, sy, sz) = m.geom_pos[g], m.geom_size[g]
        assert z - sz == pytest.approx(0.0, abs=1e-12)  # standing on the floor
        out.append(Box(name, x - sx, x + sx, y - sy, y + sy, 2 * sz))
    return out


def _cover(rects: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    count = np.zeros(shape, dtype=int)
    for r0, c0, r1, c1 in rects:
        count[r0:r1, c0:c1] += 1
    return count


@given(arrays(np.bool_, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_rectangles_cover_exactly_the_occupied_cells_once(occ: np.ndarray) -> None:
    rects = occupied_rectangles(occ)
    assert np.array_equal(_cover(rects, occ.shape), occ.astype(int))
    # never more boxes than maximal runs along the rows or the columns (merging only ever helps)
    row_runs = int(np.sum(np.diff(np.pad(occ.astype(np.int8), ((0, 0), (1, 0))), axis=1) == 1))
    col_runs = int(np.sum(np.diff(np.pad(occ.astype(np.int8), ((1, 0), (0, 0))), axis=0) == 1))
    assert len(rects) <= min(row_runs, col_runs)


def test_rectangles_merge_blocks() -> None:
    occ = np.zeros((6, 7), dtype=bool)
    occ[1:4, 2:6] = True
    occ[5, :] = True
    assert occupied_rectangles(occ).tolist() == [[1, 2, 4, 6], [5, 0, 6, 7]]
    assert occupied_rectangles(np.zeros((3, 3), dtype=bool)).shape == (0, 4)


def test_classic_map_scene_has_obstacles_exactly_on_occupied_cells() -> None:
    grid = classic_20x20()
    m = compile_scene(build_scene(grid, (0.5, 19.5, 0.0)))
    boxes = _obstacle_boxes(m)
    assert len(boxes) < int(grid.occupancy.sum())  # merged, not one box per cell
    # geom extents: rasterised back they give the grid, and every face lies on a cell edge
    back = rasterise_boxes(boxes, grid.extent, grid.resolution, "back")
    assert np.array_equal(back.occupancy, grid.occupancy)
    for b in boxes:
        for v in (b.xmin, b.xmax, b.ymin, b.ymax):
            assert v == round(v)  # 1 m cells from the origin
        assert b.height == pytest.approx(1.0)
    # rays: straight down from above every cell centre hits an obstacle iff the cell is occupied
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    group = np.zeros(6, dtype=np.uint8)
    group[OBSTACLE_GROUP] = 1
    geomid = np.zeros(1, dtype=np.int32)
    for r in range(grid.height):
        for c in range(grid.width):
            x, y = grid.cell_to_world((r, c))
            dist = mujoco.mj_ray(
                m, d, np.array([x, y, 5.0]), np.array([0.0, 0.0, -1.0]), group, 1, -1, geomid
            )
            if grid.occupancy[r, c]:
                assert dist == pytest.approx(4.0), (r, c)
            else:
                assert dist == -1.0, (r, c)


def test_walls_stand_just_outside_the_map() -> None:
    grid = classic_20x20()
    with_walls = compile_scene(build_scene(grid, (0.5, 19.5, 0.0)))
    without = compile_scene(build_scene(grid, (0.5, 19.5, 0.0), walls=False))
    walls = [b for b in _obstacle_boxes(with_walls, walls=True) if b.name.startswith("obstacle_wall")]
    assert len(walls) == 4
    assert not [b for b in _obstacle_boxes(without, walls=True) if b.name.startswith("obstacle_wall")]
    x0, x1, y0, y1 = grid.extent
    for b in walls:  # each wall touches the map from outside and never enters it
        inside = min(b.xmax, x1) > max(b.xmin, x0) and min(b.ymax, y1) > max(b.ymin, y0)
        assert not inside, b.name
    south = next(b for b in walls if b.name.endswith("south"))
    assert (south.ymax, south.xmin, south.xmax) == (y0, x0 - 1.0, x1 + 1.0)


def test_obstacle_height_and_robot_at_start_pose() -> None:
    spec = build_scene(classic_20x20(), (4.5, 10.5, math.pi / 2), obstacle_height=0.4, name="tall")
    m = compile_scene(spec)
    assert m.names.startswith(b"tall")
    assert all(b.height == pytest.approx(0.4) for b in _obstacle_boxes(m, walls=True))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    bot = QBot(m, d)
    assert bot.prefix == ROBOT_PREFIX
    assert bot.pose() == pytest.approx((4.5, 10.5, math.pi / 2))
    assert m.camera("top").id >= 0 and m.camera(ROBOT_PREFIX + "chase").id >= 0
    assert m.opt.timestep == 0.002 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert not any(m.sensor_type == mujoco.mjtSensor.mjSENS_RANGEFINDER)  # left out by default


def test_robot_params_are_written_into_the_scene() -> None:
    p = RobotParams(track=0.230, mass=4.0, torque_limit=0.5, radius=0.18)
    m = compile_scene(build_scene(classic_20x20(), (0.5, 19.5, 0.0), robot=p))
    base = m.body(ROBOT_PREFIX + "base").id
    assert m.body_subtreemass[base] == pytest.approx(4.0)
    left, right = (m.body_pos[m.body(ROBOT_PREFIX + n).id] for n in ("wheel_left", "wheel_right"))
    assert left[1] - right[1] == pytest.approx(0.230)
    assert m.actuator_ctrlrange[m.actuator(ROBOT_PREFIX + "wheel_left").id].tolist() == [-0.5, 0.5]
    assert m.geom_size[m.geom(ROBOT_PREFIX + "shell").id][0] == pytest.approx(0.18)


def test_carton_room_xml_agrees_with_the_layout() -> None:
    room = carton_room_layout()
    m = load_carton_room()
    got = {b.name: b for b in _obstacle_boxes(m, walls=True)}
    want = {b.name: b for b in room.boxes()}
    assert set(got) == set(want)
    for name, b in want.items():
        g = got[name]
        assert (g.xmin, g.xmax, g.ymin, g.ymax, g.height) == pytest.approx(
            (b.xmin, b.xmax, b.ymin, b.ymax, b.height), abs=1e-12
        ), name
    cartons = room.cartons()
    assert len(cartons) == 4
    assert all(c.half_size == pytest.approx((0.25, 0.25, 0.5)) for c in cartons)  # 0.5 x 0.5 x 1.0 m
    assert room.room_size == (4.0, 3.0)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert QBot(m, d).pose() == pytest.approx(room.start_pose)
    assert m.camera("top").id >= 0 and m.camera("chase").id >= 0


def test_carton_room_grid_is_the_layout_cell_for_cell() -> None:
    room = carton_room_layout()
    grid = carton_room_grid()
    assert grid.shape == (64, 84)
    assert grid.origin == pytest.approx((-0.6, -1.6))
    back = rasterise_boxes(_obstacle_boxes(load_carton_room(), walls=True), room.extent, 0.05, "xml")
    assert np.array_equal(back.occupancy, grid.occupancy)
    walls = 2 * 84 * 2 + 2 * 60 * 2
    assert int(grid.occupancy.sum()) == walls + 4 * 100
    # each carton is 10 x 10 cells; carton 1's south-west cell
    assert grid.world_to_cell((1.25 + 0.01, -1.5 + 0.01)).tolist() == [61, 37]
    assert grid.occupancy[61, 37] and not grid.occupancy[61, 36]
    # a coarser grid covers at least the same area
    coarse = carton_room_grid(0.2)
    assert coarse.occupancy.sum() * 0.04 >= grid.occupancy.sum() * 0.0025


def test_carton_room_path_must_turn_around_the_cartons() -> None:
    room = carton_room_layout()
    grid = carton_room_grid()
    inflated = grid.inflate(RobotParams().radius)
    start, goal = room.start_pose[:2], room.goal
    assert inflated.is_free(tuple(grid.world_to_cell(start))) and inflated.is_free(
        tuple(grid.world_to_cell(goal))
    )
    assert not grid.line_of_sight(start, goal)  # the cartons block the straight line
    # the free passage north of the cartons is 1 m wide, wider than the robot with a margin
    top_carton = max(room.cartons(), key=lambda b: b.ymax)
    assert room.room_origin[1] + room.room_size[1] - top_carton.ymax == pytest.approx(1.0)
    # a two-turn path via the passage: about the paper's 3.48 m (Table 6)
    r = RobotParams().radius + 0.025
    a = (top_carton.xmin - r, top_carton.ymax + r)
    b = (top_carton.xmax + r, top_carton.ymax + r)
    legs = [(start, a), (a, b), (b, goal)]
    assert all(grid.segment_clearance(p, q) >= RobotParams().radius for p, q in legs)
    length = sum(math.dist(p, q) for p, q in legs)
    assert 3.2 < length < 3.7


def test_load_carton_room_at_another_start_with_another_robot() -> None:
    m = load_carton_room((0.5, 1.0, 1.0), robot=RobotParams(mass=5.0))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert QBot(m, d, prefix="").pose() == pytest.approx((0.5, 1.0, 1.0))
    assert m.body_subtreemass[m.body("base").id] == pytest.approx(5.0)
    with pytest.raises(ParameterError, match="no QBot 2e"):
        apply_robot_params(mujoco.MjSpec(), RobotParams())


@pytest.mark.parametrize(
    ("pose", "message"),
    [
        ((25.0, 3.0, 0.0), "outside the map"),
        ((-0.1, 3.0, 0.0), "outside the map"),
        ((1.5, 17.5, 0.0), "lies in an obstacle"),  # cell (2, 1)
        ((0.9, 16.9, 0.0), "overlaps"),  # free cell (3, 0), 0.14 m from the corner of the block (1..2, 1..2)
        ((0.1, 19.5, 0.0), "overlaps"),  # the map edge is a wall
    ],
)
def test_bad_start_pose_is_a_map_error(pose: tuple[float, float, float], message: str) -> None:
    with pytest.raises(MapError, match=message):
        build_scene(classic_20x20(), pose)


def test_bad_input_errors() -> None:
    with pytest.raises(MapError, match="empty"):
        build_scene(GridMap(np.zeros((0, 4), dtype=bool)), (0.0, 0.0, 0.0))
    with pytest.raises(MapError, match="GridMap"):
        build_scene(np.zeros((4, 4)), (0.5, 0.5, 0.0))  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="finite"):
        build_scene(classic_20x20(), (math.nan, 3.0, 0.0))
    with pytest.raises(ParameterError, match=r"\(x, y, yaw\)"):
        build_scene(classic_20x20(), (1.0, 2.0))
    with pytest.raises(ParameterError, match="obstacle_height"):
        build_scene(classic_20x20(), (0.5, 19.5, 0.0), obstacle_height=0.0)
    with pytest.raises(MapError, match="lies in an obstacle"):
        load_carton_room((1.5, 0.0, 0.0))
    with pytest.raises(MapError, match="overlaps"):
        load_carton_room((1.1, 0.0, 0.0))
    with pytest.raises(ParameterError, match="resolution"):
        carton_room_grid(0.0)
    full = GridMap(np.ones((5, 5), dtype=bool))
    with pytest.raises(MapError, match="obstacle"):
        build_scene(full, (2.5, 2.5, 0.0))
    # without walls the map edge is not a wall: a pose near the edge is fine
    build_scene(classic_20x20(), (0.1, 19.5, 0.0), walls=False)


def test_a_100x100_grid_builds_well_under_a_second() -> None:
    rng = np.random.default_rng(3)
    occ = rng.random((100, 100)) < 0.2
    occ[45:55, 45:55] = False
    grid = GridMap(occ, resolution=0.1)
    build_scene(grid, (5.0, 5.0, 0.0))  # warm the robot-file cache
    # CPU time of this process, not wall time: other work on a loaded machine must not fail the bound
    t0 = time.process_time()
    m = compile_scene(build_scene(grid, (5.0, 5.0, 0.0)))
    assert time.process_time() - t0 < 0.5
    back = rasterise_boxes(_obstacle_boxes(m), grid.extent, grid.resolution, "back")
    assert np.array_equal(back.occupancy, grid.occupancy)
