"""The planner registry (sim/planners.py): a planner of one's own from a file or an entry point, through
``run``, ``bench barn`` and a sweep, labelled with its own name; the errors a user can make."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import pytest

from experiments.cli import main
from iaco_dwa.errors import ScenarioError
from sim.agents import AGENTS, Action, Observation, make_agent
from sim.episode import run_episode
from sim.log import read_log
from sim.planners import BUILTIN, known_planners, resolve_planner
from sim.scenarios import PLANNER_NAMES, get_scenario

PLANNER_SRC = '''
import math
from dataclasses import dataclass

from sim.agents import Action


class GoStraight:
    """Turns towards the goal and drives at it (a test planner)."""

    @dataclass(frozen=True)
    class Params:
        speed: float = 0.4  # [m/s]

    name = "go-straight"

    def reset(self, episode):
        self.goal, self.speed, self.plan = episode.goal, episode.params.speed, None
        self.radius = episode.robot.radius

    def act(self, obs):
        x, y, yaw = obs.pose
        a = math.remainder(math.atan2(self.goal[1] - y, self.goal[0] - x) - yaw, math.tau)
        return Action(v=self.speed, w=2.0 * a, subgoal=self.goal, behaviour="go_straight")


class EntryPointStraight(GoStraight):
    """The same, declared through an entry point."""

    name = "ep-straight"


class NotAnAgent:
    pass
'''

ROOM_TOML = """
map = "room.map"
resolution = 0.1
start = [0.3, 0.5, 0.0]
goal = [1.7, 0.5]
goal_tolerance = 0.2
time_limit = 8.0
"""


@pytest.fixture(scope="module")
def plugin_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with the planner file, a tiny room scenario, and a distribution declaring an entry point."""
    d = tmp_path_factory.mktemp("plugins")
    (d / "my_planner.py").write_text(PLANNER_SRC)
    (d / "ep_planner_mod.py").write_text(PLANNER_SRC)
    (d / "room.map").write_text("\n".join(["." * 20] * 10) + "\n")
    (d / "room.toml").write_text(ROOM_TOML)
    info = d / "iaco_dwa_test_planners-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: iaco-dwa-test-planners\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[iaco_dwa.planners]\nep-straight = ep_planner_mod:EntryPointStraight\n"
    )
    return d


@pytest.fixture
def on_path(plugin_dir: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``plugin_dir`` on sys.path, so that importlib.metadata finds the test distribution's entry point."""
    monkeypatch.syspath_prepend(str(plugin_dir))
    return plugin_dir


def _specs(d: Path) -> list[tuple[str, str]]:
    return [(f"{d / 'my_planner.py'}:GoStraight", "go-straight"), ("ep-straight", "ep-straight")]


def test_builtin_views_stay_the_same() -> None:
    assert list(AGENTS) == list(BUILTIN) == list(PLANNER_NAMES)
    assert make_agent("astar-dwa").name == "astar-dwa"
    with pytest.raises(ScenarioError, match="unknown planner 'nope'"):
        make_agent("nope")


def test_entry_point_is_listed_and_resolved(on_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert "ep-straight" in known_planners()
    e = resolve_planner("ep-straight")
    assert e.origin == "entry point (iaco-dwa-test-planners)" and e.params_class is not None
    assert main(["planners"]) == 0
    out = capsys.readouterr().out
    assert "ep-straight" in out and "speed=0.4" in out and "iaco-dwa" in out
    assert main(["planners", f"{on_path / 'my_planner.py'}:GoStraight"]) == 0
    assert "planner.speed" in capsys.readouterr().out


@pytest.mark.parametrize("k", [0, 1])
def test_run_labels_the_episode_with_the_agents_name(on_path: Path, tmp_path: Path, k: int) -> None:
    spec, name = _specs(on_path)[k]
    summary, log = tmp_path / "s.json", tmp_path / "l.mcap"
    code = main(["run", str(on_path / "room.toml"), "--planner", spec, "--set", "planner.speed=0.5", "--quiet",
                 "--summary", str(summary), "--log", str(log)])  # fmt: skip
    assert code == 0
    s = json.loads(summary.read_text())
    assert s["planner"] == name and s["outcome"] == "reached" and set(s["behaviours"]) == {"go_straight"}
    data = read_log(log)
    assert data.metadata["planner"] == name
    assert data.events[0].text.startswith(f"{name} on room")


def test_bench_barn_runs_any_planner(on_path: Path, tmp_path: Path, benchmarks: Path) -> None:
    (file_spec, file_name), (ep_spec, ep_name) = _specs(on_path)
    out = tmp_path / "barn"
    code = main(["bench", "barn", "--maps", str(benchmarks / "barn"), "--planners", f"{file_spec},{ep_spec}",
                 "--limit", "2", "--worst", "0", "--out", str(out), "--quiet"])  # fmt: skip
    assert code == 0
    with (out / "barn_challenge.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["world_idx", "success", "collided", "timeout", "time", "nav_metric", "planner"]
    assert [r["planner"] for r in rows] == [file_name, ep_name] * 2
    for r in rows:  # one outcome each, the run.py way: success, or collided, or timeout
        assert int(r["success"]) + int(r["collided"]) + int(r["timeout"]) == 1
        assert len(r["time"].split(".")[1]) == 4 and float(r["nav_metric"]) >= 0.0
    with (out / "barn.csv").open() as f:
        assert {r["planner"] for r in csv.DictReader(f)} == {file_name, ep_name}
    assert f"| {ep_name} |" in (out / "barn.md").read_text()


@pytest.mark.parametrize("k", [0, 1])
def test_sweep_ledger_carries_the_agents_name(on_path: Path, tmp_path: Path, k: int) -> None:
    from experiments.ledger import Ledger

    spec, name = _specs(on_path)[k]
    if k == 0:
        spec = "my_planner.py:GoStraight"  # relative to the sweep file
    cfg = on_path / f"sweep_{k}.toml"
    cfg.write_text(f'name = "own{k}"\nscenarios = ["room.toml"]\nplanners = ["{spec}"]\nseeds = 2\n'
                   '[params]\n"planner.speed" = 0.45\n')  # fmt: skip
    ledger = tmp_path / "l.sqlite"
    assert main(["sweep", str(cfg), "--ledger", str(ledger), "--quiet"]) == 0
    with Ledger(ledger) as led:
        rows = led.rows()
    assert len(rows) == 2 and {r.planner for r in rows} == {name} and {r.status for r in rows} == {"done"}
    assert {r.outcome for r in rows} == {"reached"}


def test_toml_planner_field_is_relative_to_the_file(on_path: Path) -> None:
    f = on_path / "room_own.toml"
    f.write_text(ROOM_TOML + 'planner = "my_planner.py:GoStraight"\n[params]\n"planner.speed" = 0.5\n')
    r = run_episode(get_scenario(str(f)))
    assert r.planner == "go-straight" and r.outcome == "reached"


def test_ready_made_agent_is_labelled_with_its_name() -> None:
    @dataclass
    class Still:
        name: str = "stand-still"
        plan: None = None

        def reset(self, grid, start, goal, goal_tolerance, rng, truth) -> None:  # type: ignore[no-untyped-def]
            self.goal = goal

        def act(self, obs: Observation) -> Action:
            return Action(v=0.0, w=0.0, subgoal=self.goal)

    r = run_episode(get_scenario("u_trap").with_(time_limit=0.5), agent=Still())  # type: ignore[arg-type]
    assert r.planner == "stand-still" and r.summary()["planner"] == "stand-still"


def _one_line_error(capsys: pytest.CaptureFixture[str], *parts: str) -> None:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for p in parts:
        assert p in err[0], err[0]


def test_planner_errors_are_one_line(
    on_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = on_path / "my_planner.py"
    cases = [
        ("nope", "unknown planner 'nope'"),
        (f"{tmp_path / 'missing.py'}:X", "no such file"),
        (f"{f}:Missing", "has no attribute 'Missing'"),
        (f"{f}:NotAnAgent", "is not an agent"),
        ("no_such_module_xyz:Agent", "cannot import module"),
    ]
    for spec, message in cases:
        summary = tmp_path / "s.json"
        assert main(["run", "u_trap", "--planner", spec, "--quiet", "--summary", str(summary)]) == 2
        _one_line_error(capsys, message)
        assert not summary.exists()
        barn = tmp_path / "barn"
        assert (
            main(["bench", "barn", "--planners", f"iaco-dwa,{spec}", "--limit", "1", "--out", str(barn)]) == 2
        )
        _one_line_error(capsys, message)
        assert not barn.exists()
        cfg = tmp_path / "bad.toml"
        cfg.write_text(f'scenarios = ["u_trap"]\nplanners = ["iaco-dwa", "{spec}"]\n')
        ledger = tmp_path / "bad.sqlite"
        assert main(["sweep", str(cfg), "--ledger", str(ledger), "--quiet"]) == 2
        _one_line_error(capsys, message)
        assert not ledger.exists()


def test_planner_params_are_checked_before_anything_runs(
    on_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = f"{on_path / 'my_planner.py'}:GoStraight"
    assert main(["run", "u_trap", "--planner", spec, "--set", "planner.nope=1", "--quiet"]) == 2
    _one_line_error(capsys, "Params has no parameter 'nope'", "known: speed")
    assert main(["run", "u_trap", "--planner", spec, "--set", "planner.speed=true", "--quiet"]) == 2
    _one_line_error(capsys, "Params.speed must be a number")
    assert main(["run", "u_trap", "--set", "planner.speed=0.3", "--quiet"]) == 2
    _one_line_error(capsys, "planner 'iaco-dwa' declares no parameters")
    cfg = tmp_path / "grid.toml"
    cfg.write_text(
        f'scenarios = ["u_trap"]\nplanners = ["{spec}", "iaco-dwa"]\n[grid]\n"planner.speed" = [0.3]\n'
    )
    ledger = tmp_path / "grid.sqlite"
    assert main(["sweep", str(cfg), "--ledger", str(ledger), "--quiet"]) == 2
    _one_line_error(capsys, "planner 'iaco-dwa' declares no parameters")
    assert not ledger.exists()


def test_run_accepts_a_barn_world_and_overrides(
    on_path: Path, benchmarks: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from iaco_dwa.benchmarks import load_barn

    wid = load_barn(benchmarks / "barn")[0].id
    summary = tmp_path / "s.json"
    code = main(["run", f"barn:{wid}", "--planner", f"{on_path / 'my_planner.py'}:GoStraight", "--set",
                 "planner.speed=0.3", "--quiet", "--summary", str(summary)])  # fmt: skip
    assert code in (0, 1)
    s = json.loads(summary.read_text())
    assert s["scenario"] == f"barn_{wid:03d}" and s["planner"] == "go-straight"
    # the robot drives at the set speed (0.3 m/s, not the default 0.4) until it ends
    assert 0.0 < s["path_length_m"] <= 0.3 * s["time_s"] + 0.05
    assert main(["run", "barn:x", "--quiet"]) == 2
    _one_line_error(capsys, "expected barn:ID")
