"""The memory's compiled tick (:meth:`sim.agents.memory.ObstacleMemory.clear_update`, one call of
:func:`iaco_dwa._clear_kernels.memory_step`) leaves the memory as :meth:`~sim.agents.memory.ObstacleMemory.clear`
then :meth:`~sim.agents.memory.ObstacleMemory.update` leave it, bit for bit, over random scans and many ticks
(points cleared, points on the map kept, rays on the edge of a window handed to numpy); ahead of time and JIT."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from iaco_dwa._clear_kernels import memory_step
from iaco_dwa.grid import GridMap
from sim.agents.memory import ObstacleMemory
from sim.agents.perception import mapped_occupancy, on_map


def _edge_hits(rng: np.random.Generator, pts: np.ndarray, origin: tuple[float, float]) -> np.ndarray:
    """Rays whose bearings lie on the edge of some remembered points' windows (``asin(lateral / d)`` from the
    point's, as numpy computes it, give or take a few ulps), returning beyond the point."""
    rel = pts[rng.random(len(pts)) < 0.5] - np.array(origin)
    d = np.hypot(rel[:, 0], rel[:, 1])
    rel, d = rel[d > 0.03], d[d > 0.03]
    b = np.arctan2(rel[:, 1], rel[:, 0])
    half = np.arcsin(0.025 / d)
    hb = (
        b + rng.choice([-1.0, 1.0], len(d)) * half + rng.integers(-4, 5, len(d)) * np.spacing(np.abs(b) + 1.0)
    )
    hr = d + rng.uniform(0.06, 1.0, len(d))
    return np.array(origin) + np.stack([hr * np.cos(hb), hr * np.sin(hb)], axis=1)


def _map(rng: np.random.Generator) -> tuple[Any, tuple[float, float, float, int, np.ndarray]]:
    occ = rng.random((40, 40)) < 0.05
    g = GridMap(occ, resolution=0.1, origin=(-2.0, -2.0))
    cells = mapped_occupancy(g, 0.1)
    args = (
        float(g.origin[0]),
        float(g.origin[1]),
        float(g.resolution),
        int(g.height),
        np.ascontiguousarray(cells),
    )
    return (lambda p: on_map(g, cells, p)), args


@pytest.mark.parametrize("jit", [False, True])
def test_clear_update_equals_clear_then_update(
    compiled_kernels: Any, jit: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    if jit:
        monkeypatch.setattr(memory_step, "_direct", memory_step.jit())
    rng = np.random.default_rng(8)
    undecided = cleared = 0
    for run in range(12):
        fixed, args = _map(rng)
        a = ObstacleMemory(keep_s=float(rng.choice([0.5, 30.0])), blind=0.6)
        b = ObstacleMemory(keep_s=a.keep_s, blind=0.6)
        xy = np.array([0.0, 0.0])
        for tick in range(40):
            t = 0.1 * tick
            xy = xy + rng.normal(0, 0.05, 2)
            origin = (float(xy[0]), float(xy[1]))
            n = int(rng.integers(0, 300))
            ang = rng.uniform(-math.pi, math.pi, n)
            r = rng.uniform(0.15, float(rng.choice([0.8, 3.0, 5.0])), n)
            hits = xy + np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
            if tick % 5 == 3 and len(a._pts):  # rays on the edge of the remembered points' windows
                hits = np.vstack([hits, _edge_hits(rng, a._pts, origin)])
            new = hits[rng.random(len(hits)) < 0.6]
            before = len(b._pts)
            b.clear(origin, hits, fixed)
            cleared += len(b._pts) < before
            want = b.update(t, new, origin)
            k = memory_step.direct()(a._pts, a._t, *origin, np.ascontiguousarray(hits), 0.025, 0.05, 1e-9,
                                     *args, np.ascontiguousarray(new), t, t - a.keep_s, 0.6, 4.0, 0.05,
                                     np.empty((len(new) + len(a._pts), 2)), np.empty(len(new) + len(a._pts)))  # fmt: skip
            undecided += k < 0
            got = a.clear_update(t, origin, hits, new, args)
            assert got.dtype == want.dtype and np.array_equal(got, want), (run, tick)
            assert np.array_equal(a._t, b._t) and a._pts.flags.c_contiguous
    assert cleared > 50  # the clearing did forget points
    assert undecided > 0  # and the numpy path was taken for rays on a window's edge
