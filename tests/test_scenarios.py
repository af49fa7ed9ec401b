"""The scenario registry and scenario files."""

from __future__ import annotations

import math

import pytest

from iaco_dwa.errors import ScenarioError
from sim.scenarios import SCENARIOS, get_scenario, load_scenario_toml, u_trap_grid


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_registered_scenario_builds(name: str) -> None:
    s = get_scenario(name)
    assert s.name == name
    assert s.grid.is_free(s.grid.world_to_cell(s.start[:2]))
    assert s.grid.is_free(s.grid.world_to_cell(s.goal))


def test_unknown_scenario_lists_known_ones() -> None:
    with pytest.raises(ScenarioError, match=r"unknown scenario 'nope' \(known: .*classic20"):
        get_scenario("nope")


def test_u_trap_blocks_the_straight_line() -> None:
    g = u_trap_grid()
    assert not g.line_of_sight((1.0, 3.0), (7.0, 3.0))
    assert g.line_of_sight((1.0, 3.0), (4.9, 3.0))  # the mouth of the U is open towards the start


def _write(tmp_path, body: str, map_text: str = "....\n....\n.@..\n....\n"):
    (tmp_path / "m.map").write_text(map_text)
    f = tmp_path / "s.toml"
    f.write_text(body)
    return f


def test_toml_round_trip(tmp_path) -> None:
    f = _write(
        tmp_path,
        'map = "m.map"\nresolution = 0.5\nstart_cell = [0, 0]\nstart_yaw = 1.5\ngoal = [1.75, 0.25]\n'
        'time_limit = 30\nplanner = "dwa"\n[params]\n"dwa.v_max" = 0.3\n',
    )
    s = load_scenario_toml(f)
    assert s.name == "s" and s.planner == "dwa" and s.time_limit == 30.0
    assert s.start == pytest.approx((0.25, 1.75, 1.5))
    assert s.goal == (1.75, 0.25)
    assert dict(s.params) == {"dwa.v_max": 0.3}
    assert get_scenario(str(f)).name == "s"


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (
            'map = "m.map"\nstart = [0.5, 0.5, 0]\ngoal = [3.5, 3.5]\ncolour = "red"\n',
            "unknown key(s) 'colour'",
        ),
        ("start = [0.5, 0.5, 0]\ngoal = [3.5, 3.5]\n", "missing key 'map'"),
        ('map = "x.map"\nstart = [0.5, 0.5, 0]\ngoal = [3.5, 3.5]\n', "no such map file"),
        ('map = "m.map"\ngoal = [3.5, 3.5]\n', "missing key 'start'"),
        ('map = "m.map"\nstart = [0.5, 0.5]\ngoal = [3.5, 3.5]\n', "'start' must be a list of 3 numbers"),
        (
            'map = "m.map"\nstart = [1.5, 1.5, 0]\ngoal = [3.5, 3.5]\n',
            "start (1.500, 1.500) m lies in an obstacle",
        ),
        (
            'map = "m.map"\nstart = [0.5, 0.5, 0]\ngoal = [9, 3.5]\n',
            "goal (9.000, 3.500) m is outside the map",
        ),
        (
            'map = "m.map"\nstart = [0.5, 0.5, 0]\ngoal = [3.5, 3.5]\nplanner = "rrt"\n',
            "unknown planner 'rrt'",
        ),
        (
            'map = "m.map"\nstart = [0.5, 0.5, 0]\ngoal = [3.5, 3.5]\ntime_limit = -1\n',
            "time_limit must be a positive",
        ),
        (
            'map = "m.map"\nstart = [0.5, 0.5, 0]\ngoal = [3.5, 3.5]\nseed = "x"\n',
            "'seed' has the wrong type",
        ),
        ("map = [\n", "not a valid TOML file"),
    ],
)
def test_toml_errors_name_the_problem(tmp_path, body: str, message: str) -> None:
    f = _write(tmp_path, body)
    with pytest.raises(ScenarioError) as e:
        load_scenario_toml(f)
    assert message in str(e.value)
    assert str(f) in str(e.value)


def test_missing_toml_file(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="no such scenario file"):
        get_scenario(str(tmp_path / "none.toml"))
    assert math.isfinite(get_scenario("table5").time_limit)
