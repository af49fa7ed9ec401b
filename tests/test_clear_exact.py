"""Issue 17: the free-space clearing's compiled loop (:mod:`iaco_dwa._clear_kernels`) gives the numpy code's
answer (:func:`sim.agents.clearing.seen_through_numpy`), point for point, on random scans and on rays placed on
the edge of a point's bearing window, where numpy's and the C library's ``arctan2``/``arcsin`` can disagree in
the last bit (there the loop hands the call to numpy, and must say so)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from iaco_dwa._clear_kernels import EPS, _seen_through_py
from iaco_dwa._clear_kernels import seen_through as kernel
from sim.agents.clearing import passed, seen_through_numpy
from sim.agents.memory import ObstacleMemory

LAT, BEYOND = 0.025, 0.05  # the memory's: half a 0.05 m cell, one cell


def _scan(rng: np.random.Generator) -> tuple[np.ndarray, tuple[float, float], np.ndarray]:
    """A scan's hits round an origin and remembered points, many of them near the rays' lines."""
    origin = (float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)))
    n = int(rng.integers(1, 400))
    ang = rng.uniform(-math.pi, math.pi, n)
    r = rng.uniform(0.15, 6.0, n)
    hits = np.array(origin) + np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    points = np.array(origin) + rng.uniform(-4, 4, (int(rng.integers(0, 300)), 2))
    m = n // 2
    near = np.array(origin) + (hits[:m] - np.array(origin)) * rng.uniform(0.05, 1.0, (m, 1))
    points = np.vstack([points, near + rng.normal(0, 0.02, (m, 2))])
    return points, origin, hits


def _edge_scan(rng: np.random.Generator) -> tuple[np.ndarray, tuple[float, float], np.ndarray]:
    """Points each with a ray whose bearing lies on the edge of the point's window, ``asin(lateral / d)``
    away (as numpy computes it), give or take a few ulps: the ray's line passes ``lateral`` from the point."""
    origin = (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)))
    k = 200
    d = rng.uniform(0.03, 3.0, k)
    pb = rng.uniform(-math.pi, math.pi, k)
    pb[: k // 10] = math.pi - rng.uniform(0, 1e-3, k // 10)  # across the wrap too
    pts = np.array(origin) + np.stack([d * np.cos(pb), d * np.sin(pb)], axis=1)
    rel = pts - np.array(origin)
    b_np = np.arctan2(rel[:, 1], rel[:, 0])
    half = np.arcsin(LAT / np.hypot(rel[:, 0], rel[:, 1]))
    side = rng.choice([-1.0, 1.0], k)
    ulps = rng.integers(-4, 5, k) * np.spacing(np.abs(b_np) + 1.0)
    hb = b_np + side * half + ulps
    hr = d + rng.uniform(0.06, 2.0, k)
    hits = np.array(origin) + np.stack([hr * np.cos(hb), hr * np.sin(hb)], axis=1)
    return pts, origin, hits


def _kernel(
    points: np.ndarray, origin: tuple[float, float], hits: np.ndarray, fn: Any
) -> tuple[int, np.ndarray]:
    out = np.empty(len(points), dtype=bool)
    n = fn(
        np.ascontiguousarray(points), origin[0], origin[1], np.ascontiguousarray(hits), LAT, BEYOND, EPS, out
    )
    return int(n), out


@pytest.mark.parametrize("seed", range(40))
def test_clearing_loop_is_numpy_on_random_scans(seed: int) -> None:
    points, origin, hits = _scan(np.random.default_rng(seed))
    want = seen_through_numpy(points, origin, hits, LAT, BEYOND)
    got, n = passed(points, origin, hits, LAT, BEYOND)
    assert np.array_equal(got, want) and n == int(want.sum())
    k, out = _kernel(points, origin, hits, kernel)
    assert k == n and np.array_equal(out, want)  # decided by the loop itself, not handed to numpy


def test_clearing_loop_on_the_window_edge_decides_as_numpy_or_hands_over() -> None:
    rng = np.random.default_rng(3)
    handed = 0
    for _ in range(30):
        points, origin, hits = _edge_scan(rng)
        want = seen_through_numpy(points, origin, hits, LAT, BEYOND)
        got, n = passed(points, origin, hits, LAT, BEYOND)
        assert np.array_equal(got, want) and n == int(want.sum())
        k, out = _kernel(points, origin, hits, kernel)
        if k < 0:
            handed += 1
        else:
            assert np.array_equal(out, want)
        kp, outp = _kernel(points, origin, hits, _seen_through_py)  # the plain loop numba compiles
        assert kp < 0 or np.array_equal(outp, want)
    assert handed > 0  # the edge cases did reach the hand-over


def test_clearing_loop_degenerate_inputs() -> None:
    o = (0.0, 0.0)
    empty = np.zeros((0, 2))
    pts = np.array([[1.0, 0.0], [0.01, 0.0], [np.nan, 0.0]])
    for hits in (empty, np.array([[0.0, 0.0], [3.0, 0.0]]), np.array([[np.nan, 1.0], [3.0, 0.0]])):
        with np.errstate(invalid="ignore"):  # numpy's unit vector of a ray of length 0
            want = seen_through_numpy(pts, o, hits, LAT, BEYOND)
        assert np.array_equal(passed(pts, o, hits, LAT, BEYOND)[0], want)
    assert passed(empty, o, np.array([[1.0, 0.0]]), LAT, BEYOND)[0].shape == (0,)


def test_compiled_clearing_equals_the_jit(compiled_kernels: Any) -> None:
    rng = np.random.default_rng(11)
    for _ in range(10):
        points, origin, hits = _scan(rng)
        assert _kernel(points, origin, hits, compiled_kernels.seen_through)[1].tobytes() == (
            _kernel(points, origin, hits, kernel.jit())[1].tobytes()
        )


def test_memory_clear_keeps_what_the_numpy_clearing_kept() -> None:
    """:meth:`ObstacleMemory.clear` (asks ``fixed`` of the passed points only) against the old whole-memory form."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        points, origin, hits = _scan(rng)
        x0 = origin[0]
        fixed = lambda p, x0=x0: p[:, 0] > x0  # noqa: E731 - half the plane "on the map"
        mem = ObstacleMemory(keep_s=10.0, blind=0.25)
        mem._pts, mem._t = points.copy(), np.arange(len(points), dtype=float)
        mem.clear(origin, hits, fixed)
        gone = seen_through_numpy(points, origin, hits, LAT, BEYOND) & ~fixed(points)
        assert np.array_equal(mem._pts, points[~gone]) and np.array_equal(mem._t, np.flatnonzero(~gone))
