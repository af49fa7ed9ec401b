"""``iaco-dwa compare SCENARIO --planners a,b,c [--seeds N]``: the planners on one scenario, side by side.

Writes into ``--out`` (default ``runs/compare/SCENARIO/``):

* ``compare.mp4``: one panel per planner (the first seed), on one time axis: frame ``k`` of every panel is
  simulated time ``k / fps``; a planner that finished early holds its last frame (the outcome, which its own
  video shows for one second, stays on screen). Each panel has a title bar with the planner's name, its
  outcome and time.
* ``paths.png``: every driven path (every planner and seed) on the map, with the inflation the planners keep.
* ``metrics.json``: the summary of every episode; the same metrics are printed as a table.

Nothing is written until every episode has run; an existing output is kept unless ``--force``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from experiments.cli.cmd_run import METRIC_COLUMNS, check_video_args
from experiments.gl import gl_problem
from experiments.io import OutputError, check_writable, ensure_dir, write_text
from experiments.tables import to_terminal
from sim.planners import BUILTIN, check_planner

if TYPE_CHECKING:
    import numpy as np

__all__ = ["compose_side_by_side", "register", "run"]

_BAR = 30  # height of a panel's title bar [px]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "compare", help="several planners on one scenario: one side-by-side mp4, one PNG of paths"
    )
    p.add_argument("scenario", help="a registered scenario (iaco-dwa scenarios) or a .toml file")
    p.add_argument(
        "--planners",
        required=True,
        help=f"comma-separated: {', '.join(BUILTIN)}, an entry point, package.module:Name or "
        "path/to/file.py:Name (as for run --planner)",
    )
    p.add_argument("--seeds", type=int, default=1, help="seeds per planner, from the scenario's (default 1)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default runs/compare/SCENARIO)")
    p.add_argument("--camera", default="top", help="video camera (as for run; default top)")
    p.add_argument("--overlay", default=None, metavar="LAYERS", help="video overlay layers (as for run)")
    p.add_argument("--time-limit", type=float, default=None, metavar="S", help="end each episode after S s")
    p.add_argument("--no-video", action="store_true", help="skip the video")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.set_defaults(func=run)


def _planners(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise OutputError(f"--planners: no planner in {text!r}")
    for n in names:
        check_planner(n)  # an unknown one is one line (PlannerError), before anything runs
    return list(dict.fromkeys(names))


def run(args: argparse.Namespace) -> int:
    from experiments.figures import save_episode_figure
    from sim.scenarios import get_scenario

    scenario = get_scenario(args.scenario)
    planners = _planners(args.planners)
    if args.seeds < 1:
        raise OutputError(f"--seeds must be at least 1, got {args.seeds}")
    if args.time_limit is not None:
        if not args.time_limit > 0:
            raise OutputError(f"--time-limit must be positive, got {args.time_limit}")
        scenario = dataclasses.replace(scenario, time_limit=float(args.time_limit))
    out = args.out if args.out is not None else Path("runs/compare") / Path(scenario.name).stem
    video = None if args.no_video else out / "compare.mp4"
    check_video_args(video, args.camera, args.overlay)
    if video is not None and gl_problem():
        print(f"iaco-dwa: notice: no video ({gl_problem()}); comparing without it", file=sys.stderr)
        video = None
    for f in (video, out / "paths.png", out / "metrics.json"):
        if f is not None:
            check_writable(f, force=args.force)
    clips = Path(tempfile.mkdtemp(prefix=".compare.", dir=ensure_dir(out))) if video is not None else None
    try:
        results, panels = _run_all(scenario, planners, args.seeds, clips, args.camera, args.overlay)
        if video is not None and panels:
            compose_side_by_side(panels, video)
    finally:
        if clips is not None:
            shutil.rmtree(clips, ignore_errors=True)
    rows = [r.summary() for r in results]
    print(
        to_terminal(
            rows, METRIC_COLUMNS, title=f"\n{scenario.name}: {len(planners)} planners, {args.seeds} seed(s)"
        )
    )
    save_episode_figure(
        out / "paths.png", scenario.grid,
        [(f"{r.planner}" + (f" (seed {r.seed})" if args.seeds > 1 else "") + f": {r.outcome}", r.trajectory[:, 1:3])
         for r in results],
        start=scenario.start, goal=scenario.goal, robot_radius=0.175,
        title=f"{scenario.name}: " + ", ".join(planners),
    )  # fmt: skip
    write_text(out / "metrics.json", json.dumps(rows, indent=2) + "\n")
    if video is not None and panels:
        print(f"video:   {video}")
    print(f"paths:   {out / 'paths.png'}\nmetrics: {out / 'metrics.json'}")
    return 0


def _run_all(
    scenario: Any, planners: list[str], seeds: int, clips: Path | None, camera: str, overlay: str | None
) -> tuple[list[Any], list[tuple[str, Path]]]:  # fmt: skip
    """Every (planner, seed) episode; the first seed of each planner with a video into the folder ``clips``."""
    from sim.episode import run_episode

    results: list[Any] = []
    panels: list[tuple[str, Path]] = []
    for name in planners:
        for k in range(seeds):
            seed = scenario.seed + k
            clip = clips / f"{name}.mp4" if clips is not None and k == 0 else None
            r = run_episode(scenario, planner=name, seed=seed, video=clip, camera=camera, overlay=overlay)
            print(f"{name} (seed {seed}): {r.outcome} in {r.time:.1f} s", file=sys.stderr)
            results.append(r)
            if clip is not None and r.video_path:
                panels.append((f"{name}: {r.outcome} in {r.time:.1f} s", clip))
    return results, panels


def _read(path: Path) -> tuple[float, list[np.ndarray]]:
    import imageio_ffmpeg
    import numpy as np

    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return float(meta["fps"]), [np.frombuffer(f, dtype=np.uint8).reshape(h, w, 3) for f in gen]


def _titled(frame: np.ndarray, label: str, height: int, width: int) -> np.ndarray:
    import cv2
    import numpy as np

    panel = np.full((height + _BAR, width, 3), 30, dtype=np.uint8)
    panel[_BAR : _BAR + frame.shape[0], : frame.shape[1]] = frame
    cv2.putText(panel, label, (8, _BAR - 9), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA)
    return panel


def compose_side_by_side(panels: list[tuple[str, Path]], path: Path) -> Path:
    """Put the videos ``(label, mp4)`` side by side on one time axis into ``path``.

    A shorter video holds its last frame until the longest ends. Panels of different sizes are padded.
    """
    import imageio_ffmpeg
    import numpy as np

    clips = [(label, *_read(p)) for label, p in panels]
    fps = clips[0][1]
    height = max(f[0].shape[0] for _, _, f in clips)
    width = max(f[0].shape[1] for _, _, f in clips)
    n = max(len(f) for _, _, f in clips)
    size = (width * len(clips), height + _BAR)
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    writer = imageio_ffmpeg.write_frames(str(tmp), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=2, quality=None,
                                         output_params=["-crf", "22", "-preset", "veryfast", "-movflags", "+faststart"])  # fmt: skip
    writer.send(None)
    try:
        for k in range(n):
            row = [_titled(f[min(k, len(f) - 1)], label, height, width) for label, _, f in clips]
            writer.send(np.ascontiguousarray(np.hstack(row)))
    finally:
        writer.close()
    tmp.replace(path)
    return path
