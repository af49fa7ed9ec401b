"""Episode logs (sim/log/): round trip, Foxglove encodings, crash safety and recovery."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk

from iaco_dwa.errors import IacoDwaError
from iaco_dwa.grid import GridMap
from sim.log import TOPICS, EpisodeLog, LogError, episode_metadata, grid_from_message, read_log, recover
from sim.log.scene import FREE_RGBA, OCCUPIED_RGBA

ANGLES = np.linspace(-math.pi, math.pi, 36, endpoint=False)
REPO = Path(__file__).resolve().parents[1]


def tick_values(k: int) -> tuple[float, float, float, float, float, float]:
    """The pose written at tick k: t [s], x, y [m], yaw [rad] (crossing +-pi), v [m/s], w [rad/s]."""
    return (k * 0.1, 0.01 * k - 1.0, 2.0 + math.sin(k), 0.37 * k, 0.3 + 0.001 * k, -0.2 + 0.01 * k)


def wrap(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def write_episode(path: Path, ticks: int, k_cand: int = 5, flush_every_s: float = 1.0) -> EpisodeLog:
    grid = GridMap(np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=bool), 0.5, (-1.0, 2.0))
    log = EpisodeLog(path, {"scenario": "unit", "seed": "7"}, flush_every_s=flush_every_s)
    log.grid(0.0, grid)
    log.path(0.0, [[0.0, 0.0], [1.0, 0.5], [2.0, 0.5]])
    log.subgoals(0.0, [[1.0, 0.5], [2.0, 0.5]])
    for k in range(ticks):
        t, x, y, yaw, v, w = tick_values(k)
        log.pose(t, x, y, yaw, v, w)
        log.scan(t, ANGLES, np.full(ANGLES.size, 1.5), 0.05, 6.0)
        cand = np.stack(
            [np.column_stack([np.linspace(0, 1, 10) + j, np.full(10, k * 0.01)]) for j in range(k_cand)]
        )
        log.trajectories(t, cand[0], cand)
        log.weights(t, 0.2, 0.3, 0.5, c=0.25)
    return log


def test_round_trip_topics_counts_poses_metadata(tmp_path: Path) -> None:
    p = tmp_path / "ep.mcap"
    log = write_episode(p, 25)
    log.event(2.4, "subgoal", "switched to sub-goal 1", "info")
    log.event(2.4, "outcome", "reached", "warning")
    log.close({"status": "reached", "time_s": 2.4, "collided": False, "turns": 3})
    data = read_log(p)
    assert set(data.topics) == set(TOPICS)
    assert data.topics["/robot/pose"] == data.topics["/tf"] == data.topics["/robot/velocity"] == 25
    assert data.topics["/scan"] == data.topics["/dwa/trajectories"] == data.topics["/fuzzy/weights"] == 25
    assert data.topics["/map"] == data.topics["/plan/global"] == data.topics["/plan/subgoals"] == 1
    assert data.topics["/events"] == 2
    assert data.schemas == TOPICS
    assert data.schemas["/dwa/trajectories"] == "foxglove.SceneUpdate"
    expected = np.array([tick_values(k) for k in range(25)])
    assert data.poses.shape == (25, 6)
    np.testing.assert_allclose(data.poses[:, 0], expected[:, 0], rtol=0, atol=1e-9)  # ns resolution
    np.testing.assert_array_equal(data.poses[:, [1, 2, 4, 5]], expected[:, [1, 2, 4, 5]])
    np.testing.assert_allclose(wrap(data.poses[:, 3] - expected[:, 3]), 0.0, atol=1e-12)
    assert np.all(np.abs(data.poses[:, 3]) <= math.pi)
    assert data.duration == pytest.approx(2.4)
    assert data.metadata["scenario"] == "unit" and data.metadata["seed"] == "7"
    assert data.metadata["version.mcap"] == "1.6.0" and "version.mujoco" in data.metadata
    assert data.outcome == {"status": "reached", "time_s": 2.4, "collided": False, "turns": 3}
    assert [(e.name, e.level) for e in data.events] == [("subgoal", "info"), ("outcome", "warning")]
    assert data.recovery is None
    weights = [m for _, m in data.messages("/fuzzy/weights")]
    assert weights[0] == {"alpha": 0.2, "beta": 0.3, "gamma": 0.5, "c": 0.25}
    with pytest.raises(ValueError):
        data.poses[0, 0] = 1.0  # the result is read-only
    with open(p, "rb") as f:  # the file is sound: every chunk and the summary pass their CRCs
        checked = make_reader(f, validate_crcs=True)
        assert sum(1 for _ in checked.iter_messages()) == sum(data.topics.values())
    tf = data.last("/tf")
    assert (tf.parent_frame_id, tf.child_frame_id) == ("world", "base_link")
    assert (tf.translation.x, tf.translation.y) == tick_values(24)[1:3]


@pytest.mark.parametrize("compression", ["lz4", "zstd", "none"])
def test_every_compression_reads_back_and_recovers(tmp_path: Path, compression: str) -> None:
    p = tmp_path / f"{compression}.mcap"
    log = EpisodeLog(p, {}, compression=compression)
    for k in range(300):
        log.pose(*tick_values(k))
    log.close({"status": "timeout"})
    np.testing.assert_array_equal(read_log(p).poses[:, 1], [tick_values(k)[1] for k in range(300)])
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(p.read_bytes()[: int(p.stat().st_size * 0.6)])
    assert 0 < recover(cut, tmp_path / "rec.mcap").topics["/robot/pose"] < 300
    with pytest.raises(LogError, match="compression must be one of lz4, zstd, none"):
        EpisodeLog(tmp_path / "bad.mcap", {}, compression="gzip")


def test_episode_metadata_strings() -> None:
    @dataclass(frozen=True)
    class Params:
        alpha: float = 1.0
        rho: float = 0.5

    meta = episode_metadata("carton_room", 3, aco=Params(), extra={"k": [1, 2]})
    assert meta == {
        "scenario": "carton_room",
        "seed": "3",
        "parameters.aco": '{"alpha": 1.0, "rho": 0.5}',
        "parameters.extra": '{"k": [1, 2]}',
    }
    assert episode_metadata("x", None)["seed"] == "none"


def test_grid_rows_flipped_to_foxglove_order(tmp_path: Path) -> None:
    occ = np.array([[1, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]], dtype=bool)
    grid = GridMap(occ, 0.25, (3.0, -1.0))
    p = tmp_path / "g.mcap"
    with EpisodeLog(p, {}) as log:
        log.grid(0.0, grid)
    msg = read_log(p).last("/map")
    assert (msg.pose.position.x, msg.pose.position.y) == (3.0, -1.0)
    assert (msg.cell_size.x, msg.cell_size.y, msg.column_count, msg.row_stride) == (0.25, 0.25, 4, 4 * 5)
    # five bytes a cell: red, green, blue, alpha, occupancy
    assert [(f.name, f.offset) for f in msg.fields] == [
        ("red", 0), ("green", 1), ("blue", 2), ("alpha", 3), ("rgba", 0), ("occupancy", 4)
    ]  # fmt: skip
    occupancy = list(msg.data[4::5])
    # row 0 of the Grid is at the pose origin: the GridMap's bottom (south) row
    assert occupancy[:4] == [0, 0, 0, 100]
    assert occupancy[8:] == [100, 100, 0, 0]
    rgba = np.frombuffer(msg.data, np.uint8).reshape(-1, 5)[:, :4]
    np.testing.assert_array_equal(rgba[np.array(occupancy) == 100], [OCCUPIED_RGBA] * 3)
    np.testing.assert_array_equal(rgba[np.array(occupancy) == 0], [FREE_RGBA] * 9)
    back = grid_from_message(msg)
    np.testing.assert_array_equal(back.occupancy, occ)
    assert (back.resolution, back.origin) == (0.25, (3.0, -1.0))
    # the occupied cell (2, 3) has its centre at the same world point in both
    np.testing.assert_array_equal(back.cell_to_world((2, 3)), grid.cell_to_world((2, 3)))


def test_scan_and_trajectories_decode_to_what_was_written(tmp_path: Path) -> None:
    p = tmp_path / "s.mcap"
    ranges = np.array([0.01, 1.0, 7.0, np.nan, -1.0, 2.5])
    angles = np.linspace(-1.0, 1.5, 6)
    rng = np.random.default_rng(3)
    cand = rng.normal(size=(4, 7, 2))
    ragged = [rng.normal(size=(3, 2)), rng.normal(size=(5, 2))]
    with EpisodeLog(p, {}) as log:
        log.scan(0.5, angles, ranges, 0.05, 6.0)
        log.trajectories(0.5, cand[2], cand)
        log.trajectories(0.6, ragged[1], ragged)
    data = read_log(p)
    scan = data.last("/scan")
    assert scan.frame_id == "laser"  # base_link raised to the ring (the /tf of an episode's log)
    assert (scan.start_angle, scan.end_angle) == (-1.0, 1.5)
    ranges_back = np.array(scan.ranges)  # REP 117: too close -inf, too far or no hit +inf, NaN stays
    np.testing.assert_array_equal(ranges_back, [-math.inf, 1.0, math.inf, math.nan, math.inf, 2.5])
    (_, ch, _), *_ = make_reader(open(p, "rb")).iter_messages(topics=["/scan"])
    assert ch.metadata == {"range_min": "0.05", "range_max": "6.0"}
    msgs = [m for _, m in data.messages("/dwa/trajectories")]
    for msg, strips, best in ((msgs[0], list(cand), cand[2]), (msgs[1], ragged, ragged[1])):
        cands, chosen = msg.entities
        assert (cands.id, chosen.id, cands.frame_id) == ("candidates", "chosen", "world")
        assert len(cands.lines) == len(strips)
        for line, xy in zip(cands.lines, strips, strict=True):
            assert line.type == LinePrimitive.LINE_STRIP
            np.testing.assert_array_equal([(q.x, q.y) for q in line.points], xy)
            assert {q.z for q in line.points} == {0.02}
        np.testing.assert_array_equal([(q.x, q.y) for q in chosen.lines[0].points], best)
    # the numpy encoding equals the one protobuf itself builds
    ref = SceneUpdate()
    e = ref.entities.add(id="chosen", frame_id="world")
    e.timestamp.FromNanoseconds(500_000_000)
    line = e.lines.add(type=LinePrimitive.LINE_STRIP, thickness=0.04)
    line.pose.orientation.w = 1.0
    line.color.r, line.color.g, line.color.b, line.color.a = 0.0, 0.8, 0.2, 1.0
    for x, y in cand[2]:
        line.points.add(x=x, y=y, z=0.02)
    decoded = SceneUpdate.FromString(
        msgs[0].SerializeToString()
    )  # the decoder's own class -> the generated one
    assert decoded.entities[1] == ref.entities[0]


def test_chunks_flushed_every_simulated_second(tmp_path: Path) -> None:
    p = tmp_path / "f.mcap"
    write_episode(p, 50, k_cand=1).close({"status": "timeout"})  # 4.9 s of small messages, far below 1 MiB
    summary = make_reader(open(p, "rb")).get_summary()
    assert summary is not None
    ends = sorted(c.message_end_time for c in summary.chunk_indexes)
    # flushes before the first sample of t = 1, 2, 3, 4 s; the rest is closed by finish()
    assert len(ends) == 5
    assert ends[:4] == [900_000_000, 1_900_000_000, 2_900_000_000, 3_900_000_000]


def _chunk_ends_and_counts(path: Path) -> list[tuple[int, int]]:
    """(end offset [bytes], messages) of every chunk record of a finished file, read independently."""

    class Counting:
        def __init__(self, f):  # type: ignore[no-untyped-def]
            self.f, self.pos = f, 0

        def read(self, n: int = -1) -> bytes:
            b = self.f.read(n)
            self.pos += len(b)
            return b

    out = []
    with open(path, "rb") as f:
        c = Counting(f)
        for rec in StreamReader(c, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                out.append((c.pos, sum(isinstance(r, Message) for r in breakup_chunk(rec))))
    return out


def test_cut_file_recovers_all_but_the_last_chunk(tmp_path: Path) -> None:
    full, cut, rec = tmp_path / "full.mcap", tmp_path / "cut.mcap", tmp_path / "rec.mcap"
    write_episode(full, 200).close({"status": "reached"})
    blob = full.read_bytes()
    n_cut = int(len(blob) * 0.6)
    cut.write_bytes(blob[:n_cut])
    with pytest.raises(LogError, match="--recover"):
        read_log(cut)
    chunks = _chunk_ends_and_counts(full)
    expected = sum(n for end, n in chunks if end <= n_cut)
    lost = [n for end, n in chunks if end > n_cut]
    assert len(lost) >= 2 and expected > 0  # the cut is mid-file: something is lost, something kept

    report = recover(cut, rec)
    assert report.messages == expected
    assert not report.complete and report.metadata == ("episode",)
    assert report.bytes_total == n_cut and 0 < report.bytes_read <= n_cut
    data = read_log(rec)
    assert data.outcome is None and data.recovery is not None
    assert data.recovery["messages"] == str(expected)
    assert data.metadata["scenario"] == "unit"
    assert sum(data.topics.values()) == expected
    original = read_log(full).poses
    n = len(data.poses)
    assert n > 0
    np.testing.assert_array_equal(data.poses, original[:n])

    # a finished file recovers whole, outcome included
    report_full = recover(full, tmp_path / "again.mcap")
    assert report_full.complete and report_full.messages == sum(n for _, n in chunks)
    assert read_log(tmp_path / "again.mcap").outcome == {"status": "reached"}


WRITER = textwrap.dedent(
    """
    import math, sys, time
    import numpy as np
    from sim.log import EpisodeLog
    log = EpisodeLog(sys.argv[1], {"scenario": "killed"})
    angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    k = 0
    while True:
        t = k * 0.1
        log.pose(t, 0.01 * k, 0.0, 0.0, 0.1, 0.0)
        log.scan(t, angles, np.full(360, 2.0), 0.05, 6.0)
        if k == 35:
            print("ready", flush=True)
        k += 1
        time.sleep(0.001)
    """
)


def test_killed_writer_leaves_a_recoverable_file(tmp_path: Path) -> None:
    p, rec = tmp_path / "killed.mcap", tmp_path / "killed.recovered.mcap"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(p)], stdout=subprocess.PIPE, env=env, text=True
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    with pytest.raises(LogError, match="--recover"):
        read_log(p)
    report = recover(p, rec)
    data = read_log(rec)
    # "ready" came after tick 35: the flushes at t = 1, 2, 3 s had written ticks 0..29 at least
    assert len(data.poses) >= 30 and report.topics["/robot/pose"] == len(data.poses)
    np.testing.assert_allclose(data.poses[:, 1], 0.01 * np.arange(len(data.poses)))
    assert data.metadata["scenario"] == "killed" and data.outcome is None


def test_garbage_missing_and_bad_input(tmp_path: Path) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"this is not an mcap file at all" * 10)
    with pytest.raises(LogError, match="not an MCAP file") as e:
        read_log(junk)
    assert "\n" not in str(e.value) and isinstance(e.value, IacoDwaError)
    with pytest.raises(LogError, match="not an MCAP file"):
        recover(junk, tmp_path / "out.mcap")
    assert not (tmp_path / "out.mcap").exists()
    with pytest.raises(LogError, match="no such file"):
        read_log(tmp_path / "nope.mcap")
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(LogError, match="not an MCAP file"):
        read_log(empty)
    headless = tmp_path / "headless.mcap"  # the magic, then nothing: a writer killed at once
    headless.write_bytes(b"\x89MCAP0\r\n")
    with pytest.raises(LogError, match="never finished.*--recover"):
        read_log(headless)
    with pytest.raises(LogError, match="strings"):
        EpisodeLog(tmp_path / "m.mcap", {"seed": 3})  # type: ignore[dict-item]
    with pytest.raises(LogError, match="cannot write"):
        EpisodeLog(tmp_path / "no" / "such" / "dir.mcap", {})
    log = EpisodeLog(tmp_path / "x.mcap", {})
    with pytest.raises(LogError, match=">= 0"):
        log.pose(-1.0, 0, 0, 0, 0, 0)
    with pytest.raises(LogError, match="equally spaced"):
        log.scan(0.0, [0.0, 0.1, 0.3], [1.0, 1.0, 1.0], 0.0, 5.0)
    with pytest.raises(LogError, match=r"\(N, 2\)"):
        log.path(0.0, [1.0, 2.0])
    with pytest.raises(LogError, match="level"):
        log.event(0.0, "x", "y", "loud")
    log.close({})
    with pytest.raises(LogError, match="closed"):
        log.pose(0.0, 0, 0, 0, 0, 0)
    with pytest.raises(LogError, match="no topic"):
        next(read_log(tmp_path / "x.mcap").messages("/nope"))


def test_exception_inside_with_block_finishes_the_file(tmp_path: Path) -> None:
    p = tmp_path / "a.mcap"
    with pytest.raises(RuntimeError), EpisodeLog(p, {}) as log:
        log.pose(0.0, 1.0, 2.0, 0.0, 0.0, 0.0)
        raise RuntimeError("boom")
    data = read_log(p)
    assert data.outcome == {"status": "aborted", "reason": "RuntimeError: boom"}
    assert len(data.poses) == 1
