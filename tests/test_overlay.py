"""The video of an episode as a person sees it: overlays (sim/overlay.py), cameras (sim/cameras.py), compare."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from sim.cameras import top_view_size
from sim.episode import run_episode
from sim.overlay import CHOSEN_RGBA, DEFAULT_LAYERS, LAYERS, TRAIL_RGBA, parse_layers
from sim.scenarios import get_scenario

REPO = Path(__file__).resolve().parents[1]


def short(name: str = "carton_room", seconds: float = 3.0) -> object:
    return dataclasses.replace(get_scenario(name), time_limit=seconds)


def frames(path: Path) -> tuple[dict[str, object], np.ndarray]:
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return meta, np.stack([np.frombuffer(f, dtype=np.uint8).reshape(h, w, 3) for f in gen])


def near_colour(img: np.ndarray, rgba: tuple[float, ...], tol: int = 60) -> np.ndarray:
    want = np.array(rgba[:3]) * 255
    return np.abs(img.astype(int) - want).max(axis=2) < tol


def world_to_pixel(xy: np.ndarray, extent: tuple[float, ...], size: tuple[int, int]) -> np.ndarray:
    """Where the orthographic top view (sim.cameras) shows a world point."""
    x0, x1, y0, y1 = extent
    w, h = size
    metres = 1.06 * max(y1 - y0, (x1 - x0) * h / w)  # the frame's height in metres
    px = h / metres
    return np.array([w / 2 + (xy[0] - (x0 + x1) / 2) * px, h / 2 - (xy[1] - (y0 + y1) / 2) * px])


def test_layers_parse() -> None:
    assert parse_layers(None) == DEFAULT_LAYERS and "rays" not in DEFAULT_LAYERS
    assert parse_layers("all") == frozenset(LAYERS) and parse_layers("none") == frozenset()
    assert parse_layers("trail, scan") == {"trail", "scan"}
    with pytest.raises(Exception, match="unknown overlay layer 'trial'"):
        parse_layers("trial")


def test_top_view_fits_the_map() -> None:
    w, h = top_view_size((0.0, 4.5, 0.0, 13.5))  # a BARN world
    assert h > 2.5 * w and w % 2 == 0 and h % 2 == 0 and w * h <= 640 * 480 * 1.01
    w, h = top_view_size((0.0, 4.0, 0.0, 3.0))  # the carton room
    assert w > h


@pytest.mark.render
def test_video_shows_trail_chosen_arc_and_hud(tmp_path: Path) -> None:
    sc = short()
    plain = run_episode(sc)
    r = run_episode(sc, video=tmp_path / "a.mp4", log=tmp_path / "a.mcap")
    assert r.video_path, r.video_error
    # overlays and logs change nothing of what is driven
    np.testing.assert_array_equal(plain.trajectory, r.trajectory)
    meta, fr = frames(tmp_path / "a.mp4")
    size = meta["size"]
    assert len(fr) == round(sc.time_limit * 20) + 20  # 20 fps, plus the outcome held for one second
    last = fr[-21]  # the last state before the outcome is held
    extent = sc.grid.extent
    start = world_to_pixel(np.array(sc.start[:2]), extent, size)
    end = world_to_pixel(r.trajectory[-1, 1:3], extent, size)
    mid = world_to_pixel(r.trajectory[len(r.trajectory) // 2, 1:3], extent, size)

    def around(mask: np.ndarray, p: np.ndarray, radius: int) -> int:
        c, rr = int(p[0]), int(p[1])
        return int(mask[max(0, rr - radius) : rr + radius, max(0, c - radius) : c + radius].sum())

    trail = near_colour(last, TRAIL_RGBA)
    assert around(trail, mid, 12) > 5 and around(trail, start, 12) > 0
    chosen = near_colour(last, CHOSEN_RGBA, 80) & (last[..., 1] > 180) & (last[..., 0] < 90)
    assert around(chosen, end, 40) > 5
    hud = (slice(0, 40), slice(0, 200))
    assert np.abs(fr[10][hud].astype(int) - fr[40][hud].astype(int)).max() > 50  # the time changed
    # the outcome banner in the middle of the last frame
    assert near_colour(fr[-1], (200 / 255, 40 / 255, 40 / 255, 1), 40).sum() > 500


@pytest.mark.render
@pytest.mark.parametrize("camera", ["chase", "head", "follow", "qbot/chase"])
def test_robot_cameras_give_videos(tmp_path: Path, camera: str) -> None:
    r = run_episode(short(seconds=1.0), video=tmp_path / "c.mp4", camera=camera)
    assert r.video_path, r.video_error
    meta, fr = frames(tmp_path / "c.mp4")
    assert meta["size"] == (640, 480) and len(fr) == 40 and fr[5].std() > 5


def test_unknown_camera_and_bad_video_path_fail_before_the_episode(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "experiments.cli", "run", "carton_room", "--video", str(tmp_path / "v.mp4")]
    before = os.times()
    p = subprocess.run([*cmd, "--camera", "nonsense"], capture_output=True, text=True, env=env, timeout=120)
    after = os.times()
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        "iaco-dwa: error: unknown camera 'nonsense': use one of top, follow, chase, head, qbot/head, qbot/chase"
    ]
    # under 5 s of work (the wall time depends on what else runs on the machine)
    assert (after.children_user + after.children_system) - (before.children_user + before.children_system) < 5
    bad = [sys.executable, "-m", "experiments.cli", "run", "carton_room", "--video", str(tmp_path / "v.txt")]
    p = subprocess.run(bad, capture_output=True, text=True, env=env, timeout=120)
    assert (
        p.returncode == 2
        and "a video must be written as .mp4" in p.stderr
        and len(p.stderr.splitlines()) == 1
    )
    assert not list(tmp_path.iterdir())


@pytest.mark.render
def test_compare_writes_one_video_and_one_png(tmp_path: Path) -> None:
    from experiments.cli import main

    out = tmp_path / "cmp"
    rc = main(["compare", "carton_room", "--planners", "iaco-dwa,astar-dwa,dwa", "--time-limit", "1.5",
               "--out", str(out)])  # fmt: skip
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["compare.mp4", "metrics.json", "paths.png"]
    meta, fr = frames(out / "compare.mp4")
    assert (
        meta["size"][0] >= 3 * 600 and len(fr) == 30 + 20
    )  # three panels on one time axis, the outcome held
    rows = json.loads((out / "metrics.json").read_text())
    assert [r["planner"] for r in rows] == ["iaco-dwa", "astar-dwa", "dwa"]
    assert (out / "paths.png").read_bytes()[:4] == b"\x89PNG"
