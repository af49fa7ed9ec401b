"""The table4 experiment: IDWA and IDWA1 reach the target in our field; fixed weights struggle; CLI output."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from experiments import cli
from experiments.table4 import GOAL, GOAL_TOLERANCE, START, controllers, table4_obstacles
from iaco_dwa.unicycle import simulate


def _run(name: str):  # type: ignore[no-untyped-def]
    return simulate(controllers()[name], START, GOAL, table4_obstacles(), goal_tolerance=GOAL_TOLERANCE)


def test_field_blocks_the_straight_line() -> None:
    line = np.linspace(START.as_array()[:2], GOAL, 200)
    assert table4_obstacles().distance(line).min() < 0


def test_idwa_and_idwa1_reach_without_collision() -> None:
    for name in ("IDWA", "IDWA1"):
        tr = _run(name)
        assert tr.reached and not tr.collision, name
        assert tr.min_clearance > 0.1, name
        assert tr.path_length < 12.0, name


def test_fixed_weights_struggle() -> None:
    idwa = _run("IDWA")
    case2 = _run("DWA Case2")
    case1 = _run("DWA Case1")
    assert case2.path_length > 1.5 * idwa.path_length  # the safety-heavy weights take a long detour
    assert case1.min_clearance < 0.01 and case1.time > 2 * idwa.time  # heading-heavy: grinds along a pillar


def test_cli_writes_results_and_refuses_overwrite(tmp_path: Path) -> None:
    out = tmp_path / "t4"
    assert cli.main(["experiment", "table4", "--out", str(out)]) == 0
    for f in ("table4.md", "table4.csv", "fig11_paths.png", "fig12_weights.png", "fig13_velocities.png"):
        assert (out / f).stat().st_size > 0
    text = (out / "table4.md").read_text()
    # our results, not the paper's: each row of the CSV is the run of that controller, shown in the markdown
    rows = {r["method"]: r for r in csv.DictReader((out / "table4.csv").open())}
    assert sorted(rows) == sorted(controllers())
    for name in ("IDWA", "IDWA1"):
        tr = _run(name)
        assert float(rows[name]["path_m"]) == tr.path_length and rows[name]["outcome"] == "reached"
        assert f"| {name} | {tr.path_length:.3f} | yes | no |" in text
    assert cli.main(["experiment", "table4", "--out", str(out)]) == 2
    assert cli.main(["experiment", "table4", "--out", str(out), "--force"]) == 0
