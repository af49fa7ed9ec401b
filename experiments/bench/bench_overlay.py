"""The cost of the video's overlays per rendered frame (``python -m experiments.bench overlay``).

The carton room (IACO-DWA, the first 8 s) is recorded from the top camera with the default layers and with
all of them (``rays`` too). Every 4th frame is rendered three more times, not written: with the global path
only (the video before the overlays), with the scene layers (user geoms), and with the scene layers and the
HUD (OpenCV text); the medians of the three, and of the extra geoms, are reported in milliseconds per frame.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from experiments.tables import Column, to_markdown

SECONDS = 8.0


def measure(layers: str, folder: Path) -> dict[str, object]:
    from sim.episode import run_episode
    from sim.render import VideoRecorder
    from sim.scenarios import get_scenario

    times: dict[str, list[float]] = {"plain": [], "scene": [], "hud": []}
    geoms: list[int] = []
    orig = VideoRecorder.add_frame

    def timed(
        self: Any, data: Any, overlay_paths: Any = (), scene_hook: Any = None, image_hook: Any = None
    ) -> Any:
        if self.frames % 4 == 0 and scene_hook is not None:
            base = self._renderer.scene
            for key, hooks in (
                ("plain", (None, None)),
                ("scene", (scene_hook, None)),
                ("hud", (scene_hook, image_hook)),
            ):
                t0 = time.perf_counter()
                self.render_frame(data, overlay_paths, *hooks)
                times[key].append(1e3 * (time.perf_counter() - t0))
                if key == "scene":
                    geoms.append(int(base.ngeom))
            self.render_frame(data, overlay_paths)
            geoms[-1] -= int(base.ngeom)
        return orig(self, data, overlay_paths, scene_hook, image_hook)

    sc = dataclasses.replace(get_scenario("carton_room"), time_limit=SECONDS)
    VideoRecorder.add_frame = timed  # type: ignore[method-assign]
    try:
        r = run_episode(sc, video=folder / f"{layers}.mp4", overlay=None if layers == "default" else layers)
    finally:
        VideoRecorder.add_frame = orig  # type: ignore[method-assign]
    if not r.video_path:
        return {"layers": layers, "note": r.video_error}
    med = {k: statistics.median(v) for k, v in times.items()}
    return {
        "layers": layers,
        "frames": len(times["plain"]),
        "geoms": statistics.median(geoms),
        "plain_ms": med["plain"],
        "scene_ms": med["scene"],
        "hud_ms": med["hud"],
        "overlay_ms": med["hud"] - med["plain"],
        "note": "",
    }


def main(out: Path) -> None:
    from experiments.gl import gl_problem

    if gl_problem():
        print(f"bench overlay: skipped ({gl_problem()})")
        return
    with tempfile.TemporaryDirectory(dir=out) as tmp:
        rows = [measure(layers, Path(tmp)) for layers in ("default", "all")]
    for row in rows:
        if row["layers"] == "default":
            row["layers"] = "default (all but rays)"
    cols = [
        Column("layers"),
        Column("frames", "frames timed"),
        Column("geoms", "overlay geoms", ".0f"),
        Column("plain_ms", "path only [ms]", ".1f"),
        Column("scene_ms", "+ scene layers [ms]", ".1f"),
        Column("hud_ms", "+ HUD [ms]", ".1f"),
        Column("overlay_ms", "overlay cost [ms/frame]", ".1f"),
        Column("note"),
    ]
    head = (
        f"Overlay cost per rendered frame: carton room, top camera, first {SECONDS:g} s of IACO-DWA, medians; "
        f"cpu count {os.cpu_count()}"
    )
    text = head + "\n\n" + to_markdown(rows, cols)
    (out / "overlay.md").write_text(text + "\n")
    print(text)
