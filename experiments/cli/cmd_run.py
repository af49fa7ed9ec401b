"""``iaco-dwa run SCENARIO``: one closed-loop episode in MuJoCo, with a progress bar and a table of metrics."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from experiments.cli.args import seed_arg
from experiments.gl import gl_problem
from experiments.io import check_outputs, write_text
from experiments.overrides import SET_METAVAR, parse_sets
from experiments.tables import Column, to_terminal
from sim.overlay_layers import LAYERS
from sim.planners import BUILTIN, check_planner

__all__ = ["METRIC_COLUMNS", "register", "run"]

METRIC_COLUMNS = [
    Column("planner"),
    Column("outcome"),
    Column("time_s", "time [s]", ".1f"),
    Column("path_length_m", "driven [m]", ".3f"),
    Column("plan_length_m", "plan [m]", ".3f"),
    Column("turns"),
    Column("min_clearance_m", "clearance [m]", ".3f"),
    Column("heading_change_per_m", "turn [rad/m]", ".2f"),
    Column("max_angular_acceleration", "max dw/dt [rad/s2]", ".2f"),
    Column("real_time_factor", "RTF", ".0f"),
]


def register(sub: Any) -> None:
    p = sub.add_parser("run", help="run one closed-loop episode in MuJoCo")
    p.add_argument(
        "scenario", help="a registered scenario (iaco-dwa scenarios), barn:ID (a BARN world) or a .toml file"
    )
    p.add_argument("--planner", default=None, metavar="PLANNER",
                   help=f"{', '.join(BUILTIN)}, an entry point (iaco-dwa planners), package.module:Name or "
                        "path/to/file.py:Name (default: the scenario's)")  # fmt: skip
    p.add_argument("--set", action="append", default=[], metavar=SET_METAVAR,
                   help="override a scenario parameter, e.g. dwa.v_max=0.4 or planner.FIELD=VALUE for the "
                        "planner's Params (repeatable)")  # fmt: skip
    p.add_argument(
        "--seed", type=seed_arg, default=None, help="default: the scenario's (a whole number >= 0)"
    )
    p.add_argument("--profile", default=None,
                   help="robot profile: a name (iaco-dwa profiles) or a .toml file (default: the scenario's)")  # fmt: skip
    p.add_argument("--log", type=Path, default=None, help="write an MCAP log (open it in Foxglove)")
    p.add_argument("--video", type=Path, default=None, help="write an H.264 mp4 (needs EGL or OSMesa)")
    p.add_argument(
        "--camera",
        default="top",
        help="video camera: top (the whole map, from above), follow (tracks the robot), chase (behind the "
        "robot), head (the Kinect's view), or a camera of the model such as qbot/chase (default top)",
    )
    p.add_argument(
        "--overlay",
        default=None,
        metavar="LAYERS",
        help=f"what the video draws over the scene, comma-separated: {', '.join(LAYERS)}; or all, none "
        f"(default: all but rays)",
    )
    p.add_argument("--plot", type=Path, default=None, help="write a PNG of the map, plan and driven path")
    p.add_argument("--summary", type=Path, default=None, help="write the metrics as JSON")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def check_video_args(video: Path | None, camera: str, overlay: str | None) -> None:
    """A bad video path, camera or overlay layer is a user error now, before any episode runs."""
    from sim.cameras import check_camera, check_video_path
    from sim.overlay import parse_layers

    if video is not None:
        check_video_path(video)
    check_camera(camera)
    parse_layers(overlay)


def run(args: argparse.Namespace) -> int:
    from sim.scenarios import get_scenario

    scenario = get_scenario(args.scenario)
    if args.profile is not None:
        scenario = scenario.with_(profile=args.profile)
    sets = parse_sets(args.set)
    if sets:
        scenario = scenario.with_(params={**dict(scenario.params), **sets})
    if args.planner is not None:
        check_planner(args.planner)  # an unknown planner ends here, before any output file is checked
    outputs = {"--log": args.log, "--video": args.video, "--plot": args.plot, "--summary": args.summary}
    check_outputs(outputs, force=args.force)  # every one writable, no two the same file, before any work
    check_video_args(args.video, args.camera, args.overlay)
    if args.video is not None and gl_problem():
        print(f"iaco-dwa: notice: no video ({gl_problem()}); running without it", file=sys.stderr)
        args.video = None
    result = run_and_report(
        scenario, args.planner, args.seed, args.log, args.video, args.camera, args.quiet, args.overlay
    )
    if args.plot is not None:
        from experiments.figures import save_episode_figure

        save_episode_figure(
            args.plot, scenario.grid, [(result.planner, result.trajectory[:, 1:3])], plan=result.plan,
            start=scenario.start, goal=scenario.goal, robot_radius=0.175,
            title=f"{scenario.name}: {result.planner}, {result.outcome} in {result.time:.1f} s",
        )  # fmt: skip
        print(f"plot:    {args.plot}")
    if args.summary is not None:
        write_text(args.summary, json.dumps(result.summary(), indent=2) + "\n")
        print(f"summary: {args.summary}")
    return 0 if result.reached else 1


def run_and_report(
    scenario: Any, planner: str | None, seed: int | None, log: Path | None, video: Path | None, camera: str,
    quiet: bool = False, overlay: str | None = None,
) -> Any:  # fmt: skip
    """Run with a progress bar over simulated time, print the metrics table and output paths."""
    from tqdm import tqdm

    from sim.episode import run_episode

    name = planner or scenario.planner
    bar = tqdm(total=scenario.time_limit, unit="sim s", desc=f"{scenario.name} [{name}]", disable=True if quiet else None, mininterval=0.5,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.0f} sim s [{elapsed}]")  # fmt: skip

    def progress(t: float, limit: float) -> None:
        bar.update(t - bar.n)

    try:
        result = run_episode(scenario, planner=planner, seed=seed, log=log, video=video, camera=camera,
                             progress=progress, overlay=overlay)  # fmt: skip
    finally:
        bar.close()
    title = f"\n{scenario.name} (seed {result.seed}, profile {result.profile})"
    print(to_terminal([result.summary()], METRIC_COLUMNS, title=title))
    if result.log_path:
        print(f"log:     {result.log_path}")
    if result.video_path:
        print(f"video:   {result.video_path}")
    elif video is not None:
        print(f"video:   none ({result.video_error})")
    return result
