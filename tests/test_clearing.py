"""Free-space clearing of the obstacle memory (sim.agents.clearing, ObstacleMemory.clear) and the tracker's
speed gate (MotionPredictor.speed_max)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from sim.agents.clearing import seen_through
from sim.agents.memory import ObstacleMemory
from sim.moving import MotionPredictor


def _brute(points: np.ndarray, origin: tuple[float, float], hits: np.ndarray, lateral: float, beyond: float):
    """Every point against every ray: the definition the sorted search must give."""
    rel = points - np.array(origin)
    d = hits - np.array(origin)
    r = np.hypot(d[:, 0], d[:, 1])
    u = d / r[:, None]
    along = rel @ u.T
    across = np.abs(rel[:, :1] * u[:, 1] - rel[:, 1:] * u[:, 0])
    return ((along > 0) & (across < lateral) & (r[None, :] > along + beyond)).any(axis=1)


def test_a_return_beyond_a_remembered_hit_clears_it_and_nothing_else() -> None:
    origin = (1.0, 2.0)
    hits = np.array([[3.0, 2.0], [1.0, 2.6]])  # rays east (2 m) and north (0.6 m)
    points = np.array([
        [1.22, 2.0],  # on the east ray, 0.22 m: within any keep radius, cleared all the same
        [2.96, 2.0],  # on it, but only 0.04 m before the return: within a cell of it, kept
        [3.50, 2.0],  # behind the return, kept
        [2.00, 2.03],  # 3 cm off the east ray's line: kept
        [2.00, 2.01],  # 1 cm off it: cleared
        [1.0, 2.56],  # on the north ray, 0.04 m before the return
        [1.0, 2.3],  # on it, 0.3 m before: cleared
        [0.0, 2.0],  # west: no ray there (a missing return), kept
    ])  # fmt: skip
    got = seen_through(points, origin, hits, lateral=0.025, beyond=0.05)
    np.testing.assert_array_equal(got, [True, False, False, False, True, False, True, False])


def test_no_return_clears_nothing() -> None:
    points = np.array([[0.2, 0.0], [1.0, 1.0]])
    assert not seen_through(points, (0.0, 0.0), np.zeros((0, 2)), 0.025, 0.05).any()


def test_bearings_across_the_wrap_are_compared() -> None:
    # a ray due west (bearing pi) and a point just south of it (bearing -pi + small)
    hits = np.array([[-3.0, 0.0]])
    points = np.array([[-1.0, -0.01]])
    assert seen_through(points, (0.0, 0.0), hits, 0.025, 0.05).all()


@given(st.integers(0, 10_000))
def test_sorted_search_is_the_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    origin = (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)))
    n = int(rng.integers(1, 80))
    ang = rng.uniform(-math.pi, math.pi, n)
    r = rng.uniform(0.15, 6.0, n)
    hits = np.array(origin) + np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    points = np.array(origin) + rng.uniform(-4, 4, (int(rng.integers(0, 200)), 2))
    near = hits[: n // 2] * rng.uniform(0.2, 1.0, (n // 2, 1)) + rng.normal(0, 0.02, (n // 2, 2))
    points = np.vstack([points, near])  # many points near the rays' lines
    got = seen_through(points, origin, hits, 0.025, 0.05)
    want = _brute(points, origin, hits, 0.025, 0.05) & (np.hypot(*(points - np.array(origin)).T) > 0.025)
    np.testing.assert_array_equal(got, want)


def test_memory_forgets_a_hit_inside_its_keep_radius_only_when_seen_through() -> None:
    mem = ObstacleMemory(keep_s=1.0, blind=0.25)
    mem.update(0.0, np.array([[0.22, 0.0]]), (0.0, 0.0))
    # 5 s later, no return on that bearing (a dropout or nothing in range): kept, it lies in the keep radius
    mem.clear((0.0, 0.0), np.array([[0.0, 3.0]]))
    assert len(mem.update(5.0, np.zeros((0, 2)), (0.0, 0.0))) == 1
    # a return 4 m beyond it on the same bearing: the ray crossed where it was
    mem.clear((0.0, 0.0), np.array([[4.0, 0.001]]))
    assert len(mem.update(5.1, np.zeros((0, 2)), (0.0, 0.0))) == 0


def test_hits_on_the_map_are_never_cleared() -> None:
    mem = ObstacleMemory(keep_s=10.0, blind=0.25)
    mem.update(0.0, np.array([[1.0, 0.0], [2.0, 0.0]]), (0.0, 0.0))
    on_box = lambda pts: pts[:, 0] > 1.5  # noqa: E731 - the second hit lies on a mapped box
    mem.clear((0.0, 0.0), np.array([[4.0, 0.0]]), on_box)
    np.testing.assert_array_equal(mem.update(0.1, np.zeros((0, 2)), (0.0, 0.0)), [[2.0, 0.0]])


def test_speed_gate_keeps_a_fast_mover() -> None:
    blob = np.array([[2.0, 0.0], [2.0, 0.05], [2.0, 0.1]])
    step = np.array([0.0, 0.35])  # 3.5 m/s at 10 Hz: beyond the fixed 0.3 m gate
    fixed, gated = MotionPredictor(), MotionPredictor(speed_max=2.5)
    for p in (fixed, gated):
        p.moving_points(0.0, blob)
    _, v_fixed, _ = fixed.moving_points(0.1, blob + step)
    assert len(v_fixed) == 0  # lost: a new, still cluster
    _, v_gated, _ = gated.moving_points(0.1, blob + step)
    # 0.35 m lies within 2.5 m/s x 0.1 s + the 0.15 m cluster gap: the same cluster (smoothed against the
    # new track's zero, as before)
    np.testing.assert_allclose(v_gated, np.broadcast_to([0.0, 1.75], v_gated.shape), atol=1e-9)
    far = MotionPredictor(speed_max=2.5)
    far.moving_points(0.0, blob)
    _, v_far, _ = far.moving_points(0.1, blob + np.array([0.0, 0.45]))  # beyond 0.4 m: lost
    assert len(v_far) == 0


def test_dynabarn_world_12_no_longer_stands_before_hits_of_a_cylinder_that_went(benchmarks) -> None:  # type: ignore[no-untyped-def]
    """Time scale 0.7, world 12: a cylinder's hits 0.22-0.25 m ahead, inside the 0.25 m keep radius, held the
    robot 0.3 m from the start for ever; the rays that pass them now clear them (about 10 s CPU)."""
    from sim.dynabarn import dynabarn_by_name
    from sim.episode import run_episode

    s = dynabarn_by_name("dynabarn:12@0.7", benchmarks / "dynabarn")
    kept = run_episode(s.with_(params={**s.params, "agent.memory_clear": False}), seed=0)
    assert kept.outcome != "reached"
    cleared = run_episode(s, seed=0)  # the default profile clears
    assert cleared.outcome == "reached"
