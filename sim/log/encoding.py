"""The hand-written protobuf encoding of the line strips of ``/plan/global`` and ``/dwa/trajectories``.

Line strips are the bulk of a log (40-50 candidate rollouts a tick). They are encoded with numpy instead of
protobuf objects: a foxglove.Point3 with x, y, z set is 27 bytes (three tagged doubles), an element of
LinePrimitive.points (field 5) is its tag, its length and those 27 bytes. The protobuf decoder reads the
result as the same messages as the protobuf classes build (tested, ``tests/test_log.py``).

It pays (``python -m experiments.bench log``, both ways in the same run, 2 cores shared): a typical tick's
``/dwa/trajectories``, 40 candidates of 30 points and the chosen one, takes 31-34 us with this encoder
against 800 us building the foxglove_schemas_protobuf SceneUpdate/LinePrimitive messages and
``SerializeToString`` (24-26x), and the whole logged control tick (pose, 360-beam scan, trajectories,
weights, lz4 chunks) 0.23-0.26 ms against 1.04-1.06 ms (4.1-4.5x; two runs).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from google.protobuf.timestamp_pb2 import Timestamp

from sim.log.common import _LINE_Z, WORLD_FRAME
from sim.log.wire import stamp_field


def _stamp(ns: int) -> Timestamp:
    return Timestamp(seconds=ns // 1_000_000_000, nanos=ns % 1_000_000_000)


def _color(rgba: Sequence[float]) -> Color:
    r, g, b, a = (float(c) for c in rgba)
    return Color(r=r, g=g, b=b, a=a)


_POINT = np.dtype(
    [
        ("tag", "u1"),
        ("len", "u1"),
        ("tx", "u1"),
        ("x", "<f8"),
        ("ty", "u1"),
        ("y", "<f8"),
        ("tz", "u1"),
        ("z", "<f8"),
    ]
)
_POINTS_FIELD = 5  # LinePrimitive.points
_LINES_FIELD = 11  # SceneEntity.lines
_ENTITIES_FIELD = 2  # SceneUpdate.entities


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _field(number: int, payload: bytes) -> bytes:
    """A length-delimited protobuf field."""
    return _field_head(number, len(payload)) + payload


def _field_head(number: int, size: int) -> bytes:
    """The tag and length of a length-delimited protobuf field of ``size`` bytes."""
    return _varint((number << 3) | 2) + _varint(size)


def _points_bytes(xy: np.ndarray) -> bytes:
    """Encoded ``LinePrimitive.points`` for world points (N, 2) [m] at z = _LINE_Z."""
    a = np.empty(len(xy), dtype=_POINT)
    a["tag"], a["len"], a["tx"], a["ty"], a["tz"] = (_POINTS_FIELD << 3) | 2, 27, 0x09, 0x11, 0x19
    a["x"], a["y"], a["z"] = xy[:, 0], xy[:, 1], _LINE_Z
    return a.tobytes()


def _line_header(rgba: Sequence[float], thickness: float) -> bytes:
    """A line strip without its points: type, identity pose, thickness [m], colour."""
    line = LinePrimitive(type=LinePrimitive.LINE_STRIP, thickness=thickness, color=_color(rgba))
    line.pose.orientation.w = 1.0
    return line.SerializeToString()


# .rows: this thread's structured arrays of _strips_bytes by shape, their constants set, filled in place
_ROWS = threading.local()
_ROWS_KEPT = 16


def _strip_rows(k: int, n: int, header: bytes) -> np.ndarray:
    """The structured array for ``k`` line strips of ``n`` points with ``header``: everything but x and y set
    (made once a shape and reused: a tick's candidates mostly have the shape of the last tick's)."""
    kept: dict[tuple[int, int, bytes], np.ndarray] | None = getattr(_ROWS, "rows", None)
    if kept is None:
        kept = _ROWS.rows = {}
    rows = kept.get((k, n, header))
    if rows is not None:
        return rows
    prefix = _varint((_LINES_FIELD << 3) | 2) + _varint(len(header) + n * _POINT.itemsize) + header
    rows = np.empty(k, dtype=np.dtype([("pre", f"V{len(prefix)}"), ("pts", _POINT, (n,))]))
    rows["pre"] = np.frombuffer(prefix, dtype=f"V{len(prefix)}")[0]
    pts = rows["pts"]
    pts["tag"], pts["len"], pts["tx"], pts["ty"], pts["tz"] = (_POINTS_FIELD << 3) | 2, 27, 0x09, 0x11, 0x19
    pts["z"] = _LINE_Z
    if len(kept) >= _ROWS_KEPT:
        kept.clear()
    kept[(k, n, header)] = rows
    return rows


def _strips_bytes(strips: np.ndarray, header: bytes) -> bytes:
    """Encoded ``SceneEntity.lines`` fields, one line strip per row of ``strips`` (K, T, 2) [m], all alike.

    Every line has the same length, so the field tag, length and line header are the same for all of them
    and the whole batch is one numpy structured array.
    """
    k, n = strips.shape[:2]
    rows = _strip_rows(k, n, header)
    pts = rows["pts"]
    pts["x"], pts["y"] = strips[..., 0], strips[..., 1]
    return rows.tobytes()


_ENTITY_HEADS: dict[str, bytes] = {}  # SceneEntity's frame_id and id fields, by id


def _entity_parts(
    ns: int, entity_id: str, strips: Sequence[np.ndarray] | np.ndarray, header: bytes
) -> tuple[bytes, bytes]:
    """:func:`_entity_bytes` in two parts: the entity's timestamp, frame and id fields, and its line strips."""
    head = _ENTITY_HEADS.get(entity_id)
    if head is None:
        head = _ENTITY_HEADS[entity_id] = SceneEntity(frame_id=WORLD_FRAME, id=entity_id).SerializeToString()
    entity = stamp_field(ns) + head
    if isinstance(strips, np.ndarray):
        return entity, _strips_bytes(strips, header)
    return entity, b"".join(_field(_LINES_FIELD, header + _points_bytes(xy)) for xy in strips)


def _entity_bytes(ns: int, entity_id: str, strips: Sequence[np.ndarray] | np.ndarray, header: bytes) -> bytes:
    """An encoded SceneEntity in ``world`` holding one line strip per (N, 2) array, all drawn alike."""
    return b"".join(_entity_parts(ns, entity_id, strips, header))
