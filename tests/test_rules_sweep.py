"""The sweep's failed -> retried -> done path, in the ledger and through :func:`run_sweep`.

A failed row must be replaced by the next attempt; a done row never is. The episodes are stand-ins (the
first attempt raises, as a crashed episode would), so the path runs in milliseconds.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

import sim.episode
from experiments.ledger import Ledger, LedgerError
from experiments.sweep import EpisodeSpec, SweepConfig, pending, run_spec, run_sweep


def _row(h: str, status: str, **kw: Any) -> dict[str, Any]:
    return {"hash": h, "sweep": "s", "scenario": "carton_room", "planner": "dwa", "seed": 0, "params": "{}",
            "status": status, **kw}  # fmt: skip


def test_ledger_replaces_a_failed_row_but_never_a_done_one(tmp_path: Path) -> None:
    with Ledger(tmp_path / "l.sqlite") as led:
        led.record(_row("a", "failed", error="RuntimeError: boom"))
        led.record(_row("b", "done", outcome="reached", metrics='{"time": 1}'))
        assert led.done_hashes() == {"b"}
        led.record(_row("a", "failed", error="RuntimeError: again"))  # failed -> failed: the newer error
        assert [r.error for r in led.rows() if r.hash == "a"] == ["RuntimeError: again"]
        led.record(_row("a", "done", outcome="stuck", metrics='{"time": 2}'))  # failed -> done: replaced
        led.record(_row("b", "done", outcome="collision", metrics='{"time": 9}'))  # done -> done: kept
        led.record(_row("b", "failed", error="late failure"))  # done -> failed: kept
        rows = {r.hash: r for r in led.rows()}
        assert led.count() == 2 and led.done_hashes() == {"a", "b"}
    assert (rows["a"].status, rows["a"].outcome, rows["a"].error) == ("done", "stuck", None)
    assert (rows["b"].status, rows["b"].outcome, rows["b"].metrics, rows["b"].error) == (
        "done", "reached", '{"time": 1}', None,
    )  # fmt: skip


class _Flaky:
    """An episode that raises on its first ``fail`` calls, then ends ``reached``."""

    def __init__(self, fail: int) -> None:
        self.calls = 0
        self.fail = fail

    def __call__(self, scenario: Any, **_: Any) -> SimpleNamespace:
        self.calls += 1
        if self.calls <= self.fail:
            raise RuntimeError(f"crash {self.calls}")
        return SimpleNamespace(outcome="reached", planner="dwa", summary=lambda: {"time": 3.5, "wall_time_s": 0.1},
                               log_path=None, video_path=None, wall_time=0.1)  # fmt: skip


def test_failed_episode_is_retried_until_done(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    flaky = _Flaky(fail=1)
    monkeypatch.setattr(sim.episode, "run_episode", flaky)
    spec = EpisodeSpec("s", "carton_room", "dwa", 0)
    cfg = SweepConfig("s", (spec, spec))  # a duplicate runs once
    ledger = tmp_path / "s.sqlite"
    first = run_sweep(cfg, ledger)
    assert (first.total, first.skipped, first.done, first.failed) == (2, 0, 0, 1)
    with Ledger(ledger) as led:
        (row,) = led.rows()
        assert (row.status, row.error) == ("failed", "RuntimeError: crash 1")
        assert pending(cfg, led) == [spec]  # the failed row is still to do
    second = run_sweep(cfg, ledger)
    assert (second.skipped, second.done, second.failed) == (0, 1, 0)
    with Ledger(ledger) as led:
        (row,) = led.rows()
        assert (row.status, row.outcome, row.error) == ("done", "reached", None)
        assert row.metrics_dict == {"time": 3.5}  # wall time is not a result
        assert pending(cfg, led) == []
    third = run_sweep(cfg, ledger)
    assert (third.skipped, third.done, third.failed) == (1, 0, 0) and flaky.calls == 2


def test_run_spec_turns_an_exception_into_a_failed_row(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sim.episode, "run_episode", _Flaky(fail=5))
    row = run_spec((EpisodeSpec("s", "carton_room", "dwa", 3, (("dwa.vmax", 0.4),), 7.0), None, None))
    assert row["status"] == "failed" and row["error"] == "RuntimeError: crash 1" and row["seed"] == 3
    assert row["params"] == '{"dwa.vmax":0.4}' and "outcome" not in row


def test_ledger_keeps_every_column_and_filters_by_sweep(tmp_path: Path) -> None:
    before = datetime.now(UTC).replace(microsecond=0)
    path = tmp_path / "new" / "deeper" / "l.sqlite"  # its folder is made on first use
    with Ledger(path) as led:
        led.record(_row("b2", "done", outcome="reached", metrics='{"time": 1.5}', mcap="/x/b2.mcap",
                        video="/x/b2.mp4", wall_s=0.25) | {"sweep": "b", "seed": "3"})  # fmt: skip
        led.record(_row("a1", "failed", error="ValueError: no") | {"params": '{"dwa.v_max":0.4}'})
        led.record(_row("a0", "done", outcome="stuck") | {"planner": "iaco-dwa", "scenario": "u_trap"})
        assert led.count() == 3
        assert [r.hash for r in led.rows()] == ["a0", "a1", "b2"]  # ordered by hash
        assert [r.hash for r in led.rows("b")] == ["b2"] and [r.hash for r in led.rows("s")] == ["a0", "a1"]
        assert led.rows("nobody") == []
        assert led._db.execute("PRAGMA journal_mode").fetchone() == ("wal",)  # readers never block the writer
        a0, a1, b2 = led.rows()
    assert (b2.sweep, b2.scenario, b2.planner, b2.seed, b2.params, b2.status, b2.outcome) == (
        "b", "carton_room", "dwa", 3, "{}", "done", "reached",
    )  # fmt: skip
    assert (b2.metrics_dict, b2.mcap, b2.video, b2.wall_s, b2.error) == ({"time": 1.5}, "/x/b2.mcap", "/x/b2.mp4",
                                                                          0.25, None)  # fmt: skip
    assert (a1.params, a1.error, a1.outcome, a1.metrics, a1.metrics_dict) == ('{"dwa.v_max":0.4}', "ValueError: no",
                                                                              None, None, {})  # fmt: skip
    assert (a0.planner, a0.scenario) == ("iaco-dwa", "u_trap")
    for r in (a0, a1, b2):
        finished = datetime.fromisoformat(r.finished)
        assert finished.tzinfo is not None and before <= finished <= datetime.now(UTC)
        assert r.finished == finished.isoformat(timespec="seconds")
    # the key leaves out what depends on where and when it ran
    assert b2.key() == ("b2", "b", "carton_room", "dwa", 3, "{}", "done", "reached", '{"time": 1.5}')


def test_a_file_that_is_not_a_ledger_is_one_clear_error(tmp_path: Path) -> None:
    bad = tmp_path / "notes.sqlite"
    bad.write_text("these are my notes, not a database\n" * 50)
    with pytest.raises(LedgerError, match=r"notes\.sqlite: not a sweep ledger"):
        Ledger(bad)
    assert bad.read_text().startswith("these are my notes")  # and it is left as it was
