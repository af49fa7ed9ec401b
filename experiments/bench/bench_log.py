"""Cost of recording: MCAP logging per control tick, and offscreen video frames per second.

* Logging: one control tick = ``pose`` + ``scan`` (360 beams) + ``trajectories`` (50 candidates of 30 points,
  a 3 s rollout at 0.1 s, and the chosen one) + ``weights``, written for 3000 ticks (5 simulated minutes at
  10 Hz, with the 1 s chunk flushes and the final summary). Reported: wall time per tick (whole loop / ticks,
  median of 3 runs), the per-call share, and the bytes per tick on disk, for lz4, zstd and no compression.
* Video: a 6 x 6 m floor with 20 boxes and a moving box, from a fixed top camera, with a 50-segment path
  overlay, at 640x480 and 320x240 under MUJOCO_GL (egl from ``make bench``): frames per second of
  rendering alone (``update_scene`` + ``render``, no overlay) and of :class:`sim.render.VideoRecorder`
  (rendering + H.264 encoding), 60 frames each after 5 warm-up frames; rendering alone also with the
  model's own shadow/multisample settings (MuJoCo's defaults), which the recorder overrides.
* Encoding: does the numpy line-strip encoder of :mod:`sim.log.encoding` pay? A typical tick's
  ``/dwa/trajectories`` (40 candidates of 30 points and the chosen one) encoded by it and by building the
  foxglove_schemas_protobuf SceneUpdate/LinePrimitive messages and ``SerializeToString`` (both decode to the
  same message, checked), and the whole tick logged both ways (as above, 40 candidates, lz4), in the same
  run; reported as the ratio protobuf / numpy.

Run: ``python -m experiments.bench log`` (writes ``runs/bench/bench_log.md``).
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal

TICKS = 3000
BEAMS = 360
CANDIDATES = 50
STEPS = 30
FRAMES = 60
ENC_CANDIDATES = 40  # a typical tick's candidate rollouts (the DWA's admissible ones)
ENC_REPS = 2000


def _protobuf_trajectories(ns: int, chosen: np.ndarray, strips: Any) -> bytes:
    """``/dwa/trajectories`` built with the protobuf classes, as :meth:`EpisodeLog.trajectories` draws it."""
    from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    from sim.log.common import _LINE_Z, WORLD_FRAME
    from sim.log.encoding import _stamp

    msg = SceneUpdate()
    for entity_id, lines, rgba, thickness in (
        ("candidates", strips, (0.6, 0.6, 0.6, 0.6), 0.01),
        ("chosen", [chosen], (0.0, 0.8, 0.2, 1.0), 0.04),
    ):
        e = msg.entities.add(timestamp=_stamp(ns), frame_id=WORLD_FRAME, id=entity_id)
        for xy in lines:
            line = e.lines.add(type=LinePrimitive.LINE_STRIP, thickness=thickness)
            line.pose.orientation.w = 1.0
            line.color.r, line.color.g, line.color.b, line.color.a = rgba
            for x, y in xy.tolist():
                line.points.add(x=x, y=y, z=_LINE_Z)
    return msg.SerializeToString()


def _numpy_trajectories(log: Any, ns: int, chosen: np.ndarray, strips: Any) -> bytes:
    """``/dwa/trajectories`` as :meth:`EpisodeLog.trajectories` encodes it (the numpy encoder)."""
    from sim.log.encoding import _ENTITIES_FIELD, _entity_bytes, _field

    data = _field(_ENTITIES_FIELD, _entity_bytes(ns, "candidates", strips, log._candidate_header))
    return data + _field(_ENTITIES_FIELD, _entity_bytes(ns, "chosen", [chosen], log._chosen_header))


def _protobuf_log_class() -> Any:
    """An :class:`EpisodeLog` whose ``trajectories`` builds protobuf messages, not the numpy encoding."""
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    from sim.log import EpisodeLog
    from sim.log.writer import _candidates, _ns, _xy

    class ProtobufLog(EpisodeLog):
        def trajectories(self, t: float, chosen: Any, candidates: Any) -> None:
            self._check_open()
            ns = _ns(t)
            self._tick(ns)
            data = _protobuf_trajectories(ns, _xy(chosen, "chosen"), _candidates(candidates))
            self._write("/dwa/trajectories", ns, data, self._channel("/dwa/trajectories", SceneUpdate()))

    return ProtobufLog


def bench_encoding(folder: Path) -> list[dict[str, object]]:
    """The numpy encoder against the protobuf classes: one tick's trajectories, and the whole logged tick."""
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    from sim.log import EpisodeLog

    cand = _tick_inputs(np.random.default_rng(0), ENC_CANDIDATES)["cand"]
    with EpisodeLog(folder / "enc.mcap", {"scenario": "bench"}) as log:
        ways = {
            "numpy": lambda ns: _numpy_trajectories(log, ns, cand[0], cand),
            "protobuf": lambda ns: _protobuf_trajectories(ns, cand[0], list(cand)),
        }
        same = SceneUpdate.FromString(ways["numpy"](7)) == SceneUpdate.FromString(ways["protobuf"](7))
        if not same:
            raise AssertionError("bench_log: the numpy encoding does not decode to the protobuf message")
        us: dict[str, float] = {}
        for name, fn in ways.items():
            times = []
            for _ in range(3):
                t0 = time.perf_counter()
                for k in range(ENC_REPS):
                    fn(k)
                times.append((time.perf_counter() - t0) / ENC_REPS * 1e6)
            us[name] = statistics.median(times)
    (folder / "enc.mcap").unlink()
    tick = {
        "numpy": bench_logging(folder, "lz4", ENC_CANDIDATES)[1]["total_s"] / TICKS * 1e6,
        "protobuf": bench_logging(folder, "lz4", ENC_CANDIDATES, _protobuf_log_class())[1]["total_s"]
        / TICKS
        * 1e6,
    }
    return [
        {"what": f"/dwa/trajectories ({ENC_CANDIDATES} x {STEPS} points + chosen)", **_ratio(us)},
        {"what": "whole tick (pose, scan, trajectories, weights; lz4)", **_ratio(tick)},
    ]


def _ratio(us: dict[str, float]) -> dict[str, object]:
    return {"numpy_us": us["numpy"], "protobuf_us": us["protobuf"], "ratio": us["protobuf"] / us["numpy"]}


def _tick_inputs(rng: np.random.Generator, candidates: int = CANDIDATES) -> dict[str, np.ndarray]:
    heading = rng.uniform(-1, 1, candidates)[:, None] * np.linspace(0, 1.5, STEPS)[None, :]
    step = 0.05
    cand = np.stack(
        [np.cumsum(step * np.cos(heading), axis=1), np.cumsum(step * np.sin(heading), axis=1)], -1
    )
    return {"ranges": rng.uniform(0.2, 6.0, BEAMS), "cand": cand}


def bench_logging(
    folder: Path, compression: str, candidates: int = CANDIDATES, log_class: Any = None
) -> tuple[list[dict[str, object]], dict[str, float]]:
    from sim.log import EpisodeLog

    log_class = EpisodeLog if log_class is None else log_class
    rng = np.random.default_rng(0)
    angles = np.linspace(-np.pi, np.pi, BEAMS, endpoint=False)
    inputs = [_tick_inputs(rng, candidates) for _ in range(50)]
    totals: list[float] = []
    parts: dict[str, list[float]] = {"pose": [], "scan": [], "trajectories": [], "weights": []}
    size = 0
    for rep in range(3):
        path = folder / f"bench_{rep}.mcap"
        spent = dict.fromkeys(parts, 0.0)
        t0 = time.perf_counter()
        with log_class(path, {"scenario": "bench"}, compression=compression) as log:
            for k in range(TICKS):
                t = 0.1 * k
                x = inputs[k % 50]
                a = time.perf_counter()
                log.pose(t, 0.01 * k, 1.0, 0.001 * k, 0.4, 0.1)
                b = time.perf_counter()
                log.scan(t, angles, x["ranges"], 0.05, 6.0)
                c = time.perf_counter()
                log.trajectories(t, x["cand"][0], x["cand"])
                d = time.perf_counter()
                log.weights(t, 0.3, 0.3, 0.4, c=0.5)
                e = time.perf_counter()
                spent["pose"] += b - a
                spent["scan"] += c - b
                spent["trajectories"] += d - c
                spent["weights"] += e - d
            log.close({"status": "timeout"})
        totals.append(time.perf_counter() - t0)
        for k_, v in spent.items():
            parts[k_].append(v)
        size = path.stat().st_size
        path.unlink()
    total = statistics.median(totals)
    rows: list[dict[str, object]] = [
        {"compression": compression, "what": name, "us_per_tick": statistics.median(v) / TICKS * 1e6}
        for name, v in parts.items()
    ]
    rows.append(
        {
            "compression": compression,
            "what": "whole tick (incl. flushes, close)",
            "us_per_tick": total / TICKS * 1e6,
            "bytes_per_tick": size / TICKS,
        }
    )
    return rows, {"bytes_per_tick": size / TICKS, "total_s": total}


XML_HEAD = """
<mujoco>
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1"/>
    <geom type="plane" size="3 3 0.1" rgba="0.85 0.85 0.85 1"/>
    <camera name="top" pos="0 0 7" xyaxes="1 0 0 0 1 0"/>
    <body name="robot" pos="-2 0 0.1"><joint type="slide" axis="1 0 0"/>
      <geom type="cylinder" size="0.18 0.1" rgba="0.2 0.2 0.2 1"/></body>
"""


def _scene_xml(rng: np.random.Generator) -> str:
    boxes = "".join(
        f'    <geom type="box" pos="{x:.2f} {y:.2f} 0.2" size="0.2 0.2 0.2" rgba="0.7 0.5 0.3 1"/>\n'
        for x, y in rng.uniform(-2.7, 2.7, (20, 2))
    )
    return XML_HEAD + boxes + "  </worldbody>\n</mujoco>\n"


def bench_render(folder: Path) -> list[dict[str, object]]:
    from sim.render import RenderError, VideoRecorder, _renderer, gl_backend, probe_gl

    status = probe_gl()
    if not status.available:
        return [
            {
                "size": "-",
                "backend": status.backend,
                "render_fps": None,
                "video_fps": None,
                "note": status.reason,
            }
        ]
    import mujoco

    rng = np.random.default_rng(0)
    model = mujoco.MjModel.from_xml_string(_scene_xml(rng))
    data = mujoco.MjData(model)
    path_xy = np.column_stack([np.linspace(-2.5, 2.5, 51), 0.8 * np.sin(np.linspace(0, 6, 51))])
    rows: list[dict[str, object]] = []
    settings = (("model default (shadows 4096, 4 samples)", None, None), ("VideoRecorder default", 1024, 0))
    for label, shadow, samples in settings:
        for w, h in ((640, 480), (320, 240)):
            r = _renderer(model, w, h, shadow, samples)
            try:
                times = []
                for k in range(FRAMES + 5):
                    data.qpos[0] = 0.05 * k
                    mujoco.mj_forward(model, data)
                    a = time.perf_counter()
                    r.update_scene(data, camera="top")
                    r.render()
                    times.append(time.perf_counter() - a)
            finally:
                r.close()
            row: dict[str, object] = {
                "settings": label,
                "size": f"{w}x{h}",
                "backend": gl_backend(),
                "render_fps": FRAMES / sum(times[5:]),
            }
            if shadow is not None:  # the recorder itself, with its defaults
                video = folder / f"bench_{w}x{h}.mp4"
                try:
                    with VideoRecorder(model, video, camera="top", width=w, height=h) as rec:
                        for _ in range(5):
                            rec.add_frame(data, [path_xy])
                        a = time.perf_counter()
                        for k in range(FRAMES):
                            data.qpos[0] = 0.05 * k
                            mujoco.mj_forward(model, data)
                            rec.add_frame(data, [path_xy])
                        row["video_fps"] = FRAMES / (time.perf_counter() - a)
                    row["note"] = f"{video.stat().st_size / 1024:.0f} KiB for {FRAMES + 5} frames"
                except RenderError as e:
                    row["note"] = str(e)
            rows.append(row)
    return rows


ENC_COLUMNS = [
    Column("what"),
    Column("numpy_us", "numpy encoder [us]", ".1f"),
    Column("protobuf_us", "protobuf classes [us]", ".1f"),
    Column("ratio", "protobuf / numpy", ".1f"),
]
ENC_HEAD = (
    "Line-strip encoding (sim.log.encoding) against the protobuf classes, one tick, median of 3 "
    f"({ENC_REPS} encodings; the whole tick: {TICKS} ticks)"
)


def main(out: Path) -> None:
    with tempfile.TemporaryDirectory(dir=out) as tmp:
        folder = Path(tmp)
        log_rows: list[dict[str, object]] = []
        for compression in ("lz4", "zstd", "none"):
            log_rows += bench_logging(folder, compression)[0]
        enc_rows = bench_encoding(folder)
        render_rows = bench_render(folder)
    log_cols = [
        Column("compression"),
        Column("what", "log call"),
        Column("us_per_tick", "us / tick", ".1f"),
        Column("bytes_per_tick", "bytes / tick", ".0f"),
    ]
    render_cols = [
        Column("settings"),
        Column("size"),
        Column("backend"),
        Column("render_fps", "render only [frames/s]", ".1f"),
        Column("video_fps", "render + H.264 [frames/s]", ".1f"),
        Column("note"),
    ]
    head = (
        f"MCAP logging, {TICKS} ticks (pose + scan of {BEAMS} beams + {CANDIDATES} candidates x {STEPS} points "
        f"+ weights), median of 3 runs; cpu count {os.cpu_count()}; the flush (compression) of each chunk "
        "falls on the first call of a tick, pose"
    )
    print(head)
    print(to_terminal(log_rows, log_cols))
    print()
    print(ENC_HEAD)
    print(to_terminal(enc_rows, ENC_COLUMNS))
    print()
    print(f"offscreen video ({FRAMES} frames, 20 boxes, 50-segment path overlay)")
    print(to_terminal(render_rows, render_cols))
    md = "\n".join(
        [
            "# bench_log",
            "",
            head,
            "",
            to_markdown(log_rows, log_cols),
            ENC_HEAD,
            "",
            to_markdown(enc_rows, ENC_COLUMNS),
            f"Offscreen video ({FRAMES} frames, 20 boxes, 50-segment path overlay)",
            "",
            to_markdown(render_rows, render_cols),
        ]
    )
    write_text(out / "bench_log.md", md)
