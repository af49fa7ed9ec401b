"""``iaco-dwa inspect``: tables, plot, recovery of a cut log, one-line errors."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from experiments.cli import main
from experiments.cli.cmd_inspect import recovered_path
from iaco_dwa.grid import GridMap
from sim.log import EpisodeLog, read_log

ANGLES = np.linspace(-np.pi, np.pi, 90, endpoint=False)


def write_log(path: Path, ticks: int, close: bool = True) -> None:
    """The robot drives along +x at 0.5 m/s, 0.05 m per 0.1 s tick, on a 4 x 6 map of 0.5 m cells."""
    occ = np.zeros((4, 6), dtype=bool)
    occ[0, 5] = occ[3, 0] = True
    log = EpisodeLog(path, {"scenario": "cli-test", "seed": "1"})
    log.grid(0.0, GridMap(occ, 0.5, (0.0, 0.0)))
    log.path(0.0, [[0.25, 1.0], [2.75, 1.0]])
    log.subgoals(0.0, [[1.5, 1.0], [2.75, 1.0]])
    rng = np.random.default_rng(0)
    for k in range(ticks):
        t = 0.1 * k
        log.pose(t, 0.25 + 0.05 * k, 1.0, 0.0, 0.5, 0.0)
        log.scan(t, ANGLES, rng.uniform(0.2, 3.0, ANGLES.size), 0.1, 6.0)
        log.trajectories(t, np.zeros((8, 2)), rng.normal(size=(20, 8, 2)))
        log.weights(t, 0.3, 0.3, 0.4)
    if close:
        log.event(0.1 * (ticks - 1), "outcome", "reached the goal")
        log.close({"status": "reached", "time_s": round(0.1 * (ticks - 1), 6)})


def test_inspect_prints_tables(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "run.mcap"
    write_log(p, 21)
    assert main(["inspect", str(p)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{p}: 130 messages on 10 topics, 2.000 s simulated")  # 21 ticks x 6 + 3 + 1 event
    assert re.search(r"^/robot/pose +foxglove\.PoseInFrame +21 +10\.50$", out, re.M)
    assert re.search(r"^/map +foxglove\.Grid +1 +0\.50$", out, re.M)
    assert re.search(r"^status +reached$", out, re.M)
    assert re.search(r"^driven length \[m\] +1$", out, re.M)  # 20 steps of 0.05 m
    assert re.search(r"^mean \|v\| \[m/s\] +0\.5$", out, re.M)
    assert re.search(r"^scenario +cli-test$", out, re.M)
    assert re.search(r"^ *2\.000 +info +outcome +reached the goal$", out, re.M)


def test_inspect_plot_and_force(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p, png = tmp_path / "run.mcap", tmp_path / "figs" / "run.png"
    write_log(p, 10)
    assert main(["inspect", str(p), "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    assert f"plot: {png}" in capsys.readouterr().out
    before = png.read_bytes()
    assert main(["inspect", str(p), "--plot", str(png)]) == 2
    err = capsys.readouterr().err
    assert err == f"iaco-dwa: error: {png}: exists already (pass --force to overwrite it)\n"
    assert png.read_bytes() == before
    assert main(["inspect", str(p), "--plot", str(png), "--force"]) == 0


def test_recover_a_cut_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    full, cut = tmp_path / "full.mcap", tmp_path / "cut.mcap"
    write_log(full, 150)
    blob = full.read_bytes()
    cut.write_bytes(blob[: int(0.6 * len(blob))])
    assert main(["inspect", str(cut)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--recover" in err and "never finished" in err

    out_path = recovered_path(cut)
    assert out_path == tmp_path / "cut.recovered.mcap"
    assert main(["inspect", str(cut), "--recover", "--plot", str(tmp_path / "cut.png")]) == 0
    out = capsys.readouterr().out
    saved = read_log(out_path)
    n = sum(saved.topics.values())
    assert 0 < n < sum(read_log(full).topics.values())
    assert out.startswith(f"recovered {n} messages from {cut} (cut at byte ")
    assert "outcome: none (the episode never closed its log)" in out
    assert (tmp_path / "cut.png").exists()
    np.testing.assert_array_equal(saved.poses, read_log(full).poses[: len(saved.poses)])

    assert main(["inspect", str(cut), "--recover"]) == 2  # never overwrite without --force
    assert "exists already" in capsys.readouterr().err
    out_path.unlink()
    assert main(["inspect", "--recover", str(cut)]) == 0  # the output name omitted, FILE after the flag
    assert read_log(out_path).topics == saved.topics
    other = tmp_path / "other.mcap"
    assert main(["inspect", str(cut), "--recover", str(other)]) == 0
    assert read_log(other).topics == saved.topics


def test_garbage_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(bytes(range(256)) * 4)
    for argv in (
        ["inspect", str(junk)],
        ["inspect", str(junk), "--recover"],
        ["inspect", str(tmp_path / "no")],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("iaco-dwa: error: ") and err.count("\n") == 1, err
    assert not recovered_path(junk).exists()
    assert main(["inspect"]) == 2
    assert capsys.readouterr().err.startswith("iaco-dwa: error: no log file given")
