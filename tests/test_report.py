"""iaco-dwa report: reads the experiments' results and writes the page with computed notes."""

from __future__ import annotations

import shutil

from experiments.cli import main
from experiments.report import _table1_notes, _table56_notes


def test_table1_notes_are_computed_from_the_rows() -> None:
    rows = [
        {"algorithm": "ACO", "len_mean": "40", "len_best": "39", "len_worst": "41", "turns_mean": "10", "grid_opt": "1/20"},
        {"algorithm": "Simulation 1", "len_mean": "38", "len_best": "37", "len_worst": "39", "turns_mean": "8", "grid_opt": "2/20"},
        {"algorithm": "IACO", "len_mean": "36", "len_best": "35", "len_worst": "36.5", "turns_mean": "5", "grid_opt": "2/20"},
        {"algorithm": "A*", "len_best": "37"},
        {"algorithm": "any-angle optimum", "len_best": "35"},
    ]  # fmt: skip
    text = "\n".join(_table1_notes(rows))
    assert "36.0000 m against ACO's 40.0000 m (10.0% shorter" in text
    assert "shorter than ACO, as in the paper" in text
    assert "0.00% above it, its worst 4.29% above" in text


def test_report_reuses_stored_results(tmp_path, capsys) -> None:
    runs = tmp_path / "runs"
    for name in ("table5", "table6"):
        (runs / name).mkdir(parents=True)
        (runs / name / f"{name}.csv").write_text(
            "planner,outcome,path_length_m,plan_length_m,turns,max_angular_acceleration,heading_change_per_m,"
            "min_clearance_m,collisions,time_s\niaco-dwa,reached,3.5,3.4,0,1.2,0.8,0.05,0,20.0\n"
        )
        (runs / name / f"{name}.md").write_text(f"# {name}\n\nbody of {name}\n")
    assert main(["experiment", "table1", "--runs", "2", "--out", str(runs / "table1")]) == 0
    assert main(["experiment", "table4", "--out", str(runs / "table4"), "--max-time", "5"]) == 0
    page = tmp_path / "docs" / "results.md"
    assert main(["report", "--runs", str(runs), "--reuse", "--out", str(page)]) == 0
    text = page.read_text()
    for title in ("Table 1", "Table 4", "Table 5", "Table 6"):
        assert f"## {title}" in text
    assert "iaco-dwa: reached, driven 3.500 m" in text
    assert (tmp_path / "docs" / "results" / "table1.png").is_file()
    # the page is not overwritten without --force
    assert main(["report", "--runs", str(runs), "--reuse", "--out", str(page)]) == 2
    shutil.rmtree(runs)


def test_table56_notes_name_the_paper_figure() -> None:
    rows = [{"planner": "iaco-dwa", "outcome": "reached", "path_length_m": "3.5", "turns": "0",
             "max_angular_acceleration": "1", "min_clearance_m": "0.1", "collisions": "0", "time_s": "20"}]  # fmt: skip
    assert "3.482 m with 2 turns" in "\n".join(_table56_notes(rows, 3.482, 2))
