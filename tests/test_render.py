"""Offscreen video (sim/render.py) on a tiny model of its own: a box sliding over a plane."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np
import pytest

from sim.render import RenderError, VideoRecorder, gl_backend, probe_gl

pytestmark = pytest.mark.render
REPO = Path(__file__).resolve().parents[1]

XML = """
<mujoco>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="box" pos="-1 0 0.1">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.1 0.1 0.1" rgba="1 0 0 1"/>
    </body>
    <camera name="chase" pos="0 -3 2" xyaxes="1 0 0 0 0.6 0.8"/>
  </worldbody>
</mujoco>
"""
PATH = np.array([[-1.5, -1.0], [0.0, -1.0], [1.5, 1.0]])  # a 2D path on the floor, drawn in pure blue
BLUE = (0.0, 0.0, 1.0, 1.0)


def model_and_data() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = mujoco.MjModel.from_xml_string(XML)
    return m, mujoco.MjData(m)


def record(
    path: Path,
    n: int,
    overlay: bool,
    camera: str = "top",
    size: tuple[int, int] = (160, 120),
    style: str = "line",
) -> None:
    m, d = model_and_data()
    with VideoRecorder(
        m, path, camera=camera, width=size[0], height=size[1], fps=10, path_style=style
    ) as rec:
        for k in range(n):
            d.qpos[0] = 0.1 * k  # the box moves 0.1 m a frame
            mujoco.mj_forward(m, d)
            rec.add_frame(d, [(PATH, BLUE)] if overlay else ())
    assert rec.info is not None and rec.info.frames == n


def read_back(path: Path) -> tuple[dict[str, object], np.ndarray]:
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    frames = np.stack([np.frombuffer(f, dtype=np.uint8).reshape(h, w, 3) for f in gen])
    return meta, frames


def blue_pixels(frame: np.ndarray) -> int:
    f = frame.astype(int)
    return int(((f[..., 2] > 150) & (f[..., 0] < 90) & (f[..., 1] < 120)).sum())


def test_video_frames_codec_and_overlay(tmp_path: Path) -> None:
    assert gl_backend() == "egl"  # conftest's default
    with_path, without, capsules = tmp_path / "a.mp4", tmp_path / "b.mp4", tmp_path / "c.mp4"
    record(with_path, 12, overlay=True)
    record(without, 12, overlay=False)
    record(capsules, 2, overlay=True, style="capsule")
    meta, frames = read_back(with_path)
    assert frames.shape == (12, 120, 160, 3)
    assert meta["codec"] == "h264" and str(meta["pix_fmt"]).startswith("yuv420p")
    assert meta["fps"] == 10.0
    assert frames.std(axis=(1, 2, 3)).min() > 10  # not blank: floor, box, path
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).max() > 100  # the box moved
    _, plain = read_back(without)
    assert min(blue_pixels(f) for f in frames) > 40  # 2-pixel lines, chroma at half resolution
    assert max(blue_pixels(f) for f in plain) == 0
    _, caps = read_back(capsules)  # 3 cm capsules are wider than the 2-pixel lines at 160x120
    assert blue_pixels(caps[0]) > 1.5 * blue_pixels(frames[0])
    blob = with_path.read_bytes()
    assert blob.index(b"moov") < blob.index(b"mdat")  # faststart: playable while it downloads
    assert not list(tmp_path.glob(".*partial*"))


def test_named_camera_and_errors(tmp_path: Path) -> None:
    record(tmp_path / "chase.mp4", 3, overlay=False, camera="chase", size=(64, 48))
    assert read_back(tmp_path / "chase.mp4")[1].shape == (3, 48, 64, 3)
    m, d = model_and_data()
    with pytest.raises(RenderError, match=r"camera 'side' is not in the model \(cameras: chase\)"):
        VideoRecorder(m, tmp_path / "x.mp4", camera="side")
    with pytest.raises(RenderError, match="does not exist"):
        VideoRecorder(m, tmp_path / "no" / "x.mp4")
    with pytest.raises(RenderError, match="even number"):
        VideoRecorder(m, tmp_path / "x.mp4", width=641)
    with VideoRecorder(m, tmp_path / "x.mp4", width=32, height=32) as rec:
        with pytest.raises(RenderError, match=r"\(N, 2\) or \(N, 3\)"):
            rec.add_frame(d, [np.zeros(3)])
    assert not (tmp_path / "x.mp4").exists()  # no frame, no file
    with pytest.raises(RenderError, match="closed"):
        rec.add_frame(d)


def test_frame_due_paces_the_video_in_simulated_time(tmp_path: Path) -> None:
    m, d = model_and_data()
    mujoco.mj_forward(m, d)
    with VideoRecorder(m, tmp_path / "paced.mp4", width=32, height=32, fps=4) as rec:
        ticks = [0.1 * k for k in range(21)]  # 2 s of 10 Hz control
        for t in ticks:
            if rec.frame_due(t):
                rec.add_frame(d)
    assert rec.info is not None and rec.info.frames == 9  # t = 0, 0.25 (at 0.3), ..., 2.0
    assert read_back(tmp_path / "paced.mp4")[0]["duration"] == pytest.approx(9 / 4, abs=0.01)


def test_full_geom_buffer_drops_segments_instead_of_overflowing(tmp_path: Path) -> None:
    m, d = model_and_data()
    mujoco.mj_forward(m, d)
    long_path = np.column_stack([np.linspace(-1, 1, 12_000), np.zeros(12_000)])
    with VideoRecorder(m, tmp_path / "long.mp4", width=32, height=32) as rec:
        rec.add_frame(d, [long_path])
        maxgeom = rec._renderer.scene.maxgeom
    assert rec.info is not None
    # the scene holds maxgeom geoms; the model's own (floor, box) come first
    assert rec.info.overlay_segments_dropped == 11_999 - (maxgeom - 2)


OSMESA = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    import mujoco
    from sim.render import VideoRecorder, gl_backend, probe_gl
    from tests.test_render import XML, PATH, BLUE
    m = mujoco.MjModel.from_xml_string(XML); d = mujoco.MjData(m)
    with VideoRecorder(m, sys.argv[1], width=96, height=64, fps=5) as rec:
        mro = [c.__module__ for c in type(rec._renderer._gl_context).__mro__]
        module = next(n for n in mro if n in ("mujoco.osmesa", "mujoco.egl"))
        for k in range(5):
            d.qpos[0] = 0.2 * k
            mujoco.mj_forward(m, d)
            rec.add_frame(d, [(PATH, BLUE)])
    print(json.dumps({"backend": gl_backend(), "context": module, "probe": probe_gl().available}))
    """
)


def run_py(code: str, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    # mujoco's EGL backend sets PYOPENGL_PLATFORM=egl in this process: the child must choose for itself
    inherited = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    full_env = {**inherited, "PYTHONPATH": str(REPO), **env}
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        env=full_env,
        timeout=120,
        cwd=REPO,
    )


def test_osmesa_in_a_subprocess(tmp_path: Path) -> None:
    out = tmp_path / "osmesa.mp4"
    proc = run_py(OSMESA, str(out), MUJOCO_GL="osmesa")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    assert info == {"backend": "osmesa", "context": "mujoco.osmesa", "probe": True}
    meta, frames = read_back(out)
    assert meta["codec"] == "h264" and frames.shape == (5, 64, 96, 3)
    assert frames.std(axis=(1, 2, 3)).min() > 10 and min(blue_pixels(f) for f in frames) > 20


BROKEN = textwrap.dedent(
    """
    import sys
    from sim.render import RenderError, VideoRecorder, gl_backend, probe_gl
    status = probe_gl()
    print("probe", status.available, status.reason)
    try:
        import mujoco
        m = mujoco.MjModel.from_xml_string("<mujoco/>")
        VideoRecorder(m, "never.mp4")
    except RenderError as e:
        print("error", e)
    except Exception as e:
        print("error-import", type(e).__name__)
    """
)


def test_bogus_backend_is_one_clear_line() -> None:
    proc = run_py(BROKEN, MUJOCO_GL="bogus")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0] == (
        "probe False offscreen rendering unavailable (MUJOCO_GL=bogus): unknown backend, "
        "use one of egl, osmesa, glfw, glx"
    )
    # mujoco itself refuses to import with a bogus MUJOCO_GL: the caller sees that before any recorder
    assert lines[1] == "error-import RuntimeError"


def test_failing_egl_is_one_clear_line() -> None:
    proc = run_py(BROKEN, MUJOCO_GL="egl", MUJOCO_EGL_DEVICE_ID="99")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 2
    prefix = "offscreen rendering unavailable (MUJOCO_GL=egl): The MUJOCO_EGL_DEVICE_ID"
    assert lines[0].startswith(f"probe False {prefix}")
    assert lines[1].startswith(f"error {prefix}")
    assert not (REPO / "never.mp4").exists()


def test_probe_in_process() -> None:
    assert probe_gl().available
