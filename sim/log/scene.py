"""The log's messages for what a person watches in Foxglove's 3D panel: sub-goals, goal, footprint, frames,
point clouds and the coloured map (built here, written by :class:`sim.log.writer.EpisodeLog`).

* The map Grid carries its colour in the cells: four ``uint8`` fields ``red``, ``green``, ``blue``, ``alpha``
  and, over the same four bytes, a ``uint32`` field ``rgba``, then the ``uint8`` field ``occupancy``
  (0 free, 100 occupied). The 3D panel picks a colour mode from the field names when the user has set none:
  Lichtblick and recent Foxglove choose "rgba-fields" when ``red``/``green``/``blue``/``alpha`` are present;
  older Foxglove releases (the open-source studio) choose mode ``rgba`` for a field named ``rgba``, read as a
  little-endian ``uint32`` in byte order ``abgr``, i.e. the bytes R, G, B, A in memory. Either way the map
  shows free cells light grey and obstacles dark grey with no settings; a single ``uint8`` field would be
  scaled by the turbo colour map over 0-255 instead.
* Scans as point clouds (``foxglove.PointCloud``, float32 ``x``, ``y``, ``z``) hold only the beams that hit
  something within range: nothing for the panel to draw at infinity.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

from iaco_dwa.grid import GridMap
from sim.log.common import _LINE_Z, _OCCUPIED, BASE_FRAME, WORLD_FRAME
from sim.log.encoding import _color, _stamp

__all__ = [
    "CELL_STRIDE",
    "FREE_RGBA",
    "LASER_FRAME",
    "OCCUPANCY_OFFSET",
    "OCCUPIED_RGBA",
    "footprint_update",
    "goal_update",
    "map_grid",
    "movers_update",
    "point_cloud",
    "static_transform",
    "subgoals_update",
]

LASER_FRAME = "laser"
FREE_RGBA = (236, 236, 236, 255)
OCCUPIED_RGBA = (45, 45, 50, 255)
CELL_STRIDE = 5  # red, green, blue, alpha, occupancy [bytes]
OCCUPANCY_OFFSET = 4
_SUBGOAL = (1.0, 0.55, 0.0, 0.8)
_CURRENT = (1.0, 0.0, 1.0, 1.0)
_GOAL = (0.0, 0.8, 0.1, 1.0)


def map_grid(ns: int, grid: GridMap) -> Grid:
    """The occupancy map as a coloured foxglove.Grid (rows flipped: row 0 at the south edge, see sim.log)."""
    occ = np.ascontiguousarray(grid.occupancy[::-1])
    cells = np.empty((*occ.shape, CELL_STRIDE), dtype=np.uint8)
    cells[..., :4] = np.where(
        occ[..., None], np.array(OCCUPIED_RGBA, np.uint8), np.array(FREE_RGBA, np.uint8)
    )
    cells[..., OCCUPANCY_OFFSET] = occ.astype(np.uint8) * np.uint8(_OCCUPIED)
    u8, u32 = PackedElementField.UINT8, PackedElementField.UINT32
    fields = [
        PackedElementField(name=n, offset=k, type=u8) for k, n in enumerate(("red", "green", "blue", "alpha"))
    ]
    fields += [PackedElementField(name="rgba", offset=0, type=u32),
               PackedElementField(name="occupancy", offset=OCCUPANCY_OFFSET, type=u8)]  # fmt: skip
    msg = Grid(timestamp=_stamp(ns), frame_id=WORLD_FRAME, column_count=grid.width,
               row_stride=grid.width * CELL_STRIDE, cell_stride=CELL_STRIDE, fields=fields, data=cells.tobytes())  # fmt: skip
    msg.pose.position.x, msg.pose.position.y = grid.origin
    msg.pose.orientation.w = 1.0
    msg.cell_size.x = msg.cell_size.y = grid.resolution
    return msg


def point_cloud(ns: int, frame: str, xyz: np.ndarray) -> PointCloud:
    """Points ``(N, 3)`` [m] in ``frame`` as a foxglove.PointCloud of float32 ``x``, ``y``, ``z``."""
    pts = np.ascontiguousarray(np.asarray(xyz, dtype="<f4").reshape(-1, 3))
    f32 = PackedElementField.FLOAT32
    fields = [PackedElementField(name=n, offset=4 * k, type=f32) for k, n in enumerate("xyz")]
    msg = PointCloud(timestamp=_stamp(ns), frame_id=frame, point_stride=12, fields=fields, data=pts.tobytes())
    msg.pose.orientation.w = 1.0
    return msg


def static_transform(ns: int, parent: str, child: str, xyz: Sequence[float], quat_wxyz: Sequence[float]
                     ) -> FrameTransform:  # fmt: skip
    """A fixed ``parent -> child`` transform (translation [m], rotation as a unit quaternion w, x, y, z)."""
    tf = FrameTransform(timestamp=_stamp(ns), parent_frame_id=parent, child_frame_id=child)
    tf.translation.x, tf.translation.y, tf.translation.z = (float(v) for v in xyz)
    w, x, y, z = (float(v) for v in quat_wxyz)
    tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z = w, x, y, z
    return tf


def _sphere(e: object, x: float, y: float, size: float, rgba: Sequence[float], z: float = _LINE_Z) -> None:
    s = e.spheres.add()  # type: ignore[attr-defined]
    s.pose.position.x, s.pose.position.y, s.pose.position.z = x, y, z
    s.pose.orientation.w = 1.0
    s.size.x = s.size.y = s.size.z = size
    s.color.CopyFrom(_color(rgba))


def _circle(e: object, x: float, y: float, r: float, rgba: Sequence[float], thickness: float) -> None:
    line = e.lines.add()  # type: ignore[attr-defined]
    line.type = LinePrimitive.LINE_STRIP
    line.thickness = thickness
    line.pose.orientation.w = 1.0
    line.color.CopyFrom(_color(rgba))
    for a in np.linspace(0.0, 2 * math.pi, 49):
        p = line.points.add()
        p.x, p.y, p.z = x + r * math.cos(a), y + r * math.sin(a), _LINE_Z


def subgoals_update(ns: int, pts: np.ndarray, current: int | None) -> SceneUpdate:
    """Every sub-goal as a sphere of 0.15 m (orange), the current one larger and magenta, joined by a line."""
    msg = SceneUpdate()
    e = msg.entities.add(timestamp=_stamp(ns), frame_id=WORLD_FRAME, id="subgoals")
    for k, (x, y) in enumerate(pts.tolist()):
        if k == current:
            _sphere(e, x, y, 0.25, _CURRENT)
        else:
            _sphere(e, x, y, 0.15, _SUBGOAL)
    if current is not None:
        e.metadata.add(key="current", value=str(current))
    return msg


def goal_update(ns: int, xy: Sequence[float], tolerance: float) -> SceneUpdate:
    """The goal: a green sphere and its tolerance circle (radius ``tolerance`` [m]) on the floor."""
    msg = SceneUpdate()
    e = msg.entities.add(timestamp=_stamp(ns), frame_id=WORLD_FRAME, id="goal")
    x, y = float(xy[0]), float(xy[1])
    _sphere(e, x, y, 0.12, _GOAL, z=0.06)
    _circle(e, x, y, float(tolerance), _GOAL, 0.03)
    e.metadata.add(key="tolerance_m", value=repr(float(tolerance)))
    return msg


def footprint_update(ns: int, radius: float, height: float) -> SceneUpdate:
    """The robot's footprint in ``base_link`` (frame-locked): a translucent disc and a heading arrow."""
    msg = SceneUpdate()
    e = msg.entities.add(timestamp=_stamp(ns), frame_id=BASE_FRAME, id="footprint", frame_locked=True)
    c = e.cylinders.add()
    c.pose.position.z = height / 2
    c.pose.orientation.w = 1.0
    c.size.x = c.size.y = 2 * float(radius)
    c.size.z = float(height)
    c.bottom_scale = c.top_scale = 1.0
    c.color.CopyFrom(_color((0.2, 0.4, 0.9, 0.45)))
    a = e.arrows.add()
    a.pose.position.z = height + 0.01
    a.pose.orientation.w = 1.0
    a.shaft_length, a.shaft_diameter = float(radius), 0.03
    a.head_length, a.head_diameter = 0.08, 0.08
    a.color.CopyFrom(_color((1.0, 1.0, 1.0, 0.9)))
    return msg


def movers_update(ns: int, pts: np.ndarray, vel: np.ndarray, horizon: float) -> SceneUpdate:
    """Tracked moving obstacle points (yellow spheres) and their predicted paths over ``horizon`` [s]."""
    msg = SceneUpdate()
    e = msg.entities.add(timestamp=_stamp(ns), frame_id=WORLD_FRAME, id="movers")
    e.lifetime.nanos = 200_000_000  # gone when no longer tracked (two control ticks)
    if not len(pts):
        return msg
    line = e.lines.add()
    line.type = LinePrimitive.LINE_LIST
    line.thickness = 0.03
    line.pose.orientation.w = 1.0
    line.color.CopyFrom(_color((1.0, 0.85, 0.0, 1.0)))
    for (x, y), (vx, vy) in zip(pts.tolist(), vel.tolist(), strict=True):
        _sphere(e, x, y, 0.08, (1.0, 0.85, 0.0, 1.0), z=0.1)
        for px, py in ((x, y), (x + horizon * vx, y + horizon * vy)):
            p = line.points.add()
            p.x, p.y, p.z = px, py, _LINE_Z
    return msg
