"""``iaco-dwa plan``: a result table, a PNG, and one-line errors with exit code 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from experiments.cli import main


@pytest.fixture
def mapfile(tmp_path: Path) -> Path:
    p = tmp_path / "m.map"
    p.write_text("type octile\nheight 4\nwidth 5\nmap\n.....\n.@@@.\n...@.\n.@...\n")
    return p


@pytest.mark.parametrize("algo", ["iaco", "aco", "sim1", "astar", "anyangle"])
def test_plan_prints_a_table(mapfile: Path, algo: str, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["plan", "--map", str(mapfile), "--start", "0,0", "--goal", "3,4", "--algo", algo]) == 0
    out = capsys.readouterr().out
    assert algo in out and "length [m]" in out and "yes" in out


def test_plan_png_and_refusal(mapfile: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    png = tmp_path / "p.png"
    args = ["plan", "--map", str(mapfile), "--start", "0,0", "--goal", "3,4", "--png", str(png)]
    assert main(args) == 0 and png.stat().st_size > 0
    assert main(args) == 2
    assert "exists already" in capsys.readouterr().err
    assert main([*args, "--force"]) == 0


@pytest.mark.parametrize(
    ("extra", "msg"),
    [
        (["--start", "0,1,2", "--goal", "3,4"], "--start must be ROW,COL"),
        (["--start", "1,1", "--goal", "3,4"], "start (row 1, col 1) is inside an obstacle"),
        (["--start", "0,0", "--goal", "9,4"], "goal (row 9, col 4) is outside the 4x5 map"),
        (["--start", "0,0", "--goal", "3,4", "--resolution", "-1"], "--resolution"),
    ],
)
def test_plan_bad_input_one_line_exit_2(mapfile: Path, extra: list[str], msg: str, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["plan", "--map", str(mapfile), *extra]) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1 and "Traceback" not in err


def test_plan_missing_map_and_unreachable(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["plan", "--map", str(tmp_path / "nope.map"), "--start", "0,0", "--goal", "1,1"]) == 2
    assert "no such map file" in capsys.readouterr().err
    p = tmp_path / "walled.map"
    p.write_text("type octile\nheight 3\nwidth 3\nmap\n.@.\n@@.\n...\n")
    assert main(["plan", "--map", str(p), "--start", "0,0", "--goal", "2,2"]) == 1
    assert "goal unreachable from start" in capsys.readouterr().out
