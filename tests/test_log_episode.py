"""The MCAP log of a real episode, as the Foxglove 3D panel reads it (sim/outputs.py, sim/log/scene.py)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from sim.episode import run_episode
from sim.log import EPISODE_TOPICS, read_log
from sim.scenarios import get_scenario

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def demo_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[object, object, Path]:
    """The demo's scenario (carton_room, IACO-DWA), cut to 10 s so the first sub-goal switch is in it."""
    sc = dataclasses.replace(get_scenario("carton_room"), time_limit=10.0)
    path = tmp_path_factory.mktemp("log") / "demo.mcap"
    r = run_episode(sc, log=path)
    return sc, r, path


def test_every_topic_is_written(demo_log: tuple[object, object, Path]) -> None:
    _, _, path = demo_log
    data = read_log(path)
    assert data.schemas == EPISODE_TOPICS


def test_first_subgoals_hold_every_key_node_and_switches_highlight(
    demo_log: tuple[object, object, Path],
) -> None:
    sc, r, path = demo_log
    data = read_log(path)
    msgs = list(data.messages("/plan/subgoals"))
    t0, first = msgs[0]
    assert t0 == 0.0
    pts = np.array([(s.pose.position.x, s.pose.position.y) for s in first.entities[0].spheres])
    keys = np.asarray(r.plan)[1:-1]  # the key nodes between the start and the goal cells
    assert len(keys) >= 1 and len(pts) == len(keys) + 1
    np.testing.assert_allclose(pts[:-1], keys)
    np.testing.assert_allclose(pts[-1], sc.goal)
    assert len(msgs) >= 2  # a switch happened: every sub-goal again, the current one larger
    _, again = msgs[1]
    sizes = [s.size.x for s in again.entities[0].spheres]
    assert len(sizes) == len(pts) and sorted(sizes)[-1] > sorted(sizes)[-2]


def test_tf_has_the_laser_and_head_frames_at_the_model_offsets(demo_log: tuple[object, object, Path]) -> None:
    _, _, path = demo_log
    data = read_log(path)
    frames = {}
    for _, tf in data.messages("/tf"):
        frames.setdefault(tf.child_frame_id, tf)
    assert set(frames) == {"base_link", "laser", "head_camera"}
    assert frames["base_link"].parent_frame_id == "world"
    m = mujoco.MjModel.from_xml_path(str(REPO / "models" / "qbot2e.xml"))
    site = m.site("scan_origin")
    laser = frames["laser"]
    assert laser.parent_frame_id == "base_link"
    np.testing.assert_allclose(
        [laser.translation.x, laser.translation.y, laser.translation.z], m.site_pos[site.id]
    )
    assert laser.translation.z == pytest.approx(0.251)
    head = frames["head_camera"]
    np.testing.assert_allclose(
        [head.translation.x, head.translation.y, head.translation.z], m.cam_pos[m.camera("head").id]
    )
    scan = data.last("/scan")
    assert scan.frame_id == "laser"


def test_scan_points_are_all_finite_and_the_layout_draws_only_them(
    demo_log: tuple[object, object, Path],
) -> None:
    _, _, path = demo_log
    data = read_log(path)
    n_inf = 0
    for (_, cloud), (_, scan) in zip(data.messages("/scan/points"), data.messages("/scan"), strict=True):
        xyz = np.frombuffer(cloud.data, dtype="<f4").reshape(-1, 3)
        assert cloud.frame_id == "laser" and np.isfinite(xyz).all()
        ranges = np.array(scan.ranges)
        n_inf += int((~np.isfinite(ranges)).sum())
        assert len(xyz) == int(np.isfinite(ranges).sum())
    assert n_inf > 0  # the carton room has beams that hit nothing within 6 m: they are left out
    layout = json.loads((REPO / "docs" / "foxglove_layout.json").read_text())
    three = next(v for k, v in layout["configById"].items() if k.startswith("3D!"))
    assert three["followTf"] == "world"
    assert three["topics"]["/scan/points"]["visible"] and not three["topics"]["/scan"]["visible"]
    plotted = {
        p["value"] for k, v in layout["configById"].items() if k.startswith("Plot!") for p in v["paths"]
    }
    assert {"/robot/velocity.v", "/robot/velocity.w", "/fuzzy/weights.alpha", "/fuzzy/weights.beta",
            "/fuzzy/weights.gamma"} <= plotted  # fmt: skip
    assert any(v.get("topicToRender") == "/events" for v in layout["configById"].values())


def test_goal_footprint_map_colour_memory(demo_log: tuple[object, object, Path]) -> None:
    sc, _, path = demo_log
    data = read_log(path)
    goal = data.last("/plan/goal").entities[0]
    assert (goal.spheres[0].pose.position.x, goal.spheres[0].pose.position.y) == pytest.approx(sc.goal)
    ring = np.array([(p.x, p.y) for p in goal.lines[0].points])
    assert np.hypot(*(ring - np.array(sc.goal)).T) == pytest.approx(sc.goal_tolerance)
    foot = data.last("/robot/footprint").entities[0]
    assert foot.frame_id == "base_link" and foot.frame_locked
    assert foot.cylinders[0].size.x == pytest.approx(2 * 0.175)
    grid = data.last("/map")
    names = {f.name for f in grid.fields}
    assert {"red", "green", "blue", "alpha", "rgba", "occupancy"} <= names  # coloured with no settings
    memory = data.last("/dwa/memory")
    assert memory.frame_id == "world" and len(memory.data) > 0
    assert math.isfinite(np.frombuffer(memory.data, dtype="<f4").sum())
