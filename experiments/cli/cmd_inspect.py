"""``iaco-dwa inspect FILE.mcap``: what an episode log holds, a plot of the run, recovery of a cut file.

* ``iaco-dwa inspect FILE.mcap``: topics (schema, messages, rate), duration, the episode metadata, the
  outcome and metrics of the driven path, the events, as aligned tables.
* ``--plot OUT.png``: the map (last ``/map``), the planned path (last ``/plan/global``), the sub-goals and the
  driven path (``/robot/pose``).
* ``--recover [OUT.mcap]``: for a log whose episode was killed (no summary, cut mid-chunk): copy everything
  readable into a new, finished file (default ``FILE.recovered.mcap``), report what was saved, then inspect
  (and plot) the recovered file. An existing output is kept unless ``--force``. When the episode writing
  FILE.mcap was killed, what it wrote is in ``.FILE.partial.mcap`` beside it (the earlier FILE.mcap, if any,
  is untouched): ``--recover`` reads that file.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from experiments.io import check_outputs, write_figure
from experiments.tables import Column, to_terminal

if TYPE_CHECKING:
    import numpy as np

    from sim.log import LogData

__all__ = ["driven_metrics", "recovered_path", "register", "render_report"]

_DEFAULT = "<FILE.recovered.mcap>"
_MAX_EVENTS = 20


def register(sub: Any) -> None:
    p = sub.add_parser(
        "inspect",
        help="show what an episode log (MCAP) holds; plot it; recover a cut one",
        description="Show what an episode log holds (topics, outcome, metrics, events), plot the run, "
        "or recover a log whose episode was killed.",
    )
    # optional so that `inspect --recover FILE.mcap` (the output name omitted) also works, see run()
    p.add_argument(
        "file", type=Path, nargs="?", metavar="FILE.mcap", help="an episode log written by iaco-dwa run"
    )
    p.add_argument(
        "--plot", type=Path, metavar="OUT.png", help="draw the map, the planned and the driven path"
    )
    p.add_argument(
        "--recover",
        nargs="?",
        const=_DEFAULT,
        default=None,
        metavar="OUT.mcap",
        help="write what a cut/unfinished log still holds to OUT.mcap (default FILE.recovered.mcap)",
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.set_defaults(func=run)


def recovered_path(src: Path) -> Path:
    """The default output of ``--recover``: ``run.mcap`` -> ``run.recovered.mcap``."""
    stem = src.name[: -len(".mcap")] if src.name.endswith(".mcap") else src.name
    return src.with_name(f"{stem}.recovered.mcap")


def driven_metrics(log: LogData) -> dict[str, object]:
    """Metrics of the driven path from the logged poses (world frame).

    Returns:
        ``pose samples``, ``driven length [m]`` (sum of the straight steps between samples), ``net
        displacement [m]``, ``mean |v| [m/s]``, ``max |v| [m/s]``, ``max |w| [rad/s]``, ``total |heading change|
        [rad]`` (sum of the wrapped yaw steps).
    """
    import numpy as np

    p = log.poses
    if len(p) == 0:
        return {"pose samples": 0}
    steps = np.diff(p[:, 1:3], axis=0)
    dyaw = (np.diff(p[:, 3]) + math.pi) % (2 * math.pi) - math.pi
    return {
        "pose samples": len(p),
        "driven length [m]": float(np.hypot(steps[:, 0], steps[:, 1]).sum()),
        "net displacement [m]": float(np.hypot(*(p[-1, 1:3] - p[0, 1:3]))),
        "mean |v| [m/s]": float(np.abs(p[:, 4]).mean()),
        "max |v| [m/s]": float(np.abs(p[:, 4]).max()),
        "max |w| [rad/s]": float(np.abs(p[:, 5]).max()),
        "total |heading change| [rad]": float(np.abs(dyaw).sum()),
    }


def _kv(d: dict[str, object], title: str, width: int = 100) -> str:
    """Key/value table; values longer than ``width`` characters are cut (the log keeps them whole)."""

    def cut(v: object) -> object:
        return v if not isinstance(v, str) or len(v) <= width else v[: width - 1] + "…"

    rows = [{"key": k, "value": cut(v)} for k, v in d.items()]
    return to_terminal(rows, [Column("key", ""), Column("value", "", ".4g")], title=title)


def render_report(log: LogData) -> str:
    """The text ``iaco-dwa inspect`` prints for one log."""
    out = [
        f"{log.path}: {sum(log.topics.values())} messages on {len(log.topics)} topics, "
        f"{log.duration:.3f} s simulated ({log.start:.3f} .. {log.end:.3f} s)"
    ]
    if log.recovery is not None:
        out.append(f"recovered from {log.recovery.get('source', '?')} ({log.recovery.get('stopped', '?')})")
    rate = log.duration if log.duration > 0 else math.nan
    rows = [
        {
            "topic": t,
            "schema": log.schemas.get(t, ""),
            "messages": n,
            "rate": n / rate if rate == rate else None,
        }
        for t, n in sorted(log.topics.items())
    ]
    cols = [Column("topic"), Column("schema"), Column("messages"), Column("rate", "rate [Hz]", ".2f")]
    out += ["", to_terminal(rows, cols, title="topics")]
    if log.metadata:
        out += ["", _kv(dict(log.metadata), "episode")]
    if log.outcome is None:
        out += ["", "outcome: none (the episode never closed its log)"]
    else:
        out += ["", _kv(log.outcome, "outcome")]
    out += ["", _kv(driven_metrics(log), "metrics (from the logged poses)")]
    if log.events:
        ev = [{"t": e.t, "level": e.level, "name": e.name, "text": e.text} for e in log.events[:_MAX_EVENTS]]
        cols = [Column("t", "t [s]", ".3f"), Column("level"), Column("name"), Column("text")]
        out += ["", to_terminal(ev, cols, title="events")]
        if len(log.events) > _MAX_EVENTS:
            out.append(f"... and {len(log.events) - _MAX_EVENTS} more events")
    return "\n".join(out)


def _inside(xy: np.ndarray, extent: tuple[float, float, float, float]) -> bool:
    x0, x1, y0, y1 = extent
    return bool(((xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)).all())


def plot_log(log: LogData, out: Path, force: bool) -> Path:
    """Draw the map, the planned path, the sub-goals and the driven path into a PNG (atomic write)."""
    import numpy as np

    from experiments.plots import draw_grid, draw_path, new_axes

    fig, axes = new_axes()
    ax = axes[0][0]
    grid = log.grid()
    if grid is not None:
        draw_grid(ax, grid)
    planned = log.path_xy("/plan/global")
    if planned is not None and len(planned):
        draw_path(ax, planned, label="planned path", color="tab:blue", linewidth=2)
    sub = log.last("/plan/subgoals")
    if sub is not None:
        pts = np.array([(s.pose.position.x, s.pose.position.y) for e in sub.entities for s in e.spheres])
        if len(pts):
            ax.plot(pts[:, 0], pts[:, 1], "o", color="tab:orange", markersize=5, label="sub-goals")
    if len(log.poses):
        draw_path(ax, log.poses[:, 1:3], label="driven path", color="tab:red", linewidth=1.5)
        ax.plot(*log.poses[0, 1:3], "s", color="tab:green", label="start")
        ax.plot(*log.poses[-1, 1:3], "*", color="tab:red", markersize=10, label="end")
    # the map's extent, widened to anything drawn outside it (a robot that left the map stays visible)
    drawn = [a for a in (planned, log.poses[:, 1:3]) if a is not None and len(a)]
    if grid is not None:
        x0, x1, y0, y1 = grid.extent
        drawn.append(np.array([[x0, y0], [x1, y1]]))
    if drawn:
        allxy = np.concatenate(drawn)
        lo, hi = allxy.min(axis=0), allxy.max(axis=0)
        pad = (
            0.02 * max(float((hi - lo).max()), 1.0)
            if grid is None or not _inside(allxy, grid.extent)
            else 0.0
        )
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    status = (log.outcome or {}).get("status", "no outcome")
    ax.set_title(f"{log.path.name}: {status}")
    ax.legend(loc="best", fontsize="small")
    return write_figure(out, fig, force=force)


def run(args: argparse.Namespace) -> int:
    from sim.log import LogError, read_log, recover

    if args.file is None:
        if args.recover in (None, _DEFAULT):
            raise LogError(
                "no log file given: iaco-dwa inspect FILE.mcap [--plot OUT.png] [--recover [OUT.mcap]]"
            )
        args.file, args.recover = Path(args.recover), _DEFAULT  # `inspect --recover FILE.mcap`
    src: Path = args.file
    out = None
    if args.recover is not None:
        out = recovered_path(src) if args.recover == _DEFAULT else Path(args.recover)
    check_outputs({"--plot": args.plot, "--recover": out}, args.force, inputs={"FILE.mcap": src})
    plot_out = args.plot
    if out is not None:
        rep = recover(src, out)
        state = "a finished file" if rep.complete else f"cut at byte {rep.bytes_read} of {rep.bytes_total}"
        print(
            f"recovered {rep.messages} messages from {rep.source} ({state}; stopped: {rep.stopped}) into {out}"
        )
        src = out
        print()
    log = read_log(src)
    print(render_report(log))
    if plot_out is not None:
        plot_log(log, plot_out, force=args.force)
        print(f"\nplot: {plot_out}")
    return 0
