"""BARN: the challenge's score, the scenario of a world, the fixed-weight DWA agent, one bench episode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiments.bench.barn import barn_score, reference_length, run_barn, summarise, write_outputs
from iaco_dwa.benchmarks import BarnWorld, load_barn
from sim.agents import TABLE2_CASE3, make_agent
from sim.scenarios import barn_scenario


def test_score_follows_the_challenge_formula() -> None:
    assert barn_score(True, 15.0, 10.0) == pytest.approx(0.5)  # clipped up to 2 T_opt
    assert barn_score(True, 50.0, 10.0) == pytest.approx(0.2)
    assert barn_score(True, 99.0, 10.0) == pytest.approx(0.125)  # clipped down to 8 T_opt
    assert barn_score(False, 15.0, 10.0) == 0.0


def test_reference_length_runs_start_cells_goal(benchmarks) -> None:
    w0 = load_barn(benchmarks / "barn")[0]
    # two cells above the start: centres (-2.175, 3.075) and (-2.175, 3.225)
    w = BarnWorld(
        0, w0.grid, (-2.25, 3.0), 1.57, (-2.25, 13.0), (69, 15), (3, 15), np.array([[69, 15], [68, 15]])
    )
    expected = math.hypot(0.075, 0.075) + 0.15 + math.hypot(0.075, 13.0 - 3.225)
    assert reference_length(w) == pytest.approx(expected, abs=1e-12)
    assert reference_length(w0) >= 10.0


def test_barn_scenario_uses_the_challenge_rules(benchmarks) -> None:
    w = load_barn(benchmarks / "barn")[1]
    s = barn_scenario(w)
    assert s.name == "barn_006" and s.start == (-2.25, 3.0, 1.57) and s.goal == (-2.25, 13.0)
    assert (s.goal_tolerance, s.time_limit, s.walls) == (1.0, 100.0, False)


def test_dwa_fixed_agent_uses_table2_weights_without_eq10(benchmarks) -> None:
    s = barn_scenario(load_barn(benchmarks / "barn")[1])
    ag = make_agent("dwa-fixed")
    ag.reset(s.grid, s.start, s.goal, s.goal_tolerance, np.random.default_rng(0), None)
    assert ag.plan is None
    idwa = ag._idwa  # type: ignore[attr-defined]
    assert idwa.fixed_weights == TABLE2_CASE3 and not idwa.angular_correction


def test_one_barn_episode_end_to_end(benchmarks, tmp_path) -> None:
    (run,) = run_barn(benchmarks / "barn", planners=("astar-dwa",), limit=1)
    assert run.world == 0 and run.outcome == "reached" and run.success
    assert run.score == pytest.approx(run.t_opt_s / np.clip(run.time_s, 2 * run.t_opt_s, 8 * run.t_opt_s))
    assert run.min_clearance_m > 0
    (row,) = summarise([run])
    assert (row["success"], row["collision"], row["runs"]) == (1.0, 0.0, 1)
    paths = write_outputs([run], tmp_path, benchmarks / "barn", worst=1, v_top=0.7)
    assert paths["png"].stat().st_size > 5000
    assert "| astar-dwa | qbot | 1 | 1.000 |" in paths["md"].read_text()
    assert 0 < run.score_jackal < run.score  # the Jackal T_opt is shorter: a QBot success scores below 0.5
