"""Benchmark maps: the classic 20x20 ACO grid (built in), BARN and DynaBARN worlds and MovingAI scenarios (read
from disk).

The BARN and MovingAI sets are never copied into the project. They are read from a folder given by the user,
else from ``$IACO_DWA_BENCHMARKS``, else from ``shared/benchmarks`` found beside the project (``../shared``
from the repository root, as laid out in this workplace). See ``shared/benchmarks/README.md`` for the formats.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from iaco_dwa.errors import MapError, ScenarioError
from iaco_dwa.grid import Cell, GridMap, load_map

__all__ = [
    "CLASSIC_20X20_ROWS",
    "BarnWorld",
    "DynaBarnObstacle",
    "DynaBarnWorld",
    "MovingAIProblem",
    "benchmarks_dir",
    "classic_20x20",
    "load_barn",
    "load_dynabarn",
    "load_movingai",
    "load_scen",
]

ENV_VAR = "IACO_DWA_BENCHMARKS"

#: The matrix ``G`` of the classic MATLAB ant-colony demo ``yiqun2.m`` (``@`` = obstacle), top row first.
#: Start = cell (0, 0), goal = cell (19, 19); with 1 m cells and origin (0, 0) their centres are the paper's
#: (0.5, 19.5) and (19.5, 0.5).
CLASSIC_20X20_ROWS: tuple[str, ...] = (
    "......@@@...........",
    ".@@...@@@...........",
    ".@@...@@@...........",
    "......@@@...........",
    "......@@@...........",
    ".@@@..@@@...........",
    ".@@@..@@@...........",
    ".@@@..@@@.@@@@......",
    ".@@@......@@@@......",
    "..........@@@@......",
    ".......@@@@@@@......",
    ".......@@@@@@@......",
    "...........@@@.@@@@.",
    "...........@@@.@@@@.",
    "@@@@.......@@@.@@@@.",
    "@@@@..@@@@@@........",
    "......@@@@@@.....@@.",
    "..........@@.....@@.",
    "..........@@..@.....",
    "..........@@........",
)
CLASSIC_START: Cell = (0, 0)
CLASSIC_GOAL: Cell = (19, 19)


def classic_20x20() -> GridMap:
    """The classic 20x20 ACO map with 1 m cells and origin (0, 0) (118 of 400 cells blocked)."""
    return GridMap.from_strings(CLASSIC_20X20_ROWS, resolution=1.0, origin=(0.0, 0.0), name="classic_20x20")


def benchmarks_dir(path: str | Path | None = None) -> Path:
    """Locate the benchmark folder.

    Args:
        path: An explicit folder; wins over everything else.

    Raises:
        ScenarioError: if no folder is found, saying how to give one.
    """
    if path is not None:
        p = Path(path)
        if not p.is_dir():
            raise ScenarioError(f"{p}: benchmark folder not found")
        return p
    env = os.environ.get(ENV_VAR)
    if env:
        p = Path(env)
        if not p.is_dir():
            raise ScenarioError(f"{ENV_VAR}={env}: benchmark folder not found")
        return p
    starts = [Path.cwd(), Path(__file__).resolve().parent]
    for start in starts:
        for d in (start, *start.parents):
            cand = d / "shared" / "benchmarks"
            if cand.is_dir():
                return cand
    raise ScenarioError(f"benchmark data not found: pass a folder (--benchmarks DIR) or set {ENV_VAR}")


# ---------------------------------------------------------------------- BARN
@dataclass(frozen=True, eq=False)
class BarnWorld:
    """One BARN world as an occupancy grid, with the challenge's start and goal.

    Attributes:
        id: BARN world index N (``world_N.world``).
        grid: 30 x 90 cells of 0.15 m, origin (-4.5, 0) [m].
        start_xy: World start (x, y) [m].
        start_yaw: Start heading [rad] (1.57: north).
        goal_xy: World goal (x, y) [m].
        start_cell: ``(row, col)`` of the start.
        goal_cell: ``(row, col)`` of the goal.
        reference_path: ``(N, 2)`` BARN reference path cells ``(row, col)`` (through the obstacle field only).
    """

    id: int
    grid: GridMap
    start_xy: tuple[float, float]
    start_yaw: float
    goal_xy: tuple[float, float]
    start_cell: Cell
    goal_cell: Cell
    reference_path: np.ndarray

    @property
    def reference_length(self) -> float:
        """Length of the reference path [m] (8-connected steps, times the resolution)."""
        d = np.diff(self.reference_path, axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum() * self.grid.resolution)


def load_barn(folder: str | Path | None = None) -> list[BarnWorld]:
    """Read every world listed in ``barn.jsonl`` of a BARN folder (default: ``<benchmarks>/barn``).

    Raises:
        ScenarioError / MapError: naming the file and line at fault.
    """
    base = Path(folder) if folder is not None else benchmarks_dir() / "barn"
    index = base / "barn.jsonl"
    if not index.is_file():
        raise ScenarioError(f"{index}: no barn.jsonl in the BARN folder")
    worlds: list[BarnWorld] = []
    for n, line in enumerate(index.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            res = float(rec["resolution_m"])
            origin = (float(rec["origin_m"][0]), float(rec["origin_m"][1]))
            grid = load_map(base / rec["map"], resolution=res, origin=origin)
            sc = (int(rec["start_cell"][0]), int(rec["start_cell"][1]))
            gc = (int(rec["goal_cell"][0]), int(rec["goal_cell"][1]))
            world = BarnWorld(
                id=int(rec["id"]),
                grid=grid,
                start_xy=(float(rec["start_m"][0]), float(rec["start_m"][1])),
                start_yaw=float(rec["start_yaw_rad"]),
                goal_xy=(float(rec["goal_m"][0]), float(rec["goal_m"][1])),
                start_cell=sc,
                goal_cell=gc,
                reference_path=np.asarray(rec["reference_path_cells"], dtype=np.int64).reshape(-1, 2),
            )
        except MapError:
            raise
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise ScenarioError(f"{index}: line {n}: malformed record ({type(e).__name__}: {e})") from None
        grid.check_cell(sc, "BARN start")
        grid.check_cell(gc, "BARN goal")
        worlds.append(world)
    if not worlds:
        raise ScenarioError(f"{index}: no worlds listed")
    return worlds


# ---------------------------------------------------------------------- DynaBARN
@dataclass(frozen=True)
class DynaBarnObstacle:
    """One moving cylinder of a DynaBARN world (``shared/benchmarks/README.md``, section DynaBARN).

    Attributes:
        name: Its name in the world file.
        radius: Cylinder radius [m] (0.5).
        height: Cylinder height [m] (1.0).
        loop: Repeats with the period of the last waypoint's time.
        interpolation: ``"spline"`` (Catmull-Rom) or ``"linear"``.
        waypoints: ``((t s, x m, y m), ...)``, t from 0, strictly increasing.
    """

    name: str
    radius: float  # [m]
    height: float  # [m]
    loop: bool
    interpolation: str
    waypoints: tuple[tuple[float, float, float], ...]


@dataclass(frozen=True, eq=False)
class DynaBarnWorld:
    """One DynaBARN world: three walls, moving cylinders, the trial's start, goal and time limit.

    Attributes:
        id: World index N (``world_N``).
        walls: ``((cx, cy, sx, sy), ...)``: box centres and sizes [m] (x = -10, y = +10, y = -10; open at x = +10).
        obstacles: The moving cylinders.
        start: ``(x [m], y [m], yaw [rad])``, 1 m outside the open side, facing in (west).
        goal: ``(x, y)`` [m], 19 m across.
        timeout_s: Trial time limit [s] (100).
    """

    id: int
    walls: tuple[tuple[float, float, float, float], ...]
    obstacles: tuple[DynaBarnObstacle, ...]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    timeout_s: float

    def grid(self, resolution: float = 0.25, behind_start: float = 1.25) -> GridMap:
        """The walls as an occupancy grid over the arena and its walls, stretched east past the start by
        ``behind_start`` [m]. At 0.25 m (or any divisor of it) the cells are exactly the 0.5 m walls."""
        x0 = min(cx - sx / 2 for cx, cy, sx, sy in self.walls)
        y0 = min(cy - sy / 2 for cx, cy, sx, sy in self.walls)
        y1 = max(cy + sy / 2 for cx, cy, sx, sy in self.walls)
        x1 = max(self.start[0] + behind_start, max(cx + sx / 2 for cx, cy, sx, sy in self.walls))
        w, h = math.ceil((x1 - x0) / resolution - 1e-9), math.ceil((y1 - y0) / resolution - 1e-9)
        occ = np.zeros((h, w), dtype=bool)
        for cx, cy, sx, sy in self.walls:
            c0 = math.floor((cx - sx / 2 - x0) / resolution + 1e-9)
            c1 = math.ceil((cx + sx / 2 - x0) / resolution - 1e-9)
            r_top = math.floor((y1 - (cy + sy / 2)) / resolution + 1e-9)
            r_bot = math.ceil((y1 - (cy - sy / 2)) / resolution - 1e-9)
            occ[max(r_top, 0) : r_bot, max(c0, 0) : c1] = True
        return GridMap(
            occ, resolution=resolution, origin=(x0, y0), name=f"dynabarn_{self.id}@{resolution:g}m"
        )


def _dynabarn_obstacle(rec: dict[str, object]) -> DynaBarnObstacle:
    wps = rec["waypoints"]
    assert isinstance(wps, list)
    return DynaBarnObstacle(
        name=str(rec["name"]),
        radius=float(rec["radius"]),  # type: ignore[arg-type]
        height=float(rec["height"]),  # type: ignore[arg-type]
        loop=bool(rec["loop"]),
        interpolation=str(rec["interpolation"]),
        waypoints=tuple((float(t), float(x), float(y)) for t, x, y in wps),
    )


def load_dynabarn(folder: str | Path | None = None) -> list[DynaBarnWorld]:
    """Read every world of ``dynabarn.jsonl`` in a DynaBARN folder (default: ``<benchmarks>/dynabarn``).

    Raises:
        ScenarioError: naming the file and line at fault.
    """
    base = Path(folder) if folder is not None else benchmarks_dir() / "dynabarn"
    index = base / "dynabarn.jsonl"
    if not index.is_file():
        raise ScenarioError(f"{index}: no dynabarn.jsonl in the DynaBARN folder")
    worlds: list[DynaBarnWorld] = []
    for n, line in enumerate(index.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            walls = tuple(
                (float(w["center"][0]), float(w["center"][1]), float(w["size"][0]), float(w["size"][1]))
                for w in rec["walls"]
            )
            start = (float(rec["start"][0]), float(rec["start"][1]), float(rec["start"][2]))
            worlds.append(DynaBarnWorld(
                id=int(rec["id"]), walls=walls, obstacles=tuple(_dynabarn_obstacle(o) for o in rec["obstacles"]),
                start=start, goal=(float(rec["goal"][0]), float(rec["goal"][1])),
                timeout_s=float(rec["timeout_s"]),
            ))  # fmt: skip
        except (KeyError, TypeError, ValueError, IndexError, AssertionError) as e:
            raise ScenarioError(f"{index}: line {n}: malformed record ({type(e).__name__}: {e})") from None
    if not worlds:
        raise ScenarioError(f"{index}: no worlds listed")
    return worlds


# ---------------------------------------------------------------------- MovingAI
@dataclass(frozen=True)
class MovingAIProblem:
    """One MovingAI scenario line.

    Attributes:
        map_name: The ``.map`` file name.
        bucket: ``floor(optimal_length / 4)``.
        start: ``(row, col)``; the file's ``(start_x, start_y)`` is ``(col, row)``.
        goal: ``(row, col)``.
        optimal_length: Published optimum [cells] (8-connected, octile, no corner cutting).
    """

    map_name: str
    bucket: int
    start: Cell
    goal: Cell
    optimal_length: float


def load_scen(path: str | Path) -> list[MovingAIProblem]:
    """Read a MovingAI ``version 1`` ``.scen`` file.

    Raises:
        ScenarioError: naming the file and line of a malformed entry.
    """
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8").splitlines()
    except OSError as e:
        raise ScenarioError(f"{p}: cannot read the scenario file ({e.strerror or e})") from None
    if not lines or not lines[0].strip().lower().startswith("version"):
        raise ScenarioError(f"{p}: line 1: expected 'version 1'")
    out: list[MovingAIProblem] = []
    for n, ln in enumerate(lines[1:], start=2):
        if not ln.strip():
            continue
        f = ln.split("\t") if "\t" in ln else ln.split()
        if len(f) != 9:
            raise ScenarioError(f"{p}: line {n}: expected 9 fields, got {len(f)}")
        try:
            bucket = int(f[0])
            sx, sy, gx, gy = (int(v) for v in f[4:8])
            opt = float(f[8])
        except ValueError:
            raise ScenarioError(f"{p}: line {n}: non-numeric field") from None
        if not math.isfinite(opt) or opt < 0:
            raise ScenarioError(f"{p}: line {n}: optimal length {f[8]!r} is not a length")
        out.append(MovingAIProblem(Path(f[1]).name, bucket, (sy, sx), (gy, gx), opt))
    return out


def load_movingai(folder: str | Path | None = None) -> list[tuple[GridMap, list[MovingAIProblem]]]:
    """Every ``*.map`` with its ``*.map.scen`` in a MovingAI folder (default: ``<benchmarks>/movingai``)."""
    base = Path(folder) if folder is not None else benchmarks_dir() / "movingai"
    maps = sorted(base.glob("*.map"))
    if not maps:
        raise ScenarioError(f"{base}: no .map files in the MovingAI folder")
    out: list[tuple[GridMap, list[MovingAIProblem]]] = []
    for m in maps:
        scen = m.with_name(m.name + ".scen")
        if not scen.is_file():
            continue
        grid = load_map(m)
        problems = load_scen(scen)
        for k, pr in enumerate(problems):
            for what, cell in (("start", pr.start), ("goal", pr.goal)):
                try:
                    grid.check_cell(cell, what)
                except MapError as e:
                    raise ScenarioError(f"{scen}: problem {k + 1}: {e}") from None
        out.append((grid, problems))
    return out
