"""The per-tick messages of an episode log encoded by hand, byte for byte as the protobuf classes encode them,
and an MCAP writer whose ``add_message`` does the ``mcap`` library's work in one record write (issue 17).

A logged control tick writes ~11 messages; building each foxglove message as protobuf objects and handing it
to ``mcap``'s pure-Python ``add_message`` cost more than the rest of the log. Here:

* **Protobuf by hand** (the wire format: fields in field-number order, proto3 scalars left out when their bits
  are zero, ``-0.0`` and NaN written, a sub-message written when set even if empty): the timestamp is field 1
  of every message written here, so a message is its timestamp's field followed by the bytes of the same
  message without it; what does not change from tick to tick (frame ids, poses of the sensor frames, the
  point clouds' field lists) is serialized once by the protobuf classes themselves and reused.
* **MCAP** (:class:`FastMcapWriter`): the same statistics, chunk index and Message record bytes as
  ``mcap.writer.Writer.add_message`` (mcap 1.x), written with one ``struct`` call; for any other version of
  the library it is the library's own method. :meth:`FastMcapWriter.add_messages` does it for a batch (the
  messages :class:`sim.log.EpisodeLog` queued, a tick's worth) in one pass, a message given whole or in parts.
  Measured in one process against main's writer, alternating blocks (session 9): about 0.9x the CPU time per
  logged tick, the files byte for byte the same; what is left is the encoders (~45 %), lz4 on the chunks
  (~25 %) and writing the chunks (crc32, copies, the file: ~30 %).

Both give the same files: ``tests/test_log_wire.py`` compares every encoder here with the protobuf classes
(random values, zeros of both signs, NaN, infinities) and a log written by :class:`FastMcapWriter` with one
written by the library's ``Writer`` byte for byte.
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any

import numpy as np
from mcap.records import MessageIndex
from mcap.writer import Writer

__all__ = [
    "FastMcapWriter",
    "double",
    "frame_transform",
    "json_object",
    "laser_scan",
    "length_field",
    "point_cloud",
    "pose_in_frame",
    "stamp_field",
    "stamped",
    "varint",
]

_D = struct.Struct("<d")
_ZERO = bytes(8)
#: A Message record's head: opcode 0x05, record length, channel id, sequence, log time, publish time.
_MESSAGE = struct.Struct("<BQHIQQ")
_MESSAGE_OPCODE = 0x05
_MESSAGE_FIXED = 22  # the Message record's bytes before its data
_MESSAGE_HEAD = _MESSAGE.size  # the record's opcode, length and those 22 bytes
_INDEX_OPCODE = 0x07  # MessageIndex
_ONE_BYTE = [bytes((n,)) for n in range(128)]
#: A message's data for :meth:`FastMcapWriter.add_messages`: its bytes, or its parts in order.
Message = bytes | tuple[bytes, ...]


def varint(n: int) -> bytes:
    """An unsigned protobuf varint (``n >= 0``)."""
    if n < 128:
        return _ONE_BYTE[n]
    out = bytearray()
    while n >= 128:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


def length_field(tag: bytes, payload: bytes) -> bytes:
    """A length-delimited field: its tag byte(s), the payload's length, the payload."""
    return tag + varint(len(payload)) + payload


def double(tag: bytes, v: float) -> bytes:
    """A proto3 ``double`` field: nothing when ``v`` is +0.0 (all bits zero), else the tag and 8 bytes."""
    b = _D.pack(v)
    return b"" if b == _ZERO else tag + b


# the last time stamped [ns] and its field: a tick's messages share it
_last_stamp: tuple[int, bytes] = (-1, b"")


def stamp_field(ns: int) -> bytes:
    """Field 1 (``timestamp``, a google.protobuf.Timestamp) of a message at ``ns`` >= 0 [ns]."""
    global _last_stamp
    last = _last_stamp  # one tuple, read and replaced whole: two logs in two threads cannot mix its halves
    if ns == last[0]:
        return last[1]
    s, n = divmod(ns, 1_000_000_000)
    body = (b"\x08" + varint(s) if s else b"") + (b"\x10" + varint(n) if n else b"")
    field = b"\x0a" + _ONE_BYTE[len(body)] + body
    _last_stamp = (ns, field)
    return field


_JSON_FORMATS: dict[tuple[str, ...], str] = {}  # by the keys: the object with a %r for each value


def json_object(obj: dict[str, float]) -> bytes:
    """``json.dumps(obj).encode()`` for a dict of str -> float: finite floats are written as ``repr``, as json
    writes them (anything else goes to json itself)."""
    keys, values = tuple(obj), tuple(obj.values())
    for v in values:
        if type(v) is not float or not math.isfinite(v):
            return json.dumps(obj).encode()
    fmt = _JSON_FORMATS.get(keys)
    if fmt is None:
        fmt = _JSON_FORMATS[keys] = (
            "{" + ", ".join(json.dumps(k).replace("%", "%%") + ": %r" for k in keys) + "}"
        )
    return (fmt % values).encode()


class _MessageIndex(MessageIndex):
    """A chunk's MessageIndex record written in one ``struct`` call (the library writes 16 bytes a call)."""

    def write(self, stream: Any) -> None:
        n = len(self.records)
        flat = [v for pair in self.records for v in pair]
        stream.write(struct.pack(f"<BQHI{2 * n}Q", _INDEX_OPCODE, 6 + 16 * n, self.channel_id, 16 * n, *flat))


class FastMcapWriter(Writer):
    """``mcap.writer.Writer`` with ``add_message`` in one record write (the same bytes, see the module)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        names = ("statistics", "chunk_builder", "chunk_size", "finalize_chunk")
        self._fast = all(hasattr(self, f"_Writer__{a}") for a in names)
        if self._fast:
            cb = self._Writer__chunk_builder  # type: ignore[attr-defined]
            self._fast = cb is None or (
                all(hasattr(cb, a) for a in ("message_indices", "num_messages", "record_writer"))
                and hasattr(cb.record_writer, "_buffer")
            )

    def add_message(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0
    ) -> None:
        cb = self._Writer__chunk_builder  # type: ignore[attr-defined]
        if not self._fast or not cb:
            super().add_message(channel_id, log_time, data, publish_time, sequence)
            return
        st = self._Writer__statistics  # type: ignore[attr-defined]
        if st.message_count == 0:
            st.message_start_time = log_time
        else:
            st.message_start_time = min(log_time, st.message_start_time)
        st.message_end_time = max(log_time, st.message_end_time)
        st.channel_message_counts[channel_id] += 1
        st.message_count += 1
        if cb.num_messages == 0:
            cb.message_start_time = log_time
        else:
            cb.message_start_time = min(cb.message_start_time, log_time)
        cb.message_end_time = max(cb.message_end_time, log_time)
        index = cb.message_indices.get(channel_id)
        if not index:
            index = cb.message_indices[channel_id] = _MessageIndex(channel_id=channel_id, records=[])
        buf = cb.record_writer._buffer
        index.records.append((log_time, buf.tell()))
        cb.num_messages += 1
        buf.write(
            _MESSAGE.pack(
                _MESSAGE_OPCODE, _MESSAGE_FIXED + len(data), channel_id, sequence, log_time, publish_time
            )
        )
        buf.write(data)
        if buf.tell() > self._Writer__chunk_size:  # type: ignore[attr-defined]
            self._Writer__finalize_chunk()  # type: ignore[attr-defined]

    def add_messages(self, items: list[tuple[int, int, Message]]) -> None:
        """``add_message(channel_id, log_time, data, log_time)`` for each ``(channel_id, log_time, data)`` in turn:
        the same bytes (a chunk that outgrows ``chunk_size`` is finished after the same message), with the
        statistics, the index and the record heads of all of them made in one pass and handed to the chunk's
        buffer without joining them first. ``data`` is the message's bytes or a tuple of its parts in order (a
        message of tens of kB, ``/dwa/trajectories``, is then never copied whole before the chunk holds it).

        The items written are taken off the front of ``items``: after an exception (a KeyboardInterrupt, a
        message whose parts cannot be read) it holds just those not written. The statistics, the chunk's
        message index and its times count a message only once its bytes are in the chunk, so that the file
        stays consistent (review s9 F4)."""
        done = 0  # items written so far: taken off ``items`` however this ends
        try:
            cb = self._Writer__chunk_builder  # type: ignore[attr-defined]
            if not self._fast or not cb:
                for cid, t, data in items:
                    self.add_message(cid, t, data if isinstance(data, bytes) else b"".join(data), t)
                    done += 1
                return
            st = self._Writer__statistics  # type: ignore[attr-defined]
            limit = self._Writer__chunk_size  # type: ignore[attr-defined]
            counts, pack = st.channel_message_counts, _MESSAGE.pack
            n = len(items)
            while done < n:
                cb = self._Writer__chunk_builder  # type: ignore[attr-defined]
                indices = cb.message_indices
                buf = cb.record_writer._buffer
                pos = buf.tell()
                parts: list[Any] = []
                records: list[tuple[int, int, int]] = []  # (channel, time, offset) of each, for the index
                first = cb.num_messages == 0
                lo = hi = items[done][1]
                for cid, t, data in items[done:]:
                    lo, hi = min(lo, t), max(hi, t)
                    records.append((cid, t, pos))
                    if isinstance(data, bytes):
                        size = len(data)
                        parts.append(pack(_MESSAGE_OPCODE, _MESSAGE_FIXED + size, cid, 0, t, t))
                        parts.append(data)
                    else:
                        size = sum(map(len, data))
                        parts.append(pack(_MESSAGE_OPCODE, _MESSAGE_FIXED + size, cid, 0, t, t))
                        parts.extend(data)
                    pos += _MESSAGE_HEAD + size
                    if pos > limit:
                        break
                buf.writelines(parts)
                # the bytes are in the chunk: only now do the statistics, the index and the chunk's head count them
                for cid, t, at in records:
                    counts[cid] += 1
                    index = indices.get(cid)
                    if not index:
                        index = indices[cid] = _MessageIndex(channel_id=cid, records=[])
                    index.records.append((t, at))
                k = len(records)
                if st.message_count == 0:
                    st.message_start_time = lo
                else:
                    st.message_start_time = min(lo, st.message_start_time)
                st.message_end_time = max(hi, st.message_end_time)
                st.message_count += k
                cb.message_start_time = lo if first else min(cb.message_start_time, lo)
                cb.message_end_time = max(cb.message_end_time, hi)
                cb.num_messages += k
                done += k
                if pos > limit:
                    self._Writer__finalize_chunk()  # type: ignore[attr-defined]
        finally:
            del items[:done]


def stamped(ns: int, rest: Any) -> bytes:
    """A message whose field 1 is its timestamp: the timestamp at ``ns`` and ``rest``, the message without it
    (a protobuf object with ``timestamp`` unset, serialized here, or its bytes)."""
    if not isinstance(rest, bytes):
        rest = rest.SerializeToString()
    return stamp_field(ns) + rest


def pose_in_frame(ns: int, head: bytes, x: float, y: float, qz: float, qw: float) -> bytes:
    """A foxglove.PoseInFrame at (x, y) [m] turned by the quaternion (0, 0, qz, qw); ``head`` its frame_id field."""
    position = length_field(b"\x0a", double(b"\x09", x) + double(b"\x11", y))
    orientation = length_field(b"\x12", double(b"\x19", qz) + double(b"\x21", qw))
    return stamp_field(ns) + head + length_field(b"\x1a", position + orientation)


def frame_transform(ns: int, head: bytes, x: float, y: float, qz: float, qw: float) -> bytes:
    """A foxglove.FrameTransform by (x, y, 0) [m] and (0, 0, qz, qw); ``head`` its parent and child fields."""
    translation = length_field(b"\x22", double(b"\x09", x) + double(b"\x11", y))
    rotation = length_field(b"\x2a", double(b"\x19", qz) + double(b"\x21", qw))
    return stamp_field(ns) + head + translation + rotation


def laser_scan(ns: int, head: bytes, start: float, end: float, ranges: np.ndarray) -> bytes:
    """A foxglove.LaserScan; ``head`` its frame_id and pose fields, ``ranges`` (N,) float64 [m]."""
    packed = (
        length_field(b"\x32", np.ascontiguousarray(ranges, dtype="<f8").tobytes()) if len(ranges) else b""
    )
    return stamp_field(ns) + head + double(b"\x21", start) + double(b"\x29", end) + packed


def point_cloud(ns: int, head: bytes, data: bytes) -> bytes:
    """A foxglove.PointCloud; ``head`` its frame_id, pose, point_stride and fields, ``data`` the points."""
    return stamp_field(ns) + head + (length_field(b"\x32", data) if data else b"")
