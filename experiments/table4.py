"""Experiment ``table4``: DWA with Table 2's fixed weights against IDWA1 and IDWA (paper 4.2, Table 4, Figs 11-13).

Set-up (Table 3): start (0, 0) facing north (+y, as in the MATLAB DWA demo the paper's parameters come from),
target (8, 8), reached within 0.5 m, the kinematic limits of Table 3 (the :class:`~iaco_dwa.dwa.DWAParams`
defaults), robot radius 0.175 m, 10 Hz control in the kinematic unicycle simulator.

The obstacle field is ours (the paper's is only drawn in Figure 11): ten pillars of radius 0.3 m, see
:data:`PILLARS`. Three pairs form gates on and beside the diagonal from start to target; the last three
surround the target, which sits 0.6 m from the nearest pillar's surface (the paper's "obstacles near the target
point"). The straight line to the target is blocked by the pillars at (1.5, 1.5), (4, 4) and (6.4, 6.4).

Weights: Table 2's values are used as given. The paper does not say what ``delta`` in Eq (9) is; we read it as
the classic normalisation of the MATLAB DWA code that Table 3's parameters come from: each critic's raw score
divided by its sum over the admissible candidates. Then only the ratios of alpha, beta, gamma matter (scaling
all three picks the same command), so the small absolute values of Table 2 are harmless, but each normalised
term varies only by its relative spread over the window, so a weight ratio of 2 (Case1) or 3 (Case2) is a
strong preference.

What the fixed weights do in this field (see the figures): Case1 (heading-heavy) drives into the gap between
the pillars at (5.4, 4.6) and (4.6, 5.4), creeps along a pillar at zero clearance and stalls (timeout); Case2
(clearance- and speed-heavy) keeps away from the pillars around the target and circles it before it gets in;
Case3 reaches it. Our DWA rejects every candidate that would touch an obstacle, so no run can collide here:
the paper's "unsafe" shows here as zero minimum clearance or a timeout.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments.io import check_writable, write_figure, write_text
from experiments.registry import register
from experiments.tables import Column, to_csv, to_markdown, to_terminal
from iaco_dwa.dwa import IDWA, DWAParams, DWAWeights, Obstacles, RobotState
from iaco_dwa.unicycle import UnicycleTrace, simulate
from iaco_dwa.worlds import TABLE4_GOAL, TABLE4_PILLAR_RADIUS, TABLE4_PILLARS, TABLE4_START

__all__ = [
    "GOAL",
    "PAPER_TABLE4",
    "PILLARS",
    "PILLAR_RADIUS",
    "START",
    "TABLE2",
    "Table4Row",
    "controllers",
    "run_all",
    "table4_obstacles",
]

START = RobotState(*TABLE4_START, 0.0, 0.0)
GOAL = TABLE4_GOAL
GOAL_TOLERANCE = 0.5  # [m]
MAX_TIME = 120.0  # [s]
PILLAR_RADIUS = TABLE4_PILLAR_RADIUS  # [m]
PILLARS = TABLE4_PILLARS  # [m]
#: Table 2: (alpha, beta, gamma) of the DWA cases.
TABLE2: dict[str, DWAWeights] = {
    "DWA Case1": DWAWeights(0.2, 0.1, 0.1),
    "DWA Case2": DWAWeights(0.1, 0.3, 0.3),
    "DWA Case3": DWAWeights(0.1, 0.1, 0.1),
}
#: Table 4 of the paper: path length [m] (None where it prints "-") and its "safety" column.
PAPER_TABLE4: dict[str, tuple[float | None, bool]] = {
    "DWA Case1": (None, False),
    "DWA Case2": (None, True),
    "DWA Case3": (11.7440, False),
    "IDWA1": (11.6330, True),
    "IDWA": (11.6320, True),
}


def table4_obstacles() -> Obstacles:
    """The pillars of our field as obstacle discs."""
    return Obstacles.from_points(np.array(PILLARS), radius=PILLAR_RADIUS)


def controllers(params: DWAParams | None = None) -> dict[str, IDWA]:
    """The five rows of Table 4, by name."""
    p = params or DWAParams()
    out = {name: IDWA.dwa(w, p) for name, w in TABLE2.items()}
    out["IDWA1"] = IDWA.idwa1(p)
    out["IDWA"] = IDWA(p)
    return out


@dataclass(frozen=True)
class Table4Row:
    """One row: a controller's run."""

    name: str
    trace: UnicycleTrace

    def as_row(self) -> dict[str, object]:
        paper_len, paper_safe = PAPER_TABLE4[self.name]
        t = self.trace
        return {
            "method": self.name,
            "path_m": t.path_length,
            "reached": t.reached,
            "collision": t.collision,
            "min_clearance_m": t.min_clearance,
            "time_s": t.time,
            "outcome": t.outcome,
            "paper_path_m": paper_len,
            "paper_safety": paper_safe,
        }


def run_all(params: DWAParams | None = None, max_time: float = MAX_TIME) -> list[Table4Row]:
    """Simulate every row of Table 4 in our field."""
    obs = table4_obstacles()
    return [
        Table4Row(name, simulate(ctl, START, GOAL, obs, goal_tolerance=GOAL_TOLERANCE, max_time=max_time))
        for name, ctl in controllers(params).items()
    ]


COLUMNS = [
    Column("method", "method"),
    Column("path_m", "path [m]", ".3f"),
    Column("reached", "reached"),
    Column("collision", "collision"),
    Column("min_clearance_m", "min clearance [m]", ".3f"),
    Column("time_s", "time [s]", ".1f"),
    Column("outcome", "outcome"),
    Column("paper_path_m", "paper path [m]", ".4f"),
    Column("paper_safety", "paper safety"),
]


def _figures(rows: list[Table4Row]) -> dict[str, object]:
    from experiments.plots import new_axes, plt

    figs: dict[str, object] = {}
    fig, axes = new_axes(1, 1, size=6.5)
    ax = axes[0, 0]
    for cx, cy in PILLARS:
        ax.add_patch(plt.Circle((cx, cy), PILLAR_RADIUS, color="0.35"))
    for r in rows:
        xy = r.trace.states[:, :2]
        ax.plot(
            xy[:, 0], xy[:, 1], label=f"{r.name} ({r.trace.outcome})", lw=1.6 if "IDWA" in r.name else 1.0
        )
    ax.plot(*START.as_array()[:2], "ko")
    ax.add_patch(plt.Circle(GOAL, GOAL_TOLERANCE, fill=False, ls="--", color="k"))
    ax.plot(*GOAL, "k*", ms=12)
    ax.set_aspect("equal")
    ax.set_xlim(-1, 10)
    ax.set_ylim(-1, 10)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Figure 11: paths of DWA (Table 2) and IDWA in our field")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    figs["fig11_paths.png"] = fig

    fig, axes = new_axes(1, 2, size=4.0)
    for ax, name in zip(axes[:, 0], ("IDWA", "IDWA1"), strict=True):
        t = next(r.trace for r in rows if r.name == name)
        tt = t.times[:-1]
        for k, lab in enumerate(("alpha", "beta", "gamma")):
            ax.plot(tt, t.weights[:, k], label=lab)
        ax.plot(tt, t.fuzzy_c, "k:", label="c (F3)")
        ax.set_ylabel("weight [-]")
        ax.set_title(f"Figure 12: fuzzy weights of {name}")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    axes[1, 0].set_xlabel("time [s]")
    fig.set_size_inches(8, 6)
    fig.tight_layout()
    figs["fig12_weights.png"] = fig

    fig, axes = new_axes(1, 2, size=4.0)
    for r in rows:
        tt = r.trace.times[:-1]
        axes[0, 0].plot(tt, r.trace.commands[:, 0], label=r.name)
        axes[1, 0].plot(tt, np.degrees(r.trace.commands[:, 1]), label=r.name)
    axes[0, 0].set_ylabel("v [m/s]")
    axes[1, 0].set_ylabel("w [deg/s]")
    axes[1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title("Figure 13: (a) linear and (b) angular velocity")
    for ax in axes[:, 0]:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.set_size_inches(8, 6)
    fig.tight_layout()
    figs["fig13_velocities.png"] = fig
    return figs


FILES = ("table4.md", "table4.csv", "fig11_paths.png", "fig12_weights.png", "fig13_velocities.png")


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--max-time", type=float, default=MAX_TIME, help=f"timeout per run [s] (default {MAX_TIME:g})"
    )


@register(
    "table4", "Table 4: DWA (Table 2 weights) vs IDWA1 and IDWA in a pillar field, Figures 11-13", _add_args
)
def run(args: argparse.Namespace) -> int:
    out = Path(args.out) if args.out is not None else Path("runs/table4")
    for f in FILES:  # refuse before any work is done
        check_writable(out / f, force=args.force)
    rows = run_all(max_time=float(getattr(args, "max_time", MAX_TIME)))
    table = [r.as_row() for r in rows]
    print(to_terminal(table, COLUMNS, title="Table 4 (ours beside the paper's)"))
    md = [
        "# Table 4: DWA and IDWA in our pillar field",
        "",
        f"Start ({START.x:g}, {START.y:g}) facing +y, target {GOAL}, reached within {GOAL_TOLERANCE} m, "
        "Table 3 limits, robot radius 0.175 m, pillars of radius 0.3 m (see `experiments/table4.py`). "
        "`paper` columns: the paper's Table 4 (its field differs: only drawn in its Figure 11).",
        "",
        to_markdown(table, COLUMNS),
        "Reading of the paper: `delta` of Eq (9) = each critic divided by its sum over the admissible candidates "
        "(only weight ratios matter); Dist = smallest clearance along the continuous arc, capped at 1 m; "
        "candidates whose arc touches an obstacle are rejected, so collisions cannot occur and the paper's "
        "'unsafe' appears as zero minimum clearance or a timeout. Fuzzy rules: `docs/fuzzy_rules.md`.",
        "",
        "Figures: `fig11_paths.png` (paths), `fig12_weights.png` (fuzzy weights over time), "
        "`fig13_velocities.png` (v and w over time).",
        "",
    ]
    write_text(out / "table4.md", "\n".join(md), force=True)
    write_text(out / "table4.csv", to_csv(table, COLUMNS), force=True)
    for name, fig in _figures(rows).items():
        write_figure(out / name, fig, force=True)
    print(f"wrote {', '.join(FILES)} to {out}")
    return 0
