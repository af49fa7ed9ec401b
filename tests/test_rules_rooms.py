"""The rooms benchmark's success gate on every outcome, and its summary, with stand-in episodes (no MuJoCo):
a run succeeds only if it reached the goal, touched nothing and ended within the world's time limit."""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import sim.episode
import sim.rooms
from experiments.bench import rooms
from experiments.bench.rooms import RoomsRun, summarise
from sim.rooms import load_rooms, rooms_scenario


@pytest.fixture(scope="module")
def world() -> Any:
    return load_rooms()[0]


def _job(monkeypatch: pytest.MonkeyPatch, world: Any, outcome: str, collisions: int, t: float,
         seen: list[Any] | None = None, job: tuple[Any, ...] | None = None) -> RoomsRun:  # fmt: skip
    def run_episode(scenario: Any, seed: int = -1, **_: Any) -> SimpleNamespace:
        if seen is not None:
            seen.append((scenario, seed))
        return SimpleNamespace(outcome=outcome, collisions=collisions, time=t, path_length=2.0 * world.optimum_m,
                               min_clearance=0.2, wall_time=0.5, trajectory=np.arange(18.0).reshape(3, 6),
                               plan=np.ones((2, 2)), profile=scenario.profile)  # fmt: skip

    monkeypatch.setattr(sim.episode, "run_episode", run_episode)
    return rooms._job(job or (None, world.id, "dwa-fixed", 0, (), None))


def test_rooms_success_gate_on_every_outcome(world: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    limit = rooms_scenario(world).time_limit
    cases = [
        ("reached", 0, limit / 2, True),
        ("reached", 0, limit, True),  # the limit itself still counts
        ("reached", 1, limit / 2, False),  # a touch on the way spoils an arrival
        ("reached", 0, limit + 0.1, False),  # late
        ("collision", 1, 3.0, False),
        ("collision", 0, 3.0, False),
        ("timeout", 0, limit, False),
        ("stuck", 0, 15.1, False),
        ("no_path", 0, 0.0, False),
    ]
    for outcome, collisions, t, success in cases:
        run = _job(monkeypatch, world, outcome, collisions, t)
        assert (run.outcome, run.success, run.collisions, run.time_s) == (outcome, success, collisions, t)
        assert run.time_limit_s == limit and run.optimum_m == world.optimum_m
        assert run.ratio == pytest.approx(2.0)
        assert (run.world, run.min_clearance_m, run.wall_s) == (world.id, 0.2, 0.5)


def test_rooms_job_runs_its_world_with_its_planner_seed_profile_and_params(
    world: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[Any] = []
    run = _job(monkeypatch, world, "reached", 0, 1.0, seen, (None, world.id, "astar-dwa", 7, (("dwa.v_max", 0.4),),
                                                              "paper"))  # fmt: skip
    ((sc, seed),) = seen
    assert (sc.planner, sc.profile, seed, run.planner, run.profile) == (
        "astar-dwa",
        "paper",
        7,
        "astar-dwa",
        "paper",
    )
    assert dict(sc.params)["dwa.v_max"] == 0.4
    assert (
        run.trajectory.tolist() == [[1.0, 2.0], [7.0, 8.0], [13.0, 14.0]]
        and run.plan.tolist() == [[1.0, 1.0]] * 2
    )
    _job(monkeypatch, world, "reached", 0, 1.0, seen)
    assert dict(seen[1][0].params) == dict(rooms_scenario(world).params)  # no overrides: the benchmark's own
    folders: list[Any] = []

    def load(folder: Any = None) -> Any:
        folders.append(folder)
        return load_rooms()

    monkeypatch.setattr(sim.rooms, "load_rooms", load)
    _job(monkeypatch, world, "reached", 0, 1.0, None, ("my/rooms", world.id, "dwa-fixed", 0, (), None))
    assert folders == ["my/rooms"]  # the job's folder is the one loaded


def _run(planner: str, outcome: str, success: bool, t: float, length: float, collisions: int = 0,
         profile: str = "qbot") -> RoomsRun:  # fmt: skip
    z = np.zeros((0, 2))
    return RoomsRun(0, planner, profile, outcome, success, t, 60.0, 10.0, length, collisions, 0.1, 0.1, z, z)


def test_rooms_summary_counts_each_outcome_once() -> None:
    runs = [
        _run("a", "reached", True, 20.0, 12.0),
        _run("a", "reached", True, 40.0, 16.0, profile="paper"),
        _run("a", "reached", False, 30.0, 11.0, collisions=1),  # touched on the way: a collision run
        _run("a", "collision", False, 5.0, 3.0, collisions=0),  # a collision outcome whatever the counter
        _run("a", "timeout", False, 60.0, 9.0),
        _run("a", "stuck", False, 15.1, 1.0),
        _run("a", "no_path", False, 0.0, 0.0),
        _run("b", "stuck", False, 20.0, 1.0),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no mean over an empty list of successes (b has none)
        a, b = summarise(runs)
    assert (a["planner"], a["profile"], a["runs"], b["planner"], b["runs"]) == ("a", "qbot,paper", 7, "b", 1)
    assert a["success"] == pytest.approx(2 / 7) and a["collisions"] == 2
    assert a["stuck"] == pytest.approx(2 / 7) and a["timeout"] == pytest.approx(1 / 7)
    assert a["mean_time_s"] == pytest.approx(30.0)  # successes only
    assert a["mean_ratio"] == pytest.approx(1.4) and a["max_ratio"] == pytest.approx(1.6)
    assert b["success"] == 0.0 and b["stuck"] == 1.0 and b["collisions"] == 0
    assert all(math.isnan(float(b[k])) for k in ("mean_time_s", "mean_ratio", "max_ratio"))  # type: ignore[arg-type]
