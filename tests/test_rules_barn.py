"""The BARN gates on every outcome: success only for a clean arrival within the limit, score 0 for any failure.

The bench job (:func:`experiments.bench.barn._job`) is run with a stand-in for the episode, so each outcome and
each near-miss of the success rule (one collision, just over the limit) is seen without simulating it.
"""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import sim.episode
from experiments.bench import barn
from experiments.bench.barn import BarnRun, barn_score, reference_length, summarise
from iaco_dwa.benchmarks import load_barn
from sim.scenarios import barn_scenario

LIMIT = 100.0


def _fake_episode(outcome: str, collisions: int, t: float, seen: list[Any] | None = None) -> Any:
    def run_episode(scenario: Any, seed: int = -1, **_: Any) -> SimpleNamespace:
        if seen is not None:
            seen.append((scenario, seed))
        traj = np.arange(18.0).reshape(3, 6)  # columns t, x, y, yaw, v, w: all different
        return SimpleNamespace(outcome=outcome, collisions=collisions, time=t, path_length=4.0,
                               min_clearance=0.2, wall_time=0.5, trajectory=traj, plan=np.ones((2, 2)),
                               planner=scenario.planner, profile=scenario.profile)  # fmt: skip

    return run_episode


@pytest.fixture
def world(benchmarks, monkeypatch):  # type: ignore[no-untyped-def]
    w = load_barn(benchmarks / "barn")[0]

    def one_world(folder: str, wid: int) -> Any:
        assert (folder, wid) == ("barn", 0)
        return w

    monkeypatch.setattr(barn, "_world", one_world)
    return w


def _job(monkeypatch, outcome: str, collisions: int, t: float) -> BarnRun:  # type: ignore[no-untyped-def]
    monkeypatch.setattr(sim.episode, "run_episode", _fake_episode(outcome, collisions, t))
    return barn._job(("barn", 0, "dwa-fixed", 0, 0.7, LIMIT, (), None))


def test_barn_job_runs_its_world_with_its_planner_seed_limit_and_params(world, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    seen: list[Any] = []
    monkeypatch.setattr(sim.episode, "run_episode", _fake_episode("reached", 0, 30.0, seen))
    run = barn._job(("barn", 0, "astar-dwa", 7, 0.7, 60.0, (("dwa.v_max", 0.4),), None))
    ((sc, seed),) = seen
    assert (sc.planner, sc.time_limit, seed) == ("astar-dwa", 60.0, 7)
    assert dict(sc.params)["dwa.v_max"] == 0.4 and dict(sc.params)["scan.count"] == 360  # added to BARN's own
    assert (run.world, run.planner, run.path_length_m, run.min_clearance_m, run.wall_s) == (0, "astar-dwa", 4.0,
                                                                                          0.2, 0.5)  # fmt: skip
    assert run.trajectory.tolist() == [[1.0, 2.0], [7.0, 8.0], [13.0, 14.0]]  # x, y of each tick
    assert run.plan.tolist() == [[1.0, 1.0], [1.0, 1.0]]
    barn._job(("barn", 0, "astar-dwa", 7, 0.7, 60.0, (), None))
    assert dict(seen[1][0].params) == dict(barn_scenario(world).params)  # no overrides: BARN's parameters
    assert seen[1][0].profile == barn_scenario(world).profile  # no profile given: the scenario's own
    run = barn._job(("barn", 0, "astar-dwa", 7, 0.7, 60.0, (), "paper"))
    assert seen[2][0].profile == run.profile == "paper" != barn_scenario(world).profile


@pytest.mark.parametrize(
    ("outcome", "collisions", "t", "success"),
    [
        ("reached", 0, 40.0, True),
        ("reached", 0, LIMIT, True),  # the limit itself still counts
        ("reached", 1, 40.0, False),  # a touch on the way spoils an arrival
        ("reached", 0, LIMIT + 0.1, False),  # late
        ("collision", 1, 12.0, False),
        ("collision", 0, 12.0, False),  # whatever the counter says, a collision outcome is no success
        ("timeout", 0, LIMIT, False),
        ("stuck", 0, 15.1, False),
        ("no_path", 0, 0.0, False),
    ],
)
def test_barn_success_gate_on_every_outcome(world, monkeypatch, outcome, collisions, t, success) -> None:  # type: ignore[no-untyped-def]
    run = _job(monkeypatch, outcome, collisions, t)
    t_opt = reference_length(world) / 0.7
    assert (run.outcome, run.success, run.time_s) == (outcome, success, t)
    assert run.t_opt_s == pytest.approx(t_opt, rel=1e-12)
    if success:
        assert run.score == pytest.approx(t_opt / min(max(t, 2 * t_opt), 8 * t_opt), rel=1e-12)
        assert run.score > 0
    else:
        assert run.score == 0.0


def test_barn_score_clips_at_both_ends_and_is_zero_for_a_failure() -> None:
    # inside the clip range the score is T_opt / T exactly; at the edges it saturates
    assert barn_score(True, 30.0, 10.0) == pytest.approx(1 / 3, rel=1e-15)
    assert barn_score(True, 20.0, 10.0) == 0.5 and barn_score(True, 19.9, 10.0) == 0.5
    assert barn_score(True, 80.0, 10.0) == 0.125 and barn_score(True, 80.1, 10.0) == 0.125
    assert barn_score(True, 79.9, 10.0) == pytest.approx(10 / 79.9, rel=1e-15)
    for t in (0.0, 15.0, 50.0, 1e6):
        assert barn_score(False, t, 10.0) == 0.0


def _run(planner: str, outcome: str, success: bool, t: float, score: float) -> BarnRun:
    z = np.zeros((0, 2))
    return BarnRun(0, planner, outcome, success, t, 10.0, score, 1.0, 0.1, 0.1, z, z)


def test_summary_rates_count_each_outcome_once() -> None:
    runs = [
        _run("a", "reached", True, 30.0, 1 / 3),
        _run("a", "reached", True, 50.0, 0.2),
        _run("a", "collision", False, 5.0, 0.0),
        _run("a", "timeout", False, 100.0, 0.0),
        _run("a", "stuck", False, 15.1, 0.0),
        _run("a", "no_path", False, 0.0, 0.0),
        _run("b", "stuck", False, 20.0, 0.0),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no mean over an empty list of successes (b has none)
        a, b = summarise(runs)
    assert (a["planner"], a["runs"], b["planner"], b["runs"]) == ("a", 6, "b", 1)
    assert a["success"] == pytest.approx(2 / 6) and a["collision"] == pytest.approx(1 / 6)
    assert a["timeout"] == pytest.approx(1 / 6) and a["stuck"] == pytest.approx(2 / 6)  # stuck + no_path
    assert a["mean_time_s"] == pytest.approx(40.0)  # successes only
    assert a["mean_score"] == pytest.approx((1 / 3 + 0.2) / 6)
    assert b["success"] == 0.0 and b["stuck"] == 1.0 and math.isnan(float(b["mean_time_s"]))  # type: ignore[arg-type]


def test_summary_means_the_jackal_score_and_the_time_ratio_of_successes() -> None:
    z = np.zeros((0, 2))
    runs = [  # t_opt 10 s: T / T_opt of the successes 3.0 and 5.0; the failure's 9.0 is left out
        BarnRun(
            0,
            "a",
            "reached",
            True,
            30.0,
            10.0,
            1 / 3,
            1.0,
            0.1,
            0.1,
            z,
            z,
            score_jackal=0.125,
            profile="qbot",
        ),
        BarnRun(
            1,
            "a",
            "reached",
            True,
            50.0,
            10.0,
            0.2,
            1.0,
            0.1,
            0.1,
            z,
            z,
            score_jackal=0.0625,
            profile="paper",
        ),
        BarnRun(2, "a", "timeout", False, 90.0, 10.0, 0.0, 1.0, 0.1, 0.1, z, z, profile="qbot"),
        BarnRun(3, "b", "stuck", False, 15.1, 10.0, 0.0, 1.0, 0.1, 0.1, z, z, profile="qbot"),
    ]
    a, b = summarise(runs)
    assert (
        a["profile"] == "qbot,paper" and b["profile"] == "qbot"
    )  # each profile once, in order of appearance
    assert a["mean_score_jackal"] == pytest.approx((0.125 + 0.0625) / 3)
    assert a["mean_t_ratio"] == pytest.approx(4.0)
    assert b["mean_score_jackal"] == 0.0 and math.isnan(float(b["mean_t_ratio"]))  # type: ignore[arg-type]
