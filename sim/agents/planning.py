"""The global path of the agents that have one: plan on the inflated grid, key-node optimise, route through it."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from iaco_dwa.aco import ACOParams
from iaco_dwa.errors import ScenarioError
from iaco_dwa.grid import GridMap
from iaco_dwa.metrics import count_turns, path_length
from iaco_dwa.params import replace_checked
from iaco_dwa.plan import PlanResult, get_planner
from iaco_dwa.smoothing import optimise_path
from sim.agents.config import AgentConfig

__all__ = ["near_polyline", "plan_global", "route_waypoints"]


def plan_global(
    algo: str, grid: GridMap, start: tuple[float, float], goal: tuple[float, float], cfg: AgentConfig,
    rng: np.random.Generator,
) -> PlanResult:  # fmt: skip
    """Plan a grid path on the map inflated by the robot radius plus margin, then key-node optimise it.

    The grid search needs free *cells* (the inflated map); the key-node optimisation then checks every
    shortcut against the true map with the exact clearance ``radius + margin`` (section 3.1.3 with the robot's
    size), of which shortcuts may give up ``cfg.shortcut_slack`` of the margin. With no path at the full
    margin, ``cfg.door_margin`` (when set and smaller) and then the radius alone are tried. When the planner
    finds no path on an inflated grid, ``cfg.global_fallback`` (when set) plans on the same grid.
    """
    planner = get_planner(algo)
    result: PlanResult | None = None
    for margin in _margins(cfg):
        clearance = cfg.robot_radius + margin
        inflated = grid.inflate(clearance)
        sc = tuple(int(v) for v in inflated.world_to_cell(start))
        gc = tuple(int(v) for v in inflated.world_to_cell(goal))
        if not (inflated.in_bounds(sc) and inflated.in_bounds(gc)):
            break
        # the start and goal cells may lie within the margin of an obstacle: free them for the search
        occ = inflated.occupancy.copy()
        occ[sc] = occ[gc] = False
        inflated = inflated.with_occupancy(occ)
        params: Any = None
        if algo in ("iaco", "aco", "sim1"):
            base = {"iaco": ACOParams.iaco, "aco": ACOParams.classic, "sim1": ACOParams.simulation1}[algo]()
            params = replace_checked(base, {**cfg.aco, "optimise_path": False}, where="aco")
        result = planner(inflated, (sc[0], sc[1]), (gc[0], gc[1]), params, rng)
        if not result.success and cfg.global_fallback:
            result = get_planner(cfg.global_fallback)(inflated, (sc[0], sc[1]), (gc[0], gc[1]), None, rng)
        if result.success:
            optimise = algo in ("iaco", "astar") and (algo != "iaco" or cfg.aco.get("optimise_path", True))
            wp = (
                optimise_path(
                    grid,
                    result.cells,
                    clearance=cfg.robot_radius + margin * (1.0 - cfg.shortcut_slack) - 1e-6,
                )
                if optimise
                else grid.cell_to_world(result.cells)
            )
            return replace(result, waypoints=wp, length=path_length(wp), turns=count_turns(wp))
    if result is None:
        raise ScenarioError("the start or the goal lies outside the map: no room to plan")
    return result


def _margins(cfg: AgentConfig) -> tuple[float, ...]:
    """The plan margins [m] tried in turn: ``safety_margin``, ``door_margin`` (if set and smaller), 0."""
    if 0.0 < cfg.door_margin < cfg.safety_margin:
        return (cfg.safety_margin, cfg.door_margin, 0.0)
    return (cfg.safety_margin, 0.0)


def route_waypoints(
    plan: PlanResult | None, start: tuple[float, float, float], goal: tuple[float, float]
) -> np.ndarray:
    """The waypoints to drive ``(M, 2)`` [m]: the plan's key nodes between the true start and goal.

    The plan begins at the start cell's centre and ends at the goal cell's; without a plan (or with a failed
    one) the route is the straight line.
    """
    if plan is None or not plan.success:
        return np.array([start[:2], goal], dtype=float)
    return np.vstack([start[:2], np.asarray(plan.waypoints, dtype=float)[1:-1], goal])


def near_polyline(points: np.ndarray, line: np.ndarray, radius: float) -> np.ndarray:
    """``(K,)`` bool: which of ``points`` ``(K, 2)`` lie within ``radius`` [m] of the polyline ``(M, 2)``."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(p) == 0 or len(line) < 2:
        return np.zeros(len(p), dtype=bool)
    a, b = line[:-1], line[1:]
    ab = b - a
    L2 = np.maximum((ab**2).sum(axis=1), 1e-12)
    s = np.clip(((p[:, None, :] - a[None]) * ab[None]).sum(axis=2) / L2[None], 0.0, 1.0)
    closest = a[None] + s[..., None] * ab[None]
    dist = np.hypot(p[:, None, 0] - closest[..., 0], p[:, None, 1] - closest[..., 1])
    return np.asarray((dist <= radius).any(axis=1), dtype=bool)
