"""The log's hand-encoded messages and its fast MCAP writer (sim/log/wire.py) give the same bytes as the
protobuf classes and the ``mcap`` library: every encoder against the message built with the classes, and a
whole log of every per-tick method against the same log written the way it was before (the classes and
``mcap``'s own ``Writer``), message for message and byte for byte."""

from __future__ import annotations

import io
import json
import math
from collections import Counter
from pathlib import Path
from typing import IO, Any

import numpy as np
import pytest
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader
from mcap.records import Message as McapMessage
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from sim.log import EpisodeLog, wire
from sim.log import writer as log_writer
from sim.log.encoding import _ENTITIES_FIELD, _field, _line_header, _points_bytes, _stamp
from sim.log.reader import _counts, read_log
from sim.log.scene import movers_update, point_cloud, static_transform
from sim.log.wire import (
    FastMcapWriter,
    frame_transform,
    json_object,
    laser_scan,
    pose_in_frame,
    stamp_field,
    stamped,
)
from sim.log.wire import point_cloud as point_cloud_bytes

SPECIAL = [0.0, -0.0, 1.0, -1.5, math.nan, math.inf, -math.inf, 5e-324, 1e300]


def values(rng: np.random.Generator, n: int) -> list[float]:
    """``n`` floats, a third of them the special values (zeros of both signs, NaN, infinities, extremes)."""
    return [float(rng.choice(SPECIAL)) if rng.random() < 0.35 else float(rng.normal(0, 3)) for _ in range(n)]


def test_stamp_and_json_match_protobuf_and_json() -> None:
    rng = np.random.default_rng(1)
    for ns in [
        0,
        1,
        999_999_999,
        1_000_000_000,
        17_500_000_000,
        2**62,
        *rng.integers(0, 2**40, 200).tolist(),
    ]:
        assert stamp_field(ns) == PoseInFrame(timestamp=_stamp(ns)).SerializeToString()
        assert stamp_field(ns) == stamp_field(ns)  # the one-entry cache
    for _ in range(300):
        keys = ["alpha", "beta", "gamma", 'q"uote', "ünï", "5%r", "a\\b", "c"][: int(rng.integers(1, 9))]
        obj = {k: v for k, v in zip(keys, values(rng, len(keys)), strict=True)}
        assert json_object(obj) == json.dumps(obj).encode()
    for other in (np.float64(0.25), 3, True, None):  # not a float: json's own answer
        assert (
            json_object({"alpha": 0.5, "beta": other}) == json.dumps({"alpha": 0.5, "beta": other}).encode()
        )  # type: ignore[dict-item]


def test_pose_and_transform_match_the_protobuf_classes() -> None:
    rng = np.random.default_rng(2)
    head_p = PoseInFrame(frame_id="world").SerializeToString()
    head_t = FrameTransform(parent_frame_id="world", child_frame_id="base_link").SerializeToString()
    for _ in range(2000):
        ns = int(rng.integers(0, 10**11))
        x, y, qz, qw = values(rng, 4)
        p = PoseInFrame(timestamp=_stamp(ns), frame_id="world")
        p.pose.position.x, p.pose.position.y = x, y
        p.pose.orientation.z, p.pose.orientation.w = qz, qw
        assert pose_in_frame(ns, head_p, x, y, qz, qw) == p.SerializeToString()
        tf = FrameTransform(timestamp=_stamp(ns), parent_frame_id="world", child_frame_id="base_link")
        tf.translation.x, tf.translation.y = x, y
        tf.rotation.z, tf.rotation.w = qz, qw
        assert frame_transform(ns, head_t, x, y, qz, qw) == tf.SerializeToString()
        xyz, quat = values(rng, 3), values(rng, 4)
        static = static_transform(0, "base_link", "laser", xyz, quat)
        static.ClearField("timestamp")
        assert (
            stamped(ns, static) == static_transform(ns, "base_link", "laser", xyz, quat).SerializeToString()
        )


def test_scan_and_point_cloud_match_the_protobuf_classes() -> None:
    rng = np.random.default_rng(3)
    head = LaserScan(frame_id="laser")
    head.pose.orientation.w = 1.0
    for n in (2, 3, 36, 360, 1000):
        ns = int(rng.integers(0, 10**11))
        a0, a1 = values(rng, 2)
        r = np.array(values(rng, n))
        msg = LaserScan(
            timestamp=_stamp(ns), frame_id="laser", start_angle=a0, end_angle=a1, ranges=r.tolist()
        )
        msg.pose.orientation.w = 1.0
        assert laser_scan(ns, head.SerializeToString(), a0, a1, r) == msg.SerializeToString()
    cloud_head = point_cloud(0, "world", np.zeros((0, 3)))
    cloud_head.ClearField("timestamp")
    for n in (0, 1, 7, 400):
        ns = int(rng.integers(0, 10**11))
        xyz = np.array(values(rng, 3 * n)).reshape(n, 3)
        with np.errstate(over="ignore"):  # 1e300 does not fit a float32: inf, in both
            data = np.asarray(xyz, dtype="<f4").tobytes()
            want = point_cloud(ns, "world", xyz).SerializeToString()
        assert point_cloud_bytes(ns, cloud_head.SerializeToString(), data) == want


def messages(path: Path) -> list[tuple[str, int, int, bytes]]:
    with open(path, "rb") as f:
        return [(c.topic, m.log_time, m.publish_time, m.data) for _, c, m in make_reader(f).iter_messages()]


def old_tick(w: Writer, cid: dict[str, int], ns: int, k: int, rng: np.random.Generator) -> None:
    """The per-tick messages as the writer built them before (protobuf classes, numpy, ``mcap``'s Writer)."""
    x, y, yaw, v, om = 0.01 * k - 1.0, 2.0 + math.sin(k), 0.37 * k, 0.3, -0.2 + 0.01 * k
    qz, qw = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
    p = PoseInFrame(timestamp=_stamp(ns), frame_id="world")
    p.pose.position.x, p.pose.position.y = x, y
    p.pose.orientation.z, p.pose.orientation.w = qz, qw
    tf = FrameTransform(timestamp=_stamp(ns), parent_frame_id="world", child_frame_id="base_link")
    tf.translation.x, tf.translation.y = x, y
    tf.rotation.z, tf.rotation.w = qz, qw
    out = [("/robot/pose", p.SerializeToString()), ("/tf", tf.SerializeToString()),
           ("/robot/velocity", json.dumps({"v": v, "w": om}).encode()),
           ("/tf", static_transform(ns, "base_link", "laser", (0.1, -0.0, 0.2), (1.0, 0.0, 0.0, 0.0)).SerializeToString())]  # fmt: skip
    ranges, angles = rng.uniform(-1, 7, 36), np.linspace(-math.pi, math.pi, 36, endpoint=False)
    r = np.where((ranges < 0) | (ranges > 6.0), np.inf, np.where(ranges < 0.05, -np.inf, ranges))
    scan = LaserScan(timestamp=_stamp(ns), frame_id="laser", start_angle=float(angles[0]),
                     end_angle=float(angles[-1]), ranges=r.tolist())  # fmt: skip
    scan.pose.orientation.w = 1.0
    out.append(("/scan", scan.SerializeToString()))
    pts = rng.normal(size=(int(rng.integers(0, 20)), 2))
    out.append(
        (
            "/dwa/memory",
            point_cloud(ns, "world", np.column_stack([pts, np.zeros(len(pts))])).SerializeToString(),
        )
    )
    cand = rng.normal(size=(int(rng.integers(1, 4)), 5, 2))
    from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity

    def entity(eid: str, strips: list[np.ndarray], header: bytes) -> bytes:
        e = SceneEntity(timestamp=_stamp(ns), frame_id="world", id=eid).SerializeToString()
        return e + b"".join(_field(11, header + _points_bytes(s)) for s in strips)

    data = _field(_ENTITIES_FIELD, entity("candidates", list(cand), _line_header((0.6, 0.6, 0.6, 0.6), 0.01)))
    data += _field(_ENTITIES_FIELD, entity("chosen", [cand[0]], _line_header((0.0, 0.8, 0.2, 1.0), 0.04)))
    out.append(("/dwa/trajectories", data))
    out.append(("/fuzzy/weights", json.dumps({"alpha": 0.2, "beta": 0.3, "gamma": 0.5, "c": 0.25}).encode()))
    movers = np.zeros((0, 2)) if k % 2 else rng.normal(size=(2, 2))
    out.append(("/dwa/movers", movers_update(ns, movers, movers, 1.0).SerializeToString()))
    for topic, payload in out:
        w.add_message(channel_id=cid[topic], log_time=ns, data=payload, publish_time=ns)


def new_tick(log: EpisodeLog, t: float, k: int, rng: np.random.Generator) -> None:
    x, y, yaw, v, om = 0.01 * k - 1.0, 2.0 + math.sin(k), 0.37 * k, 0.3, -0.2 + 0.01 * k
    log.pose(t, x, y, yaw, v, om)
    log.frame(t, "base_link", "laser", np.array([0.1, -0.0, 0.2]), np.array([1.0, 0.0, 0.0, 0.0]))
    ranges, angles = rng.uniform(-1, 7, 36), np.linspace(-math.pi, math.pi, 36, endpoint=False)
    log.scan(t, angles, ranges, 0.05, 6.0)
    log.points(t, "/dwa/memory", "world", rng.normal(size=(int(rng.integers(0, 20)), 2)))
    cand = rng.normal(size=(int(rng.integers(1, 4)), 5, 2))
    log.trajectories(t, cand[0], cand)
    log.weights(t, 0.2, 0.3, 0.5, c=0.25)
    movers = np.zeros((0, 2)) if k % 2 else rng.normal(size=(2, 2))
    log.movers(t, movers, movers, 1.0)


def test_a_log_of_every_tick_method_is_the_log_written_before(tmp_path: Path) -> None:
    """EpisodeLog's per-tick methods against the messages built with the classes and written by ``mcap``'s
    ``Writer`` (the writer before issue 17's speed-up): the same messages in the same order, byte for byte."""
    new = tmp_path / "new.mcap"
    with EpisodeLog(new, {"scenario": "unit"}, flush_every_s=0.3) as log:
        rng = np.random.default_rng(4)
        for k in range(40):
            new_tick(log, k * 0.1, k, rng)
    got = messages(new)
    topics = list(dict.fromkeys(m[0] for m in got))
    buf = io.BytesIO()
    w = Writer(buf, compression=CompressionType.NONE)
    w.start()
    sid = w.register_schema("x", "jsonschema", b"{}")
    cid = {t: w.register_channel(t, "json", sid) for t in topics}
    rng = np.random.default_rng(4)
    for k in range(40):
        old_tick(w, cid, log_writer._ns(k * 0.1), k, rng)
    w.finish()
    (tmp_path / "old.mcap").write_bytes(buf.getvalue())
    want = messages(tmp_path / "old.mcap")
    assert len(got) == len(want) == 40 * 9
    assert got == want


@pytest.mark.parametrize("compression", [CompressionType.LZ4, CompressionType.NONE])
def test_fast_mcap_writer_writes_the_library_writers_file(compression: CompressionType) -> None:
    """Random messages on a few channels, chunks small enough to fill many times, flushes between: the same
    file from FastMcapWriter as from ``mcap.writer.Writer``, byte for byte."""
    files = []
    for cls in (Writer, FastMcapWriter):
        rng = np.random.default_rng(5)
        buf = io.BytesIO()
        w = cls(buf, chunk_size=4096, compression=compression)
        w.start(profile="", library="unit")
        sid = w.register_schema("x", "jsonschema", b"{}")
        cids = [w.register_channel(f"/c{i}", "json", sid) for i in range(4)]
        t = 0
        for i in range(3000):
            t += int(rng.integers(0, 3)) * 1000
            w.add_message(channel_id=cids[int(rng.integers(0, 4))], log_time=t, publish_time=t + 1,
                          data=rng.bytes(int(rng.integers(0, 600))), sequence=i)  # fmt: skip
            if i % 700 == 699:
                w.flush()
        w.finish()
        files.append(buf.getvalue())
    assert files[0] == files[1]
    assert FastMcapWriter(io.BytesIO())._fast  # the fast path is the one tested (mcap 1.x)
    assert SceneUpdate  # the classes the log registers its channels with


def test_logs_written_in_two_threads_are_the_logs_written_alone(tmp_path: Path) -> None:
    """The encoders' caches (the last timestamp, the line strips' arrays) are safe for logs in other threads."""
    import threading

    def write(path: Path, seed: int, ticks: int = 150) -> None:
        with EpisodeLog(path, {"scenario": "unit"}) as log:
            rng = np.random.default_rng(seed)
            for k in range(ticks):
                new_tick(log, k * 0.1 + seed * 0.05, k, rng)

    for seed in (1, 2):
        write(tmp_path / f"alone{seed}.mcap", seed)
    threads = [threading.Thread(target=write, args=(tmp_path / f"thread{s}.mcap", s)) for s in (1, 2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for seed in (1, 2):
        assert messages(tmp_path / f"thread{seed}.mcap") == messages(tmp_path / f"alone{seed}.mcap")


@pytest.mark.parametrize("compression", [CompressionType.LZ4, CompressionType.NONE])
def test_add_messages_writes_what_add_message_writes(compression: CompressionType) -> None:
    """Batches of messages (times going back and forth, chunks outgrown inside a batch, flushes between) through
    ``FastMcapWriter.add_messages``: the file the library's ``Writer.add_message`` writes one by one."""
    files = []
    for batched in (False, True):
        rng = np.random.default_rng(7)
        buf = io.BytesIO()
        w = (FastMcapWriter if batched else Writer)(buf, chunk_size=3000, compression=compression)
        w.start(profile="", library="unit")
        sid = w.register_schema("x", "jsonschema", b"{}")
        cids = [w.register_channel(f"/c{i}", "json", sid) for i in range(5)]
        t = 10_000
        for i in range(400):
            batch = []
            for _ in range(int(rng.integers(0, 12))):
                t += int(rng.integers(-2, 4)) * 1000
                batch.append((cids[int(rng.integers(0, 5))], t, rng.bytes(int(rng.integers(0, 500)))))
            if batched:
                assert isinstance(w, FastMcapWriter)
                w.add_messages(batch)
            else:
                for cid, ts, data in batch:
                    w.add_message(channel_id=cid, log_time=ts, data=data, publish_time=ts)
            if i % 97 == 96:
                w.flush()
        w.finish()
        files.append(buf.getvalue())
    assert len(files[0]) > 100_000
    assert files[0] == files[1]


def test_queued_messages_give_the_file_of_messages_written_at_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """EpisodeLog queues a tick's messages and writes them in one pass (before a new channel, a chunk flush, the
    end): the file is byte for byte the one of writing every message as it comes (a queue of one)."""
    files = []
    for most in (1, log_writer._PENDING_MAX):
        monkeypatch.setattr(log_writer, "_PENDING_MAX", most)
        path = tmp_path / f"q{most}.mcap"
        with EpisodeLog(path, {"scenario": "unit"}, flush_every_s=0.35) as log:
            rng = np.random.default_rng(11)
            for k in range(60):
                new_tick(log, k * 0.1, k, rng)
                if k % 7 == 3:  # a message on a new channel in the middle of the queue
                    log.event(k * 0.1, "note", f"tick {k}", "info")
                if k == 30:
                    log.path(k * 0.1, rng.normal(size=(5, 2)), topic="/plan/other")
            log.close({"outcome": "reached"})
        files.append(path.read_bytes())
    assert files[0] == files[1]


def test_a_message_in_parts_is_the_message_joined() -> None:
    """``add_messages`` takes a message as its bytes or as a tuple of its parts: the same file either way."""
    files = []
    for split in (False, True):
        rng = np.random.default_rng(8)
        buf = io.BytesIO()
        w = FastMcapWriter(buf, chunk_size=2000, compression=CompressionType.NONE)
        w.start(profile="", library="unit")
        cid = w.register_channel("/c", "json", w.register_schema("x", "jsonschema", b"{}"))
        for k in range(300):
            parts = tuple(rng.bytes(int(rng.integers(0, 90))) for _ in range(int(rng.integers(1, 5))))
            w.add_messages([(cid, 1000 * k, parts if split else b"".join(parts))])
        w.finish()
        files.append(buf.getvalue())
    assert files[0] == files[1]


class _PackInterrupted:
    """``_MESSAGE`` whose ``pack`` raises KeyboardInterrupt once, at its ``at``-th call (a Ctrl-C mid-batch)."""

    def __init__(self, real: Any, at: int) -> None:
        self.real, self.left = real, at

    def pack(self, *a: Any) -> bytes:
        self.left -= 1
        if self.left == 0:
            raise KeyboardInterrupt
        return bytes(self.real.pack(*a))


def assert_consistent(f: IO[bytes]) -> list[tuple[int, int, bytes]]:
    """The statistics and the chunks' message indexes agree with the messages the chunks hold."""
    f.seek(0)
    streamed = [
        (r.channel_id, r.log_time, r.data) for r in StreamReader(f).records if isinstance(r, McapMessage)
    ]
    f.seek(0)
    reader = make_reader(f)
    stats = reader.get_summary().statistics
    indexed = [(m.channel_id, m.log_time, m.data) for _, _, m in reader.iter_messages(log_time_order=False)]
    assert indexed == streamed  # every index entry is the message at its offset, none missing
    assert stats.message_count == len(streamed)
    assert dict(stats.channel_message_counts) == dict(Counter(c for c, _, _ in streamed))
    if streamed:
        times = [t for _, t, _ in streamed]
        assert (stats.message_start_time, stats.message_end_time) == (min(times), max(times))
    return streamed


def test_an_interrupted_batch_leaves_a_consistent_file(monkeypatch: pytest.MonkeyPatch) -> None:
    """A KeyboardInterrupt inside ``add_messages`` counts and indexes none of the messages not written, and
    leaves them in the list; writing them again gives every message once (review s9 F4)."""
    f = io.BytesIO()
    w = FastMcapWriter(f, chunk_size=200, compression=CompressionType.NONE)
    w.start(profile="", library="unit")
    cid = w.register_channel("/a", "json", w.register_schema("s", "jsonschema", b"{}"))
    w.add_messages([(cid, 1, b"{}"), (cid, 2, b"{}")])
    items: list[tuple[int, int, Any]] = [(cid, t, b"x" * 40) for t in range(3, 12)]  # a chunk finished inside
    monkeypatch.setattr(wire, "_MESSAGE", _PackInterrupted(wire._MESSAGE, 7))
    with pytest.raises(KeyboardInterrupt):
        w.add_messages(items)
    assert items[0][1] > 3 and items[-1][1] == 11  # the first chunk's messages were written, the rest left
    w.add_messages(items)
    assert not items
    w.finish()
    got = assert_consistent(f)
    assert [t for _, t, _ in got] == list(range(1, 12))


def test_an_interrupted_episode_log_is_consistent_and_complete(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A Ctrl-C while the queue is written: the log is finished as aborted with every message queued, each once,
    its statistics and index consistent; ``read_log`` and the per-topic counts (``inspect``) read it."""
    path = tmp_path / "i.mcap"
    rng = np.random.default_rng(3)
    with pytest.raises(KeyboardInterrupt), EpisodeLog(path, {"scenario": "unit"}, flush_every_s=0.35) as log:
        for k in range(40):
            if k == 20:
                monkeypatch.setattr(wire, "_MESSAGE", _PackInterrupted(wire._MESSAGE, 5))
            new_tick(log, k * 0.1, k, rng)
    with open(path, "rb") as f:
        got = assert_consistent(f)
        f.seek(0)
        topics, _ = _counts(make_reader(f).get_summary())
    assert len(got) == log.messages_written and sum(topics.values()) == len(got)
    data = read_log(path)
    assert data.outcome is not None and data.outcome["status"] == "aborted"
    assert len(list(data.messages("/robot/pose"))) == topics["/robot/pose"]
