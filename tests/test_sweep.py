"""Sweeps: TOML declarations, ledger keys, pool == one by one, resume after SIGKILL, Ray == pool."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from experiments.ledger import Ledger
from experiments.sweep import EpisodeSpec, load_sweep, run_sweep
from iaco_dwa.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[1]


def _config(tmp_path: Path, seeds: int = 2, time_limit: float = 2.0, name: str = "t") -> Path:
    f = tmp_path / f"{name}.toml"
    f.write_text(
        f'name = "{name}"\nscenarios = ["carton_room"]\nplanners = ["iaco-dwa", "dwa"]\n'
        f"seeds = {seeds}\ntime_limit = {time_limit}\n"
    )
    return f


def test_sweep_file_expands_to_the_product(tmp_path) -> None:
    f = tmp_path / "g.toml"
    f.write_text(
        'scenarios = ["carton_room", "u_trap"]\nplanners = ["dwa"]\nseeds = [3, 4]\n'
        '[params]\n"aco.n_ants" = 20\n[grid]\n"dwa.v_max" = [0.3, 0.4, 0.5]\n'
    )
    cfg = load_sweep(f)
    assert cfg.name == "g"
    assert len(cfg.episodes) == 2 * 1 * 3 * 2
    e = cfg.episodes[0]
    assert (e.scenario, e.planner, e.seed) == ("carton_room", "dwa", 3)
    assert e.params == (("aco.n_ants", 20), ("dwa.v_max", 0.3))
    assert len({x.hash for x in cfg.episodes}) == 12
    # the key depends on the configuration only
    assert EpisodeSpec("g", "u_trap", "dwa", 1).hash == EpisodeSpec("g", "u_trap", "dwa", 1).hash
    assert EpisodeSpec("g", "u_trap", "dwa", 1).hash != EpisodeSpec("g", "u_trap", "dwa", 2).hash


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('scenarios = ["carton_room"]\nplanners = ["dwa"]\ncolour = 1\n', "unknown key"),
        ('scenarios = ["nowhere"]\nplanners = ["dwa"]\n', "unknown scenario 'nowhere'"),
        ('scenarios = ["carton_room"]\nplanners = ["teleport"]\n', "unknown planner 'teleport'"),
        ('scenarios = ["carton_room"]\nplanners = ["dwa"]\nseeds = 0\n', "'seeds' must be"),
        ('scenarios = ["carton_room"]\nplanners = ["dwa"]\n[grid]\n"dwa.v_max" = 0.3\n', "non-empty list"),
    ],
)
def test_bad_sweep_files_name_the_fault(tmp_path, text, message) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ScenarioError, match=message):
        load_sweep(f)


def _keys(ledger: Path) -> list[tuple[object, ...]]:
    with Ledger(ledger) as led:
        return [r.key() for r in led.rows()]


def test_pool_gives_the_same_rows_as_one_by_one(tmp_path) -> None:
    cfg = load_sweep(_config(tmp_path))
    a = run_sweep(cfg, tmp_path / "serial.sqlite", workers=1)
    b = run_sweep(cfg, tmp_path / "pool.sqlite", workers=2)
    assert (a.done, a.failed, b.done, b.failed) == (4, 0, 4, 0)
    rows = _keys(tmp_path / "serial.sqlite")
    assert len(rows) == 4 and all(r[6] == "done" for r in rows)
    assert rows == _keys(tmp_path / "pool.sqlite")
    # a rerun finds everything done and runs nothing
    again = run_sweep(cfg, tmp_path / "pool.sqlite", workers=2)
    assert (again.skipped, again.done) == (4, 0)


def _count(ledger: Path) -> int:
    if not ledger.exists():
        return 0
    try:
        with sqlite3.connect(ledger, timeout=5) as db:
            return int(db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0])
    except sqlite3.OperationalError:  # table not created yet
        return 0


def test_killed_sweep_resumes_with_every_episode_exactly_once(tmp_path) -> None:
    # whole carton-room episodes (about 1 s each), so the kill lands mid-sweep
    cfg_file = _config(tmp_path, seeds=3, time_limit=60.0, name="kill")
    ledger = tmp_path / "kill.sqlite"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "experiments.cli", "sweep", str(cfg_file), "--ledger", str(ledger), "--quiet"],
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while _count(ledger) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _count(ledger)
    assert 2 <= before < 6, f"the kill should land mid-sweep, found {before} rows"
    with Ledger(ledger) as led:
        first = {r.hash: r for r in led.rows()}
    cfg = load_sweep(cfg_file)
    stats = run_sweep(cfg, ledger, workers=1)
    assert (stats.skipped, stats.done, stats.failed) == (before, 6 - before, 0)
    with Ledger(ledger) as led:
        rows = led.rows()
    assert sorted(r.hash for r in rows) == sorted(e.hash for e in cfg.episodes)
    # the episodes finished before the kill were not run again
    for r in rows:
        if r.hash in first:
            assert r == first[r.hash]


def test_ray_backend_gives_the_same_rows(tmp_path) -> None:
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install -e '.[test,ray]')")
    cfg = load_sweep(_config(tmp_path))
    run_sweep(cfg, tmp_path / "serial.sqlite", workers=1)
    # address="local": a new local instance, as `sweep --ray local` starts one; without it ray.init joins any cluster
    # running on this machine (test_ray_cluster's, in the other xdist worker) and refuses num_cpus
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        s = run_sweep(cfg, tmp_path / "ray.sqlite", workers=2, ray_address="local")
    finally:
        ray.shutdown()
    assert (s.done, s.failed) == (4, 0)
    assert _keys(tmp_path / "ray.sqlite") == _keys(tmp_path / "serial.sqlite")


def test_cli_summary_of_a_ledger(tmp_path, capsys) -> None:
    from experiments.cli import main

    cfg = load_sweep(_config(tmp_path, seeds=1))
    run_sweep(cfg, tmp_path / "l.sqlite")
    assert main(["sweep", "--summary", str(tmp_path / "l.sqlite"), "--plot", str(tmp_path / "s.png")]) == 0
    out = capsys.readouterr().out
    assert "carton_room" in out and "iaco-dwa" in out and (tmp_path / "s.png").stat().st_size > 1000
    assert main(["sweep", "--summary", str(tmp_path / "none.sqlite")]) == 2


def test_example_sweep_declares_barn_worlds(benchmarks) -> None:
    cfg = load_sweep(ROOT / "experiments" / "sweeps" / "barn_margin.toml")
    assert len(cfg.episodes) == 4 * 2 * 2 * 3
    assert {e.scenario for e in cfg.episodes} == {"barn:138", "barn:192", "barn:258", "barn:30"}
    assert {dict(e.params)["agent.safety_margin"] for e in cfg.episodes} == {0.05, 0.15}
