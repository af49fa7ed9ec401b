"""The reader of finished episode logs: :func:`read_log` and what it returns (:class:`LogData`)."""

from __future__ import annotations

import io
import json
import math
import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.exceptions import McapError
from mcap.reader import breakup_chunk, make_reader
from mcap.records import Chunk, Schema
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

from iaco_dwa.grid import GridMap
from sim.log.common import _LEVEL_NAMES, _OCCUPIED, LogError
from sim.log.writer import partial_log_path

__all__ = ["Event", "LogData", "grid_from_message", "read_log"]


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
    """A decoded ``foxglove.Grid`` of ``/map`` back as a :class:`GridMap` (rows flipped back: row 0 north).

    Reads the field ``occupancy`` (``uint8``, 0 free .. 100 occupied) at its offset within each cell: the
    coloured cells of :mod:`sim.log.scene` as well as the one-byte cells of earlier logs.
    """
    cols = int(msg.column_count)
    field = next((f for f in msg.fields if f.name == "occupancy"), None)
    stride = int(msg.cell_stride)
    if (
        cols <= 0 or field is None or stride < 1 or field.offset >= stride or msg.row_stride != cols * stride
        or len(msg.data) % msg.row_stride
    ):  # fmt: skip
        raise LogError(f"{name}: not a grid written by EpisodeLog (a uint8 field 'occupancy' in every cell)")
    raw = np.frombuffer(msg.data, dtype=np.uint8).reshape(-1, cols, stride)
    cells = raw[..., field.offset][::-1]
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


def _check_finished(f: IO[bytes], p: Path) -> None:
    """Raise unless the open file ``f`` starts and ends with the MCAP magic bytes (its writer finished)."""
    if f.read(len(_MAGIC)) != _MAGIC:
        raise LogError(f"{p}: not an MCAP file (it does not start with the MCAP magic bytes)")
    f.seek(-min(len(_MAGIC), p.stat().st_size), os.SEEK_END)
    if f.read() != _MAGIC or p.stat().st_size < _MIN_FINISHED:
        raise _unreadable(p, "it does not end with the MCAP footer: its writer never finished")
    f.seek(0)


def _counts(summary: Any) -> tuple[dict[str, int], dict[str, str]]:
    """Message count and schema name per topic, from the summary section."""
    stats = summary.statistics
    topics: dict[str, int] = {}
    schemas: dict[str, str] = {}
    for cid, ch in summary.channels.items():
        topics[ch.topic] = topics.get(ch.topic, 0) + stats.channel_message_counts.get(cid, 0)
        sch = summary.schemas.get(ch.schema_id)
        schemas[ch.topic] = sch.name if sch is not None else ""
    return topics, schemas


def _check_chunks(f: IO[bytes], summary: Any, p: Path) -> None:
    """Read every chunk once with its CRC checked; a damaged one is a :class:`LogError` that says which.

    The seeking reader checks only the chunks a query reads, and a flipped byte in a chunk's compressed
    data can decode to wrong messages without a complaint: this pass makes a damaged file never read like
    an intact one.
    """
    index = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    for i, ci in enumerate(index):
        try:
            f.seek(ci.chunk_start_offset + 1 + 8, io.SEEK_SET)
            breakup_chunk(Chunk.read(ReadDataStream(f)), validate_crc=True)
        except Exception as e:  # a CRC mismatch, a broken lz4/zstd frame, a cut record: all say "damaged"
            topics = sorted(
                {summary.channels[c].topic for c in ci.message_index_offsets if c in summary.channels}
            )
            why = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise LogError(
                f"{p}: chunk {i + 1} of {len(index)} is damaged (bytes {ci.chunk_start_offset}.."
                f"{ci.chunk_start_offset + ci.chunk_length}, t {ci.message_start_time * 1e-9:.3f}.."
                f"{ci.message_end_time * 1e-9:.3f} s, topics {', '.join(topics) or 'none'}: {why}); "
                f"`iaco-dwa inspect {p} --recover` gets back the chunks before it"
            ) from None
    f.seek(0)


#: The schema each topic :func:`read_log` decodes must have (a foreign MCAP may use the same topic names).
_EXPECTED_SCHEMAS = {
    "/robot/pose": "foxglove.PoseInFrame",
    "/robot/velocity": "iaco_dwa.Velocity",
    "/events": "foxglove.Log",
}


def _check_schemas(schemas: dict[str, str], p: Path) -> None:
    for topic, want in _EXPECTED_SCHEMAS.items():
        if topic in schemas and schemas[topic] != want:
            raise LogError(
                f"{p}: not a log written by iaco-dwa (topic {topic} has schema {schemas[topic]!r}, "
                f"expected {want!r})"
            )


def _samples(reader: Any, topics: dict[str, int]) -> tuple[list[Any], list[Any], list[Event]]:
    """The poses ``(t, x, y, yaw)``, velocities ``(v, w)`` and events of the log, in time order."""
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
    return poses, vels, events


def read_log(path: str | Path) -> LogData:
    """Read a finished episode log.

    Raises:
        LogError: The file is missing, not MCAP, or unfinished/truncated (the message says to use --recover).
    """
    p = Path(path)
    if not p.is_file():
        partial = partial_log_path(p)
        if partial.is_file():
            raise LogError(
                f"{p}: no such file, but {partial} is the unfinished log of an episode that was killed; get "
                f"back what it wrote with `iaco-dwa inspect {p} --recover`"
            )
        raise LogError(f"{p}: no such file")
    try:
        with open(p, "rb") as f:
            _check_finished(f, p)
            reader = make_reader(f, decoder_factories=_decoders())
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                raise _unreadable(p, "no summary section")
            stats = summary.statistics
            topics, schemas = _counts(summary)
            _check_schemas(schemas, p)
            _check_chunks(f, summary, p)
            meta: dict[str, dict[str, str]] = {}
            for rec in reader.iter_metadata():
                meta[rec.name] = dict(rec.metadata)
            poses, vels, events = _samples(reader, topics)
    except LogError:
        raise
    except (McapError, struct.error, ValueError, KeyError, EOFError, AttributeError, TypeError) as e:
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
