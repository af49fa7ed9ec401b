"""iaco-dwa run / scenarios / demo from the command line (in-process)."""

from __future__ import annotations

import json

from experiments.cli import main


def test_run_writes_summary_plot_and_log(tmp_path, capsys) -> None:
    out = tmp_path / "s.json"
    code = main(["run", "u_trap", "--quiet", "--summary", str(out), "--plot", str(tmp_path / "p.png"),
                 "--log", str(tmp_path / "l.mcap")])  # fmt: skip
    assert code == 0
    summary = json.loads(out.read_text())
    assert summary["outcome"] == "reached" and summary["planner"] == "iaco-dwa"
    assert (tmp_path / "p.png").stat().st_size > 0 and (tmp_path / "l.mcap").stat().st_size > 0
    printed = capsys.readouterr().out
    assert "reached" in printed and "driven [m]" in printed


def test_run_refuses_to_overwrite_and_keeps_the_old_file(tmp_path, capsys) -> None:
    out = tmp_path / "s.json"
    out.write_text("earlier result")
    assert main(["run", "u_trap", "--quiet", "--summary", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists already" in err[0] and "--force" in err[0]
    assert out.read_text() == "earlier result"


def test_unknown_scenario_is_one_line(capsys) -> None:
    assert main(["run", "no_such_room", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown scenario 'no_such_room'" in err[0]


def test_run_that_does_not_reach_exits_1(tmp_path) -> None:
    assert main(["run", "u_trap", "--planner", "dwa", "--quiet"]) == 1


def test_scenarios_lists_the_registry(capsys) -> None:
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in ("carton_room", "u_trap", "table4_field", "table5", "classic20"):
        assert name in out
