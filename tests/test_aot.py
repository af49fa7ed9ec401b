"""The kernels compiled ahead of time (:mod:`iaco_dwa.aot`) compute what numba's JIT of the same loops computes,
bit for bit; a call they were not built for goes to the JIT; a module built from other sources is not used."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from iaco_dwa import aot
from iaco_dwa._kernels import arc_point_min, reach, segment_box_min
from iaco_dwa.benchmarks import classic_20x20
from iaco_dwa.colony.walk import _shortcut_numba, _walk_numba
from iaco_dwa.grid import GridMap
from iaco_dwa.gridgraph import STEP, GridGraph

ROOT = Path(__file__).resolve().parents[1]


def _walk_args(n_ants: int, seed: int) -> tuple[Any, ...]:
    graph = GridGraph.build(classic_20x20())
    n = graph.n
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.0, 1.0, (n, 8)) * (graph.nbr >= 0)
    buffers = (
        np.full((n_ants, n), -1, dtype=np.int64),
        np.full((n_ants, n), -1, dtype=np.int64),
        np.zeros(n_ants),
        np.zeros(n_ants, dtype=np.int64),
        np.zeros(n_ants, dtype=bool),
    )
    return (w, graph.nbr, STEP * 0.5, 0, n - 1, n_ants, 0.4, np.random.default_rng(seed), *buffers)


@pytest.mark.parametrize("backtrack", [False, True])
def test_compiled_walk_and_shortcut_equal_the_jit(compiled_kernels: Any, backtrack: bool) -> None:
    a, b = _walk_args(30, 4), _walk_args(30, 4)
    compiled_kernels.walk(*a, backtrack)
    _walk_numba.jit()(*b, backtrack)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y)
    assert a[7].random() == b[7].random()  # the same number of draws taken from the generator
    assert a[12].any()  # some ants arrived: the shortcut below has paths to cut
    pos_a, pos_b = np.full(a[0].shape[0], -1, dtype=np.int64), np.full(a[0].shape[0], -1, dtype=np.int64)
    compiled_kernels.shortcut(a[8], a[9], a[11], a[12], a[1], a[2], a[10], pos_a)
    _shortcut_numba.jit()(b[8], b[9], b[11], b[12], b[1], b[2], b[10], pos_b)
    for x, y in zip(a[8:], b[8:], strict=True):
        assert np.array_equal(x, y)


def test_compiled_clearance_kernels_equal_the_jit(compiled_kernels: Any) -> None:
    rng = np.random.default_rng(11)
    lo = rng.uniform(0, 10, (300, 2))
    hi = lo + rng.uniform(0.05, 0.5, (300, 2))
    for _ in range(300):
        p, q = rng.uniform(0, 10, 2), rng.uniform(0, 10, 2)
        cap = float(rng.choice([1e300, 0.3]))
        args = (float(p[0]), float(p[1]), float(q[0]), float(q[1]), lo, hi, cap)
        assert compiled_kernels.segment_box_min(*args) == segment_box_min.jit()(*args)  # exactly
    n, m = 40, 200
    curved = rng.uniform(size=n) < 0.7
    vec = [rng.uniform(-2, 2, n) for _ in range(9)]
    pts = rng.uniform(-3, 3, (m, 2))
    out_a, out_b = np.empty(n), np.empty(n)
    compiled_kernels.arc_point_min(curved, *vec, pts, out_a)
    arc_point_min.jit()(curved, *vec, pts, out_b)
    assert np.array_equal(out_a, out_b)


def test_compiled_memory_kernel_equals_the_jit(compiled_kernels: Any) -> None:
    from iaco_dwa._kernels import memory_keep

    rng = np.random.default_rng(5)
    for _ in range(50):
        new = np.round(rng.uniform(-4, 4, (int(rng.integers(0, 200)), 2)), 2)
        old = np.round(rng.uniform(-4, 4, (int(rng.integers(0, 300)), 2)), 2)
        old_t = rng.uniform(0, 10, len(old))
        xy = rng.uniform(-1, 1, 2)
        args = (new, old, old_t, 10.0, float(xy[0]), float(xy[1]), 8.0, 0.6, 4.0, 0.05)
        n = len(new) + len(old)
        a, b = (np.empty((n, 2)), np.empty(n)), (np.empty((n, 2)), np.empty(n))
        ka, kb = compiled_kernels.memory_keep(*args, *a), memory_keep.jit()(*args, *b)
        assert ka == kb and np.array_equal(a[0][:ka], b[0][:kb]) and np.array_equal(a[1][:ka], b[1][:kb])


def test_compiled_arc_kernels_equal_the_jit(compiled_kernels: Any) -> None:
    from iaco_dwa._kernels import arc_clearance, arc_geometry

    rng = np.random.default_rng(6)
    for _ in range(30):
        n = int(rng.integers(1, 150))
        v, w = rng.uniform(-0.2, 0.7, n), rng.uniform(-1, 1, n)
        w[: n // 5] = 0.0
        head = (3.0, 1e-6, *rng.uniform(-5, 5, 3), 0.6, 0.8)
        geo_a = (np.empty(n, dtype=bool), np.empty((5, n)), np.empty((n, 3)))
        geo_b = (np.empty(n, dtype=bool), np.empty((5, n)), np.empty((n, 3)))
        compiled_kernels.arc_geometry(v, w, *head, *geo_a)
        arc_geometry.jit()(v, w, *head, *geo_b)
        assert all(np.array_equal(a, b) for a, b in zip(geo_a, geo_b, strict=True))
        pts = rng.uniform(-4, 4, (int(rng.integers(1, 400)), 2))
        curved, rows = geo_a[0], geo_a[1]
        args = (pts, 0.1, -0.2, np.tan(1.5 * w), 0.4, 0.6, 0.8, curved, *rows, w, v, 3.0, 0.035)
        out_a, out_b = np.empty(n), np.empty(n)
        compiled_kernels.arc_clearance(*args, out_a)
        arc_clearance.jit()(*args, out_b)
        assert np.array_equal(out_a, out_b)


def test_compiled_normalise_equals_the_jit(compiled_kernels: Any) -> None:
    from iaco_dwa._kernels import normalise

    rng = np.random.default_rng(7)
    for _ in range(100):
        n = int(rng.integers(1, 400))
        raw = rng.random((3, n)) * rng.choice([1.0, 3.1])
        mask = rng.random(n) < 0.7
        for by_sum in (True, False):
            a, b = np.zeros_like(raw), np.zeros_like(raw)
            compiled_kernels.normalise(raw, mask, by_sum, a)
            normalise.jit()(raw, mask, by_sum, b)
            assert np.array_equal(a, b)


def test_compiled_arcs_equal_the_jit(compiled_kernels: Any) -> None:
    from iaco_dwa._kernels import arcs

    rng = np.random.default_rng(8)
    for rows in (1, 40):
        v, w = rng.uniform(-0.2, 0.7, 40), rng.uniform(-1, 1, 40)
        w[:6] = 0.0
        times = rng.uniform(0, 3, (rows, 31))
        a, b = np.empty((40, 31, 3)), np.empty((40, 31, 3))
        compiled_kernels.arcs(v, w, times, 1e-6, 0.3, -1.2, 0.4, math.sin(0.4), math.cos(0.4), a)
        arcs.jit()(v, w, times, 1e-6, 0.3, -1.2, 0.4, math.sin(0.4), math.cos(0.4), b)
        assert np.array_equal(a, b)


def test_compiled_scan_hits_equal_the_jit(compiled_kernels: Any) -> None:
    from iaco_dwa._kernels import scan_hits

    rng = np.random.default_rng(10)
    n = 180
    dist = np.where(rng.random(n) < 0.2, -1.0, rng.uniform(0, 7, n))
    args = (
        dist,
        rng.standard_normal(n),
        0.05,
        rng.random(n),
        0.1,
        0.5,
        6.0,
        1.5,
        -0.5,
        rng.normal(size=(n, 3)),
    )
    out_a = (np.empty(n), np.empty(n, dtype=bool), np.empty((n, 2)))
    out_b = (np.empty(n), np.empty(n, dtype=bool), np.empty((n, 2)))
    ka, kb = compiled_kernels.scan_hits(*args, *out_a), scan_hits.jit()(*args, *out_b)
    assert ka == kb and all(
        np.array_equal(a[: ka if a.ndim == 2 else n], b[: kb if b.ndim == 2 else n])
        for a, b in zip(out_a, out_b, strict=True)
    )


def test_compiled_reach_equals_scipys_search(compiled_kernels: Any) -> None:
    rng = np.random.default_rng(2)
    for trial in range(5):
        occ = rng.uniform(size=(30, 40)) < 0.3
        occ[14:17, 19:22] = False
        graph = GridGraph.build(GridMap(occ), corner_cutting=bool(trial % 2))
        src = int(graph.index[15, 20])
        a, b = np.zeros(graph.n, dtype=bool), np.zeros(graph.n, dtype=bool)
        compiled_kernels.reach(graph.nbr, src, a, np.empty(graph.n, dtype=np.int64))
        reach.jit()(graph.nbr, src, b, np.empty(graph.n, dtype=np.int64))
        assert np.array_equal(a, b) and 1 < a.sum() < graph.n


def test_a_call_the_module_was_not_built_for_goes_to_the_jit(compiled_kernels: Any) -> None:
    rng = np.random.default_rng(5)
    lo = rng.uniform(0, 10, (50, 2))
    hi = lo + 0.3
    args = (1.0, 2.0, 7.0, 3.0)
    assert segment_box_min.fits((*args, lo, hi, 1e300))
    for bad in (np.asfortranarray(lo), lo.astype(np.float32), np.hstack([lo, lo])[:, ::2], lo.reshape(-1)):
        assert not segment_box_min.fits((*args, bad, hi, 1e300))
    # a Fortran-ordered copy is not what the compiled code reads: the JIT answers, with the same number
    assert segment_box_min(*args, np.asfortranarray(lo), hi, 1e300) == segment_box_min(*args, lo, hi, 1e300)
    walk_args = _walk_args(3, 0)
    assert _walk_numba.fits((*walk_args, False))
    legacy = np.random.RandomState(0)
    assert not _walk_numba.fits((*walk_args[:7], legacy, *walk_args[8:], False))


def test_a_module_built_from_other_sources_is_not_used(compiled_kernels: Any, monkeypatch) -> None:
    assert compiled_kernels.source_key() == aot.source_key()
    monkeypatch.setattr(aot, "_loaded", [])
    monkeypatch.setattr(aot, "source_key", lambda: compiled_kernels.source_key() + 1)
    assert aot.load() is None
    monkeypatch.undo()
    monkeypatch.setattr(aot, "_loaded", [])
    monkeypatch.setenv("IACO_DWA_AOT", "0")
    assert aot.load() is None  # switched off
    monkeypatch.undo()
    assert aot.load() is compiled_kernels


def _plan(algo: str, env: dict[str, str], tmp_path: Path) -> list[str]:
    m = tmp_path / "classic.txt"
    np.savetxt(m, classic_20x20().occupancy.astype(int), fmt="%d")
    cmd = [
        sys.executable,
        "-m",
        "experiments.cli",
        "plan",
        "--map",
        str(m),
        "--start",
        "0,0",
        "--goal",
        "19,19",
    ]
    out = subprocess.run(
        [*cmd, "--algo", algo], cwd=ROOT, env=env, capture_output=True, text=True, check=True
    )
    return [line.rsplit(maxsplit=1)[0] for line in out.stdout.splitlines()]  # without the time column


@pytest.mark.parametrize("algo", ["iaco", "iaco-bt", "iaco-ls"])
def test_plan_prints_the_same_with_and_without_the_compiled_kernels(
    compiled_kernels: Any, algo: str, tmp_path: Path
) -> None:
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p),
    }
    with_aot = _plan(algo, {**env, "IACO_DWA_AOT": "1"}, tmp_path)
    jit = _plan(algo, {**env, "IACO_DWA_AOT": "0"}, tmp_path)
    assert with_aot == jit and len(with_aot) == 4


def test_the_makefile_rebuilds_the_module_when_a_compiled_source_changes() -> None:
    """Every module a kernel comes from is hashed (SOURCES), and the Makefile's rule depends on exactly those."""
    sources = {f"iaco_dwa/{rel}" for rel in aot.SOURCES}
    for module, *_ in aot.KERNELS.values():
        assert module.replace(".", "/") + ".py" in sources, module
    rule = next(
        line for line in (ROOT / "Makefile").read_text().splitlines() if line.startswith("$(KERNELS):")
    )
    assert set(rule.split(":", 1)[1].split()) - {"$(STAMP)"} == sources


def test_compiled_dwa_step_equals_the_jit(compiled_kernels: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    """The static DWA step's two kernels (iaco_dwa._dwa_kernels), on the arguments real steps pass them."""
    from iaco_dwa._dwa_kernels import dwa_score, dwa_window
    from iaco_dwa.dwa import DWAParams, DWAPlanner, DWAWeights, Obstacles, RobotState

    seen: list[tuple[int, tuple[Any, ...]]] = []

    def recorder(k: int, fn: Any) -> Any:
        def call(*args: Any) -> Any:
            seen.append((k, tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)))
            return fn(*args)

        return call

    from iaco_dwa.aot import Kernel

    real_direct = Kernel.direct
    which = {"dwa_window": 0, "dwa_score": 1}

    def direct(self: Kernel) -> Any:  # the step's two kernels record their arguments (and run as the JIT)
        return recorder(which[self.name], self.jit()) if self.name in which else real_direct(self)

    monkeypatch.setattr(Kernel, "direct", direct)
    rng = np.random.default_rng(12)
    planner = DWAPlanner(DWAParams(v_min=-0.1))
    for _ in range(40):
        state = RobotState(
            *rng.uniform(-2, 2, 3), float(rng.uniform(-0.1, 0.5)), float(rng.uniform(-0.4, 0.4))
        )
        pts = rng.uniform(-2, 2, (int(rng.integers(0, 300)), 2))
        planner.plan(state, rng.uniform(-4, 4, 2), Obstacles.from_points(pts), DWAWeights(*rng.uniform(0, 1, 3)),
                     bool(rng.integers(2)), v_cap=float(rng.choice([math.inf, 0.1])))  # fmt: skip
    assert {k for k, _ in seen} == {0, 1}
    for k, args in seen:
        a = tuple(x.copy() if isinstance(x, np.ndarray) else x for x in args)
        b = tuple(x.copy() if isinstance(x, np.ndarray) else x for x in args)
        fn = (compiled_kernels.dwa_window, compiled_kernels.dwa_score)[k]
        assert fn(*a) == (dwa_window, dwa_score)[k].jit()(*b)
        assert all(
            not isinstance(x, np.ndarray) or x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True)
        )


def test_compiled_fuzzy_and_confirmation_kernels_equal_the_jit(compiled_kernels: Any) -> None:
    from iaco_dwa._dwa_kernels import EMPTY_KEY, confirm_hash, fuzzy_raw
    from iaco_dwa.fuzzy import FuzzyWeights
    from sim.agents.confirm import _AROUND, _ROW

    fw = FuzzyWeights()
    rng = np.random.default_rng(13)
    for gd, hd, od in rng.uniform(0, 1, (200, 3)) * (14.0, 200.0, 4.0):
        a, b = np.empty(5), np.empty(5)
        compiled_kernels.fuzzy_raw(gd, hd, od, *fw._kernel_args, a)
        fuzzy_raw.jit()(gd, hd, od, *fw._kernel_args, b)
        assert a.tobytes() == b.tobytes()
    ring = rng.integers(-30, 30, (3, 900)) * _ROW + rng.integers(-30, 30, (3, 900))
    lens = np.array([900, 0, 400])
    for head in range(3):
        pts = rng.uniform(-3, 3, (100, 2))
        outs = []
        for fn in (compiled_kernels.confirm_hash, confirm_hash.jit()):
            r, t, ok = ring.copy(), np.full((3, 2048), EMPTY_KEY, dtype=np.int64), np.empty(100, dtype=bool)
            m = fn(pts, 0.1, _ROW, _AROUND, r, lens, t, head, 2, True, ok)
            outs.append((m, r, t, ok))
        (ma, *xa), (mb, *xb) = outs
        assert ma == mb and all(np.array_equal(x, y) for x, y in zip(xa, xb, strict=True))
        assert xa[2].any() and not xa[2].all()
