"""Scenes: grid maps turned into MuJoCo worlds (MjSpec), and the hand-written carton room of the paper.

A generated scene (:func:`build_scene`) holds a floor plane, one box per maximal rectangle of occupied
cells (:func:`occupied_rectangles`), optional walls just outside the map, lights, a top-down camera, and the
QBot 2e of ``models/qbot2e.xml`` attached with ``MjSpec.attach`` at the start pose (robot names prefixed with
:data:`sim.robot.ROBOT_PREFIX`). Box faces lie exactly on the grid's cell edges, so the world and the planning
grid agree cell for cell. Every obstacle geom is named ``obstacle_*`` and lives in geom group
:data:`OBSTACLE_GROUP`; the floor is group 0, the robot's geoms groups 2 (visual) and 3 (collision).

The carton room (``models/scenes/carton_room.xml``, :func:`carton_room_layout`) is the paper's section 5 set-up:
four 0.5 x 0.5 x 1.0 m cartons in an indoor room. The paper gives no dimensions of the room or carton
positions (its Figure 17 is a photograph), so the room is 4 m x 3 m and the cartons stand in a row that the
robot must drive around: the shortest path for the 0.35 m robot is about 3.4 m with two turns, as the paper's
Table 6 reports for IACO-DWA (3.482 m, 2 turns). World coordinates put the start at the origin, so the
robot of the included file starts there without any offset.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from iaco_dwa.errors import MapError, ParameterError, ScenarioError
from iaco_dwa.grid import GridMap
from sim.robot import ROBOT_PREFIX, RobotParams, yaw_quat

__all__ = [
    "CARTON_ROOM_XML",
    "MODELS_DIR",
    "OBSTACLE_GROUP",
    "ROBOT_XML",
    "Box",
    "CartonRoom",
    "apply_robot_params",
    "build_scene",
    "carton_room_grid",
    "carton_room_layout",
    "check_start_pose",
    "compile_scene",
    "load_carton_room",
    "load_robot_spec",
    "occupied_rectangles",
    "rasterise_boxes",
]

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
ROBOT_XML = MODELS_DIR / "qbot2e.xml"
CARTON_ROOM_XML = MODELS_DIR / "scenes" / "carton_room.xml"

OBSTACLE_GROUP = 1
"""Geom group of every obstacle (boxes and walls)."""

_EPS = 1e-9
_RING_SITE = re.compile(r"range\d+")
_CARTON_RGBA = (0.72, 0.55, 0.35, 1.0)
_WALL_RGBA = (0.82, 0.82, 0.78, 1.0)


# ---------------------------------------------------------------------- the carton room as data
@dataclass(frozen=True)
class Box:
    """An axis-aligned box standing on the floor.

    Attributes:
        name: Geom name in the scene (``obstacle_*``).
        xmin: West face, world x [m].
        xmax: East face, world x [m].
        ymin: South face, world y [m].
        ymax: North face, world y [m].
        height: Height above the floor [m].
    """

    name: str
    xmin: float
    xmax: float
    ymin: float
    ymax: float
    height: float

    @property
    def centre(self) -> tuple[float, float, float]:
        """World centre ``(x, y, z)`` [m]."""
        return (0.5 * (self.xmin + self.xmax), 0.5 * (self.ymin + self.ymax), 0.5 * self.height)

    @property
    def half_size(self) -> tuple[float, float, float]:
        """Half extents ``(x, y, z)`` [m], as MuJoCo's box ``size``."""
        return (0.5 * (self.xmax - self.xmin), 0.5 * (self.ymax - self.ymin), 0.5 * self.height)


@dataclass(frozen=True)
class CartonRoom:
    """The paper's section 5 room: four 0.5 x 0.5 x 1.0 m cartons (positions chosen, see module doc).

    Attributes:
        room_size: Inner size of the room ``(x, y)`` [m].
        room_origin: World ``(x, y)`` of the room's inner south-west corner [m].
        wall_thickness: Wall thickness [m]; the walls stand outside the inner room.
        wall_height: Wall height [m].
        carton_size: Carton ``(x, y, z)`` size [m] (paper: 0.5 x 0.5 x 1.0).
        carton_centres: World ``(x, y)`` of each carton's centre [m].
        start_pose: Robot start ``(x [m], y [m], yaw [rad])`` (the world origin, facing east).
        goal: Goal ``(x, y)`` [m].
    """

    room_size: tuple[float, float] = (4.0, 3.0)  # [m]
    room_origin: tuple[float, float] = (-0.5, -1.5)  # [m]
    wall_thickness: float = 0.1  # [m]
    wall_height: float = 1.0  # [m]
    carton_size: tuple[float, float, float] = (0.5, 0.5, 1.0)  # [m]
    carton_centres: tuple[tuple[float, float], ...] = field(
        default=((1.5, -1.25), (1.5, -0.75), (1.5, -0.25), (1.5, 0.25))
    )  # [m]
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m, m, rad]
    goal: tuple[float, float] = (3.0, 0.0)  # [m]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """Outer ``(x_min, x_max, y_min, y_max)`` including the walls [m]."""
        (x0, y0), (w, h), t = self.room_origin, self.room_size, self.wall_thickness
        return (x0 - t, x0 + w + t, y0 - t, y0 + h + t)

    def walls(self) -> tuple[Box, ...]:
        """The four walls (south and north run the full outer width)."""
        x0, x1, y0, y1 = self.extent
        t, hgt = self.wall_thickness, self.wall_height
        return (
            Box("obstacle_wall_south", x0, x1, y0, y0 + t, hgt),
            Box("obstacle_wall_north", x0, x1, y1 - t, y1, hgt),
            Box("obstacle_wall_west", x0, x0 + t, y0 + t, y1 - t, hgt),
            Box("obstacle_wall_east", x1 - t, x1, y0 + t, y1 - t, hgt),
        )

    def cartons(self) -> tuple[Box, ...]:
        """The cartons, named ``obstacle_carton_1`` ... in the order of :attr:`carton_centres`."""
        sx, sy, sz = self.carton_size
        return tuple(
            Box(f"obstacle_carton_{k + 1}", x - sx / 2, x + sx / 2, y - sy / 2, y + sy / 2, sz)
            for k, (x, y) in enumerate(self.carton_centres)
        )

    def boxes(self) -> tuple[Box, ...]:
        """Walls then cartons."""
        return self.walls() + self.cartons()


def carton_room_layout() -> CartonRoom:
    """The carton room of ``models/scenes/carton_room.xml`` as data (the XML is checked against it in tests)."""
    return CartonRoom()


def rasterise_boxes(
    boxes: Sequence[Box], extent: tuple[float, float, float, float], resolution: float, name: str
) -> GridMap:
    """Occupancy grid of boxes: a cell is occupied when a box covers part of it (of positive area).

    Exact (cells = boxes) when every face lies on a cell edge, as for the carton room at 0.05 m.

    Args:
        boxes: The boxes.
        extent: ``(x_min, x_max, y_min, y_max)`` [m] to cover; the grid's origin is ``(x_min, y_min)``.
        resolution: Cell side [m].
        name: Name of the map.
    """
    if not math.isfinite(resolution) or resolution <= 0.0:
        raise ParameterError(f"{name}: resolution must be a positive number of metres, got {resolution!r}")
    x0, x1, y0, y1 = extent
    width = math.ceil((x1 - x0) / resolution - _EPS)
    height = math.ceil((y1 - y0) / resolution - _EPS)
    occ = np.zeros((height, width), dtype=bool)
    for b in boxes:
        c0 = max(math.floor((b.xmin - x0) / resolution + _EPS), 0)
        c1 = min(math.ceil((b.xmax - x0) / resolution - _EPS), width)
        k0 = max(math.floor((b.ymin - y0) / resolution + _EPS), 0)  # rows counted from the south
        k1 = min(math.ceil((b.ymax - y0) / resolution - _EPS), height)
        if c1 > c0 and k1 > k0:
            occ[height - k1 : height - k0, c0:c1] = True
    return GridMap(occ, resolution=resolution, origin=(x0, y0), name=name)


def carton_room_grid(resolution: float = 0.05) -> GridMap:
    """The carton room (walls and cartons) as an occupancy grid covering the room and its walls.

    Args:
        resolution: Cell side [m]; at 0.05 m (or any divisor of 0.05 m) the cells are exactly the boxes.
    """
    room = carton_room_layout()
    return rasterise_boxes(room.boxes(), room.extent, resolution, name=f"carton_room@{resolution:g}m")


# ---------------------------------------------------------------------- grid -> boxes
def occupied_rectangles(occupancy: np.ndarray) -> np.ndarray:
    """Cover the occupied cells with few disjoint rectangles.

    Each row is cut into maximal runs of occupied cells; a run identical (same first and last column) to one
    in the row above extends that rectangle downwards, any other run starts a new one. Done along rows and
    along columns, the orientation with fewer rectangles wins. The union of the rectangles is exactly the set
    of occupied cells, no two overlap, and there are never more rectangles than maximal runs along the rows
    (or the columns): a 1-cell-thick wall is one box, a solid block is one box.

    Args:
        occupancy: ``(H, W)`` bool, True = occupied.

    Returns:
        ``(K, 4)`` int64 rows ``(row0, col0, row1, col1)``, half-open: rows ``row0..row1-1``, cols ``col0..col1-1``.
    """
    occ = np.asarray(occupancy, dtype=bool)
    by_rows = _merge_runs(occ)
    by_cols = _merge_runs(occ.T)[:, [1, 0, 3, 2]]
    return by_cols if len(by_cols) < len(by_rows) else by_rows


def _merge_runs(occ: np.ndarray) -> np.ndarray:
    """Rectangles from identical row runs stacked downwards (see :func:`occupied_rectangles`)."""
    h, w = occ.shape
    padded = np.zeros((h, w + 2), dtype=np.int8)
    padded[:, 1:-1] = occ
    step = np.diff(padded, axis=1)
    starts_r, starts_c = np.nonzero(step == 1)
    _, ends_c = np.nonzero(step == -1)  # row-major order matches the starts one to one
    rows: list[list[tuple[int, int]]] = [[] for _ in range(h)]
    for r, c0, c1 in zip(starts_r.tolist(), starts_c.tolist(), ends_c.tolist(), strict=True):
        rows[r].append((c0, c1))
    rects: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}
    for r in range(h + 1):
        here = set(rows[r]) if r < h else set()
        for run in [run for run in open_runs if run not in here]:
            rects.append((open_runs.pop(run), run[0], r, run[1]))
        for run in here:
            open_runs.setdefault(run, r)
    rects.sort()
    return np.array(rects, dtype=np.int64).reshape(-1, 4)


def _grid_boxes(grid: GridMap, height: float) -> list[Box]:
    """The boxes of :func:`occupied_rectangles` in world metres, faces on cell edges."""
    ox, oy = grid.origin
    res, hh = grid.resolution, grid.height
    out = []
    for k, (r0, c0, r1, c1) in enumerate(occupied_rectangles(grid.occupancy).tolist()):
        out.append(
            Box(
                f"obstacle_{k}",
                ox + c0 * res,
                ox + c1 * res,
                oy + (hh - r1) * res,
                oy + (hh - r0) * res,
                height,
            )
        )
    return out


def _outer_walls(grid: GridMap, height: float) -> list[Box]:
    """Four walls one cell thick just outside the map (the map edge is a wall, as in the planning core)."""
    x0, x1, y0, y1 = grid.extent
    t = grid.resolution
    return [
        Box("obstacle_wall_south", x0 - t, x1 + t, y0 - t, y0, height),
        Box("obstacle_wall_north", x0 - t, x1 + t, y1, y1 + t, height),
        Box("obstacle_wall_west", x0 - t, x0, y0, y1, height),
        Box("obstacle_wall_east", x1, x1 + t, y0, y1, height),
    ]


# ---------------------------------------------------------------------- the robot
def load_robot_spec(robot: RobotParams | None = None, rangefinders: bool = True) -> mujoco.MjSpec:
    """``models/qbot2e.xml`` as an MjSpec, with ``robot`` written into it.

    Args:
        robot: Parameters to apply (:func:`apply_robot_params`); ``None`` keeps the file's values.
        rangefinders: Keep the ring of rangefinder sites and sensors. They are computed at every physics step
            and make it two to three times as expensive (carton room, BARN); :class:`sim.sensors.RangeScanner`
            casts the same rays with ``mj_multiRay`` at control rate for a small fraction of that
            (``experiments/bench/bench_sim.py``).
    """
    spec = _robot_template(rangefinders).copy()
    if robot is not None:
        apply_robot_params(spec, robot)
    return spec


@functools.lru_cache(maxsize=2)
def _robot_template(rangefinders: bool) -> mujoco.MjSpec:
    """The parsed robot file (parsing takes ~30 ms; callers get a copy, ~0.2 ms)."""
    spec = mujoco.MjSpec.from_file(str(ROBOT_XML))
    if not rangefinders:
        for sensor in list(spec.sensors):
            if sensor.type == mujoco.mjtSensor.mjSENS_RANGEFINDER:
                spec.delete(sensor)
        for site in list(spec.sites):
            if _RING_SITE.fullmatch(site.name):
                spec.delete(site)
    return spec


def apply_robot_params(spec: mujoco.MjSpec, robot: RobotParams, prefix: str = "") -> None:
    """Write ``robot`` into a QBot 2e spec: body radius, wheel radius and track, masses, torque limit.

    The base keeps its inertia per kilogram (scaled with its mass); each wheel is a solid disc of
    ``wheel_mass``. ``height``, ``max_speed`` and ``max_yaw_rate`` are not model quantities (the speed limit
    is the PID's). Raises :class:`ParameterError` if the spec is not a QBot 2e.
    """
    base = spec.body(prefix + "base")
    wheels = [spec.body(prefix + n) for n in ("wheel_left", "wheel_right")]
    wheel_geoms = [spec.geom(prefix + n) for n in ("wheel_left", "wheel_right")]
    wheel_visuals = [spec.geom(prefix + n) for n in ("wheel_left_visual", "wheel_right_visual")]
    round_geoms = [spec.geom(prefix + n) for n in ("shell", "deck", "shell_visual", "deck_visual")]
    motors = [spec.actuator(prefix + n) for n in ("wheel_left", "wheel_right")]
    if base is None or any(x is None for x in (*wheels, *wheel_geoms, *wheel_visuals, *round_geoms, *motors)):
        raise ParameterError(f"apply_robot_params: the spec holds no QBot 2e with prefix {prefix!r}")
    body_mass = robot.mass - 2.0 * robot.wheel_mass
    scale = body_mass / float(base.mass)
    base.mass = body_mass
    base.inertia = np.asarray(base.inertia) * scale
    r, w = robot.wheel_radius, float(wheel_visuals[0].size[1])
    disc = robot.wheel_mass * (3.0 * r * r + (2.0 * w) ** 2) / 12.0
    for k, side in enumerate((1.0, -1.0)):
        wheels[k].pos = [0.0, side * robot.track / 2.0, r]
        wheels[k].mass = robot.wheel_mass
        wheels[k].inertia = [disc, 0.5 * robot.wheel_mass * r * r, disc]
        wheel_geoms[k].size = [r, 0.0, 0.0]  # the contact sphere
        wheel_visuals[k].size = [r, w, 0.0]
    for g in round_geoms:
        g.size = [robot.radius, float(g.size[1]), 0.0]
    for a in motors:
        a.ctrlrange = [-robot.torque_limit, robot.torque_limit]
        a.ctrllimited = 1


# ---------------------------------------------------------------------- scenes
def check_start_pose(
    grid: GridMap, start_pose: Sequence[float], radius: float, edges: bool = True
) -> tuple[float, float, float]:
    """Validate a start pose on a grid: finite, inside the map, and the footprint clear of obstacles.

    Args:
        grid: The map.
        start_pose: ``(x [m], y [m], yaw [rad])``.
        radius: Footprint radius [m].
        edges: Count the map edge as a wall.

    Raises:
        ParameterError: if the pose is not three finite numbers.
        MapError: if it lies outside the map or in an obstacle, or the footprint overlaps one.
    """
    try:
        x, y, yaw = (float(v) for v in start_pose)
    except (TypeError, ValueError):
        raise ParameterError(f"start pose must be (x, y, yaw), got {start_pose!r}") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise ParameterError(f"start pose must be finite, got ({x}, {y}, {yaw})")
    grid.check_point((x, y), "start pose")
    clearance = grid.segment_clearance((x, y), (x, y), limit=radius + 1.0, edges=edges)
    if clearance < radius - 1e-9:
        raise MapError(
            f"{grid.name}: the robot footprint (radius {radius:g} m) at start ({x:.3f}, {y:.3f}) m overlaps "
            f"an obstacle{' or the map edge' if edges else ''} (clearance {clearance:.3f} m)"
        )
    return x, y, yaw


def _add_box(spec: mujoco.MjSpec, box: Box, rgba: Sequence[float]) -> None:
    spec.worldbody.add_geom(
        name=box.name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=box.centre,
        size=box.half_size,
        group=OBSTACLE_GROUP,
        rgba=list(rgba),
    )


def _new_spec(name: str) -> mujoco.MjSpec:
    """An empty spec with the scene's options: 2 ms implicit-fast steps, elliptic cones, radians, headlight."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.degree = False
    spec.option.timestep = 0.002
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    return spec


def _add_floor(spec: mujoco.MjSpec, grid: GridMap) -> None:
    """A checkered floor plane 1 m wider than the map on every side, and a directional light above it."""
    x0, x1, y0, y1 = grid.extent
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    half_w, half_h = 0.5 * (x1 - x0), 0.5 * (y1 - y0)
    spec.add_texture(
        name="floor_grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.55, 0.57, 0.60],
        rgb2=[0.48, 0.50, 0.53],
        width=64,
        height=64,
    )
    floor_mat = spec.add_material(name="floor", texrepeat=[1.0, 1.0], texuniform=True)
    floor_mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor_grid"
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        pos=[cx, cy, 0.0],
        size=[half_w + 1.0, half_h + 1.0, 0.05],
        material="floor",
        group=0,
    )
    spec.worldbody.add_light(
        name="sun",
        pos=[cx, cy, 6.0],
        dir=[0.3, 0.2, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.5, 0.5, 0.5],
        castshadow=False,
    )


def _add_top_camera(spec: mujoco.MjSpec, grid: GridMap, obstacle_height: float) -> None:
    """The camera ``top``: orthographic, looking straight down; fovy is the visible height [m], fitting the
    map at the offscreen buffer's aspect ratio with a 5 % margin."""
    x0, x1, y0, y1 = grid.extent
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    half_w, half_h = 0.5 * (x1 - x0), 0.5 * (y1 - y0)
    aspect = spec.visual.global_.offwidth / spec.visual.global_.offheight
    spec.worldbody.add_camera(
        name="top",
        pos=[cx, cy, obstacle_height + 4.0],
        proj=mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC,
        fovy=1.05 * max(2.0 * half_h, 2.0 * half_w / aspect),
    )


def build_scene(
    grid: GridMap,
    start_pose: Sequence[float],
    *,
    obstacle_height: float = 1.0,
    walls: bool = True,
    robot: RobotParams | None = None,
    cameras: bool = True,
    rangefinders: bool = False,
    name: str | None = None,
) -> mujoco.MjSpec:
    """A MuJoCo world from an occupancy grid, with the QBot 2e at ``start_pose``.

    Args:
        grid: The occupancy grid; occupied cells become boxes whose faces lie on the cell edges.
        start_pose: Robot start ``(x [m], y [m], yaw [rad])`` in the world frame.
        obstacle_height: Height of every obstacle box and wall [m].
        walls: Add four walls, one cell thick, just outside the map (the map edge is then a wall, and the
            robot's footprint must clear it).
        robot: Robot parameters written into the model; default :class:`RobotParams`.
        cameras: Add the top-down camera ``top`` (the robot brings ``head`` and ``chase``).
        rangefinders: Keep the robot's rangefinder ring (see :func:`load_robot_spec`); off by default because
            :class:`sim.sensors.RangeScanner` casts its rays with ``mj_multiRay`` at control rate.
        name: Model name; default ``<grid name>_scene``.

    Returns:
        The spec (compile it with :func:`compile_scene`). Robot elements are prefixed ``qbot/``.

    Raises:
        MapError: the start pose is outside the map, in an obstacle, or the robot footprint overlaps one.
        ParameterError: a parameter is not valid (naming it).
    """
    if not isinstance(grid, GridMap):
        raise MapError(f"build_scene needs a GridMap, got {type(grid).__name__}")
    if (
        not isinstance(obstacle_height, int | float)
        or not math.isfinite(obstacle_height)
        or obstacle_height <= 0
    ):
        raise ParameterError(f"obstacle_height must be a positive number of metres, got {obstacle_height!r}")
    params = RobotParams() if robot is None else robot
    x, y, yaw = check_start_pose(grid, start_pose, params.radius, edges=walls)

    spec = _new_spec(name if name is not None else f"{grid.name}_scene")
    _add_floor(spec, grid)
    for box in _grid_boxes(grid, float(obstacle_height)):
        _add_box(spec, box, _CARTON_RGBA)
    if walls:
        for box in _outer_walls(grid, float(obstacle_height)):
            _add_box(spec, box, _WALL_RGBA)
    if cameras:
        _add_top_camera(spec, grid, obstacle_height)

    frame = spec.worldbody.add_frame(name="robot_start", pos=[x, y, 0.0], quat=yaw_quat(yaw))
    spec.attach(load_robot_spec(params, rangefinders=rangefinders), frame=frame, prefix=ROBOT_PREFIX)
    return spec


def compile_scene(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Compile a scene spec; a compiler error becomes a :class:`ScenarioError` naming the model."""
    try:
        return spec.compile()
    except ValueError as e:
        raise ScenarioError(f"{spec.modelname}: the scene does not compile: {e}") from None


def load_carton_room(
    start_pose: Sequence[float] | None = None, robot: RobotParams | None = None
) -> mujoco.MjModel:
    """``models/scenes/carton_room.xml`` compiled, the robot at ``start_pose`` (default: the layout's start).

    Robot names in this model are unprefixed (the scene ``<include>``s the robot file).

    Args:
        start_pose: Robot start ``(x [m], y [m], yaw [rad])``; ``None`` keeps the file's (the world origin).
        robot: Parameters written into the robot (:func:`apply_robot_params`); ``None`` keeps the file's.

    Raises:
        MapError / ParameterError: for a start pose outside the room, or where the robot would overlap a
            carton or wall (checked on :func:`carton_room_grid`).
    """
    spec = mujoco.MjSpec.from_file(str(CARTON_ROOM_XML))
    if robot is not None:
        apply_robot_params(spec, robot)
    if start_pose is not None:
        radius = (robot or RobotParams()).radius
        x, y, yaw = check_start_pose(carton_room_grid(), start_pose, radius, edges=True)
        base = spec.body("base")
        base.pos = [x, y, 0.0]
        base.quat = yaw_quat(yaw)
    return compile_scene(spec)
