"""Benchmark of the ant colonies: run time, optimality on the classic map, and cost against map size.

1. Classic 20x20 map, 20 seeded runs each of ACO, Simulation 1 and IACO (numba walk), and 3 IACO runs with
   the numpy walk (the reason numba is a dependency): time per run.
2. IACO on the classic map: how often its grid path is as short as A*'s (target >= 18 of 20), and its
   optimised length against the any-angle optimum (target within 2 % in every run).
3. IACO run time against map size: random maps (20 % obstacles, seed 7) of 20x20, 50x50 and 100x100 cells
   from corner to corner, and the 50 BARN worlds on the grid inflated by the robot radius (0.175 m).

Run: ``python -m experiments.bench aco`` (part of ``make bench``); writes ``runs/bench/aco.md``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal
from iaco_dwa.aco import ACOParams
from iaco_dwa.benchmarks import CLASSIC_GOAL, CLASSIC_START, classic_20x20, load_barn
from iaco_dwa.errors import IacoDwaError
from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import GridGraph
from iaco_dwa.plan import get_planner

RUNS = 20


def _random_map(n: int, seed: int) -> GridMap:
    rng = np.random.default_rng(seed)
    while True:
        occ = rng.random((n, n)) < 0.2
        occ[0, 0] = occ[n - 1, n - 1] = False
        g = GridMap(occ, name=f"random_{n}x{n}")
        graph = GridGraph.build(g)
        if graph.reachable(graph.node((0, 0)))[graph.node((n - 1, n - 1))]:
            return g


def main(out: Path) -> None:
    sections: list[str] = ["# Ant colony benchmark", ""]
    grid = classic_20x20()
    astar = get_planner("astar")(grid, CLASSIC_START, CLASSIC_GOAL)
    anyang = get_planner("anyangle")(grid, CLASSIC_START, CLASSIC_GOAL)

    # 1. time per run on the classic map
    rows: list[dict[str, object]] = []
    iaco_runs: dict[str, list] = {}
    variants = [
        ("aco", "aco", None),
        ("sim1", "sim1", None),
        ("iaco", "iaco", None),
        ("iaco", "iaco mu=line", ACOParams.iaco(mu_mode="line")),
        # not the paper's: ants backtrack out of dead ends, and a shortcut local search (planner iaco-ls)
        ("iaco", "iaco-ls (departures)", ACOParams.iaco(dead_end="backtrack", shortcut=True)),
    ]
    for name, label, params in variants:
        plan = get_planner(name)
        plan(grid, CLASSIC_START, CLASSIC_GOAL, params, rng=0)  # numba compile / cache load, not timed
        rs = [plan(grid, CLASSIC_START, CLASSIC_GOAL, params, rng=s) for s in range(RUNS)]
        if name == "iaco":
            iaco_runs[label] = rs
        t = np.array([r.runtime_s for r in rs])
        gl = np.array([r.grid_length for r in rs])
        rows.append(
            dict(
                planner=label,
                backend="numba",
                runs=RUNS,
                t_mean=float(t.mean()),
                t_max=float(t.max()),
                grid_mean=float(gl.mean()),
                len_mean=float(np.mean([r.length for r in rs])),
            )
        )
    rs_np = [
        get_planner("iaco")(grid, CLASSIC_START, CLASSIC_GOAL, ACOParams.iaco(backend="numpy"), rng=s)
        for s in range(3)
    ]
    t = np.array([r.runtime_s for r in rs_np])
    rows.append(
        dict(
            planner="iaco",
            backend="numpy",
            runs=3,
            t_mean=float(t.mean()),
            t_max=float(t.max()),
            grid_mean=float(np.mean([r.grid_length for r in rs_np])),
            len_mean=float(np.mean([r.length for r in rs_np])),
        )
    )
    cols = [
        Column("planner"),
        Column("backend"),
        Column("runs"),
        Column("t_mean", "time mean [s]", ".4f"),
        Column("t_max", "time max [s]", ".4f"),
        Column("grid_mean", "grid length mean [m]", ".4f"),
        Column("len_mean", "length mean [m]", ".4f"),
    ]
    title = "Classic 20x20 map, 50 ants x 100 iterations (target: IACO <= 0.06 s a run)"
    print(to_terminal(rows, cols, title=title))
    sections += [f"## {title}", "", to_markdown(rows, cols)]

    # 2. optimality of IACO on the classic map
    orow = []
    ratios = {}
    for label, rs in iaco_runs.items():
        hits = sum(abs(r.grid_length - astar.grid_length) <= 1e-6 for r in rs)
        ratio = np.array([r.length / anyang.length for r in rs])
        ratios[label] = ratio
        orow.append(
            dict(
                planner=label,
                astar=astar.grid_length,
                anyangle=anyang.length,
                hits=f"{hits}/{RUNS}",
                within2=f"{int(np.sum(ratio <= 1.02 + 1e-12))}/{RUNS}",
                within1=f"{int(np.sum(ratio <= 1.01 + 1e-12))}/{RUNS}",
                worst=float((ratio.max() - 1) * 100),
                mean=float((ratio.mean() - 1) * 100),
            )
        )
    ocols = [
        Column("planner"),
        Column("astar", "A* [m]", ".4f"),
        Column("anyangle", "any-angle [m]", ".4f"),
        Column("hits", "grid = A* (target >= 18/20)"),
        Column("within2", "within 2 % (target 20/20)"),
        Column("within1", "within 1 %"),
        Column("worst", "worst excess [%]", ".2f"),
        Column("mean", "mean excess [%]", ".2f"),
    ]
    title = "IACO on the classic map: grid path vs A*, optimised length vs the any-angle optimum"
    print(to_terminal(orow, ocols, title=title))
    sections += [f"## {title}", "", to_markdown(orow, ocols)]
    for label, ratio in ratios.items():
        per_run = ", ".join(f"{(x - 1) * 100:.2f}" for x in ratio)
        sections += [f"Excess per run, {label} [%]: {per_run}", ""]

    # 3. run time against map size
    srows: list[dict[str, object]] = []
    iaco = get_planner("iaco")
    for n in (20, 50, 100):
        g = _random_map(n, 7)
        a = get_planner("astar")(g, (0, 0), (n - 1, n - 1))
        rs = [iaco(g, (0, 0), (n - 1, n - 1), rng=s) for s in range(3)]
        ok = [r for r in rs if r.success]
        srows.append(
            dict(
                map=g.name,
                free=int((~g.occupancy).sum()),
                runs=len(rs),
                ok=len(ok),
                t_mean=float(np.mean([r.runtime_s for r in rs])),
                t_max=float(np.max([r.runtime_s for r in rs])),
                gap=float(np.mean([r.grid_length / a.grid_length - 1 for r in ok]) * 100) if ok else None,
                lost=float(np.mean([r.lost_ants for r in rs]) / 5000 * 100),
            )
        )
        print(f"  {g.name}: done", flush=True)
    try:
        worlds = load_barn()
    except IacoDwaError as e:
        worlds = []
        print(f"  BARN skipped: {e}")
    if worlds:
        times, gaps, lost, ok_n, free, unreachable = [], [], [], 0, [], 0
        for w in worlds:
            g = w.grid.inflate(0.175)
            if g.occupancy[w.start_cell] or g.occupancy[w.goal_cell]:
                unreachable += 1
                continue
            free.append(int((~g.occupancy).sum()))
            a = get_planner("astar")(g, w.start_cell, w.goal_cell)
            if not a.success:
                unreachable += 1
                continue
            r = iaco(g, w.start_cell, w.goal_cell, rng=0)
            times.append(r.runtime_s)
            lost.append(r.lost_ants / 5000 * 100)
            if r.success:
                ok_n += 1
                gaps.append(r.grid_length / a.grid_length - 1)
        srows.append(
            dict(
                map=f"BARN x{len(worlds)} (inflated 0.175 m; {unreachable} closed)",
                free=int(np.mean(free)) if free else 0,
                runs=len(times),
                ok=ok_n,
                t_mean=float(np.mean(times)) if times else None,
                t_max=float(np.max(times)) if times else None,
                gap=float(np.mean(gaps) * 100) if gaps else None,
                lost=float(np.mean(lost)) if lost else None,
            )
        )
    scols = [
        Column("map"),
        Column("free", "free cells"),
        Column("runs"),
        Column("ok", "found"),
        Column("t_mean", "time mean [s]", ".3f"),
        Column("t_max", "time max [s]", ".3f"),
        Column("gap", "grid vs A* [%]", ".2f"),
        Column("lost", "ants lost [%]", ".1f"),
    ]
    title = "IACO run time against map size (50 ants x 100 iterations)"
    print(to_terminal(srows, scols, title=title))
    sections += [f"## {title}", "", to_markdown(srows, scols)]
    sections += [
        f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on a shared 2-core machine.",
        "",
    ]
    write_text(out / "aco.md", "\n".join(sections))
    print(f"wrote {out / 'aco.md'}")
