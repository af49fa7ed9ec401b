"""The equations of the colony (section 3.1): the angle factor of Eq (1), the schedules of Eqs (4) and (8),
and the pheromone updates (Eqs 5-7, and the classic Ant System's). The readings are in :mod:`iaco_dwa.aco`.
"""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa.dots import dot

__all__ = [
    "adaptive_q0",
    "adaptive_rho",
    "angle_factor",
    "ant_system_update",
    "line_factor",
    "reward_punish_update",
]


def angle_factor(cells: np.ndarray, goal: tuple[int, int], mu_min: float) -> np.ndarray:
    """Eq (1): ``mu_j = |x_T - x_j| / L_jT`` for cells ``(N, 2)`` ``(row, col)``, floored at ``mu_min``.

    ``x`` is the east coordinate (the column); ``L_jT`` the straight distance to the goal. ``mu = 1`` at the
    goal itself. Scale-free, so cells and metres give the same value.
    """
    c = np.asarray(cells, dtype=float).reshape(-1, 2)
    dx = np.abs(goal[1] - c[:, 1])
    dist = np.hypot(goal[0] - c[:, 0], dx)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu = np.where(dist > 0, dx / np.where(dist > 0, dist, 1.0), 1.0)
    return np.maximum(mu, mu_min)


def line_factor(
    cells: np.ndarray, start: tuple[int, int], goal: tuple[int, int], mu_min: float
) -> np.ndarray:
    """Alternative reading of Eq (1): cosine between the directions ``j -> T`` and ``S -> T``, floored.

    Measures how well a cell lies on the ideal line ``L_ST`` of the paper's Figure 2 as seen from the goal;
    1 at the goal and on the line, ``mu_min`` at right angles or behind.
    """
    c = np.asarray(cells, dtype=float).reshape(-1, 2)
    st = np.array([goal[0] - start[0], goal[1] - start[1]], dtype=float)
    jt = np.array(goal, dtype=float)[None, :] - c
    nj = np.hypot(jt[:, 0], jt[:, 1])
    ns = math.hypot(st[0], st[1])
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.where((nj > 0) & (ns > 0), dot(jt, st) / np.where(nj > 0, nj, 1.0) / max(ns, 1e-300), 1.0)
    return np.maximum(cos, mu_min)


def adaptive_q0(iteration: int, n_iterations: int) -> float:
    """Eq (4): ``q0 = exp(-(NC / NC_max) / 2)`` for the 1-based iteration NC."""
    return math.exp(-0.5 * iteration / n_iterations)


def adaptive_rho(
    iteration: int, n_iterations: int, rho_min: float, rho_max: float, l_sg: float, l_gb: float
) -> float:
    """Eq (8): ``rho = rho_min + (rho_max - rho_min) (NC / NC_max) (L_sg / L_gb)``; ``rho_min`` if no best yet."""
    if not math.isfinite(l_gb) or l_gb <= 0:
        return rho_min
    return rho_min + (rho_max - rho_min) * (iteration / n_iterations) * min(l_sg / l_gb, 1.0)


def reward_punish_update(
    tau: np.ndarray,
    rho: float,
    q: float,
    best_edges: tuple[np.ndarray, np.ndarray],
    l_best: float,
    worst_edges: tuple[np.ndarray, np.ndarray] | None,
    l_worst: float,
    tau_min: float,
    tau_max: float,
) -> None:
    """Eqs (5)-(7) in place: evaporate all, reward the best path, punish the worst, clamp.

    Args:
        tau: ``(N, 8)`` pheromone on directed edges (cell, move), updated in place.
        rho: Evaporation rate [-].
        q: Pheromone intensity Q [m].
        best_edges: ``(nodes, moves)`` of the best path's edges.
        l_best: Its length [m].
        worst_edges: Edges of the worst path (``None``: no punishment, e.g. it is the best path).
        l_worst: Its length [m].
        tau_min: Absolute lower bound.
        tau_max: Absolute upper bound.
    """
    tau *= 1.0 - rho
    tau[best_edges] += rho * q / l_best
    if worst_edges is not None:
        tau[worst_edges] -= rho * 2.0 * q / (l_best + l_worst)
    np.clip(tau, tau_min, tau_max, out=tau)


def ant_system_update(
    tau: np.ndarray,
    rho: float,
    q: float,
    edges: list[tuple[np.ndarray, np.ndarray]],
    lengths: list[float],
    tau_min: float,
    tau_max: float,
) -> None:
    """The classic update in place: ``tau <- (1 - rho) tau + sum_k Q / L_k`` over arrived ants, clamped."""
    tau *= 1.0 - rho
    for e, ln in zip(edges, lengths, strict=True):
        np.add.at(tau, e, q / ln)
    np.clip(tau, tau_min, tau_max, out=tau)
