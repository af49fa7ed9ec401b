"""The colony: each equation on a hand-checkable case, presets, back-ends, determinism, failures."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iaco_dwa import aco
from iaco_dwa.aco import ACOParams
from iaco_dwa.benchmarks import CLASSIC_GOAL, CLASSIC_START, classic_20x20
from iaco_dwa.errors import MapError, ParameterError, ScenarioError
from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import MOVES, STEP, GridGraph
from iaco_dwa.plan import PLANNERS, get_planner
from iaco_dwa.search import anyangle, astar

FAST = dict(n_ants=10, n_iterations=8)


# ---------------------------------------------------------------- equations
def test_eq4_q0_schedule() -> None:
    assert aco.adaptive_q0(0, 100) == 1.0
    assert aco.adaptive_q0(50, 100) == pytest.approx(math.exp(-0.25), abs=1e-15)
    assert aco.adaptive_q0(100, 100) == pytest.approx(0.6065306597126334, abs=1e-15)


def test_eq8_rho_schedule() -> None:
    # 0.2 + (0.5 - 0.2) * (50/100) * (10/20) = 0.275
    assert aco.adaptive_rho(50, 100, 0.2, 0.5, 10.0, 20.0) == pytest.approx(0.275, abs=1e-15)
    assert aco.adaptive_rho(100, 100, 0.2, 0.5, 10.0, 10.0) == pytest.approx(0.5, abs=1e-15)
    assert aco.adaptive_rho(30, 100, 0.2, 0.5, 10.0, math.inf) == 0.2  # no best path yet


def test_eq1_mu_as_written_and_floored() -> None:
    cells = np.array([[3, 4], [5, 0], [0, 0], [0, 7]])
    mu = aco.angle_factor(cells, (0, 0), mu_min=0.05)
    # (3,4): |dx| = 4, L = 5 -> 0.8; (5,0): dx = 0 -> floor 0.05; goal -> 1; (0,7): dx = L -> 1
    np.testing.assert_allclose(mu, [0.8, 0.05, 1.0, 1.0], rtol=0, atol=1e-15)


def test_eq1_line_reading() -> None:
    cells = np.array([[0, 2], [2, 2], [4, 4], [0, 0]])
    mu = aco.line_factor(cells, (0, 0), (2, 2), mu_min=0.05)
    # (0,2): j->T = (2,0) against S->T = (2,2): cos 45 deg; goal: 1; behind the goal: floor; the start: 1
    np.testing.assert_allclose(mu, [math.sqrt(0.5), 1.0, 0.05, 1.0], rtol=0, atol=1e-15)


def test_candidate_pool_keeps_shortest_distinct() -> None:
    pool: list[tuple[float, np.ndarray]] = []
    a, b, c = np.array([0, 1]), np.array([0, 2]), np.array([0, 3])
    for ln, path in ((5.0, a), (3.0, b), (3.0, b), (4.0, c), (6.0, a)):
        aco._offer(pool, ln, path, 2)
    assert [(ln, q.tolist()) for ln, q in pool] == [(3.0, [0, 2]), (4.0, [0, 3])]


def test_eqs5_to_7_one_update_with_clamp() -> None:
    tau = np.ones((2, 8))
    # rho 0.5, Q 1: best edge (0, 1) with L_best 2 -> 0.5 + 0.5 * 1/2 = 0.75
    # worst edge (1, 2) with L_worst 4 -> 0.5 - 0.5 * 2/(2+4) = 1/3, clamped up to 0.4
    aco.reward_punish_update(
        tau, 0.5, 1.0, (np.array([0]), np.array([1])), 2.0, (np.array([1]), np.array([2])), 4.0, 0.4, 10.0
    )
    assert tau[0, 1] == pytest.approx(0.75, abs=1e-15)
    assert tau[1, 2] == 0.4
    assert tau[0, 0] == 0.5 and tau[1, 7] == 0.5
    tau = np.ones((2, 8))
    aco.reward_punish_update(tau, 0.5, 1.0, (np.array([0]), np.array([1])), 2.0, None, 4.0, 0.1, 0.6)
    assert tau[0, 1] == 0.6  # clamped down to tau_max


def test_ant_system_update_sums_deposits() -> None:
    tau = np.ones((1, 8))
    e = (np.array([0]), np.array([3]))
    aco.ant_system_update(tau, 0.3, 1.0, [e, e], [2.0, 4.0], 0.01, 100.0)
    assert tau[0, 3] == pytest.approx(0.7 + 0.5 + 0.25, abs=1e-15)
    assert tau[0, 0] == pytest.approx(0.7, abs=1e-15)


def _tiny_graph() -> tuple[np.ndarray, np.ndarray]:
    """Node 0 -> node 1 (move 1, weight 1) or node 2 = goal (move 2, weight 3); node 1 -> node 2 (move 2)."""
    nbr = np.full((3, 8), -1, dtype=np.int32)
    nbr[0, 1], nbr[0, 2], nbr[1, 2] = 1, 2, 2
    w = np.zeros((3, 8))
    w[0, 1], w[0, 2], w[1, 2] = 1.0, 3.0, 1.0
    return w, nbr


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 7])
def test_eq3_pseudo_random_choice_with_fixed_generator(backend: str, seed: int) -> None:
    w, nbr = _tiny_graph()
    walk = aco._get_walk(backend)
    n = 3
    out = dict(
        nodes=np.full((4, n), -1, np.int64),
        moves=np.full((4, n), -1, np.int64),
        length=np.zeros(4),
        nsteps=np.zeros(4, np.int64),
        arrived=np.zeros(4, bool),
    )
    q0 = 0.5
    walk(w, nbr, STEP, 0, 2, 4, q0, np.random.default_rng(seed), *out.values())
    u = np.random.default_rng(seed).random((4, 2))  # first step: one (q, r) pair per ant, ant-major
    for a in range(4):
        if u[a, 0] < q0:
            first = 2  # arg-max: weight 3 beats weight 1
        else:
            first = 1 if u[a, 1] * 4.0 < 1.0 else 2  # roulette over cumulative weights [1, 4]
        assert out["nodes"][a, 1] == first
        assert out["arrived"][a]
        assert out["nsteps"][a] == (1 if first == 2 else 2)


# ---------------------------------------------------------------- parameters and presets
def test_presets() -> None:
    c = ACOParams.classic()
    assert not (c.angle_heuristic or c.adaptive_q0 or c.reward_punish or c.adaptive_rho or c.optimise_path)
    s = ACOParams.simulation1()
    assert s.angle_heuristic and s.adaptive_q0 and s.reward_punish and s.adaptive_rho and not s.optimise_path
    i = ACOParams.iaco()
    assert i.optimise_path and i == ACOParams()
    assert (i.n_ants, i.n_iterations, i.alpha, i.beta, i.rho, i.Q) == (50, 100, 1.0, 7.0, 0.3, 1.0)


@pytest.mark.parametrize(
    ("kw", "msg"),
    [
        (dict(n_ants=0), "n_ants"),
        (dict(n_iterations=2.5), "n_iterations"),
        (dict(rho=1.0), "rho"),
        (dict(rho_min=0.6, rho_max=0.5), "rho_min"),
        (dict(beta=float("nan")), "beta"),
        (dict(tau_min=2.0), "tau_min"),
        (dict(q0=1.5), "q0"),
        (dict(smoothing="spline"), "smoothing"),
        (dict(backend="cuda"), "backend"),
        (dict(mu_mode="y_axis"), "mu_mode"),
        (dict(dead_end="retry"), "dead_end"),
        (dict(candidates=0), "candidates"),
    ],
)
def test_params_validated(kw: dict[str, object], msg: str) -> None:
    with pytest.raises(ParameterError, match=msg):
        ACOParams(**kw)  # type: ignore[arg-type]


def test_registry() -> None:
    # iaco-bt and iaco-ls: the large-map variants (backtracking ants; plus the shortcut local search)
    assert set(PLANNERS) == {"iaco", "aco", "sim1", "iaco-bt", "iaco-ls", "astar", "anyangle"}
    assert get_planner("iaco-bt")(classic_20x20(), CLASSIC_START, CLASSIC_GOAL).planner == "iaco-bt"
    with pytest.raises(ScenarioError, match="known: aco, anyangle, astar, iaco, iaco-bt, iaco-ls, sim1"):
        get_planner("rrt")


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_bad_start_goal_raise_map_error(name: str) -> None:
    g = classic_20x20()
    with pytest.raises(MapError, match="start"):
        get_planner(name)(g, (0, 6), (19, 19))
    with pytest.raises(MapError, match="goal"):
        get_planner(name)(g, (0, 0), (20, 19))


# ---------------------------------------------------------------- behaviour
def test_numpy_and_numba_backends_agree_bit_for_bit() -> None:
    g = classic_20x20()
    extra: list[dict[str, object]] = [
        {},
        dict(dead_end="backtrack"),
        dict(dead_end="backtrack", shortcut=True),
    ]
    for preset, kw in itertools.product((ACOParams.classic, ACOParams.simulation1), extra):
        a = aco.plan(g, CLASSIC_START, CLASSIC_GOAL, preset(backend="numpy", n_iterations=15, **kw), rng=3)
        b = aco.plan(g, CLASSIC_START, CLASSIC_GOAL, preset(backend="numba", n_iterations=15, **kw), rng=3)
        assert np.array_equal(a.cells, b.cells)
        assert np.array_equal(a.best_per_iteration, b.best_per_iteration)
        assert a.lost_ants == b.lost_ants and a.iterations == b.iterations


@pytest.mark.parametrize("name", ["aco", "sim1", "iaco"])
def test_same_seed_same_result(name: str) -> None:
    g = classic_20x20()
    a = get_planner(name)(g, CLASSIC_START, CLASSIC_GOAL, rng=5)
    b = get_planner(name)(g, CLASSIC_START, CLASSIC_GOAL, rng=np.random.default_rng(5))
    assert np.array_equal(a.cells, b.cells) and np.array_equal(a.waypoints, b.waypoints)
    assert np.array_equal(a.best_per_iteration, b.best_per_iteration)
    assert (a.length, a.turns, a.iterations, a.lost_ants) == (b.length, b.turns, b.iterations, b.lost_ants)


def test_classic_map_iaco_result() -> None:
    g = classic_20x20()
    r = get_planner("iaco")(g, CLASSIC_START, CLASSIC_GOAL, rng=0)
    assert r.success and r.reason == ""
    assert tuple(r.cells[0]) == CLASSIC_START and tuple(r.cells[-1]) == CLASSIC_GOAL
    assert r.best_per_iteration.shape == (100,)
    assert np.all(np.diff(r.best_per_iteration) <= 0)
    assert r.best_per_iteration[r.iterations - 1] == pytest.approx(r.grid_length, abs=1e-9)
    assert r.iterations == 1 or r.best_per_iteration[r.iterations - 2] > r.grid_length + 1e-9
    assert r.grid_length >= 37.8995 - 1e-4
    assert 36.9609 <= r.length <= r.grid_length
    assert g.path_clearance(r.waypoints) >= 0.175


def test_unreachable_goal_is_a_result_and_quick() -> None:
    g = GridMap.from_strings(["....", ".@@@", ".@..", ".@.."])
    t = time.perf_counter()
    for name in ("aco", "sim1", "iaco", "astar", "anyangle"):
        r = get_planner(name)(g, (0, 0), (3, 3))
        assert not r.success and r.reason == "goal unreachable from start"
        assert r.cells.shape == (0, 2) and math.isinf(r.length)
    assert time.perf_counter() - t < 2.0


def test_corner_rule_makes_diagonal_gap_unreachable() -> None:
    g = GridMap.from_strings([".@", "@."])
    assert not get_planner("aco")(g, (0, 0), (1, 1)).success
    r = aco.plan(g, (0, 0), (1, 1), ACOParams.classic(corner_cutting=True, **FAST), rng=0)
    assert r.success and r.grid_length == pytest.approx(math.sqrt(2), abs=1e-12)


def test_start_equals_goal() -> None:
    g = GridMap.from_strings(["..", ".."])
    r = get_planner("iaco")(g, (1, 1), (1, 1))
    assert r.success and r.cells.tolist() == [[1, 1]] and r.length == 0.0


# ---------------------------------------------------------------- properties on random maps
@st.composite
def maps(draw: st.DrawFn) -> tuple[GridMap, tuple[int, int], tuple[int, int]]:
    h = draw(st.integers(3, 8))
    w = draw(st.integers(3, 8))
    occ = np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w)), dtype=bool).reshape(h, w)
    occ &= np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)  # ~25 %
    s = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    g = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    occ[s] = False
    occ[g] = False
    return GridMap(occ), s, g


def _check_grid_path(grid: GridMap, cells: np.ndarray, s: tuple[int, int], g: tuple[int, int]) -> None:
    assert tuple(cells[0]) == s and tuple(cells[-1]) == g
    assert not grid.occupancy[cells[:, 0], cells[:, 1]].any()
    assert len({tuple(c) for c in cells.tolist()}) == len(cells)  # no revisits
    moves = {tuple(m) for m in MOVES.tolist()}
    for a, b in itertools.pairwise(cells):
        d = tuple((b - a).tolist())
        assert d in moves
        if d[0] != 0 and d[1] != 0:  # corner rule
            assert not grid.occupancy[a[0] + d[0], a[1]] and not grid.occupancy[a[0], a[1] + d[1]]


@settings(max_examples=40)
@given(
    maps(),
    st.integers(0, 2**31 - 1),
    st.sampled_from(["x_axis", "line"]),
    st.sampled_from(["drop", "punish", "backtrack"]),
    st.sampled_from(["paper", "greedy", "shortest"]),
    st.booleans(),
)
def test_colony_paths_are_legal_and_never_beat_the_optima(
    case: tuple[GridMap, tuple[int, int], tuple[int, int]],
    seed: int,
    mu: str,
    dead: str,
    smooth: str,
    cut: bool,
) -> None:
    grid, s, g = case
    graph = GridGraph.build(grid)
    nodes, opt = astar(graph, graph.node(s), graph.node(g))
    params = ACOParams.iaco(mu_mode=mu, dead_end=dead, smoothing=smooth, candidates=2, shortcut=cut, **FAST)
    r = aco.plan(grid, s, g, params, rng=seed)
    if not nodes.size:
        assert not r.success and r.reason == "goal unreachable from start"
        return
    if dead == "backtrack":  # a backtracking ant always arrives when the goal is reachable
        assert r.success and r.lost_ants == 0
    if not r.success:  # reachable, but every ant of these few iterations hit a dead end
        assert r.reason == "all ants lost in dead ends" and r.lost_ants == 80
        return
    _check_grid_path(grid, r.cells, s, g)
    assert r.grid_length >= opt - 1e-9
    assert r.length <= r.grid_length + 1e-9
    assert grid.path_clearance(r.waypoints) >= 0.175
    aa = anyangle(grid, s, g, 0.175)
    assert r.length >= float(np.hypot(*np.diff(grid.cell_to_world(aa), axis=0).T).sum()) - 1e-9


# ---------------------------------------------------------------- large-map departures
#: A pocket (row 2, columns 1-3) points straight at the goal behind the wall: greedy ants run into it.
POCKET = ["......", ".@@@@.", "....@.", ".@@@@.", "......"]
POCKET_PATH = [[2, 0], [1, 0], [0, 0], [0, 1], [0, 2], [0, 3], [0, 4], [0, 5], [1, 5], [2, 5]]


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_backtracking_ants_leave_a_dead_end_that_drops_every_greedy_ant(backend: str) -> None:
    g = GridMap.from_strings(POCKET)
    kw = dict(adaptive_q0=False, q0=1.0, optimise_path=False, n_ants=3, n_iterations=2, backend=backend)
    dropped = aco.plan(g, (2, 0), (2, 5), ACOParams.iaco(**kw), rng=0)
    # always the arg-max: (2, 1) is 4 cells from the goal, (1, 0) and (3, 0) 5.1: every ant enters the pocket
    assert not dropped.success and dropped.lost_ants == 3 * 2
    r = aco.plan(g, (2, 0), (2, 5), ACOParams.iaco(dead_end="backtrack", **kw), rng=0)
    # back out of (2, 3), (2, 2), (2, 1) to the start, then north (N before S on a tie) and round the top
    assert r.success and r.lost_ants == 0
    assert r.cells.tolist() == POCKET_PATH and r.grid_length == 9.0


def _path_arrays(graph: GridGraph, cells: list[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
    nodes = np.array([[graph.node(c) for c in cells]], dtype=np.int64)
    moves = np.array([[int(np.flatnonzero(graph.nbr[a] == b)[0]) for a, b in itertools.pairwise(nodes[0])]])
    return nodes, moves


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_shortcut_cuts_a_detour_by_hand(backend: str) -> None:
    graph = GridGraph.build(GridMap.from_strings(["...", "...", "..."]))
    # (0,0) down to (2,0), right, up to (1,1), then NE to (0,2): 4 + sqrt 2 cells
    nodes, moves = _path_arrays(graph, [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 2)])
    nsteps, arrived, length = np.array([5]), np.array([True]), np.array([4.0 + math.sqrt(2)])
    pos = np.full(graph.n, -1, dtype=np.int64)
    aco._get_shortcut(backend)(nodes, moves, nsteps, arrived, graph.nbr, STEP * 0.5, length, pos)
    # from (0,0) the furthest path cell one move away is (1,1) (SE), from there (0,2) (NE)
    assert nsteps[0] == 2 and graph.cells[nodes[0, :3]].tolist() == [[0, 0], [1, 1], [0, 2]]
    assert moves[0, :2].tolist() == [5, 4]
    assert length[0] == 2 * math.sqrt(2) * 0.5
    assert np.all(pos == -1)
    arrived[0] = False  # an ant that did not arrive is left alone
    length[0] = 7.0
    aco._get_shortcut(backend)(nodes, moves, nsteps, arrived, graph.nbr, STEP, length, pos)
    assert length[0] == 7.0 and nsteps[0] == 2


def test_large_map_variants_on_a_dungeon_problem(benchmarks) -> None:
    """den312d problem 15 (optimum 98.21 cells): the paper's IACO drops 100 % of its ants and ends 95 % long."""
    from iaco_dwa.benchmarks import load_movingai

    grid, problems = next((gr, p) for gr, p in load_movingai(benchmarks / "movingai") if "den312d" in gr.name)
    pr = problems[15]
    ratio = {}
    for name in ("iaco", "iaco-bt", "iaco-ls"):
        r = get_planner(name)(grid, pr.start, pr.goal, rng=0)
        assert r.success
        ratio[name] = r.grid_length / pr.optimal_length
        assert r.length <= r.grid_length + 1e-9
    assert ratio["iaco"] > 1.9
    assert ratio["iaco-bt"] < 1.2
    assert 1.0 - 1e-9 <= ratio["iaco-ls"] < 1.06
