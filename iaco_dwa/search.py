"""Yardsticks for the colonies: A* on the same move graph, and the any-angle shortest path.

* :func:`astar`: the shortest 8-connected grid path (straight 1, diagonal sqrt(2) cells) with the same corner
  rule as the colonies (:class:`~iaco_dwa.gridgraph.GridGraph`): the optimum a grid path can reach.
* :func:`anyangle`: the shortest polyline from the start cell's centre to the goal cell's centre whose vertices
  are cell centres and along which a disc of radius ``clearance`` (the robot radius) touches no occupied
  square and no map edge. Computed exactly: Dijkstra over the visibility graph of all free cell centres, with
  the exact segment-to-square distance (:func:`iaco_dwa.smoothing.segments_clearance`). The key-node
  optimisation returns polylines of the same kind (vertices at cell centres, same clearance test), so an
  optimised path is never shorter than this optimum: it is the limit the optimisation approaches. (The
  continuous optimum, with vertices anywhere, wraps the obstacles' rounded corners and is a little shorter.)
  Its cost grows with the square of the free cells: meant for maps up to a few thousand free cells.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import STEP, GridGraph
from iaco_dwa.metrics import count_turns, grid_path_length, key_cells, path_length
from iaco_dwa.result import PlanResult
from iaco_dwa.smoothing import segments_visible

__all__ = ["AStarParams", "AnyAngleParams", "anyangle", "anyangle_plan", "astar", "astar_plan"]

_SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class AStarParams:
    """A* options.

    Attributes:
        corner_cutting: Allow a diagonal move past an occupied orthogonal cell.
    """

    corner_cutting: bool = False


@dataclass(frozen=True)
class AnyAngleParams:
    """Any-angle options.

    Attributes:
        robot_radius: Clearance the polyline keeps from every occupied square and the map edge [m].
        max_nodes: Refuse maps with more free cells than this [-] (the visibility graph is quadratic).
    """

    robot_radius: float = 0.175  # [m]
    max_nodes: int = 6000  # [-]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.robot_radius) and self.robot_radius >= 0):
            raise ParameterError(f"AnyAngleParams.robot_radius must be >= 0 m, got {self.robot_radius!r}")
        if self.max_nodes < 2:
            raise ParameterError(f"AnyAngleParams.max_nodes must be >= 2, got {self.max_nodes!r}")


def astar(graph: GridGraph, start: int, goal: int) -> tuple[np.ndarray, float]:
    """A* from node ``start`` to node ``goal``; octile-distance heuristic (admissible and consistent).

    Returns:
        ``(nodes, length)``: the node path ``(K,)`` and its length [cells]; ``(empty, inf)`` if unreachable.
    """
    cells = graph.cells
    gr, gc = int(cells[goal, 0]), int(cells[goal, 1])

    def h(v: int) -> float:
        dr = abs(int(cells[v, 0]) - gr)
        dc = abs(int(cells[v, 1]) - gc)
        return (_SQRT2 - 1.0) * min(dr, dc) + max(dr, dc)

    nbr = graph.nbr.tolist()
    step = STEP.tolist()
    g = {start: 0.0}
    parent = {start: -1}
    closed: set[int] = set()
    heap: list[tuple[float, float, int]] = [(h(start), 0.0, start)]
    while heap:
        _, gv, v = heapq.heappop(heap)
        if v in closed:
            continue
        if v == goal:
            out = [v]
            while parent[out[-1]] >= 0:
                out.append(parent[out[-1]])
            return np.array(out[::-1], dtype=np.int64), gv
        closed.add(v)
        for k, u in enumerate(nbr[v]):
            if u < 0 or u in closed:
                continue
            gu = gv + step[k]
            if gu < g.get(u, math.inf) - 1e-12:
                g[u] = gu
                parent[u] = v
                heapq.heappush(heap, (gu + h(u), gu, u))
    return np.zeros(0, dtype=np.int64), math.inf


def _result(
    name: str, grid: GridMap, cells: np.ndarray, waypoints: np.ndarray, t0: float, reason: str = ""
) -> PlanResult:
    ok = cells.shape[0] > 0
    return PlanResult(
        planner=name,
        success=ok,
        reason=reason,
        cells=cells,
        waypoints=waypoints,
        length=path_length(waypoints) if ok else math.inf,
        grid_length=grid_path_length(cells, grid.resolution) if ok else math.inf,
        turns=count_turns(waypoints) if ok else 0,
        iterations=0,
        best_per_iteration=np.zeros(0),
        lost_ants=0,
        runtime_s=time.perf_counter() - t0,
    )


def astar_plan(
    grid: GridMap, start_cell: Any, goal_cell: Any, params: AStarParams | None = None, rng: Any = None
) -> PlanResult:
    """A* as a registered planner (``rng`` is ignored). Waypoints: cell centres of the path's turns."""
    t0 = time.perf_counter()
    p = AStarParams() if params is None else params
    if not isinstance(p, AStarParams):
        raise ParameterError(f"planner 'astar' needs AStarParams, got {type(p).__name__}")
    s = grid.check_cell(start_cell, "start")
    g = grid.check_cell(goal_cell, "goal")
    graph = GridGraph.build(grid, p.corner_cutting)
    nodes, _ = astar(graph, graph.node(s), graph.node(g))
    if not nodes.size:
        return _result(
            "astar", grid, np.zeros((0, 2), np.int64), np.zeros((0, 2)), t0, "goal unreachable from start"
        )
    cells = graph.cells[nodes]
    return _result("astar", grid, cells, grid.cell_to_world(key_cells(cells)), t0)


def anyangle(grid: GridMap, start: tuple[int, int], goal: tuple[int, int], clearance: float) -> np.ndarray:
    """The any-angle optimum through cell centres (module docstring).

    Returns:
        ``(M, 2)`` int cells of the polyline's vertices, start first; ``(0, 2)`` if the goal cannot be reached.
    """
    free = np.argwhere(~grid.occupancy)
    index = np.full(grid.shape, -1, dtype=np.int64)
    index[free[:, 0], free[:, 1]] = np.arange(free.shape[0])
    si, gi = int(index[start]), int(index[goal])
    if si == gi:
        return free[[si]]
    pts = grid.cell_to_world(free)
    n = free.shape[0]
    ii, jj = np.triu_indices(n, k=1)
    # slack 1e-9 m: never stricter than the exact per-segment test the optimiser uses
    ok = segments_visible(grid, pts[ii], pts[jj], clearance, slack=1e-9)
    ii, jj = ii[ok], jj[ok]
    w = np.hypot(*(pts[ii] - pts[jj]).T)
    m = csr_matrix((w, (ii, jj)), shape=(n, n))
    dist, pred = dijkstra(m, directed=False, indices=si, return_predecessors=True)
    if not math.isfinite(dist[gi]):
        return np.zeros((0, 2), dtype=np.int64)
    out = [gi]
    while out[-1] != si:
        out.append(int(pred[out[-1]]))
    return free[out[::-1]].astype(np.int64)


def anyangle_plan(
    grid: GridMap, start_cell: Any, goal_cell: Any, params: AnyAngleParams | None = None, rng: Any = None
) -> PlanResult:
    """The any-angle optimum as a registered planner (``rng`` ignored). ``cells``: its vertices' cells."""
    t0 = time.perf_counter()
    p = AnyAngleParams() if params is None else params
    if not isinstance(p, AnyAngleParams):
        raise ParameterError(f"planner 'anyangle' needs AnyAngleParams, got {type(p).__name__}")
    s = grid.check_cell(start_cell, "start")
    g = grid.check_cell(goal_cell, "goal")
    n_free = int((~grid.occupancy).sum())
    if n_free > p.max_nodes:
        raise ParameterError(
            f"{grid.name}: any-angle search over {n_free} free cells exceeds max_nodes={p.max_nodes}"
        )
    cells = anyangle(grid, s, g, p.robot_radius)
    if not cells.size:
        return _result("anyangle", grid, cells, np.zeros((0, 2)), t0, "goal unreachable from start")
    res = _result("anyangle", grid, cells, grid.cell_to_world(cells), t0)
    return res
