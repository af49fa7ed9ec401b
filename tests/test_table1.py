"""The table1 experiment: files written, earlier results never overwritten without --force."""

from __future__ import annotations

import csv
from pathlib import Path

from experiments.cli import main


def test_table1_writes_files_and_refuses_to_overwrite(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "t1"
    assert main(["experiment", "table1", "--runs", "2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "IACO" in printed and "any-angle optimum" in printed
    for ext in ("md", "csv", "png"):
        assert (out / f"table1.{ext}").stat().st_size > 0
    rows = list(csv.DictReader((out / "table1.csv").open()))
    assert [r["algorithm"] for r in rows] == [
        "ACO",
        "Simulation 1",
        "IACO",
        "IACO (mu: x-axis)",
        "A*",
        "any-angle optimum",
    ]
    assert rows[4]["len_best"].startswith("37.8994949")
    assert all(r["runs"] == "2" for r in rows[:3])
    md = (out / "table1.md").read_text()
    assert "not this one" in md  # the paper's values beside ours come with the caveat
    # our results: the markdown shows the CSV's values, no path beats the any-angle optimum, and no grid path
    # (ACO, Simulation 1: not optimised) beats A*'s 8-connected optimum
    for r in rows:
        assert f"| {r['algorithm']} | {r['runs']} | {float(r['len_best']):.4f} |" in md
    by = {r["algorithm"]: float(r["len_best"]) for r in rows}
    assert all(v >= by["any-angle optimum"] - 1e-9 for v in by.values())
    assert by["ACO"] >= by["A*"] - 1e-9 and by["Simulation 1"] >= by["A*"] - 1e-9
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    assert main(["experiment", "table1", "--runs", "2", "--out", str(out)]) == 2
    assert "exists already" in capsys.readouterr().err
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before
    assert main(["experiment", "table1", "--runs", "0", "--out", str(tmp_path / "x")]) == 2
