"""The compiled static DWA step (:mod:`iaco_dwa.dwa.fast`) gives the parts pipeline's decision bit for bit, and
only the paper's parts take it (issue 17).

Equality is exact (the bytes of every array, NaN and signed zeros included), on random states, obstacles and
options, and on the edges: no obstacle, one candidate, nothing admissible, a speed cap, kept trajectories.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from iaco_dwa._kernels import HAVE_NUMBA
from iaco_dwa.dwa import (
    PAPER_DWA,
    DWADecision,
    DWAParams,
    DWAParts,
    DWAPlanner,
    DWAWeights,
    HeadingCritic,
    MovingPoints,
    Obstacles,
    RobotState,
    fast,
)

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="the compiled step needs numba")

FIELDS = ("v", "w", "admissible", "reason", "trajectory", "candidates", "admissible_mask", "clearance", "total",
          "chosen", "trajectories")  # fmt: skip


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and (a == b or (a != a and b != b))


def assert_same_decision(got: DWADecision, want: DWADecision) -> None:
    for f in FIELDS:
        a, b = getattr(got, f), getattr(want, f)
        assert (a is None) == (b is None), f
        assert a is None or _same(a, b), f
    assert len(got.critics) == len(want.critics)
    for c, d in zip(got.critics, want.critics, strict=True):
        assert (c.name, c.weight) == (d.name, d.weight)
        assert _same(c.raw, d.raw) and _same(c.normalised, d.normalised), c.name


def _pair(params: DWAParams) -> tuple[DWAPlanner, DWAPlanner]:
    fast_planner, parts = DWAPlanner(params), DWAPlanner(params, compiled=False)
    assert fast_planner.compiled and not parts.compiled
    return fast_planner, parts


def _random_case(rng: np.random.Generator) -> tuple[DWAParams, tuple[Any, ...], dict[str, Any]]:
    params = DWAParams(
        v_min=float(rng.choice([0.0, -0.1])),
        velocity_score=str(rng.choice(["abs", "forward"])),
        normalisation=str(rng.choice(["sum", "minmax"])),
        w_resolution=float(rng.choice([math.radians(1.0), math.radians(2.5)])),
    )
    v = float(rng.choice([0.0, -0.0, 0.02, rng.uniform(-0.1, 0.6), 2.0]))
    w = float(rng.choice([0.0, -0.0, math.radians(5.0), rng.uniform(-0.5, 0.5), 5.0]))
    state = RobotState(*rng.uniform(-3, 3, 2), float(rng.uniform(-math.pi, math.pi)), v, w)
    m = int(rng.choice([0, 1, 3, 60, 400]))
    spread = rng.uniform(-2, 2, (m, 2)) * rng.uniform(0.2, 1.5)
    pts = np.round(np.array([state.x, state.y]) + spread, int(rng.integers(1, 4)))
    obstacles = Obstacles.from_points(pts, float(rng.choice([0.0, 0.035])))
    goal = rng.uniform(-5, 5, 2) if rng.random() < 0.9 else np.array([state.x, state.y])
    weights = DWAWeights(*(float(x) for x in rng.choice([0.0, 0.1, rng.uniform(0, 1)], 3)))
    kwargs = {
        "angular_correction": bool(rng.integers(2)),
        "keep_trajectories": bool(rng.integers(2)),
        "v_cap": float(rng.choice([math.inf, 0.0, 0.2, rng.uniform(0, 0.5)])),
    }
    return params, (state, goal, obstacles, weights), kwargs


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_step_is_the_parts_decision(seed: int) -> None:
    rng = np.random.default_rng(seed)
    seen = {"ok": 0, "none": 0, "one": 0, "empty": 0, "capped": 0, "kept": 0}
    for k in range(300):
        params, args, kwargs = _random_case(rng)
        fast_planner, parts = _pair(params)
        got, want = fast_planner.plan(*args, **kwargs), parts.plan(*args, **kwargs)
        assert_same_decision(got, want)
        seen["ok" if want.admissible else "none"] += 1
        seen["one"] += len(want.candidates) == 1
        seen["empty"] += len(args[2]) == 0
        seen["capped"] += math.isfinite(kwargs["v_cap"]) and bool(
            (want.candidates[:, 0] > kwargs["v_cap"]).any()
        )
        seen["kept"] += want.trajectories is not None
        assert k or got is not want
    assert all(n > 5 for n in seen.values()), seen  # every edge was met


def test_the_carton_room_scene_is_the_parts_decision() -> None:
    """The paper's parameters on a scene like the carton room's: walls, a box, the robot moving."""
    from experiments.bench.bench_dwa import scene_points

    obstacles = Obstacles.from_points(scene_points())
    fast_planner, parts = _pair(DWAParams())
    mixed = 0
    for v, w, corr in ((0.3, math.radians(3.0), True), (0.0, 0.0, False), (0.5, -0.2, True)):
        state = RobotState(0.0, 0.0, 0.0, v, w)
        for cap in (math.inf, 0.1):
            got = fast_planner.plan(state, (4.0, 0.0), obstacles, DWAWeights(0.2, 0.1, 0.1), corr, v_cap=cap)
            want = parts.plan(state, (4.0, 0.0), obstacles, DWAWeights(0.2, 0.1, 0.1), corr, v_cap=cap)
            assert_same_decision(got, want)
            assert got.admissible
            mixed += 0 < got.admissible_mask.sum() < len(got.candidates)
    assert mixed >= 3  # admissible and rejected candidates in one set


def test_nothing_admissible_stops_and_turns_as_the_parts_do() -> None:
    ring = [(math.cos(a) * 0.1, math.sin(a) * 0.1) for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)]
    fast_planner, parts = _pair(DWAParams())
    state = RobotState(0.0, 0.0, 0.3, 0.2, 0.1)
    got = fast_planner.plan(state, (3.0, 1.0), Obstacles.from_points(ring), DWAWeights(0.2, 0.1, 0.1))
    want = parts.plan(state, (3.0, 1.0), Obstacles.from_points(ring), DWAWeights(0.2, 0.1, 0.1))
    assert not want.admissible and want.chosen == -1
    assert_same_decision(got, want)


def test_wide_sweeps_and_many_points_run_the_parts(monkeypatch: pytest.MonkeyPatch) -> None:
    """Arcs sweeping pi or more (the sampled clearance) and more than MAX_POINTS points: the compiled step
    declines, and the planner's decision is the parts'."""
    wide = DWAParams(w_max=2.0, accel_w=20.0, horizon=3.0)
    state = RobotState(0.0, 0.0, 0.0, 0.2, 1.5)
    obstacles = Obstacles.from_points(np.random.default_rng(0).uniform(-2, 2, (80, 2)))
    args = (state, (2.0, 1.0), obstacles, DWAWeights(0.2, 0.1, 0.1))
    assert fast.plan_static(wide, PAPER_DWA, *args, False, False, None, math.inf) is None
    many = Obstacles.from_points(np.random.default_rng(1).uniform(-9, 9, (fast.MAX_POINTS + 1, 2)))
    assert fast.plan_static(DWAParams(), PAPER_DWA, state, (2.0, 1.0), many, args[3], False, False, None,
                            math.inf) is None  # fmt: skip
    for params, obs in ((wide, obstacles), (DWAParams(), many)):
        fast_planner, parts = _pair(params)
        assert_same_decision(fast_planner.plan(state, (2.0, 1.0), obs, args[3]),
                             parts.plan(state, (2.0, 1.0), obs, args[3]))  # fmt: skip


@dataclass(frozen=True)
class _TwiceHeading(HeadingCritic):
    """A user's critic: the heading, doubled."""

    def score(self, ctx: Any) -> np.ndarray:
        return 2.0 * super().score(ctx)


def test_other_parts_and_moving_obstacles_take_the_parts_path(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = _spy_plan_static(monkeypatch)
    obstacles = Obstacles.from_points([(1.0, 0.4), (1.2, -0.5)])
    args = (RobotState(0.0, 0.0, 0.0, 0.2, 0.0), (3.0, 0.0), obstacles, DWAWeights(0.2, 0.1, 0.1))
    custom = DWAParts(PAPER_DWA.generators, PAPER_DWA.checks, (_TwiceHeading(), *PAPER_DWA.critics[1:]),
                      PAPER_DWA.fallbacks)  # fmt: skip
    planner = DWAPlanner(parts=custom)
    assert not planner.compiled
    d = planner.plan(*args)
    assert not calls and d.critic("heading").raw.max() > math.pi  # the user's critic scored
    copy = DWAPlanner(parts=DWAParts(*(tuple(type(p)() for p in g) for g in (
        PAPER_DWA.generators, PAPER_DWA.checks, PAPER_DWA.critics, PAPER_DWA.fallbacks))))  # fmt: skip
    assert copy.compiled  # an equal copy of the paper's parts is the paper's parts
    moving = MovingPoints([(2.0, 0.0)], [(-0.5, 0.0)], 0.1)
    paper = DWAPlanner()
    d_moving = paper.plan(*args, moving=moving)
    assert not calls and len(d_moving.candidates) > len(
        paper.plan(*args).candidates
    )  # braking paths: moving parts
    calls.clear()
    paper.plan(*args, moving=MovingPoints(np.zeros((0, 2)), np.zeros((0, 2))))  # none moves: the static step
    assert calls == [1]


def _spy_plan_static(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    calls: list[int] = []
    real = fast.plan_static

    def spy(*a: Any) -> Any:
        calls.append(1)
        return real(*a)

    monkeypatch.setattr("iaco_dwa.dwa.planner.plan_static", spy)
    return calls


def test_parts_assigned_after_construction_are_the_ones_that_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """``planner.parts = ...`` (e.g. on ``IDWA.planner``) is honoured: the user's critic scores, not the paper's
    compiled one (review s9 F1); assigning the paper's parts back takes the compiled step again."""
    calls = _spy_plan_static(monkeypatch)
    obstacles = Obstacles.from_points([(1.0, 0.4), (1.2, -0.5)])
    args = (RobotState(0.0, 0.0, 0.0, 0.2, 0.0), (3.0, 0.0), obstacles, DWAWeights(0.2, 0.1, 0.1))
    custom = DWAParts(PAPER_DWA.generators, PAPER_DWA.checks, (_TwiceHeading(), *PAPER_DWA.critics[1:]),
                      PAPER_DWA.fallbacks)  # fmt: skip
    planner = DWAPlanner()
    planner.parts = custom
    assert not planner.compiled
    d = planner.plan(*args)
    assert not calls and d.critic("heading").raw.max() > math.pi  # the user's critic scored
    assert_same_decision(d, DWAPlanner(parts=custom).plan(*args))
    planner.parts = PAPER_DWA
    assert planner.compiled
    assert_same_decision(planner.plan(*args), DWAPlanner(compiled=False).plan(*args))
    assert calls == [1]
    off = DWAPlanner(compiled=False)
    off.parts = PAPER_DWA  # compiled=False stays off whatever the parts
    assert not off.compiled


def test_the_env_switch_runs_the_parts_with_the_same_decision(monkeypatch: pytest.MonkeyPatch) -> None:
    """``IACO_DWA_COMPILED_DWA=0`` (README) gives the parts pipeline, with the compiled step's decision."""
    calls = _spy_plan_static(monkeypatch)
    rng = np.random.default_rng(11)
    monkeypatch.setenv("IACO_DWA_COMPILED_DWA", "0")
    cases = [_random_case(rng) for _ in range(20)]
    off = [DWAPlanner(params) for params, _, _ in cases]
    assert not any(p.compiled for p in off)
    got = [p.plan(*args, **kwargs) for p, (_, args, kwargs) in zip(off, cases, strict=True)]
    assert not calls
    monkeypatch.setenv("IACO_DWA_COMPILED_DWA", "1")
    for d, (params, args, kwargs) in zip(got, cases, strict=True):
        on = DWAPlanner(params)
        assert on.compiled
        assert_same_decision(d, on.plan(*args, **kwargs))
    assert calls


def test_the_compiled_nearest_distance_is_numpys(monkeypatch: pytest.MonkeyPatch) -> None:
    import iaco_dwa.dwa.obstacles as obstacles_mod

    rng = np.random.default_rng(5)
    for k in range(200):
        pts = np.round(rng.uniform(-3, 3, (int(rng.integers(1, 500)), 2)), int(rng.integers(1, 4)))
        obs = Obstacles.from_points(pts, float(rng.choice([0.0, 0.035])))
        x, y = (
            float(v) for v in (pts[0] if k % 5 == 0 else rng.uniform(-4, 4, 2))
        )  # now and then on a point
        got = obs.nearest_distance(x, y)
        monkeypatch.setattr(obstacles_mod, "HAVE_NUMBA", False)
        want = obs.nearest_distance(x, y)
        monkeypatch.setattr(obstacles_mod, "HAVE_NUMBA", True)
        assert type(got) is type(want) and got == want and math.copysign(1, got) == math.copysign(1, want), k
    for x, y in ((math.nan, 0.0), (0.0, math.nan), (math.inf, 0.0), (-math.inf, math.nan), (1e18, -1e18)):
        obs = Obstacles.from_points(
            [(1.0, 0.5), (-2.0, 0.25)], 0.035
        )  # review s9 F5: NaN, not "nothing near"
        got = obs.nearest_distance(x, y)
        monkeypatch.setattr(obstacles_mod, "HAVE_NUMBA", False)
        want = obs.nearest_distance(x, y)
        monkeypatch.setattr(obstacles_mod, "HAVE_NUMBA", True)
        assert type(got) is type(want) and (got == want or (got != got and want != want)), (x, y, got, want)


class _Inflated(Obstacles):
    """A user's obstacles that measure distance their own way: every surface 0.3 m nearer than the geometry."""

    def distance(self, xy: np.ndarray, upper_bound: float = math.inf) -> np.ndarray:
        return super().distance(xy, upper_bound + 0.3) - 0.3

    def _arc_distance(self, *a: Any, **k: Any) -> np.ndarray:  # what StaticClearance asks
        return super()._arc_distance(*a, **k) - 0.3


def test_an_obstacles_subclass_runs_the_parts_with_its_own_distance(monkeypatch: pytest.MonkeyPatch) -> None:
    """The compiled step measures the clearance itself; obstacles of a subclass (review s9: their distance
    methods were bypassed) take the parts pipeline, which asks them."""
    calls = _spy_plan_static(monkeypatch)
    pts = [(1.5, 0.8), (1.8, -0.9), (2.5, 0.1)]
    args = (RobotState(0.0, 0.0, 0.0, 0.2, 0.0), (3.0, 0.0))
    weights = DWAWeights(0.2, 0.1, 0.1)
    planner = DWAPlanner()
    assert planner.compiled
    mine = planner.plan(*args, _Inflated.from_points(pts), weights)
    assert not calls
    assert_same_decision(mine, DWAPlanner(compiled=False).plan(*args, _Inflated.from_points(pts), weights))
    plain = planner.plan(*args, Obstacles.from_points(pts), weights)
    assert calls == [1]
    nearer = mine.clearance < plain.clearance  # the subclass's distance was the one asked
    assert (mine.clearance <= plain.clearance).all() and nearer.any()
