"""``iaco-dwa demo``: the main job of ``make demo``.

Drives the simulated QBot 2e through the carton room (the paper's section 5 experiment) with IACO-DWA and
writes into ``runs/demo/``: the MCAP log (open it in Foxglove), an H.264 mp4 from the top camera (when an
offscreen GL backend is available), ``summary.json`` with the metrics, and ``run.png`` with the map, the
global plan and the driven path. The demo's own folder is overwritten on every run.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from experiments.cli.cmd_run import run_and_report
from experiments.io import ensure_dir, write_text

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser("demo", help="the carton room end-to-end, into runs/demo/ (make demo)")
    p.add_argument("--out", type=Path, default=Path("runs/demo"), help="output folder (default runs/demo)")
    p.add_argument("--no-video", action="store_true", help="skip the video")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from experiments.figures import save_episode_figure
    from sim.scenarios import get_scenario

    out = ensure_dir(args.out)
    scenario = get_scenario("carton_room")
    video = None if args.no_video else out / "carton_room.mp4"
    result = run_and_report(scenario, None, None, out / "carton_room.mcap", video, "top")
    save_episode_figure(
        out / "run.png", scenario.grid, [(result.planner, result.trajectory[:, 1:3])], plan=result.plan,
        start=scenario.start, goal=scenario.goal, robot_radius=0.175,
        title=f"carton room: {result.planner}, {result.outcome} in {result.time:.1f} s",
    )  # fmt: skip
    write_text(out / "summary.json", json.dumps(result.summary(), indent=2) + "\n")
    print(f"\nwrote {out}/: carton_room.mcap (Foxglove), {'carton_room.mp4, ' if result.video_path else ''}"
          "summary.json, run.png")  # fmt: skip
    print(f"inspect the log: iaco-dwa inspect {out}/carton_room.mcap --plot {out}/log.png")
    return 0 if result.reached else 1
