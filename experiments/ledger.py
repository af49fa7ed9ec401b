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
===========  ========================================================================================
"""

from __future__ import annotations

import json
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
    finished TEXT NOT NULL
)
"""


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

    @property
    def metrics_dict(self) -> dict[str, Any]:
        return json.loads(self.metrics) if self.metrics else {}

    def key(self) -> tuple[object, ...]:
        """Everything that must not depend on how or where the episode ran (no wall time, no timestamp)."""
        return (self.hash, self.sweep, self.scenario, self.planner, self.seed, self.params, self.status,
                self.outcome, self.metrics)  # fmt: skip


class Ledger:
    """A sweep ledger file (created on first use). Use as a context manager or call :meth:`close`."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        ensure_dir(self.path.parent if str(self.path.parent) else Path("."))
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute(_SCHEMA)
            self._db.commit()
        except sqlite3.DatabaseError as e:
            raise LedgerError(f"{self.path}: not a sweep ledger ({e})") from None

    def __enter__(self) -> Ledger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    @contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        with self._db:  # commits on success, rolls back on error
            yield self._db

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
            "finished": datetime.now(UTC).isoformat(timespec="seconds"),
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

    def rows(self, sweep: str | None = None) -> list[LedgerRow]:
        """Every row (of one sweep), ordered by hash."""
        q = "SELECT * FROM episodes" + (" WHERE sweep = ?" if sweep else "") + " ORDER BY hash"
        cur = self._db.execute(q, (sweep,) if sweep else ())
        return [LedgerRow(*r) for r in cur.fetchall()]

    def count(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0])
