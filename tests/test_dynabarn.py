"""DynaBARN (iaco_dwa.benchmarks.load_dynabarn, sim.dynabarn): worlds, grid, scenarios, the bench's rules."""

from __future__ import annotations

import pytest

from iaco_dwa.benchmarks import load_dynabarn
from iaco_dwa.errors import ScenarioError
from sim.dynabarn import DYNABARN_PARAMS, dynabarn_scenario
from sim.episode import scenario_hooks
from sim.scenarios import MOVING_WORLD, get_scenario


@pytest.fixture(scope="module")
def worlds():  # type: ignore[no-untyped-def]
    return load_dynabarn()


def test_twenty_worlds_with_the_readme_layout(worlds) -> None:  # type: ignore[no-untyped-def]
    assert [w.id for w in worlds] == list(range(0, 60, 3))
    w = worlds[0]
    assert w.start == (11.0, 0.0, 3.14159) and w.goal == (-9.0, 0.0) and w.timeout_s == 100.0
    assert sorted(len(x.obstacles) for x in worlds)[0] >= 5 and max(len(x.obstacles) for x in worlds) <= 18
    assert all(
        o.radius == 0.5 and o.loop and o.interpolation == "spline" for x in worlds for o in x.obstacles
    )


def test_grid_holds_the_three_walls_exactly_and_the_start(worlds) -> None:  # type: ignore[no-untyped-def]
    g = worlds[0].grid(0.25)
    assert g.origin == (-10.25, -10.25)
    assert g.occupancy.shape == (82, 90)  # y -10.25..10.25, x -10.25..12.25 (1.25 m past the start)
    row0 = g.world_to_cell((0.0, 0.0))[0]
    assert g.occupancy[row0, :2].all() and not g.occupancy[row0, 2:].any()  # back wall only, open east
    col0 = g.world_to_cell((0.0, 0.0))[1]
    assert g.occupancy[:2, col0].all() and g.occupancy[-2:, col0].all() and not g.occupancy[2:-2, col0].any()
    for xy in ((11.0, 0.0), (-9.0, 0.0), (10.5, 9.0)):
        assert not g.occupancy[tuple(g.world_to_cell(xy))]
    assert (
        g.occupancy[tuple(g.world_to_cell((9.9, 10.0)))]
        and not g.occupancy[tuple(g.world_to_cell((10.1, 10.0)))]
    )


def test_scenario_and_time_scale(worlds) -> None:  # type: ignore[no-untyped-def]
    w = worlds[1]
    s = dynabarn_scenario(w)
    assert s.start == w.start and s.goal == w.goal and s.goal_tolerance == 1.0 and not s.walls
    assert s.profile is None  # the default robot profile (issue 14), then the world's facts and limits
    for k, v in {**MOVING_WORLD, **DYNABARN_PARAMS}.items():
        assert s.params[k] == v
    (hook,) = scenario_hooks(s)
    assert len(hook.params.keyframed) == len(w.obstacles)
    slow = dynabarn_scenario(w, time_scale=0.7)
    (slow_hook,) = scenario_hooks(slow)
    fast_mv, slow_mv = hook.params.keyframed[0], slow_hook.params.keyframed[0]
    assert slow_mv.period == pytest.approx(fast_mv.period / 0.7)
    for t in (0.0, 1.3, 7.7):
        assert slow_mv.position(t / 0.7) == pytest.approx(fast_mv.position(t))
    assert get_scenario("dynabarn:3").name == "dynabarn_03"
    assert get_scenario("dynabarn:3@0.7").name == "dynabarn_03_x0.7"
    with pytest.raises(ScenarioError, match="no DynaBARN world 4"):
        get_scenario("dynabarn:4")
    with pytest.raises(ScenarioError, match="dynabarn:ID"):
        get_scenario("dynabarn:x")


def test_trial_rules_clock_status_and_score() -> None:
    import numpy as np

    from experiments.bench.dynabarn import dynabarn_score, trial_status

    t = np.arange(0.0, 40.0, 0.1)
    x = 11.0 - np.clip(t - 2.0, 0.0, None) * 0.5  # still for 2 s, then 0.5 m/s west
    tr = np.column_stack([t, x, np.zeros_like(t), np.full_like(t, np.pi), np.zeros_like(t), np.zeros_like(t)])
    status, trial = trial_status("reached", tr, 100.0)
    assert status == "succeeded" and trial == pytest.approx(t[-1] - 2.2, abs=0.11)  # clock from 0.1 m
    assert trial_status("collision", tr, 100.0)[0] == "collided"
    assert trial_status("collision", tr[:15], 100.0)[0] == "hit_at_start"  # before 0.1 m of motion
    assert trial_status("stuck", tr, 100.0)[0] == "timeout"
    assert trial_status("reached", tr, 30.0)[0] == "timeout"  # over the limit
    assert dynabarn_score(True, 15.0) == 0.5 and dynabarn_score(True, 40.0) == 0.25
    assert dynabarn_score(True, 200.0) == pytest.approx(10 / 80) and dynabarn_score(False, 20.0) == 0.0


def test_nav2_results_are_the_published_rates() -> None:
    from experiments.bench.dynabarn import nav2_results

    nav2 = nav2_results()
    for planner, wins in (("dwb", 14), ("mppi", 15)):
        trials = [r for (w, p), rs in nav2.items() if p == planner for r in rs]
        assert len(trials) == 60 and sum(r["status"] == "succeeded" for r in trials) == wins


def test_cli_refuses_a_bad_time_scale(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "experiments.cli", "bench", "dynabarn", "--time-scale", "0",
                        "--out", str(tmp_path)], capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 2 and "time-scale" in p.stderr and "Traceback" not in p.stderr


def test_time_scales_are_parsed_with_limits() -> None:
    from experiments.bench.dynabarn import parse_time_scales
    from iaco_dwa.errors import ParameterError

    assert parse_time_scales("0.7") == (0.7,) and parse_time_scales("0.65,0.7, 0.75") == (0.65, 0.7, 0.75)
    for bad, message in (("0", "positive"), ("11", "at most 10"), ("nan", "positive"), ("x", "comma-separated"),
                         ("0.7,0.7", "twice"), (",".join(["1"] * 9), "1 to 8"), ("", "comma-separated")):  # fmt: skip
        with pytest.raises(ParameterError, match=message):
            parse_time_scales(bad)


def test_scales_summary_has_a_row_per_scale_and_one_over_all_runs() -> None:
    import numpy as np

    from experiments.bench.dynabarn import DynaBarnRun, scales_summary

    def run(world: int, scale: float, status: str, contact: str = "") -> DynaBarnRun:
        return DynaBarnRun(world, "iaco-dwa", scale, "reached" if status == "succeeded" else "collision", status,
                           contact, 30.0, 0.3 if status == "succeeded" else 0.0, (0.0, 0.0), 0.1, 1.0,
                           np.zeros((2, 3)))  # fmt: skip

    runs = [run(1, 0.7, "succeeded"), run(2, 0.7, "collided", "robot_closing"),
            run(1, 1.0, "collided", "robot_not_closing"), run(2, 1.0, "collided", "robot_closing")]  # fmt: skip
    rows = scales_summary(
        runs, (0.7, 1.0), {(1, "dwb"): [{"status": "succeeded", "time_s": "20", "score": "0.5"}]}
    )
    assert [(r["planner"], r["time_scale"], r["runs"]) for r in rows] == [
        ("iaco-dwa", 0.7, 2),
        ("iaco-dwa", 1.0, 2),
        ("iaco-dwa", "all", 4),
        ("nav2 dwb (published)", 1.0, 1),
    ]
    assert [r["success"] for r in rows[:3]] == [0.5, 0.0, 0.25]
    assert [r["robot_closing"] for r in rows[:3]] == [1, 1, 2] and rows[2]["robot_not_closing"] == 1


@pytest.mark.slow
def test_cli_runs_several_time_scales_into_their_folders(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import csv
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "experiments.cli", "bench", "dynabarn", "--planners", "iaco-dwa", "--limit", "1",
           "--time-scale", "0.7,1", "--worst", "0", "--quiet", "--out", str(tmp_path)]  # fmt: skip
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "time scales 0.7,1" in p.stdout
    for sc in ("x0.7", "x1"):
        rows = list(csv.DictReader((tmp_path / sc / "dynabarn.csv").open()))
        assert len(rows) == 1 and float(rows[0]["time_scale"]) == float(sc[1:])
    table = list(csv.DictReader((tmp_path / "dynabarn_scales.csv").open()))
    assert [r["time_scale"] for r in table if r["planner"] == "iaco-dwa"] == ["0.7", "1.0", "all"]
    again = subprocess.run(cmd, capture_output=True, text=True)  # an earlier result is not overwritten
    assert again.returncode == 2 and "exists already" in again.stderr and "Traceback" not in again.stderr
