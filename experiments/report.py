"""``iaco-dwa report``: the paper's Tables 1, 4, 5 and 6 reproduced, ours beside the paper's, in one page.

Runs the four experiments (or, with ``--reuse``, reads the results already in ``runs/``), copies their
figures next to the page and writes ``docs/results.md``: for every table our numbers, the paper's, and a
plain statement of where they differ and why. The statements are computed from the numbers, not written
by hand, so they stay true when the code changes.
"""

from __future__ import annotations

import argparse
import csv
import shutil
from pathlib import Path
from typing import Any

from experiments import registry
from experiments.io import check_writable, ensure_dir, write_text

__all__ = ["register", "run"]

TABLES = ("table1", "table4", "table5", "table6")
FIGURES = {
    "table1": ("table1.png",),
    "table4": ("fig11_paths.png", "fig12_weights.png", "fig13_velocities.png"),
    "table5": ("table5.png",),
    "table6": ("table6.png",),
}


def register(sub: Any) -> None:
    p = sub.add_parser("report", help="reproduce Tables 1, 4, 5, 6 and write docs/results.md")
    p.add_argument(
        "--out", type=Path, default=Path("docs/results.md"), help="the page (default docs/results.md)"
    )
    p.add_argument(
        "--runs", type=Path, default=Path("runs"), help="where the experiments write (default runs/)"
    )
    p.add_argument(
        "--reuse", action="store_true", help="read results already in --runs instead of re-running"
    )
    p.add_argument("--force", action="store_true", help="overwrite the page and earlier results")
    p.set_defaults(func=run)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _f(x: str | None) -> float:
    try:
        return float(x) if x not in (None, "") else float("nan")
    except ValueError:
        return float("nan")


def _pct(a: float, b: float) -> str:
    """How much shorter ``a`` is than ``b``, in percent."""
    return f"{100.0 * (b - a) / b:.1f}%"


def _table1_notes(rows: list[dict[str, str]]) -> list[str]:
    by = {r["algorithm"]: r for r in rows}
    aco, sim1, iaco = by["ACO"], by["Simulation 1"], by["IACO"]
    printed = by.get("IACO (mu: x-axis)")
    astar, opt = _f(by["A*"]["len_best"]), _f(by["any-angle optimum"]["len_best"])
    notes = [
        f"- IACO's mean length is {_f(iaco['len_mean']):.4f} m against ACO's {_f(aco['len_mean']):.4f} m "
        f"({_pct(_f(iaco['len_mean']), _f(aco['len_mean']))} shorter; the paper: 28.1854 against 32.0671 m, "
        "12.1% on means, 8.0% on bests). Its mean turns: "
        f"{_f(iaco['turns_mean']):.2f} against {_f(aco['turns_mean']):.2f} (the paper: 4.00 against 11.08).",
        f"- Simulation 1 (no path optimisation) averages {_f(sim1['len_mean']):.4f} m, "
        + (
            "longer than ACO here: with beta = 7 and q0 near 1 early, the angle heuristic and the greedy "
            "transition lock the colony onto one route, which on this map is not the shortest grid path. "
            if _f(sim1["len_mean"]) > _f(aco["len_mean"])
            else "shorter than ACO, as in the paper. "
        )
        + f"Grid paths equal to the A* optimum ({astar:.4f} m): ACO {aco['grid_opt']}, Simulation 1 "
        f"{sim1['grid_opt']}, IACO {iaco['grid_opt']}.",
        f"- The any-angle optimum of this map for the robot's radius is {opt:.4f} m; IACO's best is "
        f"{_f(iaco['len_best']):.4f} m, {100 * (_f(iaco['len_best']) / opt - 1):.2f}% above it, its worst "
        f"{100 * (_f(iaco['len_worst']) / opt - 1):.2f}% above.",
    ]
    if printed is not None:
        notes.append(
            f"- Simulation 1 and IACO read Eq (1)'s mu as the alignment with the start-goal line (Figure 2). Read as "
            f"printed, as the angle to the x-axis, IACO gives {_f(printed['len_mean']):.4f} m on average (best "
            f"{_f(printed['len_best']):.4f} m, worst {_f(printed['len_worst']):.4f} m, "
            f"{100 * (_f(printed['len_worst']) / opt - 1):.2f}% above the optimum) with "
            f"{_f(printed['turns_mean']):.2f} turns: its runs differ, where the paper's IACO gives one result in "
            "every run."
        )
    notes.append(
        "- The paper's lengths are below this map's 8-connected optimum (37.8995 m without corner cutting): its "
        "20x20 map is another one, drawn only in its figures. Compare orderings and ratios, not metres."
    )
    return notes


def _table4_notes(rows: list[dict[str, str]]) -> list[str]:
    by = {r["method"]: r for r in rows}
    out = []
    for name, r in by.items():
        clear = _f(r["min_clearance_m"])
        out.append(
            f"- {name}: {r['outcome']}, path {_f(r['path_m']):.3f} m, minimum clearance {clear:.3f} m, "
            f"{_f(r['time_s']):.1f} s."
        )
    i1, i = by.get("IDWA1"), by.get("IDWA")
    if i1 and i:
        shorter = _f(i["path_m"]) < _f(i1["path_m"])
        out.append(
            f"- With the angular correction (Eq 10) the path is {'shorter' if shorter else 'longer'} than without "
            f"({_f(i['path_m']):.3f} against {_f(i1['path_m']):.3f} m); the paper has it 0.001 m shorter "
            "(11.632 against 11.633 m)."
        )
    out.append(
        "- Our DWA rejects every trajectory that would touch an obstacle, so a fixed-weight case cannot collide "
        "as the paper's Case1 does; it shows its weakness as a stall (timeout) at zero clearance or a long "
        "detour instead. The obstacle field is ours (the paper only draws its own)."
    )
    return out


def _table56_notes(rows: list[dict[str, str]], paper_len: float, paper_turns: int) -> list[str]:
    by = {r["planner"]: r for r in rows}
    out = []
    for name, r in by.items():
        out.append(
            f"- {name}: {r['outcome']}, driven {_f(r['path_length_m']):.3f} m, {r['turns']} turns, "
            f"max |dw/dt| {_f(r['max_angular_acceleration']):.2f} rad/s^2, minimum clearance "
            f"{_f(r['min_clearance_m']):.3f} m, {r['collisions']} collision ticks, {_f(r['time_s']):.1f} s."
        )
    ours = by.get("iaco-dwa")
    if ours is not None:
        out.append(
            f"- The paper's IACO-DWA: {paper_len} m with {paper_turns} turns on its own map; ours drives "
            f"{_f(ours['path_length_m']):.3f} m on our map. The paper counts turns of its planned polyline; we "
            "count heading changes of more than 10 degrees along the driven path, which a smooth DWA path has few of."
        )
    return out


def run(args: argparse.Namespace) -> int:
    page = check_writable(args.out, force=args.force)
    fig_dir = ensure_dir(page.parent / "results")
    for name in TABLES:
        out = args.runs / name
        if not (args.reuse and (out / f"{name}.csv").is_file()):
            ns = argparse.Namespace(out=out, seed=0, force=True, runs=20, max_time=120.0)
            code = registry.get(name).run(ns)
            if code != 0:
                return code
    parts = [
        "# Results: the paper's tables, reproduced\n",
        "Written by `iaco-dwa report` from the experiments' own output (`runs/table*/`); re-run it after any "
        "change. Tables 1 and 4 are the paper's MATLAB-style simulations (grid planner; kinematic unicycle); "
        "Tables 5 and 6 are driven closed-loop by the simulated QBot 2e in MuJoCo. Our maps and carton layout "
        "are our own: the paper's exist only in its figures.\n",
    ]
    titles = {
        "table1": "Table 1: ACO, Simulation 1 and IACO (section 4.1)",
        "table4": "Table 4: DWA with fixed weights against IDWA1 and IDWA (section 4.2)",
        "table5": "Table 5: IACO-DWA on the 20x20 map (section 4.3)",
        "table6": "Table 6: IACO-DWA in the carton room (section 5)",
    }
    for name in TABLES:
        src = args.runs / name
        md = (src / f"{name}.md").read_text(encoding="utf-8")
        body = md.split("\n", 1)[1] if md.startswith("#") else md
        body = body.replace("\n## ", "\n### ").replace("\n# ", "\n### ")
        rows = _rows(src / f"{name}.csv")
        if name == "table1":
            notes = _table1_notes(rows)
        elif name == "table4":
            notes = _table4_notes(rows)
        elif name == "table5":
            notes = _table56_notes(rows, 25.5070, 2)
        else:
            notes = _table56_notes(rows, 3.482, 2)
        figs = []
        for f in FIGURES[name]:
            if (src / f).is_file():
                shutil.copyfile(src / f, fig_dir / f)
                figs.append(f"![{f}](results/{f})")
        body = "\n".join(ln for ln in body.splitlines() if not ln.startswith("![")) + "\n"
        parts += [
            f"## {titles[name]}\n",
            body,
            "### Where ours differs from the paper, and why\n",
            *notes,
            "",
            *figs,
            "",
        ]
    write_text(page, "\n".join(parts))
    print(f"wrote {page} and {len(list(fig_dir.glob('*.png')))} figures in {fig_dir}")
    return 0
