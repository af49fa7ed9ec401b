"""Robot profiles (sim/profiles.py), the rooms benchmark's scenarios (sim/rooms.py), BARN's Jackal score."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from experiments.cli import main
from iaco_dwa.errors import ScenarioError
from sim.episode import _configs
from sim.profiles import DEFAULT_PROFILE, PROFILES, get_profile
from sim.rooms import ROOMS_GOAL_TOLERANCE, load_rooms, rooms_scenario, rooms_time_limit
from sim.scenarios import BARN_PARAMS, MOVING_PARAMS, get_scenario


def test_profiles_are_robot_parameters_only() -> None:
    assert DEFAULT_PROFILE in PROFILES and "paper" in PROFILES
    assert dict(get_profile("paper").params) == {}
    with pytest.raises(ScenarioError, match="not a robot parameter"):
        type(get_profile("paper"))("x", "bad", {"fault.range_noise": 0.1})
    with pytest.raises(ScenarioError, match="unknown profile"):
        get_profile("nope")


def test_legacy_profiles_give_the_old_overrides() -> None:
    from sim.scenarios import BARN_WORLD, MOVING_WORLD

    assert {**get_profile("barn").params, **BARN_WORLD} == BARN_PARAMS
    assert {**get_profile("moving").params, **MOVING_WORLD} == MOVING_PARAMS


def test_profile_sits_under_the_scenario_params(tmp_path: Path) -> None:
    s = get_scenario("carton_room")
    paper = _configs(s.with_(profile="paper"))[0]
    qbot = _configs(s.with_(profile="qbot"))[0]
    assert paper.sharp_turn == 0.0 and qbot.sharp_turn == pytest.approx(math.radians(60.0))
    over = _configs(s.with_(profile="qbot", params={"agent.sharp_turn": 0.5}))[0]
    assert over.sharp_turn == 0.5  # the scenario's own params win
    f = tmp_path / "mine.toml"
    f.write_text('description = "wide"\n[params]\n"agent.safety_margin" = 0.2\n')
    assert _configs(s.with_(profile=str(f)))[0].safety_margin == 0.2
    with pytest.raises(ScenarioError, match="unknown profile"):
        s.with_(profile="nope")


def test_rooms_scenarios_follow_the_benchmark_rules() -> None:
    worlds = load_rooms()
    assert len(worlds) == 20
    w = worlds[0]
    s = rooms_scenario(w)
    assert s.goal_tolerance == ROOMS_GOAL_TOLERANCE == 0.3
    assert s.time_limit == max(60.0, 8 * w.optimum_m / 0.5) == rooms_time_limit(w.optimum_m)
    assert s.start == w.start and s.profile is None
    assert get_scenario("rooms:3").name == "rooms_003"
    with pytest.raises(ScenarioError, match="no rooms world"):
        get_scenario("rooms:99")


def test_cli_profiles_and_bad_profile(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["profiles"]) == 0
    out = capsys.readouterr().out
    assert f"{DEFAULT_PROFILE} (default)" in out and "paper" in out
    assert main(["run", "carton_room", "--profile", "nope", "--quiet"]) == 2
    assert "unknown profile" in capsys.readouterr().err
    assert main(["bench", "rooms", "--profile", "nope", "--limit", "1", "--out", "/tmp/never"]) == 2


def test_sweep_hash_unchanged_without_profile() -> None:
    from experiments.sweep import EpisodeSpec

    a = EpisodeSpec("s", "carton_room", "iaco-dwa", 0)
    b = EpisodeSpec("s", "carton_room", "iaco-dwa", 0, profile="paper")
    assert a.hash != b.hash and a.profile is None


def test_barn_jackal_score_tells_successes_apart() -> None:
    from experiments.bench.barn import JACKAL_TOP_SPEED, QBOT_TOP_SPEED, barn_score

    length = 10.0
    qbot = [barn_score(True, t, length / QBOT_TOP_SPEED) for t in (25.0, 28.0)]
    jackal = [barn_score(True, t, length / JACKAL_TOP_SPEED) for t in (25.0, 28.0)]
    assert qbot[0] == qbot[1] == 0.5  # both below 2 T_opt at 0.7 m/s: a tie
    assert jackal[0] > jackal[1]
