"""The ledger's rules for sweeps that share it, without running a sweep: claims (two sweeps never take one
episode; a dead sweep's claims are taken over), read-only opening, the ``settings`` column of old ledgers, and
the refusal of files that are not ledgers, each with its exact message."""

from __future__ import annotations

import os
import re
import socket
import sqlite3
import subprocess
import sys
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import pytest

import experiments.ledger
from experiments.ledger import Ledger, LedgerError, _alive


def _row(h: str, status: str = "done", **kw: Any) -> dict[str, Any]:
    return {"hash": h, "sweep": "s", "scenario": "carton_room", "planner": "dwa", "seed": 0, "params": "{}",
            "status": status, **kw}  # fmt: skip


def _claims(path: Path) -> list[tuple[str, str, str, int]]:
    db = sqlite3.connect(path)
    try:
        return db.execute("SELECT hash, owner, host, pid FROM claims ORDER BY hash").fetchall()
    finally:
        db.close()


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_two_ledgers_never_claim_one_episode(tmp_path: Path) -> None:
    path = tmp_path / "l.sqlite"
    with Ledger(path) as a, Ledger(path) as b:
        assert a.owner != b.owner
        for led in (a, b):  # host:pid:random (4 random bytes)
            assert re.fullmatch(rf"{re.escape(socket.gethostname())}:{os.getpid()}:[0-9a-f]{{8}}", led.owner)
        a.record(_row("done1"))
        a.record(_row("fail1", "failed", error="x"))
        assert a.claim(["done1", "fail1", "e1", "e2", "e1"]) == [
            "fail1",
            "e1",
            "e2",
        ]  # done and duplicate out
        assert b.claim(["e1", "e2", "e3", "fail1"]) == ["e3"]
        assert a.claimed_by_others() == 1 and b.claimed_by_others() == 3
        host = socket.gethostname()
        assert _claims(path) == [("e1", a.owner, host, os.getpid()), ("e2", a.owner, host, os.getpid()),
                                 ("e3", b.owner, host, os.getpid()), ("fail1", a.owner, host, os.getpid())]  # fmt: skip
        db = sqlite3.connect(path)
        (claimed,) = db.execute("SELECT claimed FROM claims WHERE hash = 'e1'").fetchone()
        db.close()
        when = datetime.fromisoformat(claimed)  # UTC, to the second
        assert when.utcoffset() == timedelta(0) and abs(datetime.now(UTC) - when) < timedelta(seconds=60)
        a.record(_row("e1"))  # recording drops its own claim only
        assert [h for h, *_ in _claims(path)] == ["e2", "e3", "fail1"]
        b.record(_row("e2"))  # not b's claim: a's claim on e2 stays
        assert [h for h, *_ in _claims(path)] == ["e2", "e3", "fail1"]
        a.release()
        assert _claims(path) == [("e3", b.owner, host, os.getpid())]
        assert b.claimed_by_others() == 0 and a.claimed_by_others() == 1
        assert a.claim(["e3", "fail1"]) == ["fail1"]  # a released fail1; e3 is still b's


def test_claims_of_a_dead_sweep_are_taken_over(tmp_path: Path) -> None:
    path = tmp_path / "l.sqlite"
    Ledger(path).close()
    dead, host = _dead_pid(), socket.gethostname()
    db = sqlite3.connect(path)
    db.executemany("INSERT INTO claims VALUES (?, ?, ?, ?, ?)",
                   [("x", f"{host}:{dead}:0", host, dead, "t"), ("y", f"{host}:1:0", host, os.getpid(), "t"),
                    ("z", "far:1:0", "another-host", dead, "t")])  # fmt: skip
    db.commit()
    db.close()
    with Ledger(path) as led:
        assert not _alive(dead) and _alive(os.getpid())
        # x: same host, no such process: taken over; y: a live process; z: another host's, never judged here
        assert led.claim(["x", "y", "z"]) == ["x"]
        assert [(h, o) for h, o, *_ in _claims(path)] == [
            ("x", led.owner),
            ("y", f"{host}:1:0"),
            ("z", "far:1:0"),
        ]


def test_alive_only_asks_and_never_signals() -> None:
    # a live child that would die of any real signal (SIGHUP is reset to its default: a nohup'd parent
    # would pass on "ignored"); _alive must see it and leave it running
    child = subprocess.Popen([sys.executable, "-c", "import signal, sys, time; signal.signal(signal.SIGHUP, "
                              "signal.SIG_DFL); print('ready', flush=True); time.sleep(30)"],
                             stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert child.stdout is not None and child.stdout.readline() == "ready\n"
        assert _alive(child.pid)
        with pytest.raises(subprocess.TimeoutExpired):
            child.wait(timeout=0.3)  # still running
    finally:
        child.kill()
        child.wait()
    assert not _alive(_dead_pid())


def test_alive_counts_a_process_of_another_user_as_alive(monkeypatch: pytest.MonkeyPatch) -> None:
    def denied(pid: int, sig: int) -> None:
        raise PermissionError

    monkeypatch.setattr(os, "kill", denied)
    assert _alive(1)


def test_read_only_ledger_reads_and_never_writes(tmp_path: Path) -> None:
    path = tmp_path / "l.sqlite"
    with Ledger(path) as led:
        led.record(_row("a", settings='{"time_limit":10.0}'))
        led.claim(["b"])
    before = path.read_bytes()
    with Ledger.open_readonly(path) as ro:
        assert ro.readonly and [r.hash for r in ro.rows()] == ["a"] and ro.count() == 1
        assert ro.rows()[0].settings == '{"time_limit":10.0}' and ro.done_hashes() == {"a"}
        for write in (lambda: ro.record(_row("c")), lambda: ro.claim(["c"])):
            with pytest.raises(LedgerError, match=r"^\S*l\.sqlite: opened read-only$"):
                write()
        ro.release()  # nothing to drop: a no-op, not an error
        assert ro.claimed_by_others() == 1
        with pytest.raises(sqlite3.OperationalError, match="readonly"):  # the connection itself cannot write
            ro._db.execute("DELETE FROM episodes")
        assert ro._db.execute("PRAGMA busy_timeout").fetchone() == (30000,)  # waits up to 30 s for a writer
    assert path.read_bytes() == before
    with pytest.raises(LedgerError, match=r"^\S*none\.sqlite: no such ledger$"):
        Ledger.open_readonly(tmp_path / "none.sqlite")
    assert not (tmp_path / "none.sqlite").exists()


def _old_ledger(path: Path) -> None:
    """A ledger written before the ``settings`` column existed."""
    db = sqlite3.connect(path)
    db.execute(
        "CREATE TABLE episodes (hash TEXT PRIMARY KEY, sweep TEXT NOT NULL, scenario TEXT NOT NULL, "
        "planner TEXT NOT NULL, seed INTEGER NOT NULL, params TEXT NOT NULL, status TEXT NOT NULL, "
        "outcome TEXT, metrics TEXT, mcap TEXT, video TEXT, wall_s REAL, error TEXT, finished TEXT NOT NULL)"
    )
    db.execute("INSERT INTO episodes (hash, sweep, scenario, planner, seed, params, status, finished) "
               "VALUES ('old', 's', 'u_trap', 'dwa', 1, '{}', 'done', 't')")  # fmt: skip
    db.commit()
    db.close()


def test_a_ledger_without_settings_is_read_and_upgraded(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite"
    _old_ledger(path)
    with Ledger.open_readonly(path) as ro:  # read as it is: settings NULL
        (row,) = ro.rows()
        assert (row.hash, row.seed, row.settings) == ("old", 1, None)
    db = sqlite3.connect(path)
    assert "settings" not in [r[1] for r in db.execute("PRAGMA table_info(episodes)")]
    db.close()
    with Ledger(path) as led:  # opened to write: the column is added, the row kept
        led.record(_row("new", settings='{"a":1}'))
        assert [(r.hash, r.settings) for r in led.rows()] == [("new", '{"a":1}'), ("old", None)]
        assert led._db.execute("PRAGMA busy_timeout").fetchone() == (30000,)  # waits up to 30 s for the other
    with Ledger.open_readonly(path) as ro:  # the upgraded file is a ledger of today
        assert [(r.hash, r.settings) for r in ro.rows()] == [("new", '{"a":1}'), ("old", None)]


def _sqlite(path: Path, create: str) -> None:
    db = sqlite3.connect(path)
    db.execute(create)
    db.commit()
    db.close()


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda p: _sqlite(p, "CREATE TABLE things (a)"), "(a SQLite file without an 'episodes' table)"),
        (
            lambda p: _sqlite(p, "CREATE TABLE episodes (id INTEGER, name TEXT)"),
            "(its 'episodes' table has other columns: id, name)",
        ),
        (lambda p: p.mkdir(), "not a regular file"),
        (lambda p: p.write_bytes(b""), "an empty file"),
        (lambda p: p.write_bytes(b"SQLite format 2\x00" + b"\x00" * 100), "not a SQLite file"),
        (lambda p: p.write_bytes(b"SQLite format 3\x00" + b"\xff" * 200), "not a sweep ledger ("),
    ],
)
def test_what_is_not_a_ledger_is_refused_untouched(tmp_path: Path, make: Any, needle: str) -> None:
    path = tmp_path / "x.sqlite"
    make(path)
    before = path.read_bytes() if path.is_file() else None
    for opener in (Ledger, Ledger.open_readonly):
        with pytest.raises(LedgerError, match=r"^\S*x\.sqlite: not a sweep ledger ") as e:
            opener(path)
        assert needle in str(e.value)
    assert (path.read_bytes() if path.is_file() else None) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.sqlite"]


def test_a_ledger_in_the_working_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with Ledger("bare.sqlite") as led:  # a bare file name: its folder is "."
        led.record(_row("a"))
    assert (tmp_path / "bare.sqlite").is_file()


def test_errors_of_the_file_system_and_of_sqlite_are_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "l.sqlite"
    Ledger(path).close()

    def unreadable(*a: Any, **k: Any) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(experiments.ledger, "open", unreadable, raising=False)
    with pytest.raises(LedgerError, match=r"^\S*l\.sqlite: cannot read the ledger \(Permission denied\)$"):
        Ledger(path)
    monkeypatch.undo()

    def refuse(*a: Any, **k: Any) -> None:
        raise sqlite3.OperationalError("disk I/O error")

    monkeypatch.setattr(experiments.ledger.sqlite3, "connect", refuse)
    with pytest.raises(LedgerError, match=r"^\S*l\.sqlite: cannot open the ledger \(disk I/O error\)$"):
        Ledger.open_readonly(path)
    with pytest.raises(LedgerError, match=r"^\S*new\.sqlite: cannot create the ledger \(disk I/O error\)$"):
        Ledger(tmp_path / "new.sqlite")  # a new file is created whole in a temporary file first: that error
    assert not (tmp_path / "new.sqlite").exists()  # and nothing is left in its place
