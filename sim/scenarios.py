"""Scenarios: a world (grid), a start pose, a goal, a planner and its parameters, registered by name.

Registered scenarios are small factories (``@scenario("name")``), so tests and the CLI can loop over them. A
scenario can also be read from a TOML file (the format: :mod:`sim.scenario_toml`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from iaco_dwa.benchmarks import classic_20x20
from iaco_dwa.errors import IacoDwaError, ScenarioError
from iaco_dwa.grid import GridMap
from sim.planners import BUILTIN, check_planner

__all__ = [
    "PLANNER_NAMES",
    "SCENARIOS",
    "Scenario",
    "barn_world_scenario",
    "get_scenario",
    "load_scenario_toml",
    "scenario",
    "scenario_names",
]

#: The built-in planner names, a view of :data:`sim.planners.BUILTIN` (the registry, which also resolves entry
#: points and ``module:Name`` / ``file.py:Name`` specs).
PLANNER_NAMES: tuple[str, ...] = tuple(BUILTIN)


@dataclass(frozen=True, eq=False)
class Scenario:
    """One navigation problem.

    Attributes:
        name: Registry name or file stem.
        description: One line for ``iaco-dwa scenarios``.
        grid: The world as an occupancy grid; the MuJoCo scene is built from it.
        start: Start pose ``(x [m], y [m], yaw [rad])``, world frame.
        goal: Goal ``(x, y)`` [m], world frame.
        goal_tolerance: Distance [m] to the goal that counts as reached.
        time_limit: Simulated seconds before the episode ends as a timeout.
        planner: A planner :func:`sim.planners.resolve_planner` resolves (checked here).
        seed: Seed of the episode's random generator (planner, sensor noise).
        params: Overrides ``{"group.field": value}`` applied to the parameter dataclasses.
        walls: Put a wall around the map in the scene.
        obstacle_height: Height of the obstacle boxes [m].
        ground_truth: The local planner sees the true obstacles (grid) instead of the range scan.
        mapping: Plan on a grid made from a range scan of the scene (the paper's steps 1-2).
        source: Where the scenario came from (``registry`` or a file path).
        profile: The robot profile (:mod:`sim.profiles`: a name or a ``.toml`` file) applied under ``params``;
            None: :data:`sim.profiles.DEFAULT_PROFILE`.
    """

    name: str
    description: str
    grid: GridMap
    start: tuple[float, float, float]
    goal: tuple[float, float]
    goal_tolerance: float = 0.2
    time_limit: float = 120.0
    planner: str = "iaco-dwa"
    seed: int = 0
    params: Mapping[str, Any] = field(default_factory=dict)
    walls: bool = True
    obstacle_height: float = 1.0
    ground_truth: bool = False
    mapping: bool = False
    source: str = "registry"
    profile: str | None = None

    def __post_init__(self) -> None:
        where = f"scenario {self.name!r}" if self.source == "registry" else self.source
        if self.profile is not None:
            from sim.profiles import get_profile

            get_profile(self.profile)  # an unknown profile fails here, before anything runs
        if self.planner not in PLANNER_NAMES:
            try:
                check_planner(self.planner)
            except ScenarioError as e:
                raise ScenarioError(f"{where}: {e}") from None
        if isinstance(self.seed, bool) or not hasattr(self.seed, "__index__") or self.seed.__index__() < 0:
            raise ScenarioError(f"{where}: seed must be a whole number >= 0, got {self.seed!r}")
        for label, value in (("goal_tolerance", self.goal_tolerance), ("time_limit", self.time_limit)):
            if not (math.isfinite(value) and value > 0):
                raise ScenarioError(f"{where}: {label} must be a positive number, got {value!r}")
        if len(self.start) != 3 or not all(math.isfinite(v) for v in self.start):
            raise ScenarioError(f"{where}: start must be (x, y, yaw), got {self.start!r}")
        if len(self.goal) != 2 or not all(math.isfinite(v) for v in self.goal):
            raise ScenarioError(f"{where}: goal must be (x, y), got {self.goal!r}")
        try:
            self.grid.check_point(self.start[:2], "start")
            self.grid.check_point(self.goal, "goal")
        except IacoDwaError as e:
            raise ScenarioError(f"{where}: {e}") from None
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (re-validated)."""
        from dataclasses import replace

        return replace(self, **changes)


ScenarioFactory = Callable[[], Scenario]
SCENARIOS: dict[str, tuple[str, ScenarioFactory]] = {}


def scenario(name: str, description: str) -> Callable[[ScenarioFactory], ScenarioFactory]:
    """Decorator: register a scenario factory under ``name``."""

    def deco(fn: ScenarioFactory) -> ScenarioFactory:
        SCENARIOS[name] = (description, fn)
        return fn

    return deco


def scenario_names() -> list[str]:
    """Registered names, sorted."""
    return sorted(SCENARIOS)


def get_scenario(name_or_path: str | Path) -> Scenario:
    """A registered scenario by name, a BARN world as ``barn:ID`` (:func:`barn_world_scenario`), ``rooms:ID``
    (:mod:`sim.rooms`), a DynaBARN world (``dynabarn:ID[@SCALE]``, :mod:`sim.dynabarn`), or one read from a
    ``.toml`` file.

    Raises:
        ScenarioError: for an unknown name (listing the known ones) or a bad file.
    """
    s = str(name_or_path)
    if s in SCENARIOS:
        return SCENARIOS[s][1]()
    if s.startswith("barn:"):
        return barn_world_scenario(s)
    if s.startswith("rooms:"):  # a floor plan of the rooms benchmark (sim/rooms.py)
        from sim.rooms import rooms_by_id

        return rooms_by_id(s)
    if s.startswith("dynabarn:"):
        from sim.dynabarn import dynabarn_by_name

        return dynabarn_by_name(s)
    if s.endswith(".toml") or Path(s).is_file():
        return load_scenario_toml(s)
    raise ScenarioError(
        f"unknown scenario {s!r} (known: {', '.join(scenario_names())}; barn:ID, rooms:ID, dynabarn:ID; or give a .toml file)"
    )


def load_scenario_toml(path: str | Path) -> Scenario:
    """Read a scenario file (the format: :mod:`sim.scenario_toml`)."""
    from sim.scenario_toml import load_scenario_toml as load

    return load(path)


# ---------------------------------------------------------------------- registered scenarios
@scenario("classic20", "the classic 20x20 ACO map of Table 1, 1 m cells, top-left to bottom-right")
def _classic20() -> Scenario:
    g = classic_20x20()
    sx, sy = g.cell_to_world((0, 0))
    gx, gy = g.cell_to_world((19, 19))
    return Scenario(
        name="classic20",
        description=SCENARIOS["classic20"][0],
        grid=g,
        start=(float(sx), float(sy), -math.pi / 2),
        goal=(float(gx), float(gy)),
        goal_tolerance=0.3,
        time_limit=240.0,
    )


@scenario("table5", "the 20x20 map of Table 5: start (0.5, 0.5), goal (19.5, 16.5)")
def _table5() -> Scenario:
    return Scenario(
        name="table5",
        description=SCENARIOS["table5"][0],
        grid=classic_20x20(),
        start=(0.5, 0.5, math.pi / 2),
        goal=(19.5, 16.5),
        goal_tolerance=0.3,
        time_limit=240.0,
    )


def u_trap_grid(resolution: float = 0.1) -> GridMap:
    """An 8 m x 6 m room with a U-shaped obstacle opening towards the start (west).

    The U's back wall stands at x = 5.0-5.2 m for y in [1.6, 4.4] m; its arms run from x = 3.4 m to the back
    wall at y = 1.6-1.8 and 4.2-4.4 m. A robot driving straight from (1, 3) to (7, 3) ends inside the U.
    """
    w, h = round(8.0 / resolution), round(6.0 / resolution)
    occ = np.zeros((h, w), dtype=bool)
    g = GridMap(occ, resolution=resolution, origin=(0.0, 0.0), name="u_trap")

    def box(x0: float, x1: float, y0: float, y1: float) -> None:
        c0, c1 = round(x0 / resolution), round(x1 / resolution)
        r0, r1 = h - round(y1 / resolution), h - round(y0 / resolution)
        occ[r0:r1, c0:c1] = True

    box(5.0, 5.2, 1.6, 4.4)
    box(3.4, 5.2, 1.6, 1.8)
    box(3.4, 5.2, 4.2, 4.4)
    return g.with_occupancy(occ)


@scenario("u_trap", "a U-shaped trap between start and goal: DWA alone stalls, IACO-DWA goes round")
def _u_trap() -> Scenario:
    return Scenario(
        name="u_trap",
        description=SCENARIOS["u_trap"][0],
        grid=u_trap_grid(),
        start=(1.0, 3.0, 0.0),
        goal=(7.0, 3.0),
        goal_tolerance=0.2,
        time_limit=60.0,
    )


@scenario(
    "carton_room", "the paper's section 5 room: four 0.5 x 0.5 x 1 m cartons, 4 x 3 m, start west, goal east"
)
def _carton_room() -> Scenario:
    from sim.scene import carton_room_grid, carton_room_layout

    room = carton_room_layout()
    return Scenario(
        name="carton_room",
        description=SCENARIOS["carton_room"][0],
        grid=carton_room_grid(0.05),
        start=room.start_pose,
        goal=room.goal,
        goal_tolerance=0.15,
        time_limit=60.0,
        walls=False,  # the grid holds the room's walls
    )


@scenario("table4_field", "our Table 4 pillar field (section 4.2) in MuJoCo: start (0, 0), target (8, 8)")
def _table4_field() -> Scenario:
    from iaco_dwa.worlds import TABLE4_GOAL, TABLE4_START, table4_grid

    return Scenario(
        name="table4_field",
        description=SCENARIOS["table4_field"][0],
        grid=table4_grid(0.05),
        start=TABLE4_START,
        goal=TABLE4_GOAL,
        goal_tolerance=0.5,
        time_limit=120.0,
    )


def _profile_params(name: str) -> dict[str, Any]:
    """The overrides of the registered robot profile ``name`` (:mod:`sim.profiles`, their one definition)."""
    from sim.profiles import get_profile

    return dict(get_profile(name).params)


# ---------------------------------------------------------------------- BARN worlds
#: What every BARN scenario holds about its world: a 0.15 m cylinder slips between the default ring's 72 rays
#: (5 deg: 0.17 m apart at 2 m), so BARN's ring has 360 rays (a sensor fact of the scenario, not a behaviour).
BARN_WORLD: dict[str, Any] = {"scan.count": 360}
#: The robot profile BARN scenarios used before issue 14 (:data:`sim.profiles.PROFILES` ``"barn"``); now they
#: use the default profile.
BARN_PROFILE = "barn"
#: The overrides a BARN episode ran with before profiles: the ``barn`` profile and :data:`BARN_WORLD`.
BARN_PARAMS: dict[str, Any] = {**_profile_params(BARN_PROFILE), **BARN_WORLD}


def barn_scenario(
    world: Any, time_limit: float = 100.0, planner: str = "iaco-dwa", profile: str | None = None
) -> Scenario:
    """One BARN world (:class:`iaco_dwa.benchmarks.BarnWorld`) as a scenario, by the BARN challenge's rules.

    The robot starts at the challenge's start pose (facing north) and must come within 1 m of the goal in
    ``time_limit`` simulated seconds (100 s in the challenge). ``walls=False``: the map's own walls (columns 0
    and 29 of the obstacle field and the start box, row 89) are in the grid, and beyond the map edge the
    Gazebo world is open ground, so no wall is added around the map; the global planner still treats the
    map edge as a wall (it plans on the grid). Each BARN cylinder (radius 0.075 m) becomes a 0.15 m box on
    its cell, slightly larger than the cylinder: diagonal neighbours touch instead of leaving a 6 cm gap,
    which a 0.35 m robot cannot use anyway.

    ``profile``: the robot profile (None: :data:`sim.profiles.DEFAULT_PROFILE`, which holds what
    ``BARN_PARAMS`` held for the robot; ``"barn"`` gives the BARN runs before issue 14); the scenario's own
    ``params`` are :data:`BARN_WORLD`. Parameters (:data:`BARN_PARAMS`, overridable): BARN's generator keeps two free cells around its
    reference path, 0.375 m from the path's centre line to the nearest obstacle, so the global plan may keep
    ``agent.safety_margin = 0.15`` m beyond the robot radius (0.325 m in all) and the DWA a 0.025 m margin
    (``dwa.robot_radius = 0.2``); and a 0.15 m obstacle slips between the default ring's 72 rays (5 deg:
    0.17 m apart at 2 m), so the ring has 360 rays (``scan.count``). Key-node shortcuts keep the full margin
    (``agent.shortcut_slack = 0``): with half of it, 9 of the 50 worlds failed against 3 (same seed). With the defaults (0.05 m margin,
    72 rays) IACO-DWA reached 42 of the 50 worlds; see ``experiments/bench/barn.py``.

    ``agent.sharp_turn = 60 deg``, ``agent.crawl_speed = 0.1`` (a departure from the paper, see
    :class:`sim.agents.AgentConfig`): when the aim point lies more than 60 deg off the heading (20 deg while
    the DWA crawls below 0.1 m/s), IACO-DWA and A*-DWA stop and turn on the spot until it lies within 5 deg,
    then the IDWA drives on. Without it IACO-DWA ended stuck on worlds 138, 192 and 258 and A*-DWA on 30, 78,
    138, 258 and 294 (seed 0): after a key node that needs a sharp turn Eq (10) leaves the slowing robot too
    little turn rate and it drifts into a pocket, or crawls into a corner. ``dwa-fixed`` is not affected (no
    global path). The angles and the speed were chosen on these 50 worlds (and checked on a second seed).
    """
    return Scenario(
        name=f"barn_{world.id:03d}",
        description=f"BARN world {world.id}: start {world.start_xy} facing north, goal {world.goal_xy}",
        grid=world.grid,
        start=(world.start_xy[0], world.start_xy[1], world.start_yaw),
        goal=world.goal_xy,
        goal_tolerance=1.0,
        time_limit=time_limit,
        planner=planner,
        walls=False,
        params=BARN_WORLD,
        source=f"barn world {world.id}",
        profile=profile,
    )


def barn_world_scenario(name: str) -> Scenario:
    """``barn:ID``: the BARN world ``ID`` (from :func:`iaco_dwa.benchmarks.load_barn`) as :func:`barn_scenario`.

    Raises:
        ScenarioError: for an ID that is not a number or not a BARN world.
    """
    from iaco_dwa.benchmarks import load_barn

    try:
        wid = int(name[5:])
    except ValueError:
        raise ScenarioError(f"scenario {name!r}: expected barn:ID with a BARN world id") from None
    worlds = {w.id: w for w in load_barn()}
    if wid not in worlds:
        raise ScenarioError(f"scenario {name!r}: no BARN world {wid}")
    return barn_scenario(worlds[wid])


# ---------------------------------------------------------------------- moving obstacles (sim/moving.py)
#: How the moving scenes' robot behaviour was chosen (the ``moving`` profile; since issue 14 the scenes run the
#: default profile, which holds its parts that act on movers and occlusions but keeps the static maps' 10 s
#: memory and 0.2 m from still obstacles, 0.175 m from movers): scan hits are remembered for 1 s only (a
#: moving obstacle's old positions are not obstacles), where moving clusters go is predicted 2 s ahead (1.5 s and 3 s gave more
#: collisions in bench_robust), and the ring sees from 0.15 m (a laser ring rather than the Kinect's
#: 0.5 m blind zone, which memory cannot cover for things that move), so old hits are kept only within 0.2 m.
#: The DWA uses the bare body radius: the static scenes' margin leaves it no way out of a crossing obstacle's
#: path (with a 4 cm margin 9 of 9 carton_crossing runs collided, without it 0 of 9; 3 speeds x 3 seeds).
#: The DWA sees moving clusters as points moving at their estimated velocity (``agent.predict_mode =
#: "velocity"``, :func:`iaco_dwa.dwa.moving_clearance`; stopping or turning back where they meet the map's
#: walls), with braking paths and evasion, and may back off at up to 0.2 m/s (``dwa.v_min``; reversing earns
#: no velocity score). With still strips and no reversing, bench_robust counted 6 (seeds 0-4) and 12 (seeds
#: 5-9) collisions in 60 crossing and overtaking runs, and every corridor head-on run collided; with velocities
#: 2 and 1. The rest were a walker coming out from behind a carton while the robot drove at 0.4 m/s (its
#: centroid estimate pointed at the robot until too late) and a robot passing just ahead of a crossing walker
#: and pinned to the wall. Occlusion-aware tracking and speed (the phantom walker; the walker itself is an
#: occluder too, so the robot also slows next to it), with the turn on the spot while crawling except near a
#: walker: 0 of 120 (seeds 0-9) in bench_robust's crossing and overtaking runs. Chosen on those seeds.
#: What the moving scenes hold about their world: the ring sees from 0.15 m (a laser ring, see above).
MOVING_WORLD: dict[str, Any] = {"scan.min_range": 0.15}
#: The robot profile the moving scenes used before issue 14 (:data:`sim.profiles.PROFILES` ``"moving"``); now
#: they use the default profile, which holds its parts that act on tracked movers and occlusions.
MOVING_PROFILE = "moving"
#: The overrides a moving scene ran with before profiles: the ``moving`` profile and :data:`MOVING_WORLD`.
MOVING_PARAMS: dict[str, Any] = {**_profile_params(MOVING_PROFILE), **MOVING_WORLD}


def moving_scenario(name: str, speed: float | None = None) -> Scenario:
    """A moving-obstacle scenario with every moving obstacle's speed set to ``speed`` [m/s] (None: as
    registered)."""
    s = get_scenario(name)
    if speed is None:
        return s
    obs = [list(o) for o in s.params.get("moving.obstacles", ())]
    for o in obs:
        if o[4] > 0:
            o[4] = float(speed)
    return s.with_(params={**s.params, "moving.obstacles": obs})


def _carton_moving(name: str, obstacles: list[list[float]], **kw: Any) -> Scenario:
    from sim.scene import carton_room_grid, carton_room_layout

    room = carton_room_layout()
    return Scenario(
        name=name, description=SCENARIOS[name][0], grid=carton_room_grid(0.05), start=room.start_pose,
        goal=room.goal, goal_tolerance=0.15, time_limit=60.0, walls=False,
        params={**MOVING_WORLD, "moving.obstacles": obstacles, **kw},
    )  # fmt: skip


def _corridor_moving(name: str, obstacles: list[list[float]], width: float = 2.0, **kw: Any) -> Scenario:
    from sim.moving import corridor_grid

    return Scenario(
        name=name, description=SCENARIOS[name][0], grid=corridor_grid(8.0, width), start=(0.5, width / 2, 0.0),
        goal=(7.5, width / 2), goal_tolerance=0.2, time_limit=60.0,
        params={**MOVING_WORLD, "moving.obstacles": obstacles, **kw},
    )  # fmt: skip


@scenario(
    "carton_crossing", "carton room, a person (r 0.2 m) walks to and fro across the robot's way at 0.3 m/s"
)
def _carton_crossing() -> Scenario:
    return _carton_moving(
        "carton_crossing", [[2.4, 1.35, 2.4, -1.35, 0.3, 0.2, 0.0]], **{"moving.pingpong": True}
    )


@scenario("carton_headon", "carton room, a person walks from the goal towards the start at 0.3 m/s")
def _carton_headon() -> Scenario:
    return _carton_moving("carton_headon", [[3.2, 0.9, -0.3, 0.9, 0.3, 0.2, 0.0]])


@scenario("carton_overtaking", "carton room, a person overtakes the robot from behind at 0.5 m/s")
def _carton_overtaking() -> Scenario:
    return _carton_moving("carton_overtaking", [[-0.4, 1.2, 3.3, 1.2, 0.5, 0.2, 2.0]])


@scenario("corridor_crossing", "8 x 2 m corridor, a person crosses it at x = 4.5 m from t = 6 s at 0.3 m/s")
def _corridor_crossing() -> Scenario:
    return _corridor_moving("corridor_crossing", [[4.5, 0.25, 4.5, 1.75, 0.3, 0.2, 6.0]])


@scenario("corridor_headon", "8 x 2 m corridor, a person walks towards the robot down the middle at 0.3 m/s")
def _corridor_headon() -> Scenario:
    return _corridor_moving("corridor_headon", [[7.5, 1.0, 0.3, 1.0, 0.3, 0.2, 0.0]])


@scenario("corridor_overtaking", "8 x 2 m corridor, a person overtakes the robot from behind at 0.5 m/s")
def _corridor_overtaking() -> Scenario:
    return _corridor_moving("corridor_overtaking", [[0.3, 1.5, 7.7, 1.5, 0.5, 0.2, 3.0]])


@scenario(
    "corridor_squeeze", "0.7 m corridor, a person walks head-on at 0.5 m/s: no way to avoid a collision"
)
def _corridor_squeeze() -> Scenario:
    return _corridor_moving("corridor_squeeze", [[7.5, 0.35, 0.3, 0.35, 0.5, 0.2, 0.0]], width=0.7)


@scenario(
    "corridor_blocked", "two corridors; an obstacle the map lacks blocks the shorter: re-plan, go round"
)
def _corridor_blocked() -> Scenario:
    from sim.moving import two_route_grid

    return Scenario(
        name="corridor_blocked", description=SCENARIOS["corridor_blocked"][0], grid=two_route_grid(),
        start=(0.7, 0.6, 0.0), goal=(7.3, 0.6), goal_tolerance=0.2, time_limit=90.0,
        params={**MOVING_WORLD, "moving.obstacles": [[4.0, 0.6, 4.0, 0.6, 0.0, 0.55, 0.0]]},
    )  # fmt: skip
