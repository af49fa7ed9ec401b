"""MovingAI: the loader agrees with the published optima; the bench on a hand-made map."""

from __future__ import annotations

import math

import pytest

from experiments.bench.movingai import run_movingai, summarise, write_outputs
from experiments.io import OutputError
from iaco_dwa.benchmarks import load_movingai
from iaco_dwa.search import astar_plan


def test_astar_recomputes_every_published_optimum(benchmarks) -> None:
    n = 0
    for grid, problems in load_movingai(benchmarks / "movingai"):
        for pr in problems:
            res = astar_plan(grid, pr.start, pr.goal)
            assert res.success
            # the .scen column has 6 significant digits: agree to half a unit in the last one
            tol = 0.5 * 10.0 ** (math.floor(math.log10(pr.optimal_length)) - 5) + 1e-9
            assert abs(res.grid_length - pr.optimal_length) <= max(tol, 1e-4) + 1e-9, (grid.name, pr)
            assert abs(res.grid_length - pr.optimal_length) <= 1e-4 * pr.optimal_length
            n += 1
    assert n == 115


def _tiny(tmp_path):
    # 3 x 5, a bar in the middle: (0,0) -> (2,4) must go round it: 4 right + 2 down = 6 (no corner cutting)
    (tmp_path / "tiny.map").write_text("type octile\nheight 3\nwidth 5\nmap\n.....\n.@@@.\n.....\n")
    (tmp_path / "tiny.map.scen").write_text(
        "version 1\n1\ttiny.map\t5\t3\t0\t0\t4\t2\t6\n1\ttiny.map\t5\t3\t0\t0\t4\t0\t4\n"
    )
    return tmp_path


def test_bench_on_a_tiny_map(tmp_path) -> None:
    folder = _tiny(tmp_path)
    rows = run_movingai(folder, planners=("astar", "anyangle", "iaco", "aco"))
    assert len(rows) == 2 * 4
    by = {(r.problem, r.planner): r for r in rows}
    for k in (0, 1):
        assert by[k, "astar"].grid_ratio == pytest.approx(1.0, abs=1e-12)
        assert by[k, "astar"].ratio == pytest.approx(1.0, abs=1e-12)
        # the any-angle optimum cannot cut the bar's corners with 0.175 m clearance: also 6 and 4
        assert by[k, "anyangle"].ratio == pytest.approx(1.0, abs=1e-12)
        assert by[k, "iaco"].success and by[k, "iaco"].grid_ratio >= 1.0 - 1e-12
    s = {(x["planner"], x["map"]): x for x in summarise(rows)}
    assert s["astar", "all"]["success"] == 1.0 and s["astar", "tiny"]["problems"] == 2
    paths = write_outputs(rows, tmp_path / "out")
    assert "| astar | all | 2 | 1.000 | 1.0000 |" in paths["md"].read_text()
    assert paths["csv"].read_text().count("\n") == 1 + 8
    with pytest.raises(OutputError, match="exists already"):
        write_outputs(rows, tmp_path / "out")


def test_anyangle_above_the_size_limit_is_reported_not_run(tmp_path) -> None:
    rows = run_movingai(_tiny(tmp_path), planners=("anyangle",), anyangle_max_free=5)
    assert all(r.success is None and r.note.startswith("n/a: 12 free cells > 5") for r in rows)
    (summary,) = [x for x in summarise(rows) if x["map"] == "all"]
    assert summary["problems"] == "n/a"


def test_cli_bench_movingai(tmp_path, capsys) -> None:
    from experiments.cli import main

    folder = _tiny(tmp_path)
    args = [
        "bench",
        "movingai",
        "--benchmarks",
        str(folder),
        "--planners",
        "astar",
        "--out",
        str(tmp_path / "o"),
    ]
    assert main(args) == 0
    assert "astar" in capsys.readouterr().out
    assert main(args) == 2  # results exist: refuse without --force
    assert main([*args, "--force"]) == 0
    assert main(["bench", "movingai", "--benchmarks", str(folder), "--planners", "nope"]) == 2


def test_the_default_profile_plans_wherever_astar_does(benchmarks) -> None:
    # issue 14: the profile's IACO loses every ant on 5 of lt_foundry_n's 20 problems; its A* fallback on the
    # same inflated grid answers them (1 m cells: the 0.175 m radius plus a margin below 0.325 m blocks no cell)
    from experiments.bench.movingai import run_movingai

    rows = run_movingai(benchmarks / "movingai", ["iaco", "astar", "profile:qbot"], maps=["lt_foundry_n"])
    by = {(r.planner, r.problem): r for r in rows}
    problems = sorted({r.problem for r in rows})
    assert all(by["astar", k].success for k in problems)
    assert all(by["profile:qbot", k].success for k in problems)
    lost = [k for k in problems if not by["iaco", k].success]
    assert lost and {by["profile:qbot", k].note for k in lost} == {"by astar"}
    assert {by["profile:qbot", k].note for k in problems if k not in lost} == {"by iaco"}


def test_an_unknown_profile_planner_is_one_clear_error(tmp_path, capsys) -> None:
    from experiments.cli import main

    folder = tmp_path / "m"
    folder.mkdir()
    args = [
        "bench",
        "movingai",
        "--benchmarks",
        str(folder),
        "--planners",
        "profile:nope",
        "--out",
        str(tmp_path),
    ]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "unknown profile 'nope'" in err and "Traceback" not in err
