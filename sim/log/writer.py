"""The writer of the episode logs: :class:`EpisodeLog` (topics and encodings in :mod:`sim.log`, the 3D panel's
messages in :mod:`sim.log.scene`)."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import stat
import sys
from collections.abc import Mapping
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import IO, Any, cast

import numpy as np
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.writer import CompressionType
from mcap_protobuf.schema import build_file_descriptor_set

from iaco_dwa.grid import GridMap
from sim.log.common import _LEVELS, BASE_FRAME, WORLD_FRAME, LogError
from sim.log.encoding import (
    _ENTITIES_FIELD,
    _entity_bytes,
    _entity_parts,
    _field,
    _field_head,
    _line_header,
    _stamp,
)
from sim.log.scene import (
    LASER_FRAME,
    footprint_update,
    goal_update,
    map_grid,
    movers_update,
    point_cloud,
    static_transform,
    subgoals_update,
)
from sim.log.wire import (
    FastMcapWriter,
    Message,
    frame_transform,
    json_object,
    laser_scan,
    length_field,
    pose_in_frame,
    stamped,
)
from sim.log.wire import point_cloud as point_cloud_bytes

__all__ = ["EpisodeLog", "episode_metadata", "partial_log_path"]

_PENDING_MAX = 256  # messages queued at most (a flush every flush_every_s writes them anyway)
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


def _ns(t: float) -> int:
    """Simulated time [s] -> MCAP log time [ns]."""
    t = float(t)
    if not math.isfinite(t) or t < 0.0:
        raise LogError(f"log time must be a finite number of seconds >= 0, got {t!r}")
    return round(t * 1e9)


def _xy(points: Any, what: str) -> np.ndarray:
    a = np.asarray(points, dtype=float)
    if a.ndim != 2 or a.shape[1] not in (2, 3):
        raise LogError(f"{what}: expected an (N, 2) array of world points [m], got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise LogError(f"{what}: points must be finite")
    return a[:, :2]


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


def _unstamped(message: Any) -> Any:
    """``message`` without its timestamp (field 1), for :func:`sim.log.wire.stamped`."""
    message.ClearField("timestamp")
    return message


def _scan_head() -> LaserScan:
    """The unchanging fields of ``/scan``: the ``laser`` frame and the identity pose."""
    msg = LaserScan(frame_id=LASER_FRAME)
    msg.pose.orientation.w = 1.0
    return msg


@functools.cache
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


def partial_log_path(path: str | Path) -> Path:
    """Where :class:`EpisodeLog` writes until it closes: ``run.mcap`` -> ``.run.partial.mcap`` beside it."""
    p = Path(path)
    return p.with_name(f".{p.stem}.partial{p.suffix}")


class _LogStream:
    """The open temporary file of a log: a failed write (a full disk) becomes one :class:`LogError` line."""

    def __init__(self, f: IO[bytes], target: Path, partial: Path) -> None:
        self._f, self._target, self._partial = f, target, partial
        self.failed = ""

    def _fail(self, e: OSError) -> LogError:
        self.failed = e.strerror or str(e)
        return LogError(
            f"{self._target}: cannot write the episode log ({self.failed}); an earlier file of that name is "
            f"untouched, what was written is in {self._partial}"
        )

    def write(self, b: Any) -> int:
        try:
            return self._f.write(b)
        except OSError as e:
            raise self._fail(e) from None

    def flush(self) -> None:
        try:
            self._f.flush()
        except OSError as e:
            raise self._fail(e) from None

    def tell(self) -> int:
        return self._f.tell()

    def close(self) -> None:
        try:
            self._f.close()
        except OSError as e:
            raise self._fail(e) from None


def _open_partial(target: Path) -> tuple[_LogStream, Path]:
    """Open the temporary file of the log ``target`` (refusing a target that is not a regular file)."""
    try:
        mode = os.stat(target).st_mode
    except OSError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        raise LogError(f"{target}: is not a regular file; the episode log never replaces it")
    partial = partial_log_path(target)
    try:
        return _LogStream(open(partial, "wb"), target, partial), partial
    except OSError as e:
        raise LogError(f"{target}: cannot write the episode log ({e.strerror or e})") from None


class EpisodeLog:
    """Writes one episode to an MCAP file (a context manager).

    Every method takes the simulated time ``t`` [s] of the sample (``t >= 0``) and plain numpy/float
    arguments, so the log knows nothing of the simulator or the planners.

    Args:
        path: The file to write. Everything (with the periodic chunk flushes) goes to a temporary file beside
            it, ``.STEM.partial.mcap`` (:func:`partial_log_path`), renamed to ``path`` when :meth:`close`
            finishes the file: an earlier ``path`` stays as it was until then, and a killed process leaves
            the partial file, which ``iaco-dwa inspect path --recover`` finds.
        metadata: The ``episode`` metadata record: scenario, parameters, seed, ... (strings; package versions
            are added as ``version.*``).
        flush_every_s: Simulated time between chunk flushes [s]; a killed process loses at most this much
            (plus the 1 MiB a chunk holds at most).
        compression: Chunk compression, ``lz4`` (default), ``zstd`` or ``none``. Measured on a full control
            tick (bench_log): lz4 about 30 % faster than zstd for 25 % more bytes; both open in Foxglove.

    Attributes:
        file: The file being written.
        messages_written: Messages logged so far (all topics; each is in the file at the latest when the log
            is closed, also when it closes as aborted).

    Raises:
        LogError: The file cannot be created or written (a full disk: one line, the earlier file kept), it is
            not a regular file, or an argument is malformed.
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
        self._stream, self.partial = _open_partial(self.file)
        self._writer = FastMcapWriter(cast(IO[bytes], self._stream), compression=_COMPRESSION[compression])
        self._writer.start(profile="", library="iaco-dwa sim.log")
        self._writer.add_metadata("episode", {**dict(metadata), **_versions()})
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._channel_metadata: dict[str, dict[str, str]] = {}  # waiting for the channel's first message
        self._path_header = _line_header((0.1, 0.4, 1.0, 1.0), 0.05)
        self._candidate_header = _line_header((0.6, 0.6, 0.6, 0.6), 0.01)
        self._chosen_header = _line_header((0.0, 0.8, 0.2, 1.0), 0.04)
        self._heads: dict[Any, bytes] = {}  # the parts of the per-tick messages that do not change
        self._last_flush_ns = 0
        self._pending: list[tuple[int, int, Message]] = []  # messages not yet in the chunk (see _write)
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
        self._write_pending()  # the channel's record goes into the chunk after the messages before it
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

    def _write(self, topic: str, ns: int, data: Message, cid: int) -> None:
        """Queue a message (log time = publish time = ``ns``); the queue goes into the open chunk, in order,
        before anything else is written to the file (a channel, a chunk flush, the end), so the file is the
        one of writing each message at once (one ``add_messages`` pass instead of one call each: issue 17)."""
        pending = self._pending
        pending.append((cid, ns, data))
        self.messages_written += 1
        if len(pending) >= _PENDING_MAX:
            self._write_pending()

    def _write_pending(self) -> None:
        # add_messages takes what it wrote off the queue; after an exception the rest stays queued
        if self._pending:
            self._writer.add_messages(self._pending)

    def _proto(self, topic: str, ns: int, message: Any) -> None:
        self._write(topic, ns, message.SerializeToString(), self._channel(topic, message))

    def _json(self, topic: str, ns: int, obj: dict[str, Any], schema: dict[str, Any]) -> None:
        cid = self._channels.get(topic)
        self._write(
            topic, ns, json_object(obj), self._channel(topic, json_schema=schema) if cid is None else cid
        )

    def _bytes(self, topic: str, ns: int, data: Message, message_type: Any) -> None:
        """Write a message encoded by hand (:mod:`sim.log.wire`) of the protobuf class ``message_type``."""
        cid = self._channels.get(topic)
        self._write(topic, ns, data, self._channel(topic, message_type()) if cid is None else cid)

    def _head(self, key: Any, build: Any) -> bytes:
        """The bytes of a message's unchanging part (``build()``, a protobuf object or bytes), made once."""
        head = self._heads.get(key)
        if head is None:
            made = build()
            head = self._heads[key] = made if isinstance(made, bytes) else made.SerializeToString()
        return head

    def _tick(self, ns: int) -> None:
        """Flush the open chunk once ``flush_every_s`` of simulated time has passed since the last flush.

        Called before a sample is written, so the samples of one control tick (same ``t``) share a chunk.
        """
        if ns - self._last_flush_ns >= self.flush_every_s * 1e9:
            self._write_pending()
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
        head = self._head("pose", lambda: PoseInFrame(frame_id=WORLD_FRAME))
        self._bytes("/robot/pose", ns, pose_in_frame(ns, head, x, y, qz, qw), PoseInFrame)
        head = self._head(
            "tf", lambda: FrameTransform(parent_frame_id=WORLD_FRAME, child_frame_id=BASE_FRAME)
        )
        self._bytes("/tf", ns, frame_transform(ns, head, x, y, qz, qw), FrameTransform)
        self._json("/robot/velocity", ns, {"v": float(v), "w": float(w)}, _VELOCITY_SCHEMA)

    def scan(self, t: float, angles: Any, ranges: Any, range_min: float, range_max: float) -> None:
        """A planar range scan in the ``laser`` frame (``base_link`` raised to the ring's height).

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
        if a.tobytes() != self._heads.get("angles"):  # checked once for the ring's bearings
            step = np.diff(a)
            if float(np.ptp(step)) > 1e-6 * abs(float(step[0])) + 1e-9:
                raise LogError(
                    "scan: beam angles must be equally spaced (foxglove.LaserScan stores only the ends)"
                )
            self._heads["angles"] = a.tobytes()
        # (comparisons with NaN are False and warn of nothing: NaN stays NaN)
        r = np.where((r < 0) | (r > range_max), np.inf, np.where(r < range_min, -np.inf, r))
        if "/scan" not in self._channels:
            self._channel_metadata.setdefault(
                "/scan", {"range_min": repr(float(range_min)), "range_max": repr(float(range_max))}
            )
        head = self._head("scan", _scan_head)
        self._bytes("/scan", ns, laser_scan(ns, head, float(a[0]), float(a[-1]), r), LaserScan)

    def grid(self, t: float, grid: GridMap) -> None:
        """The occupancy map, coloured for the 3D panel (row order and fields: :mod:`sim.log.scene`)."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        self._proto("/map", ns, map_grid(ns, grid))

    def path(self, t: float, xy: Any, topic: str = "/plan/global") -> None:
        """A path in the world frame as one line strip, shape (N, 2) [m]."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        pts = _xy(xy, topic)
        data = _field(_ENTITIES_FIELD, _entity_bytes(ns, "path", [pts], self._path_header))
        self._bytes(topic, ns, data, SceneUpdate)

    def subgoals(self, t: float, xy: Any, current: int | None = None) -> None:
        """The sub-goals (key nodes of the global path) on ``/plan/subgoals``, (N, 2) [m]: spheres of 0.15 m,
        the ``current`` one (an index, or None) larger and magenta."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        self._proto("/plan/subgoals", ns, subgoals_update(ns, _xy(xy, "/plan/subgoals"), current))

    def goal(self, t: float, xy: Any, tolerance: float) -> None:
        """The goal ``(x, y)`` [m] and its tolerance circle [m] on ``/plan/goal``."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        self._proto("/plan/goal", ns, goal_update(ns, xy, tolerance))

    def footprint(self, t: float, radius: float, height: float = 0.1) -> None:
        """The robot's footprint (radius, height [m]) on ``/robot/footprint``, in ``base_link``."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        self._proto("/robot/footprint", ns, footprint_update(ns, radius, height))

    def frame(
        self, t: float, parent: str, child: str, xyz: Any, quat_wxyz: Any = (1.0, 0.0, 0.0, 0.0)
    ) -> None:
        """A fixed transform ``parent -> child`` on ``/tf`` (e.g. ``base_link -> laser``) [m]."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        key = (
            "frame",
            parent,
            child,
            np.asarray(xyz, dtype=float).tobytes(),
            np.asarray(quat_wxyz, float).tobytes(),
        )
        head = self._head(key, lambda: _unstamped(static_transform(0, parent, child, xyz, quat_wxyz)))
        self._bytes("/tf", ns, stamped(ns, head), FrameTransform)

    def points(self, t: float, topic: str, frame: str, xyz: Any) -> None:
        """Points ``(N, 2)`` or ``(N, 3)`` [m] in ``frame`` as a foxglove.PointCloud on ``topic``."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        a = np.asarray(xyz, dtype=float).reshape(len(xyz), -1) if len(xyz) else np.zeros((0, 3))
        head = self._head(("points", frame), lambda: _unstamped(point_cloud(0, frame, np.zeros((0, 3)))))
        f4 = np.zeros((len(a), 3), dtype="<f4")  # as point_cloud's float32 (N, 3), z = 0 for (N, 2) points
        f4[:, : a.shape[1]] = a
        data = f4.tobytes()
        self._bytes(topic, ns, point_cloud_bytes(ns, head, data), PointCloud)

    def movers(self, t: float, points: Any, velocities: Any, horizon: float) -> None:
        """Tracked moving obstacle points (N, 2) [m], their velocities (N, 2) [m/s] and predicted paths over
        ``horizon`` [s] on ``/dwa/movers``."""
        self._check_open()
        ns = _ns(t)
        self._tick(ns)
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
        if len(pts):
            self._proto("/dwa/movers", ns, movers_update(ns, pts, vel, float(horizon)))
            return
        head = self._head(
            "movers", lambda: _unstamped(movers_update(0, pts, vel, 0.0).entities[0])
        )  # none tracked
        self._bytes("/dwa/movers", ns, length_field(b"\x12", stamped(ns, head)), SceneUpdate)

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
        c = _entity_parts(ns, "candidates", strips, self._candidate_header)
        h = _entity_parts(
            ns, "chosen", best[None], self._chosen_header
        )  # one strip: the bytes of a list of one
        # in parts (the chunk takes them in order): tens of kB a tick are not joined into one message first
        data = (_field_head(_ENTITIES_FIELD, len(c[0]) + len(c[1])), *c,
                _field_head(_ENTITIES_FIELD, len(h[0]) + len(h[1])), *h)  # fmt: skip
        self._bytes("/dwa/trajectories", ns, data, SceneUpdate)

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
        """Write the ``outcome`` metadata record (values as strings, numbers as JSON), finish the file and
        rename it into place. After a failed write (which raised :class:`LogError` then) the unfinished
        temporary file is left for ``inspect --recover`` and nothing is renamed."""
        if self._closed:
            return
        self._closed = True
        try:
            if not self._stream.failed:
                self._write_pending()
                self._writer.add_metadata("outcome", {str(k): _metadata_value(v) for k, v in outcome.items()})
                self._writer.finish()
        finally:
            try:
                self._stream.close()
            finally:
                if not self._stream.failed:  # after a failed write (raised then) the partial file is kept
                    self._rename()

    def _rename(self) -> None:
        """Move the finished temporary file into place (the earlier file is replaced only now)."""
        try:
            os.replace(self.partial, self.file)
        except OSError as e:
            raise LogError(
                f"{self.file}: cannot move the finished log into place ({e.strerror or e}); it is {self.partial}"
            ) from None
