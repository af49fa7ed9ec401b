"""The sweep ledger: one SQLite row per episode, keyed by the hash of the episode's configuration.

Only the sweep's parent process writes, one committed transaction per finished episode, so a sweep killed at
any moment leaves every finished episode in the ledger exactly once and nothing half-written (SQLite's
journal makes each commit atomic). A restarted sweep skips every configuration whose row says ``done`` and
runs the rest (``failed`` ones again: an exception is not a finished episode).

Table ``episodes``:

===========  ========================================================================================
column       meaning
===========  ========================================================================================
hash         16 hex digits of SHA-256 over the canonical JSON of the configuration (primary key)
sweep        the sweep's name
scenario     scenario name or file, planner, seed: what was driven
planner
seed
params       JSON of the parameter overrides ``{"group.field": value}`` (sorted keys)
status       ``done`` (the episode ran to an outcome) or ``failed`` (it raised; see ``error``)
outcome      the episode's outcome (``reached``, ``collision``, ...), NULL if failed
metrics      JSON of the episode's deterministic scalar metrics (:meth:`EpisodeResult.summary` without
             the wall-clock fields and paths)
mcap, video  paths of the MCAP log and the mp4, NULL when none was written
wall_s       wall-clock seconds of the episode (varies from run to run, so kept out of ``metrics``)
error        the exception's message for ``failed`` rows
finished     UTC time the row was written (ISO 8601)
settings     JSON of what else makes the episode: the digest of the scenario's content and the sweep's
             time limit (NULL in ledgers written before it existed); ``--summary`` groups by it
===========  ========================================================================================

Table ``claims`` (one row per episode a running sweep has taken, deleted when its row is recorded or the
sweep ends): ``hash``, ``owner`` (``host:pid:random``), ``host``, ``pid``, ``claimed``. A sweep claims its
pending episodes in one ``BEGIN IMMEDIATE`` transaction (SQLite's write lock), so two sweeps on one ledger
never run the same episode: the second one runs only what the first has not claimed. A claim whose process
is gone (same host, no such pid: a sweep killed with SIGKILL) is taken over.

A file that is not a ledger (a text file, an empty file, a SQLite file without this ``episodes`` table or
with an ``episodes`` table of its own) is refused before anything is written to it; ``--summary`` opens the
ledger read-only (``file:...?mode=ro``, :meth:`Ledger.open_readonly`).
"""

from __future__ import annotations

import json
import os
import secrets
import socket
import sqlite3
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from experiments.io import ensure_dir
from iaco_dwa.errors import IacoDwaError

__all__ = ["Ledger", "LedgerError", "LedgerRow"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS episodes (
    hash TEXT PRIMARY KEY,
    sweep TEXT NOT NULL,
    scenario TEXT NOT NULL,
    planner TEXT NOT NULL,
    seed INTEGER NOT NULL,
    params TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('done', 'failed')),
    outcome TEXT,
    metrics TEXT,
    mcap TEXT,
    video TEXT,
    wall_s REAL,
    error TEXT,
    finished TEXT NOT NULL,
    settings TEXT
)
"""
_CLAIMS = """
CREATE TABLE IF NOT EXISTS claims (
    hash TEXT PRIMARY KEY,
    owner TEXT NOT NULL,
    host TEXT NOT NULL,
    pid INTEGER NOT NULL,
    claimed TEXT NOT NULL
)
"""
#: The columns of ``episodes`` (``settings`` came later: a ledger without it is still ours).
_COLUMNS = ("hash", "sweep", "scenario", "planner", "seed", "params", "status", "outcome", "metrics", "mcap",
            "video", "wall_s", "error", "finished", "settings")  # fmt: skip
_SQLITE_MAGIC = b"SQLite format 3\x00"


class LedgerError(IacoDwaError):
    """The ledger file cannot be opened or is not a sweep ledger."""


@dataclass(frozen=True)
class LedgerRow:
    """One episode of the ledger (see the module docstring for the fields)."""

    hash: str
    sweep: str
    scenario: str
    planner: str
    seed: int
    params: str
    status: str
    outcome: str | None
    metrics: str | None
    mcap: str | None
    video: str | None
    wall_s: float | None
    error: str | None
    finished: str
    settings: str | None = None

    @property
    def metrics_dict(self) -> dict[str, Any]:
        return json.loads(self.metrics) if self.metrics else {}

    def key(self) -> tuple[object, ...]:
        """Everything that must not depend on how or where the episode ran (no wall time, no timestamp)."""
        return (self.hash, self.sweep, self.scenario, self.planner, self.seed, self.params, self.status,
                self.outcome, self.metrics)  # fmt: skip


class Ledger:
    """A sweep ledger file (created on first use). Use as a context manager or call :meth:`close`.

    Raises:
        LedgerError: the file exists and is not a sweep ledger (nothing is written to it).
    """

    def __init__(self, path: str | Path, readonly: bool = False) -> None:
        self.path = Path(path)
        self.readonly = readonly
        self.owner = f"{socket.gethostname()}:{os.getpid()}:{secrets.token_hex(4)}"
        if readonly:
            self._db = _connect_readonly(self.path)
            self._has_settings = _check_ledger(self._db, self.path)
            return
        ensure_dir(self.path.parent if str(self.path.parent) else Path("."))
        if not self.path.exists():
            _create_ledger(self.path)  # whole, or not at all: a second sweep starting now sees a full ledger
        _check_file(self.path)
        _check_ledger(_connect_readonly(self.path), self.path, close=True)
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute(_SCHEMA)
            self._db.execute(_CLAIMS)
            if "settings" not in _episode_columns(self._db):
                self._db.execute("ALTER TABLE episodes ADD COLUMN settings TEXT")
        except sqlite3.DatabaseError as e:
            raise LedgerError(f"{self.path}: not a sweep ledger ({e})") from None
        self._has_settings = True

    @classmethod
    def open_readonly(cls, path: str | Path) -> Ledger:
        """The ledger opened read-only (``file:...?mode=ro``): nothing is created, changed or journalled."""
        return cls(path, readonly=True)

    def __enter__(self) -> Ledger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    @contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        """One write transaction, taken at once (``BEGIN IMMEDIATE``: the ledger's write lock); commits on
        success, rolls back on error."""
        if self.readonly:
            raise LedgerError(f"{self.path}: opened read-only")
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield self._db
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    def claim(self, hashes: list[str]) -> list[str]:
        """Take the episodes of ``hashes`` that are neither done nor claimed by a live sweep; return them.

        One transaction: of two sweeps claiming at once, each episode goes to exactly one.
        """
        host = socket.gethostname()
        now = datetime.now(UTC).isoformat(timespec="seconds")
        with self._tx() as db:
            for h, pid in db.execute("SELECT hash, pid FROM claims WHERE host = ?", (host,)).fetchall():
                if not _alive(int(pid)):
                    db.execute("DELETE FROM claims WHERE hash = ?", (h,))
            done = {h for (h,) in db.execute("SELECT hash FROM episodes WHERE status = 'done'")}
            held = {h for (h,) in db.execute("SELECT hash FROM claims")}
            mine = [h for h in dict.fromkeys(hashes) if h not in done and h not in held]
            db.executemany(
                "INSERT INTO claims (hash, owner, host, pid, claimed) VALUES (?, ?, ?, ?, ?)",
                [(h, self.owner, host, os.getpid(), now) for h in mine],
            )
        return mine

    def release(self) -> None:
        """Drop every claim of this ledger object (the sweep ends, finished or not)."""
        if not self.readonly:
            with self._tx() as db:
                db.execute("DELETE FROM claims WHERE owner = ?", (self.owner,))

    def claimed_by_others(self) -> int:
        """Episodes claimed now by another sweep."""
        q = "SELECT COUNT(*) FROM claims WHERE owner != ?"
        return int(self._db.execute(q, (self.owner,)).fetchone()[0])

    def done_hashes(self) -> set[str]:
        """Hashes of every episode that ran to an outcome."""
        return {h for (h,) in self._db.execute("SELECT hash FROM episodes WHERE status = 'done'")}

    def record(self, row: Mapping[str, Any]) -> None:
        """Write (or replace a failed row by) one episode, in its own committed transaction.

        A ``done`` row is never replaced: recording the same finished configuration twice keeps the first.
        """
        vals = {
            "hash": row["hash"], "sweep": row["sweep"], "scenario": row["scenario"], "planner": row["planner"],
            "seed": int(row["seed"]), "params": row["params"], "status": row["status"],
            "outcome": row.get("outcome"), "metrics": row.get("metrics"), "mcap": row.get("mcap"),
            "video": row.get("video"), "wall_s": row.get("wall_s"), "error": row.get("error"),
            "finished": datetime.now(UTC).isoformat(timespec="seconds"), "settings": row.get("settings"),
        }  # fmt: skip
        cols = ", ".join(vals)
        marks = ", ".join(f":{k}" for k in vals)
        with self._tx() as db:
            db.execute(
                f"INSERT INTO episodes ({cols}) VALUES ({marks}) ON CONFLICT(hash) DO UPDATE SET "
                + ", ".join(f"{k} = excluded.{k}" for k in vals if k != "hash")
                + " WHERE episodes.status != 'done'",
                vals,
            )
            db.execute("DELETE FROM claims WHERE hash = ? AND owner = ?", (vals["hash"], self.owner))

    def rows(self, sweep: str | None = None) -> list[LedgerRow]:
        """Every row (of one sweep), ordered by hash."""
        cols = ", ".join(c if c != "settings" or self._has_settings else "NULL" for c in _COLUMNS)
        q = f"SELECT {cols} FROM episodes" + (" WHERE sweep = ?" if sweep else "") + " ORDER BY hash"
        cur = self._db.execute(q, (sweep,) if sweep else ())
        return [LedgerRow(*r) for r in cur.fetchall()]

    def count(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0])


def _alive(pid: int) -> bool:
    """Whether a process of this id runs on this host."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _create_ledger(path: Path) -> None:
    """Create an empty ledger at ``path`` atomically: the schema is written to a temporary file beside it,
    which is then hard-linked into place (``os.link`` fails if ``path`` exists, so of two sweeps starting at once
    one creates it and the other opens it; neither can see a half-made file and take it for a foreign one)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        db = sqlite3.connect(tmp)
        try:
            db.execute(_SCHEMA)
            db.execute(_CLAIMS)
            db.commit()
        finally:
            db.close()
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass  # another sweep created it first
        except OSError:  # no hard links on this file system: create in place, as SQLite would
            if not path.exists():
                os.replace(tmp, path)
    except sqlite3.DatabaseError as e:
        raise LedgerError(f"{path}: cannot create the ledger ({e})") from None
    finally:
        tmp.unlink(missing_ok=True)


def _check_file(path: Path) -> None:
    """Refuse what is not a SQLite file, before SQLite turns it into one."""
    if not path.is_file():
        raise LedgerError(f"{path}: not a sweep ledger (not a regular file)")
    try:
        with open(path, "rb") as f:
            head = f.read(len(_SQLITE_MAGIC))
    except OSError as e:
        raise LedgerError(f"{path}: cannot read the ledger ({e.strerror or e})") from None
    if not head:
        raise LedgerError(f"{path}: not a sweep ledger (an empty file); give another --ledger or remove it")
    if head != _SQLITE_MAGIC:
        raise LedgerError(f"{path}: not a sweep ledger (not a SQLite file); nothing was written to it")


def _connect_readonly(path: Path) -> sqlite3.Connection:
    """``path`` opened read-only through a ``file:`` URI (``mode=ro``); the file is checked first."""
    if not path.exists():
        raise LedgerError(f"{path}: no such ledger")
    _check_file(path)
    try:
        return sqlite3.connect(path.resolve().as_uri() + "?mode=ro", uri=True, timeout=30.0)
    except sqlite3.Error as e:
        raise LedgerError(f"{path}: cannot open the ledger ({e})") from None


def _episode_columns(db: sqlite3.Connection) -> list[str]:
    return [r[1] for r in db.execute("PRAGMA table_info(episodes)")]


def _check_ledger(db: sqlite3.Connection, path: Path, close: bool = False) -> bool:
    """Raise unless ``db`` holds this module's ``episodes`` table; return whether it has ``settings``."""
    try:
        cols = _episode_columns(db)
    except sqlite3.DatabaseError as e:
        raise LedgerError(f"{path}: not a sweep ledger ({e})") from None
    finally:
        if close:
            db.close()
    if not cols:
        raise LedgerError(f"{path}: not a sweep ledger (a SQLite file without an 'episodes' table)")
    if [c for c in cols if c != "settings"] != [c for c in _COLUMNS if c != "settings"]:
        raise LedgerError(
            f"{path}: not a sweep ledger (its 'episodes' table has other columns: {', '.join(cols)})"
        )
    return "settings" in cols
