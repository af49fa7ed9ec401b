"""Episode logs: one MCAP file per episode, in Foxglove's well-known schemas.

Open the file in Foxglove (3D panel, fixed frame ``world``) and the run plays back: the map, the global path,
the sub-goals, the robot's transform, its range scan, the chosen and candidate DWA trajectories; the Plot
panel shows the velocity and the fuzzy weights; the Log panel the events.

Why ``foxglove-schemas-protobuf`` + ``mcap-protobuf-support`` rather than ``foxglove-sdk``: both are pinned
in ``pyproject.toml``; this pair is pure Python (the SDK is a 52 MB native wheel), lets one process write any
number of files at once without the SDK's per-file ``foxglove.Context`` bookkeeping, and ships the decoder
that :func:`read_log` uses, so what is written and what the tests read back go through the same schemas.
It is about 2x slower per message than the SDK (FACTS.md: 40k messages in 0.35 s against 0.16 s); the bulk
of a tick, the 50 candidate line strips, is therefore encoded with numpy instead of protobuf objects, and a
whole control tick (pose, 360-beam scan, 50 trajectories, weights) costs about 0.3 ms with lz4 chunks
(``python -m experiments.bench log``).

Topics (all times are simulated: ``log_time`` = ``t`` in nanoseconds since the episode started, so the
Foxglove timeline starts at 1970-01-01 00:00:00 and reads as simulated seconds):

==================== =========================== ===========================================================
topic                schema                      content
==================== =========================== ===========================================================
``/robot/pose``      foxglove.PoseInFrame        base_link pose in ``world`` (x, y [m], yaw as quaternion)
``/tf``              foxglove.FrameTransform     ``world`` -> ``base_link``, the same pose
``/robot/velocity``  JSON ``{v, w}``             body velocity as given: v [m/s], w [rad/s] (Plot panel)
``/scan``            foxglove.LaserScan          range scan in ``base_link``; out-of-range readings as in
                                                 ROS REP 117: ``-inf`` below ``range_min``, ``+inf`` beyond
                                                 ``range_max`` or no hit (MuJoCo's rangefinder reads -1),
                                                 NaN stays NaN; the limits are in the channel's metadata
``/map``             foxglove.Grid               occupancy, ``uint8`` field ``occupancy`` (0 free, 100
                                                 occupied, Foxglove's "map" colour mode)
``/plan/global``     foxglove.SceneUpdate        the global path, one line strip in ``world``
``/plan/subgoals``   foxglove.SceneUpdate        the sub-goals, one sphere each
``/dwa/trajectories`` foxglove.SceneUpdate       entity ``candidates`` (one line strip each, grey) and
                                                 entity ``chosen`` (one line strip, green)
``/fuzzy/weights``   JSON ``{alpha, beta, ...}`` the fuzzy DWA weights of eq (9) and any extra numbers
``/events``          foxglove.Log                sub-goal switches, outcome, warnings
==================== =========================== ===========================================================

The Grid row order: a foxglove Grid stores row 0 at its ``pose`` origin, i.e. the *south* edge with +y going
up the rows, while a :class:`~iaco_dwa.grid.GridMap` stores row 0 at the *top* (north). The writer therefore
flips the rows (``occupancy[::-1]``) and puts the pose at the GridMap's south-west corner ``origin``;
:func:`grid_from_message` flips them back.

Metadata records: ``episode`` (written first: scenario, parameters, seed as given by the caller, plus
``version.*`` for Python, numpy, mujoco, mcap and this package) and ``outcome`` (written by
:meth:`EpisodeLog.close`). MCAP metadata values are strings; :func:`read_log` turns outcome values that
parse as JSON numbers/booleans back into numbers/booleans.

Crash safety: the file is written in place (not atomically: a half-written log is worth more than none).
Messages are collected in compressed chunks (lz4 by default) and the open chunk is written out
(``mcap.Writer.flush``) at least once per ``flush_every_s`` of simulated time, so a process killed at any
moment leaves a file whose completed chunks :func:`recover` reads back; only the last, unflushed chunk is
lost. ``flush`` does not
``fsync``: a killed process keeps what it wrote (the kernel holds it), a power cut may not.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import struct
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import IO, Any, cast

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.timestamp_pb2 import Timestamp
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory
from mcap_protobuf.schema import build_file_descriptor_set

from iaco_dwa.errors import IacoDwaError
from iaco_dwa.grid import GridMap

__all__ = [
    "TOPICS",
    "EpisodeLog",
    "Event",
    "LogData",
    "LogError",
    "RecoverReport",
    "episode_metadata",
    "grid_from_message",
    "read_log",
    "recover",
]

#: The topics :class:`EpisodeLog` writes, with their schema names.
TOPICS: dict[str, str] = {
    "/robot/pose": "foxglove.PoseInFrame",
    "/tf": "foxglove.FrameTransform",
    "/robot/velocity": "iaco_dwa.Velocity",
    "/scan": "foxglove.LaserScan",
    "/map": "foxglove.Grid",
    "/plan/global": "foxglove.SceneUpdate",
    "/plan/subgoals": "foxglove.SceneUpdate",
    "/dwa/trajectories": "foxglove.SceneUpdate",
    "/fuzzy/weights": "iaco_dwa.FuzzyWeights",
    "/events": "foxglove.Log",
}

WORLD_FRAME = "world"
BASE_FRAME = "base_link"
_OCCUPIED = 100  # Foxglove's "map" colour mode: 0 free .. 100 occupied (ROS OccupancyGrid values)
_LINE_Z = 0.02  # height of drawn paths and trajectories above the floor [m]
_LEVELS = {
    "debug": Log.DEBUG,
    "info": Log.INFO,
    "warning": Log.WARNING,
    "error": Log.ERROR,
    "fatal": Log.FATAL,
}
_LEVEL_NAMES = {v: k for k, v in _LEVELS.items()}
_COMPRESSION = {"lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD, "none": CompressionType.NONE}

_VELOCITY_SCHEMA = {
    "title": "iaco_dwa.Velocity",
    "type": "object",
    "properties": {
        "v": {"type": "number", "description": "forward speed of base_link [m/s]"},
        "w": {"type": "number", "description": "yaw rate of base_link [rad/s]"},
    },
}
_WEIGHTS_SCHEMA = {
    "title": "iaco_dwa.FuzzyWeights",
    "type": "object",
    "description": "fuzzy DWA weights of eq (9): alpha (heading), beta (clearance), gamma (velocity)",
    "properties": {"alpha": {"type": "number"}, "beta": {"type": "number"}, "gamma": {"type": "number"}},
    "additionalProperties": {"type": "number"},
}


class LogError(IacoDwaError):
    """An episode log cannot be written or read (missing, truncated or not an MCAP file)."""


# --------------------------------------------------------------------------------------------- writing


def _ns(t: float) -> int:
    """Simulated time [s] -> MCAP log time [ns]."""
    t = float(t)
    if not math.isfinite(t) or t < 0.0:
        raise LogError(f"log time must be a finite number of seconds >= 0, got {t!r}")
    return round(t * 1e9)


def _stamp(ns: int) -> Timestamp:
    return Timestamp(seconds=ns // 1_000_000_000, nanos=ns % 1_000_000_000)


def _color(rgba: Sequence[float]) -> Color:
    r, g, b, a = (float(c) for c in rgba)
    return Color(r=r, g=g, b=b, a=a)


def _xy(points: Any, what: str) -> np.ndarray:
    a = np.asarray(points, dtype=float)
    if a.ndim != 2 or a.shape[1] not in (2, 3):
        raise LogError(f"{what}: expected an (N, 2) array of world points [m], got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise LogError(f"{what}: points must be finite")
    return a[:, :2]


# Line strips are the bulk of a log (50 candidate rollouts a tick), and building them point by point as
# protobuf objects costs about 0.6 ms a tick. They are encoded with numpy instead: a foxglove.Point3 with
# x, y, z set is 27 bytes (three tagged doubles), an element of LinePrimitive.points (field 5) is its tag,
# its length and those 27 bytes. The protobuf decoder reads the result like any other message (tested).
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
    return _varint((number << 3) | 2) + _varint(len(payload)) + payload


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


def _strips_bytes(strips: np.ndarray, header: bytes) -> bytes:
    """Encoded ``SceneEntity.lines`` fields, one line strip per row of ``strips`` (K, T, 2) [m], all alike.

    Every line has the same length, so the field tag, length and line header are the same for all of them
    and the whole batch is one numpy structured array.
    """
    k, n = strips.shape[:2]
    prefix = _varint((_LINES_FIELD << 3) | 2) + _varint(len(header) + n * _POINT.itemsize) + header
    rows = np.empty(k, dtype=np.dtype([("pre", f"V{len(prefix)}"), ("pts", _POINT, (n,))]))
    rows["pre"] = np.frombuffer(prefix, dtype=f"V{len(prefix)}")[0]
    pts = rows["pts"]
    pts["tag"], pts["len"], pts["tx"], pts["ty"], pts["tz"] = (_POINTS_FIELD << 3) | 2, 27, 0x09, 0x11, 0x19
    pts["x"], pts["y"], pts["z"] = strips[..., 0], strips[..., 1], _LINE_Z
    return rows.tobytes()


def _entity_bytes(ns: int, entity_id: str, strips: Sequence[np.ndarray] | np.ndarray, header: bytes) -> bytes:
    """An encoded SceneEntity in ``world`` holding one line strip per (N, 2) array, all drawn alike."""
    entity = SceneEntity(timestamp=_stamp(ns), frame_id=WORLD_FRAME, id=entity_id).SerializeToString()
    if isinstance(strips, np.ndarray):
        return entity + _strips_bytes(strips, header)
    return entity + b"".join(_field(_LINES_FIELD, header + _points_bytes(xy)) for xy in strips)


def _candidates(candidates: Any) -> np.ndarray | list[np.ndarray]:
    """Candidate rollouts as one (K, T, 2) array when they share a length, else a list of (T_k, 2) arrays."""
    if isinstance(candidates, np.ndarray):
        a = np.asarray(candidates, dtype=float)
        if a.ndim != 3 or a.shape[2] not in (2, 3):
            raise LogError(f"/dwa/trajectories: candidates must be (K, T, 2) [m], got shape {a.shape}")
        if not np.isfinite(a).all():
            raise LogError("/dwa/trajectories: candidate points must be finite")
        return a[..., :2]
    strips = [_xy(c, f"/dwa/trajectories candidate {i}") for i, c in enumerate(candidates)]
    if strips and all(len(c) == len(strips[0]) for c in strips):
        return np.stack(strips)
    return strips


def _versions() -> dict[str, str]:
    out = {"version.python": sys.version.split()[0]}
    for pkg in ("iaco-dwa", "numpy", "mujoco", "dm-control", "mcap", "foxglove-schemas-protobuf"):
        try:
            out[f"version.{pkg}"] = importlib_metadata.version(pkg)
        except importlib_metadata.PackageNotFoundError:
            out[f"version.{pkg}"] = "not installed"
    return out


def _metadata_value(v: object) -> str:
    """Outcome values as MCAP metadata strings (numbers and booleans as JSON, strings as they are)."""
    if isinstance(v, str):
        return v
    if isinstance(v, bool | int | float | np.integer | np.floating | np.bool_):
        return json.dumps(v.item() if isinstance(v, np.generic) else v)
    return json.dumps(v, default=str)


def episode_metadata(scenario: str, seed: int | None, **parameters: object) -> dict[str, str]:
    """The ``episode`` metadata record for :class:`EpisodeLog`: every value a string.

    Args:
        scenario: The scenario's name (or file).
        seed: The episode's seed (None: ``"none"``).
        **parameters: Parameter sets, each written as JSON under ``parameters.NAME``; dataclasses (the
            project's frozen parameter sets) as their fields, anything else as JSON (``str()`` if not JSON).

    Example:
        ``episode_metadata("carton_room", 0, planner=IacoParams(), dwa=DwaParams())``
    """
    out = {"scenario": str(scenario), "seed": "none" if seed is None else str(int(seed))}
    for name, value in parameters.items():
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            value = dataclasses.asdict(value)
        out[f"parameters.{name}"] = json.dumps(value, sort_keys=True, default=str)
    return out


class EpisodeLog:
    """Writes one episode to an MCAP file (a context manager).

    Every method takes the simulated time ``t`` [s] of the sample (``t >= 0``) and plain numpy/float
    arguments, so the log knows nothing of the simulator or the planners.

    Args:
        path: The file to write; created (or replaced) at once and written in place.
        metadata: The ``episode`` metadata record: scenario, parameters, seed, ... (strings; package versions
            are added as ``version.*``).
        flush_every_s: Simulated time between chunk flushes [s]; a killed process loses at most this much
            (plus the 1 MiB a chunk holds at most).
        compression: Chunk compression, ``lz4`` (default), ``zstd`` or ``none``. Measured on a full control
            tick (bench_log): lz4 about 30 % faster than zstd for 25 % more bytes; both open in Foxglove.

    Attributes:
        file: The file being written.
        messages_written: Messages written so far (all topics).

    Raises:
        LogError: The file cannot be created, or an argument is malformed.
    """

    def __init__(
        self,
        path: str | Path,
        metadata: Mapping[str, str],
        flush_every_s: float = 1.0,
        compression: str = "lz4",
    ) -> None:
        self.file = Path(path)
        if not (
            isinstance(flush_every_s, int | float) and math.isfinite(flush_every_s) and flush_every_s > 0
        ):
            raise LogError(f"flush_every_s must be a positive number of seconds, got {flush_every_s!r}")
        bad = [k for k, v in metadata.items() if not (isinstance(k, str) and isinstance(v, str))]
        if bad:
            raise LogError(f"episode metadata must map strings to strings; not so for {bad!r}")
        if compression not in _COMPRESSION:
            raise LogError(f"compression must be one of {', '.join(_COMPRESSION)}, got {compression!r}")
        self.flush_every_s = float(flush_every_s)
        try:
            self._stream: IO[bytes] = open(self.file, "wb")
        except OSError as e:
            raise LogError(f"{self.file}: cannot write the episode log ({e.strerror or e})") from None
        self._writer = McapWriter(self._stream, compression=_COMPRESSION[compression])
        self._writer.start(profile="", library="iaco-dwa sim.log")
        self._writer.add_metadata("episode", {**dict(metadata), **_versions()})
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._channel_metadata: dict[str, dict[str, str]] = {}  # waiting for the channel's first message
        self._path_header = _line_header((0.1, 0.4, 1.0, 1.0), 0.05)
        self._candidate_header = _line_header((0.6, 0.6, 0.6, 0.6), 0.01)
        self._chosen_header = _line_header((0.0, 0.8, 0.2, 1.0), 0.04)
        self._last_flush_ns = 0
        self._closed = False
        self.messages_written = 0

    # --- plumbing

    def __enter__(self) -> EpisodeLog:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if not self._closed:
            if exc_type is None:
                self.close({"status": "unknown", "reason": "log closed without an outcome"})
            else:
                self.close({"status": "aborted", "reason": f"{exc_type.__name__}: {exc}"})

    def _channel(self, topic: str, message: Any = None, json_schema: dict[str, Any] | None = None) -> int:
        cid = self._channels.get(topic)
        if cid is not None:
            return cid
        if json_schema is not None:
            name = str(json_schema["title"])
            sid = self._schemas.get(name)
            if sid is None:
                sid = self._writer.register_schema(name, "jsonschema", json.dumps(json_schema).encode())
            enc = "json"
        else:
            name = type(message).DESCRIPTOR.full_name
            sid = self._schemas.get(name)
            if sid is None:
                fds = build_file_descriptor_set(type(message))
                sid = self._writer.register_schema(name, "protobuf", fds.SerializeToString())
            enc = "protobuf"
        self._schemas[name] = sid
        cid = self._writer.register_channel(topic, enc, sid, self._channel_metadata.pop(topic, {}))
        self._channels[topic] = cid
        return cid

    def _check_open(self) -> None:
        if self._closed:
            raise LogError(f"{self.file}: the episode log is closed already")

    def _write(self, topic: str, ns: int, data: bytes, cid: int) -> None:
        self._writer.add_message(channel_id=cid, log_time=ns, data=data, publish_time=ns)
        self.messages_written += 1

    def _proto(self, topic: str, ns: int, message: Any) -> None:
        self._write(topic, ns, message.SerializeToString(), self._channel(topic, message))

    def _json(self, topic: str, ns: int, obj: dict[str, Any], schema: dict[str, Any]) -> None:
        self._write(topic, ns, json.dumps(obj).encode(), self._channel(topic, json_schema=schema))

    def _tick(self, ns: int) -> None:
        """Flush the open chunk once ``flush_every_s`` of simulated time has passed since the last flush.

        Called before a sample is written, so the samples of one control tick (same ``t``) share a chunk.
        """
        if ns - self._last_flush_ns >= self.flush_every_s * 1e9:
            self._writer.flush()
            self._last_flush_ns = ns

    # --- the samples

    def pose(self, t: float, x: float, y: float, yaw: float, v: float, w: float) -> None:
        """The robot's pose and velocity.

        Args:
            t: Simulated time [s].
            x, y: Position of base_link in the world frame [m].
            yaw: Heading of base_link, counter-clockwise from +x [rad].
            v: Forward speed [m/s].
            w: Yaw rate [rad/s].
        """
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        x, y, yaw = float(x), float(y), float(yaw)
        qz, qw = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
        p = PoseInFrame(timestamp=_stamp(ns), frame_id=WORLD_FRAME)
        p.pose.position.x, p.pose.position.y = x, y
        p.pose.orientation.z, p.pose.orientation.w = qz, qw
        self._proto("/robot/pose", ns, p)
        tf = FrameTransform(timestamp=_stamp(ns), parent_frame_id=WORLD_FRAME, child_frame_id=BASE_FRAME)
        tf.translation.x, tf.translation.y = x, y
        tf.rotation.z, tf.rotation.w = qz, qw
        self._proto("/tf", ns, tf)
        self._json("/robot/velocity", ns, {"v": float(v), "w": float(w)}, _VELOCITY_SCHEMA)

    def scan(self, t: float, angles: Any, ranges: Any, range_min: float, range_max: float) -> None:
        """A planar range scan in base_link.

        Args:
            t: Simulated time [s].
            angles: Beam bearings, equally spaced, counter-clockwise from base_link's +x, shape (N,) [rad].
            ranges: Readings, shape (N,) [m]; negative = no hit (MuJoCo), written per REP 117 (module docstring).
            range_min, range_max: The sensor's limits [m] (kept in the channel metadata).
        """
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        a = np.asarray(angles, dtype=float).ravel()
        r = np.asarray(ranges, dtype=float).ravel()
        if a.shape != r.shape or a.size < 2:
            raise LogError(f"scan: need at least 2 angles and as many ranges, got {a.size} and {r.size}")
        step = np.diff(a)
        if float(np.ptp(step)) > 1e-6 * abs(float(step[0])) + 1e-9:
            raise LogError(
                "scan: beam angles must be equally spaced (foxglove.LaserScan stores only the ends)"
            )
        with np.errstate(invalid="ignore"):
            r = np.where((r < 0) | (r > range_max), np.inf, np.where(r < range_min, -np.inf, r))
        if "/scan" not in self._channels:
            self._channel_metadata.setdefault(
                "/scan", {"range_min": repr(float(range_min)), "range_max": repr(float(range_max))}
            )
        msg = LaserScan(
            timestamp=_stamp(ns),
            frame_id=BASE_FRAME,
            start_angle=float(a[0]),
            end_angle=float(a[-1]),
            ranges=r.tolist(),
        )
        msg.pose.orientation.w = 1.0
        self._proto("/scan", ns, msg)

    def grid(self, t: float, grid: GridMap) -> None:
        """The occupancy map (see the module docstring for the row order)."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        occ = np.ascontiguousarray(grid.occupancy[::-1], dtype=np.uint8) * np.uint8(_OCCUPIED)
        msg = Grid(
            timestamp=_stamp(ns),
            frame_id=WORLD_FRAME,
            column_count=grid.width,
            row_stride=grid.width,
            cell_stride=1,
            fields=[PackedElementField(name="occupancy", offset=0, type=PackedElementField.UINT8)],
            data=occ.tobytes(),
        )
        msg.pose.position.x, msg.pose.position.y = grid.origin
        msg.pose.orientation.w = 1.0
        msg.cell_size.x = msg.cell_size.y = grid.resolution
        self._proto("/map", ns, msg)

    def path(self, t: float, xy: Any, topic: str = "/plan/global") -> None:
        """A path in the world frame as one line strip, shape (N, 2) [m]."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        pts = _xy(xy, topic)
        data = _field(_ENTITIES_FIELD, _entity_bytes(ns, "path", [pts], self._path_header))
        self._write(topic, ns, data, self._channel(topic, SceneUpdate()))

    def subgoals(self, t: float, xy: Any) -> None:
        """The sub-goals (key nodes of the global path) as spheres of 0.15 m on ``/plan/subgoals``, (N, 2) [m]."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        pts = _xy(xy, "/plan/subgoals")
        msg = SceneUpdate()
        e = msg.entities.add(timestamp=_stamp(ns), frame_id=WORLD_FRAME, id="subgoals")
        for x, y in pts.tolist():
            s = e.spheres.add()
            s.pose.position.x, s.pose.position.y, s.pose.position.z = x, y, _LINE_Z
            s.pose.orientation.w = 1.0
            s.size.x = s.size.y = s.size.z = 0.15
            s.color.CopyFrom(_color((1.0, 0.55, 0.0, 1.0)))
        self._proto("/plan/subgoals", ns, msg)

    def trajectories(self, t: float, chosen: Any, candidates: Any) -> None:
        """The DWA's candidate trajectories and the chosen one, in the world frame.

        Args:
            t: Simulated time [s].
            chosen: The chosen rollout, shape (T, 2) [m].
            candidates: Every rollout scored, a list of (T_k, 2) arrays or one (K, T, 2) array [m].
        """
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        strips = _candidates(candidates)
        best = _xy(chosen, "/dwa/trajectories chosen")
        data = _field(_ENTITIES_FIELD, _entity_bytes(ns, "candidates", strips, self._candidate_header))
        data += _field(_ENTITIES_FIELD, _entity_bytes(ns, "chosen", [best], self._chosen_header))
        self._write("/dwa/trajectories", ns, data, self._channel("/dwa/trajectories", SceneUpdate()))

    def weights(self, t: float, alpha: float, beta: float, gamma: float, **extra: float) -> None:
        """The fuzzy DWA weights of eq (9) (heading alpha, clearance beta, velocity gamma) and extra numbers."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        obj = {"alpha": float(alpha), "beta": float(beta), "gamma": float(gamma)}
        obj.update({k: float(v) for k, v in extra.items()})
        self._json("/fuzzy/weights", ns, obj, _WEIGHTS_SCHEMA)

    def event(self, t: float, name: str, text: str, level: str = "info") -> None:
        """An event (sub-goal switch, outcome, warning) on ``/events``; ``level`` is debug/info/warning/error/fatal."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        if level not in _LEVELS:
            raise LogError(f"event level must be one of {', '.join(_LEVELS)}, got {level!r}")
        self._proto("/events", ns, Log(timestamp=_stamp(ns), level=_LEVELS[level], name=name, message=text))

    def close(self, outcome: Mapping[str, object]) -> None:
        """Write the ``outcome`` metadata record (values as strings, numbers as JSON) and finish the file."""
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.add_metadata("outcome", {str(k): _metadata_value(v) for k, v in outcome.items()})
            self._writer.finish()
        finally:
            self._stream.close()


# --------------------------------------------------------------------------------------------- reading


class _JsonDecoderFactory(McapDecoderFactory):
    """Decodes the JSON channels (velocity, weights) into dicts."""

    def decoder_for(self, message_encoding: str, schema: Schema | None) -> Any:
        if message_encoding != "json":
            return None
        return lambda data: json.loads(data)


def _decoders() -> list[McapDecoderFactory]:
    return [ProtobufDecoderFactory(), _JsonDecoderFactory()]


@dataclass(frozen=True)
class Event:
    """One record of ``/events``."""

    t: float
    """Simulated time [s]."""
    name: str
    """What happened (e.g. ``subgoal``, ``outcome``)."""
    text: str
    """A human-readable line."""
    level: str
    """debug, info, warning, error or fatal."""


def _outcome_value(s: str) -> object:
    try:
        v = json.loads(s)
    except ValueError:
        return s
    return v if isinstance(v, bool | int | float) else s


def _yaw(qz: float, qw: float) -> float:
    """Heading of a rotation about +z, wrapped to [-pi, pi] [rad]."""
    return math.atan2(2.0 * qw * qz, 1.0 - 2.0 * qz * qz)


def grid_from_message(msg: Any, name: str = "map") -> GridMap:
    """A decoded ``foxglove.Grid`` of ``/map`` back as a :class:`GridMap` (rows flipped back: row 0 north)."""
    cols = int(msg.column_count)
    if cols <= 0 or msg.cell_stride != 1 or msg.row_stride != cols or len(msg.data) % cols:
        raise LogError(f"{name}: not a grid written by EpisodeLog (uint8 cells, one byte each)")
    cells = np.frombuffer(msg.data, dtype=np.uint8).reshape(-1, cols)[::-1]
    return GridMap(
        cells >= _OCCUPIED // 2,
        resolution=float(msg.cell_size.x),
        origin=(float(msg.pose.position.x), float(msg.pose.position.y)),
        name=name,
    )


def _path_points(msg: Any) -> np.ndarray:
    """The (N, 2) world points of the first line strip of a decoded SceneUpdate."""
    for e in msg.entities:
        for line in e.lines:
            return np.array([(p.x, p.y) for p in line.points], dtype=float).reshape(-1, 2)
    return np.zeros((0, 2))


@dataclass(frozen=True)
class LogData:
    """What :func:`read_log` found in a finished episode log."""

    path: Path
    """The file."""
    topics: dict[str, int]
    """Message count per topic."""
    schemas: dict[str, str]
    """Schema name per topic."""
    start: float
    """Time of the first message [s] (simulated)."""
    end: float
    """Time of the last message [s] (simulated)."""
    metadata: dict[str, str]
    """The ``episode`` metadata record (scenario, parameters, seed, versions)."""
    outcome: dict[str, object] | None
    """The ``outcome`` metadata record, or None when the episode never closed its log (a recovered file)."""
    poses: np.ndarray = field(repr=False)
    """(N, 6): t [s], x [m], y [m], yaw [rad], v [m/s], w [rad/s], one row per :meth:`EpisodeLog.pose`."""
    events: tuple[Event, ...]
    """The ``/events`` records in time order."""
    recovery: dict[str, str] | None
    """The ``recovery`` metadata record when the file was written by :func:`recover`, else None."""

    @property
    def duration(self) -> float:
        """Simulated time from the first message to the last [s]."""
        return self.end - self.start

    def messages(self, topic: str) -> Iterator[tuple[float, Any]]:
        """Every message of ``topic`` in time order, as ``(t [s], decoded message)`` (dicts for JSON channels).

        Raises:
            LogError: Unknown topic, or the file changed since it was read.
        """
        if topic not in self.topics:
            raise LogError(f"{self.path}: no topic {topic!r} (topics: {', '.join(sorted(self.topics))})")
        try:
            with open(self.path, "rb") as f:
                reader = make_reader(f, decoder_factories=_decoders())
                for _, _, m, decoded in reader.iter_decoded_messages(topics=[topic], log_time_order=True):
                    yield m.log_time * 1e-9, decoded
        except (OSError, McapError, struct.error, ValueError) as e:
            raise LogError(f"{self.path}: cannot read {topic} ({e})") from None

    def last(self, topic: str) -> Any | None:
        """The last message of ``topic``, or None if the topic is absent."""
        if topic not in self.topics:
            return None
        out = None
        for _, m in self.messages(topic):
            out = m
        return out

    def grid(self) -> GridMap | None:
        """The last map of ``/map`` as a GridMap, or None."""
        m = self.last("/map")
        return None if m is None else grid_from_message(m, name=f"{self.path.name}:/map")

    def path_xy(self, topic: str = "/plan/global") -> np.ndarray | None:
        """The last path of ``topic`` as (N, 2) world points [m], or None."""
        m = self.last(topic)
        return None if m is None else _path_points(m)


_MAGIC = b"\x89MCAP0\r\n"
_MIN_FINISHED = 2 * len(_MAGIC) + 29  # magic, footer record (opcode, length, 2 offsets, crc), magic [bytes]


def _unreadable(path: Path, why: object) -> LogError:
    return LogError(
        f"{path}: not a finished MCAP file ({why}); if the episode was killed, get back what it wrote with "
        f"`iaco-dwa inspect {path} --recover`"
    )


def read_log(path: str | Path) -> LogData:
    """Read a finished episode log.

    Raises:
        LogError: The file is missing, not MCAP, or unfinished/truncated (the message says to use --recover).
    """
    p = Path(path)
    if not p.is_file():
        raise LogError(f"{p}: no such file")
    try:
        with open(p, "rb") as f:
            if f.read(len(_MAGIC)) != _MAGIC:
                raise LogError(f"{p}: not an MCAP file (it does not start with the MCAP magic bytes)")
            f.seek(-min(len(_MAGIC), p.stat().st_size), os.SEEK_END)
            if f.read() != _MAGIC or p.stat().st_size < _MIN_FINISHED:
                raise _unreadable(p, "it does not end with the MCAP footer: its writer never finished")
            f.seek(0)
            reader = make_reader(f, decoder_factories=_decoders())
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                raise _unreadable(p, "no summary section")
            stats = summary.statistics
            topics: dict[str, int] = {}
            schemas: dict[str, str] = {}
            for cid, ch in summary.channels.items():
                topics[ch.topic] = topics.get(ch.topic, 0) + stats.channel_message_counts.get(cid, 0)
                sch = summary.schemas.get(ch.schema_id)
                schemas[ch.topic] = sch.name if sch is not None else ""
            meta: dict[str, dict[str, str]] = {}
            for rec in reader.iter_metadata():
                meta[rec.name] = dict(rec.metadata)
            poses: list[tuple[float, float, float, float]] = []
            vels: list[tuple[float, float]] = []
            events: list[Event] = []
            wanted = [t for t in ("/robot/pose", "/robot/velocity", "/events") if t in topics]
            for _, ch, m, d in reader.iter_decoded_messages(topics=wanted, log_time_order=True):
                t = m.log_time * 1e-9
                if ch.topic == "/robot/pose":
                    q = d.pose.orientation
                    poses.append((t, d.pose.position.x, d.pose.position.y, _yaw(q.z, q.w)))
                elif ch.topic == "/robot/velocity":
                    vels.append((float(d["v"]), float(d["w"])))
                else:
                    events.append(Event(t, d.name, d.message, _LEVEL_NAMES.get(d.level, "unknown")))
    except LogError:
        raise
    except (McapError, struct.error, ValueError, KeyError, EOFError) as e:
        raise _unreadable(p, f"{type(e).__name__}: {e}") from None
    except OSError as e:
        raise LogError(f"{p}: cannot read ({e.strerror or e})") from None
    if len(vels) != len(poses):
        raise LogError(f"{p}: {len(poses)} poses but {len(vels)} velocities: not a log written by EpisodeLog")
    arr = np.column_stack([np.array(poses).reshape(-1, 4), np.array(vels).reshape(-1, 2)])
    arr.setflags(write=False)
    return LogData(
        path=p,
        topics=topics,
        schemas=schemas,
        start=stats.message_start_time * 1e-9,
        end=stats.message_end_time * 1e-9,
        metadata=meta.get("episode", {}),
        outcome=None if "outcome" not in meta else {k: _outcome_value(v) for k, v in meta["outcome"].items()},
        poses=arr,
        events=tuple(events),
        recovery=meta.get("recovery"),
    )


# --------------------------------------------------------------------------------------------- recovery


@dataclass(frozen=True)
class RecoverReport:
    """What :func:`recover` got back."""

    source: Path
    """The damaged (or unfinished) file."""
    out: Path
    """The new, finished file."""
    messages: int
    """Messages recovered."""
    topics: dict[str, int]
    """Messages recovered per topic."""
    metadata: tuple[str, ...]
    """Names of the metadata records recovered (``episode``, and ``outcome`` if the episode closed)."""
    bytes_read: int
    """Bytes of the source up to the end of the last complete record."""
    bytes_total: int
    """Size of the source [bytes]."""
    complete: bool
    """True when the source was a finished file (its footer was read)."""
    stopped: str
    """Why reading stopped: ``end of file`` or the error at the cut."""


class _CountingStream:
    """A read-only stream wrapper that remembers how far the reader got."""

    def __init__(self, f: IO[bytes]) -> None:
        self._f = f
        self.pos = 0

    def read(self, n: int = -1) -> bytes:
        b = self._f.read(n)
        self.pos += len(b)
        return b


def recover(path: str | Path, out_path: str | Path) -> RecoverReport:
    """Copy every complete record of an unfinished or truncated log into a new, finished MCAP file.

    Reads the source front to back (a non-seeking :class:`mcap.stream_reader.StreamReader`, chunk CRCs
    checked) and stops cleanly at the first incomplete or corrupt record: everything of the chunks before the
    cut comes back, the chunk being written when the process died does not. The new file gets the same
    schemas, channels, messages and metadata, plus a ``recovery`` metadata record. It is written to a
    temporary file and renamed into place; checking that ``out_path`` may be overwritten is the caller's job.

    Raises:
        LogError: The source is missing or does not even start like an MCAP file, or ``out_path`` is the source.
    """
    src, out = Path(path), Path(out_path)
    if not src.is_file():
        raise LogError(f"{src}: no such file")
    if out.resolve() == src.resolve():
        raise LogError(f"{out}: the recovered file must not replace its source")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    metas: list[Metadata] = []
    complete = False
    stopped = "end of file"
    good = 0
    try:
        fin = open(src, "rb")
    except OSError as e:
        raise LogError(f"{src}: cannot read ({e.strerror or e})") from None
    with fin:
        counting = _CountingStream(fin)
        try:
            records = StreamReader(cast(IO[bytes], counting), skip_magic=False, validate_crcs=True).records
            for rec in records:
                good = counting.pos
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    messages.append(rec)
                elif isinstance(rec, Metadata):
                    metas.append(rec)
                elif type(rec).__name__ == "Footer":
                    complete = True
        except Exception as e:  # the cut: any malformed record ends the readable part, whatever its error
            if good == 0:
                raise LogError(f"{src}: not an MCAP file ({type(e).__name__}: {e})") from None
            stopped = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__
    size = src.stat().st_size
    topics: dict[str, int] = {}
    folder = out.parent if str(out.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=folder)
    except OSError as e:
        raise LogError(f"{out}: cannot write ({e.strerror or e})") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            w = McapWriter(fh, compression=CompressionType.ZSTD)
            w.start(profile="", library="iaco-dwa sim.log recover")
            sid_map = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in schemas.items()}
            cid_map: dict[int, int] = {}
            for cid, ch in channels.items():
                cid_map[cid] = w.register_channel(
                    ch.topic, ch.message_encoding, sid_map.get(ch.schema_id, 0), dict(ch.metadata)
                )
            kept = 0
            for m in messages:
                if m.channel_id not in cid_map:
                    continue
                w.add_message(cid_map[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
                topic = channels[m.channel_id].topic
                topics[topic] = topics.get(topic, 0) + 1
                kept += 1
            for md in metas:
                if md.name != "recovery":
                    w.add_metadata(md.name, dict(md.metadata))
            w.add_metadata(
                "recovery",
                {
                    "source": str(src),
                    "messages": str(kept),
                    "bytes_read": str(good),
                    "bytes_total": str(size),
                    "stopped": stopped,
                },
            )
            w.finish()
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return RecoverReport(
        source=src,
        out=out,
        messages=kept,
        topics=topics,
        metadata=tuple(md.name for md in metas if md.name != "recovery"),
        bytes_read=good,
        bytes_total=size,
        complete=complete,
        stopped=stopped,
    )
