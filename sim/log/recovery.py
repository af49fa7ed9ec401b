"""Recovery of an unfinished or truncated episode log: :func:`recover`."""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, cast

from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from sim.log.common import LogError
from sim.log.writer import partial_log_path

__all__ = ["RecoverReport", "recover", "recover_source"]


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


@dataclass
class _Records:
    """The complete records read from the front of a log, up to the cut."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    metas: list[Metadata] = field(default_factory=list)
    complete: bool = False
    stopped: str = "end of file"
    good: int = 0
    """Bytes of the source up to the end of the last complete record."""


def _read_records(src: Path) -> _Records:
    """Every complete record of ``src`` from the front, stopping cleanly at the first malformed one."""
    out = _Records()
    try:
        fin = open(src, "rb")
    except OSError as e:
        raise LogError(f"{src}: cannot read ({e.strerror or e})") from None
    with fin:
        counting = _CountingStream(fin)
        try:
            records = StreamReader(cast(IO[bytes], counting), skip_magic=False, validate_crcs=True).records
            for rec in records:
                out.good = counting.pos
                if isinstance(rec, Schema):
                    out.schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    out.channels[rec.id] = rec
                elif isinstance(rec, Message):
                    out.messages.append(rec)
                elif isinstance(rec, Metadata):
                    out.metas.append(rec)
                elif type(rec).__name__ == "Footer":
                    out.complete = True
        except Exception as e:  # the cut: any malformed record ends the readable part, whatever its error
            if out.good == 0:
                raise LogError(f"{src}: not an MCAP file ({type(e).__name__}: {e})") from None
            out.stopped = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__
    return out


def _write_records(fh: IO[bytes], src: Path, recs: _Records, size: int) -> dict[str, int]:
    """The records as a finished MCAP file (zstd) with a ``recovery`` metadata record; messages per topic."""
    topics: dict[str, int] = {}
    w = McapWriter(fh, compression=CompressionType.ZSTD)
    w.start(profile="", library="iaco-dwa sim.log recover")
    sid_map = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in recs.schemas.items()}
    cid_map: dict[int, int] = {}
    for cid, ch in recs.channels.items():
        cid_map[cid] = w.register_channel(
            ch.topic, ch.message_encoding, sid_map.get(ch.schema_id, 0), dict(ch.metadata)
        )
    kept = 0
    for m in recs.messages:
        if m.channel_id not in cid_map:
            continue
        w.add_message(cid_map[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
        topic = recs.channels[m.channel_id].topic
        topics[topic] = topics.get(topic, 0) + 1
        kept += 1
    for md in recs.metas:
        if md.name != "recovery":
            w.add_metadata(md.name, dict(md.metadata))
    w.add_metadata(
        "recovery",
        {
            "source": str(src),
            "messages": str(kept),
            "bytes_read": str(recs.good),
            "bytes_total": str(size),
            "stopped": recs.stopped,
        },
    )
    w.finish()
    return topics


def recover_source(path: str | Path) -> Path:
    """The file :func:`recover` reads for ``path``: its unfinished temporary file if there is one, else itself."""
    p = Path(path)
    partial = partial_log_path(p)
    return partial if partial.is_file() else p


def recover(path: str | Path, out_path: str | Path) -> RecoverReport:
    """Copy every complete record of an unfinished or truncated log into a new, finished MCAP file.

    Reads the source front to back (a non-seeking :class:`mcap.stream_reader.StreamReader`, chunk CRCs
    checked) and stops cleanly at the first incomplete or corrupt record: everything of the chunks before the
    cut comes back, the chunk being written when the process died does not. The new file gets the same
    schemas, channels, messages and metadata, plus a ``recovery`` metadata record. It is written to a
    temporary file and renamed into place; checking that ``out_path`` may be overwritten is the caller's job.

    The source is ``path`` itself, or, when its temporary file ``.STEM.partial.mcap`` exists beside it (the
    episode writing ``path`` was killed before it finished: :func:`sim.log.partial_log_path`), that file: the
    cut episode is the newer one, ``path`` (if any) is an earlier, finished log.

    Raises:
        LogError: The source is missing or does not even start like an MCAP file, or ``out_path`` is the source.
    """
    src, out = recover_source(path), Path(out_path)
    if not src.is_file():
        raise LogError(f"{src}: no such file")
    if out.resolve() == src.resolve():
        raise LogError(f"{out}: the recovered file must not replace its source")
    recs = _read_records(src)
    size = src.stat().st_size
    folder = out.parent if str(out.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=folder)
    except OSError as e:
        raise LogError(f"{out}: cannot write ({e.strerror or e})") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            topics = _write_records(fh, src, recs, size)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return RecoverReport(
        source=src,
        out=out,
        messages=sum(topics.values()),
        topics=topics,
        metadata=tuple(md.name for md in recs.metas if md.name != "recovery"),
        bytes_read=recs.good,
        bytes_total=size,
        complete=recs.complete,
        stopped=recs.stopped,
    )
