"""Experiment ``table1``: the paper's Table 1 and Figures 8-10 on the classic 20x20 map.

20 seeded runs (``--runs``) each of the classic ACO, "Simulation 1" and IACO, plus A* (grid optimum) and the
any-angle optimum, from the top-left cell (0, 0) to the bottom-right cell (19, 19) of
:func:`iaco_dwa.benchmarks.classic_20x20`. Run ``k`` of every colony uses seed ``--seed + k``.

Outputs in ``--out`` (default ``runs/table1``): ``table1.md`` (our table beside the paper's), ``table1.csv``
(one row per algorithm, full precision) and ``table1.png`` (best path of each on the map, and the
best-so-far length per iteration of each colony's best run).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from experiments.io import check_writable, write_figure, write_text
from experiments.registry import register
from experiments.tables import Column, to_csv, to_markdown, to_terminal
from iaco_dwa.aco import ACOParams
from iaco_dwa.benchmarks import CLASSIC_GOAL, CLASSIC_START, classic_20x20
from iaco_dwa.errors import ParameterError
from iaco_dwa.plan import PlanResult, get_planner

__all__ = ["PAPER_TABLE1", "Table1", "run", "run_table1"]

COLONIES: tuple[tuple[str, str], ...] = (
    ("aco", "ACO"),
    ("sim1", "Simulation 1"),
    ("iaco", "IACO"),
    ("iaco", "IACO (mu: x-axis)"),
)
#: Parameters of a row other than its planner's defaults. Simulation 1 and IACO read Eq (1)'s angle factor as
#: the alignment of j -> T with S -> T (Figure 2's ideal line L_ST, ``mu_mode="line"``): the reading that
#: reproduces the paper's claim of identical results in every run (issue 14: all 20 IACO runs give one path,
#: 0.96 % above the any-angle optimum; as printed, with the angle to the x-axis, they spread from 37.32 to
#: 38.25 m). "IACO (mu: x-axis)" keeps Eq (1) as printed.
ROW_PARAMS: dict[str, ACOParams] = {
    "Simulation 1": ACOParams.simulation1(mu_mode="line"),
    "IACO": ACOParams.iaco(mu_mode="line"),
    "IACO (mu: x-axis)": ACOParams.iaco(mu_mode="x_axis"),
}

#: The paper's Table 1 (its own 20x20 map, not this one): best, worst, mean of length [m], turns, iterations.
PAPER_TABLE1: dict[str, tuple[float, ...]] = {
    "ACO": (30.6274, 34.0416, 32.0671, 7, 15, 11.08, 22, 41, 31),
    "Reference [23]": (29.2132, 31.2132, 30.1672, 6, 12, 8.91, 16, 24, 22),
    "Simulation 1": (29.2132, 30.0416, 29.6182, 6, 10, 7.85, 8, 18, 14),
    "ISSA": (28.3836, 28.9780, 28.6116, 5, 9, 7.13, 20, 49, 28),
    "IACO": (28.1854, 28.1854, 28.1854, 4, 4, 4.00, 8, 17, 13),
}

COLUMNS = [
    Column("algorithm", "algorithm"),
    Column("runs", "runs"),
    Column("len_best", "length best [m]", ".4f"),
    Column("len_worst", "worst", ".4f"),
    Column("len_mean", "mean", ".4f"),
    Column("turns_best", "turns best"),
    Column("turns_worst", "worst"),
    Column("turns_mean", "mean", ".2f"),
    Column("it_best", "iterations best"),
    Column("it_worst", "worst"),
    Column("it_mean", "mean", ".2f"),
    Column("grid_opt", "grid = A*"),
    Column("time_mean", "time mean [s]", ".4f"),
]


@dataclass(frozen=True, eq=False)
class Table1:
    """The runs behind the table.

    Attributes:
        results: Algorithm label -> its results (one per seeded run; one for A* and any-angle).
        rows: One summary row per algorithm (keys of :data:`COLUMNS`).
    """

    results: dict[str, list[PlanResult]]
    rows: list[dict[str, object]]


def _summary(label: str, rs: list[PlanResult], grid_opt: float) -> dict[str, object]:
    ok = [r for r in rs if r.success]
    lens = np.array([r.length for r in ok])
    turns = np.array([r.turns for r in ok])
    its = np.array([r.iterations for r in ok])
    times = np.array([r.runtime_s for r in rs])
    row: dict[str, object] = {"algorithm": label, "runs": len(rs)}
    if ok:
        row.update(
            len_best=float(lens.min()),
            len_worst=float(lens.max()),
            len_mean=float(lens.mean()),
            turns_best=int(turns.min()),
            turns_worst=int(turns.max()),
            turns_mean=float(turns.mean()),
            it_best=int(its.min()),
            it_worst=int(its.max()),
            it_mean=float(its.mean()),
        )
        if label != "any-angle optimum":  # its cells are polyline vertices, not a grid path
            row["grid_opt"] = f"{sum(abs(r.grid_length - grid_opt) <= 1e-6 for r in ok)}/{len(rs)}"
    row["time_mean"] = float(times.mean())
    return row


def run_table1(runs: int = 20, seed: int = 0, progress: bool = True) -> Table1:
    """Run every planner on the classic map (the computation behind ``iaco-dwa experiment table1``)."""
    if runs < 1:
        raise ParameterError(f"--runs must be >= 1, got {runs}")
    grid = classic_20x20()
    results: dict[str, list[PlanResult]] = {}
    astar = get_planner("astar")(grid, CLASSIC_START, CLASSIC_GOAL)
    with tqdm(total=runs * len(COLONIES) + 1, desc="table1", unit="run", disable=not progress) as bar:
        for name, label in COLONIES:
            planner = get_planner(name)
            params = ROW_PARAMS.get(label)
            planner(grid, CLASSIC_START, CLASSIC_GOAL, params, rng=seed)  # compile/warm up: not timed
            results[label] = []
            for k in range(runs):
                results[label].append(planner(grid, CLASSIC_START, CLASSIC_GOAL, params, rng=seed + k))
                bar.update()
        results["A*"] = [astar]
        results["any-angle optimum"] = [get_planner("anyangle")(grid, CLASSIC_START, CLASSIC_GOAL)]
        bar.update()
    rows = [_summary(label, rs, astar.grid_length) for label, rs in results.items()]
    return Table1(results, rows)


def _markdown(t: Table1, runs: int, seed: int) -> str:
    paper_cols = [
        Column("algorithm", "algorithm"),
        *(
            Column(k, h, f)
            for k, h, f in (
                ("a", "length best [m]", ".4f"),
                ("b", "worst", ".4f"),
                ("c", "mean", ".4f"),
                ("d", "turns best", "g"),
                ("e", "worst", "g"),
                ("f", "mean", ".2f"),
                ("g", "iterations best", "g"),
                ("h", "worst", "g"),
                ("i", "mean", "g"),
            )
        ),
    ]
    paper_rows = [{"algorithm": k, **dict(zip("abcdefghi", v, strict=True))} for k, v in PAPER_TABLE1.items()]
    return "\n".join(
        [
            "# Table 1: ACO, Simulation 1 and IACO on the classic 20x20 map",
            "",
            f"Classic 20x20 ACO map (1 m cells), start cell (0, 0), goal cell (19, 19); {runs} runs per colony, "
            f"seeds {seed}..{seed + runs - 1}; 50 ants, 100 iterations, alpha 1, beta 7, rho 0.3, Q 1. "
            "Length: of the returned polyline (the optimised one for IACO, the grid path otherwise). "
            "Turns: heading changes along it. Iterations: first iteration at which the best-so-far length "
            "reached its final value. `grid = A*`: runs whose grid path is as short as A*'s. Time: per run, "
            "after one untimed warm-up run (numba compilation). Readings of the paper where it is silent "
            "(eta = 1/distance to the goal, pheromone bounds, dead ends) are listed in `iaco_dwa/aco.py`; "
            "Simulation 1 and IACO share their colony runs (same seeds), so their iterations agree. Simulation 1 "
            "and IACO read Eq (1)'s mu as the alignment of the move with the ideal line S-T of Figure 2 "
            '(`ACOParams.mu_mode = "line"`), the reading that reproduces the paper\'s identical results in '
            "every run; the row `IACO (mu: x-axis)` reads it as printed, as the angle to the x-axis.",
            "",
            "## Ours",
            "",
            to_markdown(t.rows, COLUMNS),
            "## The paper's Table 1",
            "",
            "The paper's values, for comparison only: its 20x20 map is not this one. Its ACO reaches 30.6274 m, "
            "below the 8-connected optimum of this map (37.8995 m without, 34.3848 m with corner cutting; see "
            "`shared/benchmarks/README.md`), so the absolute numbers cannot match; compare the ordering and "
            "the relative gains.",
            "",
            to_markdown(paper_rows, paper_cols),
        ]
    )


def _figure(t: Table1) -> object:
    from experiments.plots import draw_grid, draw_path, new_axes

    grid = classic_20x20()
    fig, axes = new_axes(ncols=2, size=6.0)
    ax, ax2 = axes[0, 0], axes[0, 1]
    draw_grid(ax, grid)
    styles = {
        "ACO": dict(color="tab:red", lw=1.6),
        "Simulation 1": dict(color="tab:orange", lw=1.6),
        "IACO": dict(color="tab:blue", lw=2.4),
        "A*": dict(color="0.3", lw=1.0, ls=":"),
        "any-angle optimum": dict(color="tab:green", lw=1.2, ls="--"),
    }
    for label, rs in t.results.items():
        ok = [r for r in rs if r.success]
        if not ok:
            continue
        best = min(ok, key=lambda r: r.length)
        draw_path(ax, best.waypoints, label=f"{label} ({best.length:.2f} m)", **styles.get(label, {}))
        if label in ("ACO", "Simulation 1", "IACO"):
            curve = best.best_per_iteration
            x = np.arange(1, curve.size + 1)
            y = np.where(np.isfinite(curve), curve, np.nan)
            ax2.step(x, y, where="post", label=label, color=styles[label]["color"])
    s = grid.cell_to_world((0, 0))
    g = grid.cell_to_world((19, 19))
    ax.plot(*s, "o", color="k", ms=6)
    ax.plot(*g, "*", color="k", ms=10)
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title("Best path of each algorithm (Figures 8-9)")
    ax2.set_xlabel("iteration")
    ax2.set_ylabel("best-so-far grid path length [m]")
    ax2.set_title("Convergence of each colony's best run (Figure 10)")
    ax2.grid(True, alpha=0.3)
    ax2.legend()
    return fig


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=20, help="seeded runs per colony (default 20)")


@register(
    "table1", "Table 1 and Figures 8-10: ACO, Simulation 1, IACO, A*, any-angle on the classic map", _add_args
)
def run(args: argparse.Namespace) -> int:
    """Run the experiment and write ``table1.md``, ``table1.csv`` and ``table1.png`` into ``--out``."""
    out = Path(args.out) if getattr(args, "out", None) is not None else Path("runs/table1")
    runs = int(getattr(args, "runs", 20))
    seed = int(getattr(args, "seed", 0))
    force = bool(getattr(args, "force", False))
    if runs < 1:
        raise ParameterError(f"--runs must be >= 1, got {runs}")
    paths = {ext: out / f"table1.{ext}" for ext in ("md", "csv", "png")}
    for p in paths.values():
        check_writable(p, force)
    t = run_table1(runs=runs, seed=seed)
    print(to_terminal(t.rows, COLUMNS, title=f"Table 1 on the classic 20x20 map ({runs} runs per colony)"))
    write_text(paths["md"], _markdown(t, runs, seed))
    write_text(paths["csv"], to_csv(t.rows, COLUMNS))
    write_figure(paths["png"], _figure(t))
    print(f"wrote {paths['md']}, {paths['csv']}, {paths['png']}")
    return 0
