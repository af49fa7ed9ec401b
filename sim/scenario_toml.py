"""Scenario files: a :class:`~sim.scenarios.Scenario` read from TOML.

A scenario file is TOML::

    name = "my_room"                  # optional (default: the file's stem)
    description = "two boxes"
    map = "room.map"                  # MovingAI .map or 0/1 matrix, relative to this file
    resolution = 0.05                 # [m] per cell
    origin = [0.0, 0.0]               # world (x, y) of the map's south-west corner [m]
    start = [0.3, 0.3, 0.0]           # x [m], y [m], yaw [rad]   (or start_cell = [row, col], start_yaw)
    goal = [3.5, 2.5]                 # x, y [m]                   (or goal_cell = [row, col])
    goal_tolerance = 0.2              # [m]
    time_limit = 60.0                 # [s] simulated
    planner = "iaco-dwa"              # any planner the registry resolves (iaco-dwa planners); a
                                      # "file.py:Name" path is relative to this file
    seed = 0
    walls = true                      # a wall around the map
    ground_truth = false              # local planner sees true obstacles instead of the range scan
    mapping = false                   # the paper's mapping steps: scan, image, OpenCV, then plan
    profile = "paper"                 # robot profile (sim/profiles.py; default: the default profile)

    [params]                          # overrides, "group.field" = value
    "aco.n_ants" = 30
    "dwa.v_max" = 0.4

Unknown keys, missing files and bad values raise :class:`~iaco_dwa.errors.ScenarioError` naming the key and
the file.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from iaco_dwa.errors import IacoDwaError, ScenarioError
from iaco_dwa.grid import GridMap, load_map
from sim.planners import resolve_spec_path
from sim.scenarios import Scenario

__all__ = ["load_scenario_toml"]

_TOML_KEYS = frozenset(
    {
        "name", "description", "map", "resolution", "origin", "start", "start_cell", "start_yaw", "goal",
        "goal_cell", "goal_tolerance", "time_limit", "planner", "seed", "walls", "obstacle_height",
        "ground_truth", "mapping", "params", "profile",
    }
)  # fmt: skip


def _floats(value: Any, n: int, key: str, where: str) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != n or not all(isinstance(v, int | float) for v in value):
        raise ScenarioError(f"{where}: '{key}' must be a list of {n} numbers, got {value!r}")
    return tuple(float(v) for v in value)


def _read_toml(p: Path) -> dict[str, Any]:
    """The parsed TOML document of the scenario file ``p``."""
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(f"{p}: no such scenario file") from None
    except OSError as e:
        raise ScenarioError(f"{p}: cannot read the scenario file ({e.strerror or e})") from None
    try:
        return tomllib.loads(raw.decode("utf-8-sig"))  # a UTF-8 BOM (Windows editors) is not an error
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(f"{p}: not a valid TOML file ({e})") from None


def _toml_grid(doc: dict[str, Any], p: Path, where: str) -> GridMap:
    """The map of a scenario file: ``map`` (relative to the file), ``resolution`` [m], ``origin`` [m]."""
    if "map" not in doc:
        raise ScenarioError(f"{where}: missing key 'map' (the map file)")
    if not isinstance(doc["map"], str):
        raise ScenarioError(f"{where}: 'map' must be a file name")
    res = doc.get("resolution", 1.0)
    if isinstance(res, bool) or not isinstance(res, int | float):
        raise ScenarioError(f"{where}: 'resolution' must be a number")
    origin = _floats(doc.get("origin", [0.0, 0.0]), 2, "origin", where)
    try:
        return load_map(p.parent / doc["map"], resolution=float(res), origin=(origin[0], origin[1]))
    except IacoDwaError as e:
        raise ScenarioError(f"{where}: {e}") from None


def _toml_pose(
    doc: dict[str, Any], grid: GridMap, key: str, cell_key: str, with_yaw: bool, where: str
) -> tuple[float, ...]:
    """The pose ``key`` (x, y [m], with yaw [rad] for the start) or the centre of the cell ``cell_key``."""
    if key in doc and cell_key in doc:
        raise ScenarioError(f"{where}: give '{key}' or '{cell_key}', not both")
    if key in doc:
        return _floats(doc[key], 3 if with_yaw else 2, key, where)
    if cell_key in doc:
        rc = _floats(doc[cell_key], 2, cell_key, where)
        if not all(v.is_integer() for v in rc):
            raise ScenarioError(f"{where}: '{cell_key}' must be whole numbers")
        try:
            grid.check_cell((int(rc[0]), int(rc[1])), cell_key)
        except IacoDwaError as e:
            raise ScenarioError(f"{where}: {e}") from None
        xy = grid.cell_to_world((int(rc[0]), int(rc[1])))
        if with_yaw:
            yaw = doc.get("start_yaw", 0.0)
            if isinstance(yaw, bool) or not isinstance(yaw, int | float):
                raise ScenarioError(f"{where}: 'start_yaw' must be a number")
            return (float(xy[0]), float(xy[1]), float(yaw))
        return (float(xy[0]), float(xy[1]))
    raise ScenarioError(f"{where}: missing key '{key}' (or '{cell_key}')")


#: The optional top-level keys of a scenario file that become :class:`Scenario` fields, with their types.
_TOML_FIELDS = {
    "goal_tolerance": (int, float),
    "time_limit": (int, float),
    "obstacle_height": (int, float),
    "planner": (str,),
    "seed": (int,),
    "walls": (bool,),
    "ground_truth": (bool,),
    "mapping": (bool,),
    "description": (str,),
    "profile": (str,),
}


def _toml_fields(doc: dict[str, Any], where: str) -> dict[str, Any]:
    """The :data:`_TOML_FIELDS` given in the file, type-checked (numbers as floats)."""
    kw: dict[str, Any] = {}
    for key, allowed in _TOML_FIELDS.items():
        if key in doc:
            v = doc[key]
            if not isinstance(v, allowed) or (bool not in allowed and isinstance(v, bool)):
                raise ScenarioError(f"{where}: '{key}' has the wrong type ({type(v).__name__})")
            kw[key] = float(v) if float in allowed and int in allowed else v
    return kw


def load_scenario_toml(path: str | Path) -> Scenario:
    """Read a scenario file (format in the module docstring)."""
    p = Path(path)
    doc = _read_toml(p)
    where = str(p)
    unknown = sorted(set(doc) - _TOML_KEYS)
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {', '.join(repr(k) for k in unknown)}")
    grid = _toml_grid(doc, p, where)
    start = _toml_pose(doc, grid, "start", "start_cell", True, where)
    goal = _toml_pose(doc, grid, "goal", "goal_cell", False, where)
    params = doc.get("params", {})
    if not isinstance(params, dict):
        raise ScenarioError(f'{where}: [params] must be a table of "group.field" = value')
    kw = _toml_fields(doc, where)
    if "planner" in kw:
        kw["planner"] = resolve_spec_path(kw["planner"], p.parent)
    name = doc.get("name", p.stem)
    if not isinstance(name, str):
        raise ScenarioError(f"{where}: 'name' must be a string")
    return Scenario(
        name=name,
        description=kw.pop("description", f"from {p.name}"),
        grid=grid,
        start=(start[0], start[1], start[2]),
        goal=(goal[0], goal[1]),
        params=params,
        source=str(p),
        **kw,
    )
