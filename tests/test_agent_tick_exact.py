"""The agent's per-tick speed-ups give exactly the numbers of the plain computations they replace (issue 17).

Each reference below is the computation as it was before (np.unique over the voxels, a KD-tree query, one
square root per point): equality is exact (``==``), not approximate, because the behaviour fingerprint hashes
every command.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.spatial import cKDTree

from iaco_dwa._kernels import _arc_point_min_py, arc_point_min
from iaco_dwa.dwa import Obstacles, RobotState
from iaco_dwa.dwa.obstacles import BRUTE_FORCE_POINTS
from iaco_dwa.dwa.trajectories import _arc_geometry
from sim.agents.confirm import _sorted_unique
from sim.agents.memory import ObstacleMemory


def _reference_update(mem: dict[str, np.ndarray], m: ObstacleMemory, t: float, points: np.ndarray,
                      xy: tuple[float, float]) -> np.ndarray:  # fmt: skip
    """The memory update as it was written with ``np.unique``."""
    new = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = np.concatenate([new, mem["pts"]])
    ts = np.concatenate([np.full(len(new), t), mem["t"]])
    dist = np.hypot(pts[:, 0] - xy[0], pts[:, 1] - xy[1])
    keep = ((ts >= t - m.keep_s) | (dist <= m.blind)) & (dist <= m.keep_range)
    pts, ts = pts[keep], ts[keep]
    if len(pts):
        ij = np.floor(pts / m.voxel).astype(np.int64)
        keys = ij[:, 0] * 1_000_003 + ij[:, 1]
        _, first = np.unique(keys, return_index=True)
        first.sort()
        pts, ts = pts[first], ts[first]
    mem["pts"], mem["t"] = pts, ts
    return pts


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("seed", range(6))
def test_memory_equals_the_unique_rebuild_on_random_scans(
    seed: int, compiled: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sim.agents.memory

    monkeypatch.setattr(sim.agents.memory, "HAVE_NUMBA", compiled and sim.agents.memory.HAVE_NUMBA)
    rng = np.random.default_rng(seed)
    m = ObstacleMemory(keep_s=float(rng.uniform(0.3, 3.0)), blind=0.6)
    ref = {"pts": np.zeros((0, 2)), "t": np.zeros(0)}
    xy = np.zeros(2)
    for k in range(60):
        t = 0.1 * k
        xy = xy + rng.normal(0.0, 0.15, 2)
        n = int(rng.integers(0, 120))
        # a ring of hits, many sharing a 5 cm voxel (coarse ranges), some beyond keep_range, some on a
        # voxel edge
        ang = rng.uniform(-math.pi, math.pi, n)
        rngs = np.round(rng.uniform(0.1, 5.0, n), int(rng.integers(1, 3)))
        pts = np.stack([xy[0] + rngs * np.cos(ang), xy[1] + rngs * np.sin(ang)], axis=1)
        if n > 4:
            pts[:3] = np.round(pts[:3] / 0.05) * 0.05
            pts[3] = pts[0]  # a duplicate within the scan
        got = m.update(t, pts, (float(xy[0]), float(xy[1])))
        want = _reference_update(ref, m, t, pts, (float(xy[0]), float(xy[1])))
        assert got.shape == want.shape and np.array_equal(got, want), f"tick {k}"
        assert np.array_equal(m._t, ref["t"])


def test_sorted_unique_is_nps_unique() -> None:
    rng = np.random.default_rng(8)
    for n in (0, 1, 2, 3, 50, 1620):
        for _ in range(20):
            keys = rng.integers(-40, 40, n).astype(np.int64) * 1_000_003 + rng.integers(-40, 40, n)
            got, want = _sorted_unique(keys), np.unique(keys)
            assert got.dtype == want.dtype and np.array_equal(got, want)


def test_nearest_distance_without_a_tree_is_the_trees_number() -> None:
    rng = np.random.default_rng(3)
    for k in range(300):
        scale = 10 ** rng.uniform(-1.5, 1.5)
        pts = rng.uniform(-1, 1, (int(rng.integers(1, 600)), 2)) * scale + rng.uniform(-20, 20, 2)
        radius = float(rng.choice([0.0, 0.035]))
        obs = Obstacles.from_points(pts, radius)
        tree = cKDTree(pts)
        for x, y in rng.uniform(-1.3, 1.3, (5, 2)) * scale + pts.mean(axis=0):
            d, _ = tree.query([[x, y]], k=1)
            assert obs.nearest_distance(float(x), float(y)) == float(d[0]) - radius, k
        assert obs._tree is None  # answered without building one


def test_large_sets_and_other_queries_build_the_tree() -> None:
    pts = np.random.default_rng(0).uniform(0, 50, (BRUTE_FORCE_POINTS + 1, 2))
    big = Obstacles.from_points(pts)
    d, _ = cKDTree(pts).query([[25.0, 25.0]], k=1)
    assert big.nearest_distance(25.0, 25.0) == float(d[0])
    assert big._tree is not None
    small = Obstacles.from_points(pts[:10])
    assert small._tree is None
    small.distance(np.array([[1.0, 2.0]]))
    assert small._tree is not None


def _per_point_reference(geo: tuple[np.ndarray, ...], v: np.ndarray, w: np.ndarray, yaw: float,
                         duration: float, q: np.ndarray) -> np.ndarray:  # fmt: skip
    """``(N,)`` the smallest of one square root per point (the arc kernel as it was written)."""
    curved, rad, cx, cy, ex, ey = geo
    s0, c0 = math.sin(yaw), math.cos(yaw)
    out = np.empty(len(rad))
    qx, qy = q[:, 0], q[:, 1]
    for i in range(len(rad)):
        if curved[i]:
            s = -1.0 if w[i] < 0 else 1.0
            rx, ry = qx - cx[i], qy - cy[i]
            w0 = s * (cx[i] * ry - cy[i] * rx) * -1.0
            w1 = s * (rx * (ey[i] - cy[i]) - ry * (ex[i] - cx[i]))
            inside = (w0 >= 0.0) & (w1 >= 0.0)
            dx, dy = qx - ex[i], qy - ey[i]
            d_end = np.minimum(np.sqrt(dx * dx + dy * dy), np.sqrt(qx * qx + qy * qy))
            d = np.where(inside, np.abs(np.sqrt(rx * rx + ry * ry) - abs(rad[i])), d_end)
        else:
            ux, uy = np.sign(v[i]) * c0, np.sign(v[i]) * s0
            t = np.minimum(np.maximum(qx * ux + qy * uy, 0.0), abs(v[i]) * duration)
            dx, dy = qx - t * ux, qy - t * uy
            d = np.sqrt(dx * dx + dy * dy)
        out[i] = min(1e300, float(d.min())) if len(q) else 1e300
    return out


@pytest.mark.parametrize("kernel", [arc_point_min, _arc_point_min_py], ids=["compiled", "python"])
def test_arc_kernel_equals_one_root_per_point(kernel: object) -> None:
    rng = np.random.default_rng(5)
    duration = 3.0
    for k in range(40):
        yaw = float(rng.uniform(-math.pi, math.pi))
        state = RobotState(0.0, 0.0, yaw)
        v = rng.uniform(-0.2, 0.7, 60)
        w = rng.uniform(-1.0, 1.0, 60)
        w[:5] = 0.0  # straight segments
        geo = _arc_geometry(state, v, w, duration)
        q = rng.uniform(-1, 1, (int(rng.integers(1, 300)), 2)) * rng.uniform(0.5, 8.0)
        curved, rad, cx, cy, ex, ey = geo
        sgn_v = np.sign(v)
        res = np.empty(v.size)
        kernel(curved, rad, cx, cy, ex, ey, np.where(w < 0, -1.0, 1.0), sgn_v * math.cos(yaw),  # type: ignore[operator]
               sgn_v * math.sin(yaw), np.abs(v) * duration, np.ascontiguousarray(q), res)  # fmt: skip
        want = _per_point_reference(geo, v, w, yaw, duration, q)
        assert np.array_equal(res, want), k


def test_wrap_angle_float_is_wrap_angle_to_the_bit() -> None:
    from iaco_dwa.dwa.params import wrap_angle, wrap_angle_float

    rng = np.random.default_rng(11)
    special = [0.0, -0.0, math.pi, -math.pi, 3 * math.pi, -3 * math.pi, math.nextafter(math.pi, 0.0), 1e-300]
    xs = np.concatenate([rng.uniform(-10, 10, 20_000), rng.uniform(-1e4, 1e4, 2_000), special])
    want = wrap_angle(xs)
    got = np.array([wrap_angle_float(x) for x in xs.tolist()])
    assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))


def _numpy_geometry(state: RobotState, v: np.ndarray, w: np.ndarray, t: float) -> tuple[np.ndarray, ...]:
    """``_arc_geometry`` and the end poses as they were written in numpy."""
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    curved = np.abs(w) >= 1e-6
    rad = np.where(curved, v / np.where(curved, w, 1.0), 0.0)
    cx, cy = -rad * s0, rad * c0
    yaw = state.yaw + w * t
    ex = np.where(curved, cx + rad * np.sin(yaw), v * t * c0)
    ey = np.where(curved, cy - rad * np.cos(yaw), v * t * s0)
    end = np.stack([state.x + ex, state.y + ey, state.yaw + w * t], axis=1)
    return curved, rad, cx, cy, ex, ey, end


def _random_window(rng: np.random.Generator, n: int) -> tuple[RobotState, np.ndarray, np.ndarray]:
    state = RobotState(*rng.uniform(-20, 20, 2), float(rng.uniform(-math.pi, math.pi)))
    v = np.round(rng.uniform(-0.2, 0.7, n), int(rng.integers(1, 4)))
    w = rng.uniform(-1.0, 1.0, n)
    w[: n // 8] = 0.0  # straight segments
    w[n // 8 : n // 6] = rng.choice([1e-6, -1e-6, 5e-7])  # at the straight/curved split
    return state, v, w


@pytest.mark.parametrize("compiled", [True, False])
def test_arc_geometry_equals_the_numpy_formulas(compiled: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    import iaco_dwa.dwa.trajectories as tr

    monkeypatch.setattr(tr, "HAVE_NUMBA", compiled and tr.HAVE_NUMBA)
    rng = np.random.default_rng(21)
    for k in range(200):
        state, v, w = _random_window(rng, int(rng.integers(1, 300)))
        t = float(rng.choice([3.0, 2.5, 0.1]))
        geo, end = tr._arc_geometry_end(state, v, w, t)
        want = _numpy_geometry(state, v, w, t)
        for got, ref in zip((*geo, end), want, strict=True):
            assert got.dtype == ref.dtype and got.shape == ref.shape and np.array_equal(got, ref), k
        assert all(np.array_equal(a, b) for a, b in zip(tr._arc_geometry(state, v, w, t), want, strict=False))


def _numpy_arc_distance(obs: Obstacles, state: RobotState, v: np.ndarray, w: np.ndarray, duration: float,
                        limit: float, geo: tuple[np.ndarray, ...]) -> np.ndarray:  # fmt: skip
    """``Obstacles._arc_distance`` as it was: the numpy broad phase, then the compiled distances."""
    out = np.full(v.shape, math.inf)
    q = obs._near_arcs(state, w, duration, limit, geo)
    if len(q) == 0:
        return out
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    curved, rad, cx, cy, ex, ey = geo
    sgn_v = np.sign(v)
    res = np.empty(v.size)
    _arc_point_min_py(curved, rad, cx, cy, ex, ey, np.where(w < 0, -1.0, 1.0), sgn_v * c0, sgn_v * s0,
                      np.abs(v) * duration, np.ascontiguousarray(q), res)  # fmt: skip
    return res - obs.radius


def test_arc_clearance_kernel_equals_the_numpy_broad_phase() -> None:
    rng = np.random.default_rng(9)
    near_none = 0
    for k in range(150):
        state, v, w = _random_window(rng, int(rng.integers(1, 200)))
        far = 12.0 if k % 10 == 0 else 0.0  # now and then nothing near the arcs
        spread = rng.uniform(-1, 1, (int(rng.integers(1, 600)), 2)) * rng.uniform(0.3, 9)
        pts = np.round(state_xy(state) + far + spread, 2)
        obs = Obstacles.from_points(pts, float(rng.choice([0.0, 0.035])))
        limit = float(rng.choice([0.35, 1.2, 0.05]))
        geo = _arc_geometry(state, v, w, 3.0)
        got = obs._arc_distance(state, v, w, 3.0, limit, geo)
        want = _numpy_arc_distance(obs, state, v, w, 3.0, limit, geo)
        near_none += bool(np.isinf(want).all())
        assert np.array_equal(got, want), k
    assert 0 < near_none < 150  # both branches: points near the arcs, and none near


def state_xy(state: RobotState) -> np.ndarray:
    return np.array([state.x, state.y])


def _numpy_normalise(raw: np.ndarray, mask: np.ndarray, mode: str) -> np.ndarray:
    """``critics.normalise`` as it was written in numpy (its numpy path, which runs without numba)."""
    from iaco_dwa.dwa.critics import _normalise_numpy

    out = np.zeros_like(raw)
    return out if not mask.any() else _normalise_numpy(raw, mask, mode, out)


@pytest.mark.parametrize("mode", ["sum", "minmax"])
def test_normalise_equals_numpys_sums(mode: str) -> None:
    from iaco_dwa.dwa.critics import normalise

    rng = np.random.default_rng(13)
    for k in range(3000):
        n, rows = int(rng.integers(1, 600)), int(rng.integers(1, 5))
        raw = np.stack([rng.random(n) * 3.14, np.minimum(rng.random(n), 0.7), rng.uniform(-0.2, 0.5, n).clip(0), rng.random(n)][:rows])  # fmt: skip
        if k % 5 == 0:
            raw[-1] = 0.0  # a row that sums to 0 / is flat
        mask = rng.random(n) < rng.uniform(0, 1)
        got, want = normalise(raw, mask, mode), _numpy_normalise(raw, mask, mode)
        assert np.array_equal(got, want), k


def _numpy_arcs(state: RobotState, v: np.ndarray, w: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``_arcs`` / ``_arcs_at`` as they were written in numpy (``times`` ``(K,)`` or ``(N, K)``)."""
    v, w = np.asarray(v, dtype=float)[:, None], np.asarray(w, dtype=float)[:, None]
    t = np.asarray(times, dtype=float)
    t = t[None, :] if t.ndim == 1 else t
    yaw = state.yaw + w * t
    straight = np.abs(w) < 1e-6
    w_safe = np.where(straight, 1.0, w)
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    x = np.where(straight, state.x + v * t * c0, state.x + v / w_safe * (np.sin(yaw) - s0))
    y = np.where(straight, state.y + v * t * s0, state.y - v / w_safe * (np.cos(yaw) - c0))
    return np.stack([x, y, yaw], axis=-1)


def test_arcs_equal_the_numpy_formulas() -> None:
    from iaco_dwa.dwa.trajectories import _arcs, _arcs_at

    rng = np.random.default_rng(17)
    for k in range(200):
        state, v, w = _random_window(rng, int(rng.integers(1, 250)))
        times = 0.05 * np.arange(int(rng.integers(1, 70)))
        got, want = _arcs(state, v, w, times), _numpy_arcs(state, v, w, times)
        assert got.shape == want.shape and np.array_equal(got, want), k
        per = rng.uniform(0, 3, (len(v), int(rng.integers(1, 40))))
        got, want = _arcs_at(state, v, w, per), _numpy_arcs(state, v, w, per)
        assert got.shape == want.shape and np.array_equal(got, want), k


@pytest.mark.parametrize("standing", [False, True])
def test_moving_gap_minima_equal_the_numpy_gaps(standing: bool) -> None:
    """``iaco_dwa._kernels.moving_gap_mins`` gives the minima ``moving_clearance`` takes of ``_moving_gaps``
    (a kernel for that module to call: it is not wired in here)."""
    from iaco_dwa._kernels import moving_gap_mins
    from iaco_dwa.dwa.moving import _moving_gaps
    from iaco_dwa.dwa.obstacles import MovingPoints

    rng = np.random.default_rng(23)
    hits = 0
    for trial in range(60):
        n, m, k = int(rng.integers(1, 60)), int(rng.integers(1, 30)), int(rng.integers(1, 40))
        t = (3.0 / k) * np.arange(k + 1) + (3.0 if standing else 0.0)
        robot = rng.uniform(-2, 2, (n, 1 if standing else k + 1, 2))
        speed = np.zeros((n, k)) if standing else np.repeat(rng.uniform(0, 0.6, n)[:, None], k, axis=1)
        stop = np.where(rng.random(m) < 0.5, rng.uniform(0, 6, m), math.inf)
        stop[: m // 4] = t[rng.integers(0, k + 1, m // 4)]  # stops at a sample time
        spread = 2.0 if trial % 2 else 12.0  # every other set mostly far from the paths
        moving = MovingPoints(rng.uniform(-spread, spread, (m, 2)), rng.uniform(-0.8, 0.8, (m, 2)), 0.05, stop,
                              rng.random(m) < 0.3)  # fmt: skip
        which = rng.random(m) < 0.8
        which[0] = True
        gap = _moving_gaps(robot, speed, t, 3.0 / k, moving, 0.2, which)
        sel = int(which.sum())
        clearance, hit, by_point = np.empty(n), np.empty((n, k), dtype=bool), np.empty((n, sel))
        moving_gap_mins(np.ascontiguousarray(robot), speed, t, 3.0 / k, np.ascontiguousarray(moving.points[which]),
                        np.ascontiguousarray(moving.velocities[which]), np.ascontiguousarray(moving.stop_after[which]),
                        np.ascontiguousarray(moving.turn_back[which]), 0.2, 0.05, clearance, hit, by_point)  # fmt: skip
        assert np.array_equal(clearance, gap.min(axis=(1, 2))), trial
        assert np.array_equal(hit, (gap <= 0.0).any(axis=1)), trial
        assert np.array_equal(by_point, gap.min(axis=2)), trial
        hits += int(hit.any())
    assert 0 < hits < 60


def test_confirmation_compiled_count_equals_the_numpy_count(monkeypatch: pytest.MonkeyPatch) -> None:
    import sim.agents.confirm as confirm

    if not confirm.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(31)
    for k, n in ((3, 5), (2, 2), (4, 4), (1, 3)):
        a, b = confirm.HitConfirmation(k, n, 0.1), confirm.HitConfirmation(k, n, 0.1)
        centre = rng.uniform(-3, 3, 2)
        for tick in range(40):
            m = int(rng.integers(0, 250 if tick % 7 else 600))  # now and then more blocks than the rows hold
            pts = centre + rng.normal(0, 1.5, (m, 2))
            pts[: m // 3] = np.round(pts[: m // 3] / 0.1) * 0.1  # on cell edges
            if (
                tick % 5 == 1 and m
            ):  # non-finite and huge coordinates: never confirmed by either (review s9 F2)
                bad = [math.inf, -math.inf, math.nan, 1e19, -1e19, 2.0**43 * 0.1, 1e300]
                pts[rng.integers(0, m, 3), rng.integers(0, 2, 3)] = rng.choice(bad, 3)
            monkeypatch.setattr(confirm, "HAVE_NUMBA", True)
            got = a.filter(pts)
            monkeypatch.setattr(confirm, "HAVE_NUMBA", False)
            want = b.filter(pts)
            assert got.shape == want.shape and np.array_equal(got, want, equal_nan=True), (k, n, tick)
            centre = centre + rng.normal(0, 0.05, 2)
    for x in (
        math.inf,
        -math.inf,
        math.nan,
        1e19,
        -1e19,
    ):  # the first scan (review s9 F2: hashed confirmed them)
        for hashed in (True, False):
            monkeypatch.setattr(confirm, "HAVE_NUMBA", hashed)
            c = confirm.HitConfirmation(2, 3)
            assert len(c.filter([[x, 0.05]])) == 0 and len(c.filter([[x, 0.05]])) == 0, (x, hashed)
            assert len(c.filter([[0.0, x]])) == 0 and len(c.filter([[1.0, 0.05]])) == 0, (x, hashed)


def _numpy_segment_clearance(g: object, p: np.ndarray, q: np.ndarray, limit: float, edges: bool) -> float:
    """``GridMap.segment_clearance`` as it was written (numpy scalars from ``np.asarray``)."""
    from iaco_dwa.grid import segment_box_min

    grid: Any = g
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    best = limit
    if edges:
        x0, x1, y0, y1 = grid.extent
        for pt in (p, q):
            best = min(best, max(0.0, min(pt[0] - x0, x1 - pt[0], pt[1] - y0, y1 - pt[1])))
        if best <= 0.0:
            return 0.0
    lo_b, hi_b, _ = grid.boundary_boxes()
    if lo_b.shape[0] == 0:
        return float(best)
    for pt in (p, q):
        c = math.floor((pt[0] - grid.origin[0]) / grid.resolution)
        r = grid.height - 1 - math.floor((pt[1] - grid.origin[1]) / grid.resolution)
        if 0 <= r < grid.height and 0 <= c < grid.width and grid.occupancy[r, c]:
            return 0.0
    cap = best if math.isfinite(best) else 1e300
    return float(
        min(best, segment_box_min(float(p[0]), float(p[1]), float(q[0]), float(q[1]), lo_b, hi_b, cap))
    )


def test_segment_clearance_with_floats_equals_the_numpy_scalars() -> None:
    from iaco_dwa.grid import GridMap

    rng = np.random.default_rng(41)
    for k in range(40):
        occ = rng.random((int(rng.integers(5, 40)), int(rng.integers(5, 40)))) < rng.uniform(0, 0.3)
        g = GridMap(occ, resolution=float(rng.choice([0.1, 0.05, 0.25])), origin=tuple(rng.uniform(-3, 3, 2)))
        x0, x1, y0, y1 = g.extent
        for _ in range(50):
            p = rng.uniform([x0 - 0.2, y0 - 0.2], [x1 + 0.2, y1 + 0.2])
            q = p if rng.random() < 0.2 else rng.uniform([x0, y0], [x1, y1])
            limit, edges = float(rng.choice([math.inf, 0.3, 1.2])), bool(rng.random() < 0.7)
            want = _numpy_segment_clearance(g, p, q, limit, edges)
            assert g.segment_clearance(p, q, limit=limit, edges=edges) == want, k
            assert g.segment_clearance(tuple(p), list(q), limit=limit, edges=edges) == want, k


def test_scan_kernel_equals_the_numpy_scan(monkeypatch: pytest.MonkeyPatch) -> None:
    import mujoco

    import sim.sensors as sensors
    from sim.episode import build_world
    from sim.scenarios import get_scenario

    w = build_world(get_scenario("carton_room"), 0)
    w.env.reset()
    m, d = w.physics.model.ptr, w.physics.data.ptr
    rng = np.random.default_rng(4)
    for k in range(20):
        params = sensors.RangeRingParams(count=int(rng.integers(8, 360)), noise_std=float(rng.choice([0.0, 0.02, 0.8])),
                                         dropout=float(rng.choice([0.0, 0.1])), min_range=float(rng.choice([0.0, 0.5])))  # fmt: skip
        d.qpos[:2] = rng.uniform(0.5, 4.5, 2)
        mujoco.mj_forward(m, d)
        a = sensors.RangeScanner(m, d, params, seed=k)
        b = sensors.RangeScanner(m, d, params, seed=k)
        monkeypatch.setattr(sensors, "HAVE_NUMBA", True)
        got = a.scan()
        monkeypatch.setattr(sensors, "HAVE_NUMBA", False)
        want = b.scan()
        for f in ("ranges", "valid", "points_world", "angles"):
            x, y = getattr(got, f), getattr(want, f)
            assert (
                x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y) and not x.flags.writeable
            ), (k, f)
        assert (got.time, got.origin, got.yaw) == (want.time, want.origin, want.yaw)
        assert a.rng.random() == b.rng.random()  # the same draws taken


def test_remaining_with_the_cached_tail_is_the_whole_sum() -> None:
    from iaco_dwa.hybrid import SubgoalTracker

    rng = np.random.default_rng(43)
    for _ in range(30):
        tr = SubgoalTracker(rng.uniform(-5, 5, (int(rng.integers(1, 9)), 2)))
        for _ in range(20):
            tr.index = int(rng.integers(0, len(tr.subgoals)))
            p = rng.uniform(-5, 5, 2)
            rest = tr.subgoals[tr.index :]
            want = float(np.hypot(*(rest[0] - p)))
            if len(rest) > 1:
                want += float(np.hypot(*np.diff(rest, axis=0).T).sum())
            assert tr.remaining(p) == want


def _numpy_target(tr: Any, xy: np.ndarray, can_see: Any, step: float = 0.1) -> tuple[float, float]:
    """``SubgoalTracker.target`` as it was written in numpy (the look-ahead polyline rebuilt every call)."""
    p = np.asarray(xy, dtype=float)
    if tr.params.lookahead <= 0:
        return tr.current  # type: ignore[no-any-return]
    pts = np.vstack([p, tr.subgoals[tr.index :]])
    seg = np.hypot(*np.diff(pts, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = min(tr.params.lookahead, float(cum[-1]))
    first = float(cum[1])

    def point(at: float) -> np.ndarray:
        k = min(max(int(np.searchsorted(cum, at, side="right")) - 1, 0), len(seg) - 1)
        t = (at - cum[k]) / seg[k] if seg[k] > 0 else 0.0
        return pts[k] + min(max(t, 0.0), 1.0) * (pts[k + 1] - pts[k])

    if s > first and can_see is not None and not can_see(p, point(s)):
        if tr.params.reacquire and not can_see(p, pts[1]):
            return tr._back_on_leg(p, can_see, step)
        lo, hi = first, s
        while hi - lo > step:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if can_see(p, point(mid)) else (lo, mid)
        s = lo
    elif s <= first and tr.params.reacquire and can_see is not None and not can_see(p, pts[1]):
        return tr._back_on_leg(p, can_see, step)
    q = point(s) if s > first else tr.subgoals[tr.index]
    return (float(q[0]), float(q[1]))


@pytest.mark.parametrize("reacquire", [False, True])
def test_lookahead_target_equals_the_numpy_polyline(reacquire: bool) -> None:
    from iaco_dwa.grid import GridMap
    from iaco_dwa.hybrid import SubgoalParams, SubgoalTracker

    rng = np.random.default_rng(47)
    for k in range(40):
        occ = rng.random((30, 30)) < 0.08
        g = GridMap(occ, resolution=0.2)
        see = lambda p, q, g=g: g.line_of_sight(p, q, clearance=0.2)  # noqa: E731
        wp = np.round(rng.uniform(0.2, 5.8, (int(rng.integers(2, 7)), 2)), int(rng.integers(1, 4)))
        params = SubgoalParams(lookahead=float(rng.choice([0.0, 0.8, 1.5, 4.0])), reacquire=reacquire)
        tr = SubgoalTracker(wp, params)
        for _ in range(25):
            tr.index = int(rng.integers(0, len(tr.subgoals)))
            p = rng.uniform(0.2, 5.8, 2)
            for cs in (see, None):
                assert tr.target(p, can_see=cs) == _numpy_target(tr, p, cs), k
