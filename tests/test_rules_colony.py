"""Eq (2)'s weight assembly inside the colony: ``tau^alpha * eta^beta * mu^lambda`` of each move's target cell.

The walk is replaced by one that records the weights it is handed and lets no ant arrive, so the weights
of the first iteration are seen exactly as the colony assembled them, and compared with Eq (2) computed
here from its parts (eta = 1 / distance to the goal in cells, floored at 0.5 cell; mu from Eq (1)).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from iaco_dwa.colony import run as colony_run
from iaco_dwa.colony.params import ACOParams
from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import GridGraph


def _weights(
    monkeypatch: pytest.MonkeyPatch, graph: GridGraph, start: int, goal: int, p: ACOParams
) -> np.ndarray:
    seen: list[np.ndarray] = []

    def walk(w: np.ndarray, *args: Any) -> None:
        seen.append(w.copy())
        args[-1][:] = False  # arrived: nobody

    monkeypatch.setattr(colony_run, "_get_walk", lambda backend, backtrack=False: walk)
    run = colony_run.run_colony(graph, start, goal, p, np.random.default_rng(0))
    assert len(seen) == p.n_iterations and run.best_nodes.size == 0
    return seen[0]


def _eq2(graph: GridGraph, goal: int, p: ACOParams, tau0: float) -> np.ndarray:
    gr, gc = graph.cells[goal]
    want = np.zeros((graph.n, 8))
    for i in range(graph.n):
        for k in range(8):
            j = graph.nbr[i, k]
            if j < 0:
                continue
            r, c = graph.cells[j]
            d = math.hypot(gr - r, gc - c)
            eta = 1.0 / max(d, 0.5)
            mu = max(abs(gc - c) / d, p.mu_min) if d > 0 else 1.0
            want[i, k] = tau0**p.alpha * eta**p.beta * (mu**p.lam if p.angle_heuristic else 1.0)
    return want


@pytest.mark.parametrize(
    "kw",
    [
        dict(alpha=1.0, beta=7.0, lam=1.0),
        dict(alpha=2.0, beta=3.0, lam=2.5),  # every exponent away from 1 and from each other
        dict(alpha=0.0, beta=2.0, lam=0.5),
        dict(alpha=1.5, beta=1.0, lam=3.0, angle_heuristic=False),
        dict(alpha=2.0, beta=2.0, lam=2.0, tau0=0.3),
    ],
)
def test_first_iteration_weights_follow_eq2(monkeypatch: pytest.MonkeyPatch, kw: dict[str, Any]) -> None:
    occ = np.zeros((5, 6), dtype=bool)
    occ[1:4, 2] = True
    graph = GridGraph.build(GridMap(occ, resolution=0.5))
    start, goal = graph.node((4, 0)), graph.node((0, 5))
    p = ACOParams(n_ants=3, n_iterations=2, backend="numpy", **kw)
    l_sg = math.hypot(4, 5) * 0.5
    tau0 = p.tau0 if p.tau0 is not None else p.Q / l_sg
    got = _weights(monkeypatch, graph, start, goal, p)
    np.testing.assert_allclose(got, _eq2(graph, goal, p, tau0), rtol=1e-12, atol=0)
    assert (got[graph.nbr < 0] == 0).all() and (got[graph.nbr >= 0] > 0).all()


def test_each_iteration_evaporates_at_eq8s_rate(monkeypatch: pytest.MonkeyPatch) -> None:
    # Eq (8): rho = rho_min + (rho_max - rho_min) (NC / NC_max) (L_sg / L_gb), with L_gb the best-so-far length;
    # the colony must pass each argument in its place (a swap gives another rate from the 2nd iteration on)
    seen: list[tuple[float, float]] = []
    real = colony_run._update

    def update(tau: np.ndarray, p: ACOParams, rho: float, *args: Any) -> None:
        seen.append((rho, args[-3]))  # best_len
        real(tau, p, rho, *args)

    monkeypatch.setattr(colony_run, "_update", update)
    occ = np.zeros((6, 8), dtype=bool)
    occ[1:5, 3] = True
    graph = GridGraph.build(GridMap(occ, resolution=0.5))
    start, goal = graph.node((5, 0)), graph.node((0, 7))
    p = ACOParams(n_ants=6, n_iterations=5, rho_min=0.1, rho_max=0.6, backend="numpy")
    colony_run.run_colony(graph, start, goal, p, np.random.default_rng(3))
    l_sg = math.hypot(5, 7) * 0.5
    assert len(seen) == 5
    for it, (rho, l_gb) in enumerate(seen, start=1):
        assert rho == pytest.approx(0.1 + 0.5 * (it / 5) * min(l_sg / l_gb, 1.0), rel=1e-12), it
    assert len({round(r, 12) for r, _ in seen}) == 5  # a new rate every iteration
