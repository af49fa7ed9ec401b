"""MovingAI benchmark: the global planners on the Dragon Age scenarios of ``shared/benchmarks/movingai``.

Every problem of every ``.map``/``.map.scen`` pair is solved by each planner on the raw grid (1 m cells, so
lengths in cells are metres; ``.``  free, ``@``/``T`` blocked; 8-connected, no corner cutting, as the
published optima). Per problem and planner:

Planners (default): ``iaco`` (the paper's IACO), ``iaco-bt`` (IACO whose ants backtrack out of dead ends
instead of being dropped: the colony alone, a departure), ``iaco-ls`` (``iaco-bt`` plus a local search that
shortens every ant's grid path before the pheromone update: a departure, ACO + local search), ``aco``,
``astar``, ``anyangle``. Compare ``iaco-ls`` with ``iaco-bt`` to see what the local search adds.
``profile:NAME`` (not a default) plans as ``iaco-dwa``'s agent under robot profile ``NAME`` does (``profile:qbot``:
the paper's IACO on the inflated grid with the A* fallback; :mod:`experiments.bench.profile_plan`). On 1 m cells
the inflation by 0.175 m plus a margin below 0.325 m blocks no free cell, so A* on the inflated grid is
``astar``.

* ``grid_ratio``: length of the planner's grid path (``PlanResult.grid_length``) / the published optimum.
  A* must give exactly 1; the ant colonies 1 or more.
* ``ratio``: length of the planner's final polyline (``PlanResult.length``: the key-node optimised path for
  IACO, the any-angle optimum for ``anyangle``, the grid path itself for A* and the classic ACO) / the
  published optimum. Below 1 means the optimised path is shorter than the best grid path.
* ``success``, ``time_s`` (wall clock of the planner call; the colonies' numba back-end is compiled before
  the first timed call).

The optimised and any-angle polylines keep the planners' default robot clearance (0.175 m, i.e. a 0.35 m
robot on 1 m cells), so they never squeeze through the zero-width gap between two diagonal blocked cells.

The any-angle optimum (:func:`iaco_dwa.search.anyangle`) costs a visibility graph over all free cells, about
20 s for 2,000 free cells and minutes beyond. Here the graph is built once per map (not once per problem, as
:func:`iaco_dwa.search.anyangle_plan` does) and only on maps with at most ``anyangle_max_free`` free cells;
on larger maps the any-angle rows are ``n/a`` (``success`` None). Its ``time_s`` is the Dijkstra search
of one problem plus the map's graph build time divided by the map's problem count.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from experiments.io import check_writable, write_text
from experiments.tables import Column, to_csv, to_markdown, to_terminal
from iaco_dwa.benchmarks import MovingAIProblem, benchmarks_dir, load_movingai
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.metrics import path_length
from iaco_dwa.plan import PLANNERS, PlanResult, get_planner
from iaco_dwa.search import AnyAngleParams
from iaco_dwa.smoothing import segments_visible

__all__ = [
    "DEFAULT_PLANNERS",
    "SUMMARY_COLUMNS",
    "MovingAIRow",
    "VisibilityGraph",
    "run_movingai",
    "summarise",
    "write_outputs",
]

DEFAULT_PLANNERS: tuple[str, ...] = ("iaco", "iaco-bt", "iaco-ls", "aco", "astar", "anyangle")


@dataclass(frozen=True)
class MovingAIRow:
    """One planner on one problem.

    Attributes:
        map: Map file stem.
        problem: 0-based index of the problem in its ``.scen`` file.
        bucket: The ``.scen`` bucket (``floor(optimum / 4)``).
        planner: Registered planner name.
        optimum: Published optimal length [cells = m].
        success: Path found; None when the planner was not run (``n/a``).
        grid_length: Grid path length [m] (nan on failure or n/a).
        length: Final polyline length [m] (nan on failure or n/a).
        grid_ratio: ``grid_length / optimum`` [-].
        ratio: ``length / optimum`` [-].
        time_s: Wall-clock time of the planner call [s].
        note: Why a row is n/a or failed ("" otherwise).
    """

    map: str
    problem: int
    bucket: int
    planner: str
    optimum: float
    success: bool | None
    grid_length: float
    length: float
    grid_ratio: float
    ratio: float
    time_s: float
    note: str = ""

    def as_dict(self) -> dict[str, object]:
        return {
            "map": self.map,
            "problem": self.problem,
            "bucket": self.bucket,
            "planner": self.planner,
            "optimum": self.optimum,
            "success": self.success,
            "grid_length": self.grid_length,
            "length": self.length,
            "grid_ratio": self.grid_ratio,
            "ratio": self.ratio,
            "time_s": self.time_s,
            "note": self.note,
        }


@dataclass(frozen=True, eq=False)
class VisibilityGraph:
    """The any-angle visibility graph of one map, built once and searched per problem.

    Attributes:
        free: ``(n, 2)`` free cells ``(row, col)``.
        index: ``(H, W)`` node index of each free cell, -1 for blocked ones.
        matrix: ``(n, n)`` sparse upper-triangular edge lengths [m] between mutually visible centres.
        build_s: Wall-clock time of the build [s].
    """

    free: np.ndarray
    index: np.ndarray
    matrix: csr_matrix
    build_s: float

    @classmethod
    def build(cls, grid: GridMap, clearance: float, chunk: int = 500_000) -> VisibilityGraph:
        """All pairs of free cell centres joined by a segment that keeps ``clearance`` [m] (same test and
        slack as :func:`iaco_dwa.search.anyangle`)."""
        t0 = time.perf_counter()
        free = np.argwhere(~grid.occupancy)
        index = np.full(grid.shape, -1, dtype=np.int64)
        index[free[:, 0], free[:, 1]] = np.arange(free.shape[0])
        pts = grid.cell_to_world(free)
        n = free.shape[0]
        ii, jj = np.triu_indices(n, k=1)
        keep = np.zeros(ii.shape[0], dtype=bool)
        for a in range(0, ii.shape[0], chunk):
            b = min(a + chunk, ii.shape[0])
            keep[a:b] = segments_visible(grid, pts[ii[a:b]], pts[jj[a:b]], clearance, slack=1e-9)
        ii, jj = ii[keep], jj[keep]
        w = np.hypot(*(pts[ii] - pts[jj]).T)
        m = csr_matrix((w, (ii, jj)), shape=(n, n))
        return cls(free, index, m, time.perf_counter() - t0)

    def shortest(self, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray:
        """``(M, 2)`` cells of the any-angle optimum's vertices, start first; ``(0, 2)`` if unreachable."""
        si, gi = int(self.index[start]), int(self.index[goal])
        if si < 0 or gi < 0:
            return np.zeros((0, 2), dtype=np.int64)
        if si == gi:
            return self.free[[si]]
        dist, pred = dijkstra(self.matrix, directed=False, indices=si, return_predecessors=True)
        if not math.isfinite(dist[gi]):
            return np.zeros((0, 2), dtype=np.int64)
        out = [gi]
        while out[-1] != si:
            out.append(int(pred[out[-1]]))
        return self.free[out[::-1]].astype(np.int64)


def _warm_up(planners: Sequence[str]) -> None:
    """Compile the colonies' numba back-end outside the timed calls."""
    colonies = [p for p in planners if p in ("iaco", "aco", "sim1", "iaco-bt", "iaco-ls")]
    colonies += ["iaco"] if any(p.startswith("profile:") for p in planners) else []
    if colonies:
        g = GridMap(np.zeros((4, 4), dtype=bool), resolution=1.0, origin=(0.0, 0.0), name="warm-up")
        for p in colonies:
            get_planner(p)(g, (0, 0), (3, 3), None, 0)


def _row(name: str, k: int, pr: MovingAIProblem, planner: str, res: PlanResult | None, t: float,
         note: str = "") -> MovingAIRow:  # fmt: skip
    nan = math.nan
    if res is None:
        return MovingAIRow(name, k, pr.bucket, planner, pr.optimal_length, None, nan, nan, nan, nan, t, note)
    opt = pr.optimal_length if pr.optimal_length > 0 else nan
    gl = res.grid_length if res.success else nan
    ln = res.length if res.success else nan
    return MovingAIRow(name, k, pr.bucket, planner, pr.optimal_length, res.success, gl, ln, gl / opt,
                       ln / opt, t, note or res.reason)  # fmt: skip


def run_movingai(
    folder: str | Path | None = None,
    planners: Sequence[str] = DEFAULT_PLANNERS,
    seed: int = 0,
    anyangle_max_free: int = 2100,
    maps: Sequence[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[MovingAIRow]:
    """Solve every problem of the MovingAI folder with every planner.

    Args:
        folder: MovingAI folder (default ``<benchmarks>/movingai``).
        planners: Registered planner names (:data:`iaco_dwa.plan.PLANNERS`), or ``profile:NAME``: the global
            planner of robot profile ``NAME`` (:mod:`experiments.bench.profile_plan`; its ``note`` names the
            planner that found the path, the fallback's where it stepped in).
        seed: Seed of the ant colonies (the same for every problem).
        anyangle_max_free: Maps with more free cells get ``n/a`` any-angle rows [-].
        maps: Only these map stems (default: all).
        progress: Called with a short message per map.

    Raises:
        ParameterError: for an unknown planner.
        ScenarioError: for a missing or malformed folder.
    """
    from experiments.bench.profile_plan import PREFIX, plan_with_profile, profile_config

    profiles = {p: profile_config(p[len(PREFIX) :]) for p in planners if p.startswith(PREFIX)}
    for p in planners:
        if p not in PLANNERS and p not in profiles:
            known = ", ".join(sorted(PLANNERS))
            raise ParameterError(
                f"unknown planner {p!r} (known: {known}, or profile:NAME for a robot profile)"
            )
    base = Path(folder) if folder is not None else benchmarks_dir() / "movingai"
    _warm_up(planners)
    rows: list[MovingAIRow] = []
    clearance = AnyAngleParams().robot_radius
    for grid, problems in load_movingai(base):
        name = Path(grid.name).stem
        if maps is not None and name not in maps:
            continue
        n_free = int((~grid.occupancy).sum())
        if progress is not None:
            progress(
                f"{name}: {grid.shape[1]}x{grid.shape[0]}, {n_free} free cells, {len(problems)} problems"
            )
        vis: VisibilityGraph | None = None
        if "anyangle" in planners and n_free <= anyangle_max_free:
            vis = VisibilityGraph.build(grid, clearance)
        for k, pr in enumerate(problems):
            for planner in planners:
                if planner == "anyangle":
                    if vis is None:
                        note = f"n/a: {n_free} free cells > {anyangle_max_free}"
                        rows.append(_row(name, k, pr, planner, None, math.nan, note))
                        continue
                    t0 = time.perf_counter()
                    cells = vis.shortest(pr.start, pr.goal)
                    t = time.perf_counter() - t0 + vis.build_s / len(problems)
                    rows.append(_row(name, k, pr, planner, _anyangle_result(grid, cells, t), t))
                    continue
                if planner in profiles:  # the profile's own IACO with its margins and fallback
                    t0 = time.perf_counter()
                    res = plan_with_profile(grid, pr.start, pr.goal, profiles[planner], seed)
                    note = f"by {res.planner}" if res.success else ""
                    rows.append(_row(name, k, pr, planner, res, time.perf_counter() - t0, note))
                    continue
                res = get_planner(planner)(grid, pr.start, pr.goal, None, seed)
                rows.append(_row(name, k, pr, planner, res, res.runtime_s))
    return rows


def _anyangle_result(grid: GridMap, cells: np.ndarray, t: float) -> PlanResult:
    from iaco_dwa.metrics import count_turns

    ok = cells.shape[0] > 0
    wp = grid.cell_to_world(cells) if ok else np.zeros((0, 2))
    length = path_length(wp) if ok else math.inf
    return PlanResult("anyangle", ok, "" if ok else "goal unreachable from start", cells, wp, length, length,
                      count_turns(wp) if ok else 0, 0, np.zeros(0), 0, t)  # fmt: skip


def _mean(vals: Sequence[float]) -> float:
    v = [x for x in vals if not math.isnan(x)]
    return float(np.mean(v)) if v else math.nan


SUMMARY_COLUMNS = [
    Column("planner"),
    Column("map"),
    Column("problems"),
    Column("success", "success", ".3f"),
    Column("grid_ratio", "grid / opt", ".4f"),
    Column("max_grid_ratio", "max grid / opt", ".4f"),
    Column("ratio", "final / opt", ".4f"),
    Column("time_s", "time [s]", ".3f"),
]

ROW_COLUMNS = [Column(k) for k in MovingAIRow.__dataclass_fields__]


def summarise(rows: Sequence[MovingAIRow]) -> list[dict[str, object]]:
    """Per planner and map, then per planner over all maps ("all"): success rate over the problems run,
    mean ratios over the successful ones, mean time; ``n/a`` where the planner was not run."""
    out: list[dict[str, object]] = []
    planners = list(dict.fromkeys(r.planner for r in rows))
    maps = list(dict.fromkeys(r.map for r in rows))
    for p in planners:
        for m in [*maps, "all"]:
            sel = [r for r in rows if r.planner == p and (m == "all" or r.map == m)]
            ran = [r for r in sel if r.success is not None]
            if not sel:
                continue
            if not ran:
                out.append({"planner": p, "map": m, "problems": "n/a", "success": None, "grid_ratio": None,
                            "max_grid_ratio": None, "ratio": None, "time_s": None})  # fmt: skip
                continue
            ok = [r for r in ran if r.success]
            gr = [r.grid_ratio for r in ok]
            out.append(
                {
                    "planner": p,
                    "map": m,
                    "problems": len(ran) if len(ran) == len(sel) else f"{len(ran)}/{len(sel)}",
                    "success": len(ok) / len(ran),
                    "grid_ratio": _mean(gr),
                    "max_grid_ratio": max(gr) if gr else math.nan,
                    "ratio": _mean([r.ratio for r in ok]),
                    "time_s": _mean([r.time_s for r in ran]),
                }
            )
    return out


def write_outputs(rows: Sequence[MovingAIRow], out: Path, force: bool = False) -> dict[str, Path]:
    """``movingai.csv`` (one row per problem and planner), ``movingai_summary.csv`` and ``movingai.md``."""
    paths = {k: out / f for k, f in (("csv", "movingai.csv"), ("summary", "movingai_summary.csv"),
                                     ("md", "movingai.md"))}  # fmt: skip
    for p in paths.values():
        check_writable(p, force)
    summary = summarise(rows)
    write_text(paths["csv"], to_csv([r.as_dict() for r in rows], ROW_COLUMNS))
    write_text(paths["summary"], to_csv(summary, SUMMARY_COLUMNS))
    overall = [s for s in summary if s["map"] == "all"]
    md = [
        "# MovingAI benchmark (Dragon Age maps, 1 m cells)\n",
        "Lengths relative to the published optimum (8-connected, octile, no corner cutting). `grid / opt`:",
        "the planner's grid path; `final / opt`: its final polyline (IACO: key-node optimised; any-angle:",
        "the visibility-graph optimum through cell centres with 0.175 m clearance). Means over successful",
        "problems. `iaco`: the paper's IACO; `iaco-bt`: its ants step back out of dead ends instead of being",
        "dropped (a departure); `iaco-ls`: `iaco-bt` plus a local search that cuts detours out of every ant's",
        "grid path before the pheromone update (a departure; `iaco-bt` is the same colony without it).",
        "Command: `iaco-dwa bench movingai`.\n",
        "## All maps\n",
        to_markdown(overall, SUMMARY_COLUMNS),
        "## Per map\n",
        to_markdown([s for s in summary if s["map"] != "all"], SUMMARY_COLUMNS),
    ]
    write_text(paths["md"], "\n".join(md))
    return paths


def print_summary(rows: Sequence[MovingAIRow]) -> str:
    """The terminal table (all maps first, then per map)."""
    s = summarise(rows)
    return to_terminal([r for r in s if r["map"] == "all"] + [r for r in s if r["map"] != "all"],
                       SUMMARY_COLUMNS, title="MovingAI: length ratio to the published optimum")  # fmt: skip
