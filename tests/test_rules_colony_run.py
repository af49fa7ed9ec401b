"""The colony run's other modes, each on a small map: the line reading of Eq (1) in the weights, local search
(shortcut), dead ends punished, the iteration-best reward, the seed handling and the run's summary fields."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest

from iaco_dwa.colony import run as colony_run
from iaco_dwa.colony.equations import line_factor
from iaco_dwa.colony.params import ACOParams
from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import GridGraph


def _graph() -> tuple[GridGraph, int, int]:
    occ = np.zeros((6, 7), dtype=bool)
    occ[1:5, 3] = True  # a wall to go round
    occ[4, 5:7] = True  # and a dead-end pocket at the bottom right
    graph = GridGraph.build(GridMap(occ, resolution=0.5))
    return graph, graph.node((4, 1)), graph.node((1, 5))


def test_line_reading_of_eq1_in_the_first_weights(monkeypatch: pytest.MonkeyPatch) -> None:
    graph, start, goal = _graph()
    seen: list[np.ndarray] = []

    def walk(w: np.ndarray, *args: Any) -> None:
        seen.append(w.copy())
        args[-1][:] = False

    monkeypatch.setattr(colony_run, "_get_walk", lambda backend, backtrack=False: walk)
    p = ACOParams(n_ants=2, n_iterations=1, backend="numpy", mu_mode="line", alpha=1.0, beta=2.0, lam=1.5)
    colony_run.run_colony(graph, start, goal, p, np.random.default_rng(0))
    tau0 = p.Q / (math.hypot(3, 4) * 0.5)  # L_SG: start (4, 1) to goal (1, 5), 5 cells of 0.5 m
    mu = line_factor(graph.cells, (4, 1), (1, 5), p.mu_min)
    want = np.zeros((graph.n, 8))
    for i in range(graph.n):
        for k in range(8):
            j = graph.nbr[i, k]
            if j >= 0:
                d = math.hypot(*(graph.cells[j] - graph.cells[goal]))
                want[i, k] = tau0 * (1.0 / max(d, 0.5)) ** 2 * mu[j] ** 1.5
    np.testing.assert_allclose(seen[0], want, rtol=1e-12, atol=0)


def _legal(graph: GridGraph, nodes: np.ndarray, start: int, goal: int) -> float:
    assert nodes[0] == start and nodes[-1] == goal
    total = 0.0
    for a, b in itertools.pairwise(nodes):
        assert b in graph.nbr[a], (a, b)
        total += math.hypot(*(graph.cells[b] - graph.cells[a])) * 0.5
    return total


@pytest.mark.parametrize(
    "kw",
    [
        dict(shortcut=True),
        dict(dead_end="punish"),
        dict(elitist=False),
        dict(dead_end="backtrack"),
        dict(adaptive_rho=False, alpha=2.0),
    ],
)
def test_every_mode_finds_a_legal_path_and_reports_it(kw: dict[str, Any]) -> None:
    graph, start, goal = _graph()
    p = ACOParams(n_ants=12, n_iterations=8, backend="numpy", **kw)
    run = colony_run.run_colony(graph, start, goal, p, np.random.default_rng(1))
    assert math.isfinite(run.best_length) and run.best_length == pytest.approx(_legal(graph, run.best_nodes,
                                                                                      start, goal))  # fmt: skip
    assert run.best_length >= (3 * math.sqrt(2) + 3) * 0.5 - 1e-9  # never below the optimum round the wall
    curve = run.best_per_iteration
    assert curve.shape == (8,) and np.all(np.diff(curve) <= 1e-12) and curve[-1] == run.best_length
    k = run.iterations  # the first iteration at the final best
    assert curve[k - 1] == run.best_length and (k == 1 or curve[k - 2] > run.best_length + 1e-9)
    assert np.array_equal(run.candidates[0], run.best_nodes)
    assert 0 <= run.lost_ants <= 12 * 8


def test_shortcut_shortens_the_first_iterations_walks() -> None:
    # the same seed gives the same first walks (same weights, same draws); local search only removes detours
    graph, start, goal = _graph()
    plain = colony_run.run_colony(graph, start, goal, ACOParams(n_ants=12, n_iterations=1, backend="numpy"),
                                  np.random.default_rng(5))  # fmt: skip
    cut = colony_run.run_colony(graph, start, goal, ACOParams(n_ants=12, n_iterations=1, backend="numpy",
                                                              shortcut=True), np.random.default_rng(5))  # fmt: skip
    assert cut.best_length <= plain.best_length + 1e-9 and math.isfinite(cut.best_length)


def test_seeds_and_a_never_arriving_colony() -> None:
    assert colony_run._generator(None).random() == np.random.default_rng(0).random()
    assert colony_run._generator(7).random() == np.random.default_rng(7).random()
    assert colony_run._generator(np.int64(7)).random() == np.random.default_rng(7).random()
    for bad in (True, 1.5, "7"):
        with pytest.raises(
            ParameterError, match="^rng must be a numpy.random.Generator, an int seed or None, got "
        ):
            colony_run._generator(bad)  # type: ignore[arg-type]
    assert colony_run._first(np.array([3.0, 2.0, 2.0]), 2.0) == 2
    assert colony_run._first(np.array([math.inf, math.inf]), math.inf) == 0
