"""Simulator costs: physics steps per second, range-scan cost (mj_multiRay vs rangefinders), scene build time.

Run: ``python -m experiments.bench sim`` (writes ``runs/bench/sim.md``). Each timing is the best of several
repeats, since the machine is shared; the figures are wall-clock on one core.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal
from iaco_dwa.benchmarks import load_barn
from iaco_dwa.grid import GridMap
from sim.control import WheelPID
from sim.scene import build_scene, carton_room_grid, carton_room_layout, compile_scene, load_carton_room
from sim.sensors import RangeScanner

CONTROL_HZ = 10.0


def _best(fn: Callable[[], float], repeats: int = 3) -> float:
    return min(fn() for _ in range(repeats))


def _step_rate(model: mujoco.MjModel, steps: int, pid: bool) -> float:
    """Physics steps per second, optionally with the wheel PID before every step."""
    d = mujoco.MjData(model)
    ctl = WheelPID(model) if pid else None
    if ctl is not None:
        ctl.set_target(0.3, 0.2)
    for _ in range(50):
        mujoco.mj_step(model, d)

    def run() -> float:
        t0 = time.perf_counter()
        if ctl is None:
            for _ in range(steps):
                mujoco.mj_step(model, d)
        else:
            for _ in range(steps):
                ctl.update(model, d)
                mujoco.mj_step(model, d)
        return time.perf_counter() - t0

    return steps / _best(run)


def _scan_cost(model: mujoco.MjModel, method: str, calls: int) -> float:
    """Seconds per ``RangeScanner.scan()`` call."""
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    scanner = RangeScanner(model, d, method=method)  # type: ignore[arg-type]

    def run() -> float:
        t0 = time.perf_counter()
        for _ in range(calls):
            scanner.scan()
        return time.perf_counter() - t0

    return _best(run) / calls


def _raw_multiray_cost(model: mujoco.MjModel, calls: int) -> float:
    """Seconds per ``RangeScanner.raw_ranges()``: ray directions and one ``mj_multiRay``, no noise or points."""
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    scanner = RangeScanner(model, d)

    def run() -> float:
        t0 = time.perf_counter()
        for _ in range(calls):
            scanner.raw_ranges()
        return time.perf_counter() - t0

    return _best(run) / calls


def _random_grid(n: int, seed: int) -> GridMap:
    rng = np.random.default_rng(seed)
    occ = rng.random((n, n)) < 0.2
    c = n // 2
    occ[c - 3 : c + 3, c - 3 : c + 3] = False
    return GridMap(occ, resolution=0.1, name=f"random{n}")


def _build_times(
    grid: GridMap, start: tuple[float, float, float], repeats: int = 5
) -> tuple[float, float, int]:
    """Median build and compile times [s] and the number of obstacle boxes."""
    builds, compiles = [], []
    model = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        spec = build_scene(grid, start)
        t1 = time.perf_counter()
        model = compile_scene(spec)
        t2 = time.perf_counter()
        builds.append(t1 - t0)
        compiles.append(t2 - t1)
    assert model is not None
    boxes = sum(1 for g in range(model.ngeom) if model.geom(g).name.startswith("obstacle_"))
    return statistics.median(builds), statistics.median(compiles), boxes


def main(out: Path) -> None:
    room = carton_room_layout()
    barn = load_barn()[0]
    barn_start = (*barn.start_xy, barn.start_yaw)

    scenes: list[tuple[str, mujoco.MjModel]] = [
        ("carton room XML (72 rangefinders)", load_carton_room()),
        (
            "carton room generated, no rangefinders",
            compile_scene(build_scene(carton_room_grid(), room.start_pose)),
        ),
        (
            f"BARN {barn.id} (30x90) with rangefinders",
            compile_scene(build_scene(barn.grid, barn_start, rangefinders=True)),
        ),
        (f"BARN {barn.id} (30x90), no rangefinders", compile_scene(build_scene(barn.grid, barn_start))),
    ]
    steps = 20000
    rows: list[dict[str, object]] = []
    for label, model in scenes:
        dt = float(model.opt.timestep)
        bare = _step_rate(model, steps, pid=False)
        with_pid = _step_rate(model, steps, pid=True)
        rows.append(
            {
                "scene": label,
                "geoms": model.ngeom,
                "steps_s": bare,
                "rtf": bare * dt,
                "steps_s_pid": with_pid,
                "rtf_pid": with_pid * dt,
            }
        )
    physics_cols = [
        Column("scene"),
        Column("geoms", "geoms"),
        Column("steps_s", "mj_step/s", ".0f"),
        Column("rtf", "real-time x", ".0f"),
        Column("steps_s_pid", "step+PID/s", ".0f"),
        Column("rtf_pid", "real-time x (PID)", ".0f"),
    ]

    # Range scans: multiRay at control rate vs. rangefinders computed at every physics step.
    steps_per_tick = round(1.0 / (CONTROL_HZ * float(scenes[0][1].opt.timestep)))
    scan_rows: list[dict[str, object]] = []
    for (label_ring, with_ring), (_, without_ring) in ((scenes[0], scenes[1]), (scenes[2], scenes[3])):
        name = label_ring.split(" with")[0].split(" XML")[0]
        step_ring = 1.0 / _step_rate(with_ring, 10000, pid=False)
        step_bare = 1.0 / _step_rate(without_ring, 10000, pid=False)
        ring_per_step = max(step_ring - step_bare, 0.0)
        multiray = _scan_cost(without_ring, "multiray", 3000)
        raw = _raw_multiray_cost(without_ring, 3000)
        read = _scan_cost(with_ring, "sensors", 3000)
        scan_rows.append(
            {
                "scene": name,
                "multiray_us": multiray * 1e6,
                "raw_us": raw * 1e6,
                "sensors_read_us": read * 1e6,
                "ring_step_us": ring_per_step * 1e6,
                "multiray_tick_us": multiray * 1e6,
                "sensors_tick_us": (read + steps_per_tick * ring_per_step) * 1e6,
            }
        )
    scan_cols = [
        Column("scene"),
        Column("multiray_us", "multiRay scan() [us]", ".1f"),
        Column("raw_us", "raw_ranges() [us]", ".1f"),
        Column("sensors_read_us", "sensor scan() [us]", ".1f"),
        Column("ring_step_us", "ring cost per physics step [us]", ".1f"),
        Column("multiray_tick_us", "multiRay per 10 Hz tick [us]", ".1f"),
        Column("sensors_tick_us", f"sensors per tick ({steps_per_tick} steps) [us]", ".1f"),
    ]

    build_rows: list[dict[str, object]] = []
    for n in (20, 50, 100, 200):
        grid = _random_grid(n, seed=n)
        c = n * 0.05
        b, cpl, boxes = _build_times(grid, (c, c, 0.0))
        build_rows.append(
            {
                "grid": f"{n}x{n} random 20%",
                "occupied": int(grid.occupancy.sum()),
                "boxes": boxes,
                "build_ms": b * 1e3,
                "compile_ms": cpl * 1e3,
                "total_ms": (b + cpl) * 1e3,
            }
        )
    for label, grid, start in (
        ("carton room 84x64", carton_room_grid(), room.start_pose),
        (f"BARN {barn.id} 30x90", barn.grid, barn_start),
    ):
        b, cpl, boxes = _build_times(grid, start)
        build_rows.append(
            {
                "grid": label,
                "occupied": int(grid.occupancy.sum()),
                "boxes": boxes,
                "build_ms": b * 1e3,
                "compile_ms": cpl * 1e3,
                "total_ms": (b + cpl) * 1e3,
            }
        )
    build_cols = [
        Column("grid"),
        Column("occupied", "occupied cells"),
        Column("boxes", "obstacle boxes"),
        Column("build_ms", "build_scene [ms]", ".1f"),
        Column("compile_ms", "compile [ms]", ".1f"),
        Column("total_ms", "total [ms]", ".1f"),
    ]

    sections = [
        ("Physics (2 ms step, robot driving)", rows, physics_cols),
        ("Range scan, 72 rays", scan_rows, scan_cols),
        ("Scene build time (median of 5)", build_rows, build_cols),
    ]
    md = ["# bench sim", "", "`python -m experiments.bench sim`", ""]
    for title, r, cols in sections:
        print(to_terminal(r, cols, title=title), end="\n\n")
        md += [f"## {title}", "", to_markdown(r, cols)]
    write_text(out / "sim.md", "\n".join(md))
