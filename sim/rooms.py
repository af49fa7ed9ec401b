"""The rooms benchmark (``<benchmarks>/rooms``): indoor floor plans of 3 x 3 rooms joined by 0.6 m doors, cut
from the MovingAI rooms maps at 0.1 m, each with a start pose and a goal (``rooms.jsonl``; see the
benchmarks' README).

:func:`load_rooms` reads a folder in that format, :func:`rooms_scenario` makes one world a scenario by the
benchmark's rules (issue 14): the robot starts at the file's pose and heading and must come within 0.3 m of the
goal, without collision, within ``max(60 s, 8 x optimum / 0.5 m/s)``. ``iaco-dwa run rooms:ID`` runs one;
``iaco-dwa bench rooms`` all of them (:mod:`experiments.bench.rooms`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from iaco_dwa.benchmarks import benchmarks_dir
from iaco_dwa.errors import MapError, ScenarioError
from iaco_dwa.grid import GridMap, load_map
from sim.scenarios import Scenario

__all__ = [
    "ROOMS_GOAL_TOLERANCE",
    "RoomsWorld",
    "load_rooms",
    "rooms_by_id",
    "rooms_scenario",
    "rooms_time_limit",
]

#: Within this distance [m] of the goal counts as reached.
ROOMS_GOAL_TOLERANCE = 0.3


@dataclass(frozen=True, eq=False)
class RoomsWorld:
    """One floor plan of the rooms benchmark.

    Attributes:
        id: World index.
        grid: The floor plan (0.1 m cells).
        start: Start pose ``(x [m], y [m], yaw [rad])``.
        goal: Goal ``(x, y)`` [m].
        optimum_m: The shortest 8-connected path on the grid, start cell to goal cell [m] (``grid_optimum_m``).
        doors_between: Doors on the way from the start's room to the goal's.
    """

    id: int
    grid: GridMap
    start: tuple[float, float, float]
    goal: tuple[float, float]
    optimum_m: float
    doors_between: int


def rooms_time_limit(optimum_m: float) -> float:
    """``max(60 s, 8 x optimum / 0.5 m/s)`` [s]."""
    return max(60.0, 8.0 * optimum_m / 0.5)


def load_rooms(folder: str | Path | None = None) -> list[RoomsWorld]:
    """Every world of ``rooms.jsonl`` in ``folder`` (default ``<benchmarks>/rooms``), in file order.

    Raises:
        ScenarioError / MapError: naming the file and line at fault.
    """
    base = Path(folder) if folder is not None else benchmarks_dir() / "rooms"
    index = base / "rooms.jsonl"
    if not index.is_file():
        raise ScenarioError(f"{index}: no rooms.jsonl in the rooms folder")
    worlds: list[RoomsWorld] = []
    for n, line in enumerate(index.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            grid = load_map(base / rec["map"], resolution=float(rec["resolution_m"]),
                            origin=(float(rec["origin_m"][0]), float(rec["origin_m"][1])))  # fmt: skip
            world = RoomsWorld(
                id=int(rec["id"]),
                grid=grid,
                start=(float(rec["start_m"][0]), float(rec["start_m"][1]), float(rec["start_yaw_rad"])),
                goal=(float(rec["goal_m"][0]), float(rec["goal_m"][1])),
                optimum_m=float(rec["grid_optimum_m"]),
                doors_between=int(rec.get("doors_between", 0)),
            )
        except MapError:
            raise
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise ScenarioError(f"{index}: line {n}: malformed record ({type(e).__name__}: {e})") from None
        worlds.append(world)
    if not worlds:
        raise ScenarioError(f"{index}: no worlds listed")
    return worlds


def rooms_scenario(
    world: RoomsWorld, planner: str = "iaco-dwa", time_limit: float | None = None, profile: str | None = None
) -> Scenario:
    """One floor plan as a scenario (the benchmark's rules; ``time_limit`` None: :func:`rooms_time_limit`)."""
    return Scenario(
        name=f"rooms_{world.id:03d}",
        description=f"rooms world {world.id}: {world.doors_between} doors, optimum {world.optimum_m:.2f} m",
        grid=world.grid,
        start=world.start,
        goal=world.goal,
        goal_tolerance=ROOMS_GOAL_TOLERANCE,
        time_limit=rooms_time_limit(world.optimum_m) if time_limit is None else time_limit,
        planner=planner,
        source=f"rooms world {world.id}",
        profile=profile,
    )


def rooms_by_id(spec: str, folder: str | Path | None = None) -> Scenario:
    """``rooms:ID`` as a scenario.

    Raises:
        ScenarioError: for a bad id.
    """
    try:
        wid = int(spec.partition(":")[2])
    except ValueError:
        raise ScenarioError(f"scenario {spec!r}: expected rooms:ID with a rooms world id") from None
    worlds = {w.id: w for w in load_rooms(folder)}
    if wid not in worlds:
        raise ScenarioError(f"scenario {spec!r}: no rooms world {wid} (ids {min(worlds)}-{max(worlds)})")
    return rooms_scenario(worlds[wid])
