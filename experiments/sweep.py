"""Sweeps: scenarios x planners x parameter values x seeds, declared in TOML, run on a pool, kept in a ledger.

A sweep file::

    name = "carton_speeds"              # optional (default: the file's stem); names the ledger rows
    scenarios = ["carton_room", "u_trap", "barn:6", "rooms/my.toml"]   # registered names, BARN worlds
                                        # ("barn:ID"), or scenario files (relative to this file)
    planners = ["iaco-dwa", "astar-dwa"]  # any planner the registry resolves (iaco-dwa planners); a
                                        # "file.py:Name" path is relative to this file
    seeds = [0, 1, 2]                   # or a count: seeds = 3 -> 0, 1, 2
    time_limit = 30.0                   # optional: replaces every scenario's limit [s]
    profile = "paper"                   # optional: the robot profile of every episode (sim/profiles.py)
    log = false                         # write an MCAP log per episode (beside the ledger)
    video = false                       # write an mp4 per episode (needs EGL or OSMesa)

    [params]                            # fixed overrides for every episode, "group.field" = value
    "aco.n_ants" = 30

    [grid]                              # swept values: the Cartesian product of all lists
    "dwa.v_max" = [0.3, 0.5]

Each episode is an :class:`EpisodeSpec`; its ledger key is the hash of its canonical JSON, so the same
episode has the same key in every run of the sweep, on every machine and backend. Episodes run on a local
process pool (``spawn``; each worker imports MuJoCo and makes its own renderer if it renders) or, with an
address, on Ray (``ray.util.multiprocessing.Pool``, which mirrors :class:`multiprocessing.pool.Pool`): one
code path, the same rows.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import multiprocessing as mp
import os
import time
import tomllib
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.ledger import Ledger, LedgerRow
from iaco_dwa.errors import IacoDwaError, ScenarioError

__all__ = [
    "EpisodeSpec",
    "SweepConfig",
    "SweepStats",
    "load_sweep",
    "make_pool",
    "pending",
    "run_spec",
    "run_sweep",
    "scenario_digest",
    "summary_rows",
    "validate_sweep",
]

#: Metrics of :meth:`sim.episode.EpisodeResult.summary` that depend on the machine, not the episode.
_NONDETERMINISTIC = ("wall_time_s", "real_time_factor", "log", "video")


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode of a sweep.

    Attributes:
        sweep: The sweep's name.
        scenario: Scenario name, ``barn:ID`` or an absolute scenario file path.
        planner: The planner as the registry resolves it (:mod:`sim.planners`); its ledger rows carry the
            agent's own name.
        seed: Episode seed.
        params: Overrides ``(("group.field", value), ...)``, sorted by key.
        time_limit: Replaces the scenario's time limit [s] (None: keep it).
        profile: The robot profile (None: the scenario's); part of the hash only when given.
    """

    sweep: str
    scenario: str
    planner: str
    seed: int
    params: tuple[tuple[str, Any], ...] = ()
    time_limit: float | None = None
    profile: str | None = None
    scenario_digest: str = ""

    def params_json(self) -> str:
        return json.dumps(dict(self.params), sort_keys=True, separators=(",", ":"))

    def settings_json(self) -> str:
        """What else makes the episode besides scenario, planner, seed and overrides (the ledger's
        ``settings``): the digest of the scenario's content, the time limit and the robot profile."""
        return json.dumps({"scenario_digest": self.scenario_digest, "time_limit": self.time_limit,
                           "profile": self.profile}, sort_keys=True, separators=(",", ":"))  # fmt: skip

    @property
    def hash(self) -> str:
        """16 hex digits of SHA-256 over the canonical JSON of every field.

        With ``scenario_digest`` (always, from :func:`load_sweep`) the key follows the scenario's content,
        not its name: an edited scenario file, map or registered scenario is a new episode and runs again.
        """
        doc = {"sweep": self.sweep, "scenario": self.scenario, "planner": self.planner, "seed": self.seed,
               "params": dict(self.params), "time_limit": self.time_limit}  # fmt: skip
        if self.scenario_digest:
            doc["scenario_digest"] = self.scenario_digest
        if self.profile is not None:  # earlier ledgers' keys stay valid
            doc["profile"] = self.profile
        blob = json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


@dataclass(frozen=True)
class SweepConfig:
    """A parsed sweep file.

    Attributes:
        name: Sweep name.
        episodes: Every episode, in declaration order (scenario, planner, grid point, seed).
        log: Write an MCAP log per episode.
        video: Write an mp4 per episode.
        source: The file it came from.
    """

    name: str
    episodes: tuple[EpisodeSpec, ...]
    log: bool = False
    video: bool = False
    source: str = ""


_KEYS = frozenset(
    {"name", "scenarios", "planners", "seeds", "time_limit", "log", "video", "params", "grid", "profile"}
)


def _str_list(doc: Mapping[str, Any], key: str, where: str) -> list[str]:
    v = doc.get(key)
    if not isinstance(v, list) or not v or not all(isinstance(s, str) for s in v):
        raise ScenarioError(f"{where}: '{key}' must be a non-empty list of strings")
    return list(v)


def load_sweep(path: str | Path) -> SweepConfig:
    """Read a sweep file (format in the module docstring); every scenario and planner is checked up front.

    Raises:
        ScenarioError: naming the file and the key at fault.
    """
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8-sig"))
    except FileNotFoundError:
        raise ScenarioError(f"{p}: no such sweep file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(f"{p}: not a readable TOML sweep file ({e})") from None
    where = str(p)
    unknown = sorted(set(doc) - _KEYS)
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {', '.join(repr(k) for k in unknown)}")
    name = doc.get("name", p.stem)
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where}: 'name' must be a non-empty string")
    scenarios = []
    for s in _str_list(doc, "scenarios", where):
        if s.endswith(".toml"):
            f = (p.parent / s).resolve()
            if not f.is_file():
                raise ScenarioError(f"{where}: scenario file {s!r} not found")
            s = str(f)
        scenarios.append(s)
    planners = _planners(_str_list(doc, "planners", where), p.parent, where)
    seeds_raw = doc.get("seeds", [0])
    if isinstance(seeds_raw, int) and not isinstance(seeds_raw, bool) and seeds_raw >= 1:
        seeds = list(range(seeds_raw))
    elif (
        isinstance(seeds_raw, list)
        and seeds_raw
        and all(isinstance(v, int) and not isinstance(v, bool) for v in seeds_raw)
    ):
        seeds = list(seeds_raw)
    else:
        raise ScenarioError(f"{where}: 'seeds' must be a count >= 1 or a list of whole numbers")
    if any(v < 0 for v in seeds):
        raise ScenarioError(f"{where}: 'seeds' must be whole numbers >= 0, got {min(seeds)}")
    tl = doc.get("time_limit")
    if tl is not None and (isinstance(tl, bool) or not isinstance(tl, int | float) or not tl > 0):
        raise ScenarioError(f"{where}: 'time_limit' must be a positive number of seconds")
    profile = doc.get("profile")
    if profile is not None:
        from sim.profiles import get_profile

        if not isinstance(profile, str):
            raise ScenarioError(f"{where}: 'profile' must be a profile name or a .toml file")
        if profile.endswith(".toml"):
            profile = str((p.parent / profile).resolve())
        try:
            get_profile(profile)
        except ScenarioError as e:
            raise ScenarioError(f"{where}: {e}") from None
    fixed = doc.get("params", {})
    grid = doc.get("grid", {})
    for key, table in (("params", fixed), ("grid", grid)):
        if not isinstance(table, dict) or not all(isinstance(k, str) and "." in k for k in table):
            raise ScenarioError(f'{where}: [{key}] must be a table of "group.field" = value')
    for k, vals in grid.items():
        if not isinstance(vals, list) or not vals:
            raise ScenarioError(f"{where}: [grid] {k!r} must be a non-empty list of values")
        if k in fixed:
            raise ScenarioError(f"{where}: {k!r} is both in [params] and in [grid]")
    digests = {s: scenario_digest(_scenario(s)) for s in scenarios}  # fail before anything runs
    _check_planner_params(planners, fixed, grid, where)
    gkeys = sorted(grid)
    points = [dict(zip(gkeys, combo, strict=True)) for combo in itertools.product(*(grid[k] for k in gkeys))]
    episodes = tuple(
        EpisodeSpec(
            name,
            s,
            pl,
            int(seed),
            tuple(sorted({**fixed, **pt}.items())),
            None if tl is None else float(tl),
            profile,
            digests[s],
        )
        for s in scenarios
        for pl in planners
        for pt in points
        for seed in seeds
    )
    for flag in ("log", "video"):
        if not isinstance(doc.get(flag, False), bool):
            raise ScenarioError(f"{where}: '{flag}' must be true or false")
    config = SweepConfig(name, episodes, bool(doc.get("log", False)), bool(doc.get("video", False)), where)
    validate_sweep(config)
    return config


def scenario_digest(sc: Any) -> str:
    """16 hex digits of SHA-256 over what a scenario drives: the map's cells, size and place, the start, the
    goal, every field and override (not its name, description or file path)."""
    g = sc.grid
    doc = {
        "cells": hashlib.sha256(np.ascontiguousarray(g.occupancy, dtype=np.uint8).tobytes()).hexdigest(),
        "shape": list(g.occupancy.shape), "resolution": g.resolution, "origin": list(g.origin),
        "start": list(sc.start), "goal": list(sc.goal), "goal_tolerance": sc.goal_tolerance,
        "time_limit": sc.time_limit, "planner": sc.planner, "seed": sc.seed, "params": dict(sc.params),
        "walls": sc.walls, "obstacle_height": sc.obstacle_height, "ground_truth": sc.ground_truth,
        "mapping": sc.mapping,
    }  # fmt: skip
    blob = json.dumps(doc, sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def validate_sweep(config: SweepConfig) -> None:
    """Check every episode's configuration before the first one runs: every parameter value of every grid
    point (the parameter sets, faults, moving obstacles, the agent), and a GL backend if video is asked.

    Raises:
        IacoDwaError: the first fault as one line, naming the sweep file and the episode's overrides.
    """
    from sim.agents import make_agent
    from sim.episode import _configs, scenario_hooks

    where = config.source or config.name
    scenarios: dict[str, Any] = {}
    checked: set[tuple[str, str, str, float | None]] = set()
    for e in config.episodes:
        key = (e.scenario, e.planner, e.params_json(), e.time_limit)
        if key in checked:
            continue
        checked.add(key)
        try:
            if e.scenario not in scenarios:
                scenarios[e.scenario] = _scenario(e.scenario)
            sc = _with_spec(scenarios[e.scenario], e)
            cfg = _configs(sc)[0]
            scenario_hooks(sc)
            make_agent(e.planner, cfg)
        except IacoDwaError as err:
            raise ScenarioError(f"{where}: {e.scenario} with {e.params_json()}: {err}") from None
        except (TypeError, ValueError) as err:  # a value of the wrong shape that the checks let through
            raise ScenarioError(f"{where}: {e.scenario} with {e.params_json()}: {err}") from None
    if config.video:
        from sim.render import probe_gl

        status = probe_gl()
        if not status.available:
            raise ScenarioError(f"{where}: video = true, but {status.reason}")


def _with_spec(sc: Any, spec: EpisodeSpec) -> Any:
    """The scenario with the episode's overrides and time limit."""
    changes: dict[str, Any] = {"params": {**dict(sc.params), **dict(spec.params)}}
    if spec.time_limit is not None:
        changes["time_limit"] = spec.time_limit
    if spec.profile is not None:
        changes["profile"] = spec.profile
    return sc.with_(**changes)


def _planners(specs: list[str], base: Path, where: str) -> list[str]:
    """The sweep's planners, each resolved now (``file.py:Name`` paths made absolute from ``base``)."""
    from sim.planners import resolve_planner, resolve_spec_path

    out = []
    for spec in specs:
        spec = resolve_spec_path(spec, base)
        try:
            resolve_planner(spec)
        except ScenarioError as e:
            raise ScenarioError(f"{where}: {e}") from None
        out.append(spec)
    return out


def _check_planner_params(
    planners: list[str], fixed: Mapping[str, Any], grid: Mapping[str, Any], where: str
) -> None:
    """Every ``planner.*`` value of ``[params]`` and ``[grid]`` against every planner's ``Params``."""
    from sim.planners import resolve_planner

    own = {k[8:]: [v] for k, v in fixed.items() if k.startswith("planner.")}
    own.update({k[8:]: list(v) for k, v in grid.items() if k.startswith("planner.")})
    for spec in planners:
        entry = resolve_planner(spec)
        for key, values in own.items():
            for v in values:
                entry.params({key: v}, where)


def _scenario(name: str) -> Any:
    from sim.scenarios import get_scenario

    return get_scenario(name)  # registered names, barn:ID and scenario files


def run_spec(job: tuple[EpisodeSpec, str | None, str | None]) -> dict[str, Any]:
    """Run one episode and return its ledger row (a plain dict, so it crosses process boundaries).

    Never raises for a failing episode: an exception becomes a ``failed`` row with its message.
    """
    spec, log, video = job
    row: dict[str, Any] = {"hash": spec.hash, "sweep": spec.sweep, "scenario": spec.scenario,
                           "planner": spec.planner, "seed": spec.seed, "params": spec.params_json(),
                           "settings": spec.settings_json()}  # fmt: skip
    t0 = time.perf_counter()
    try:
        from sim.episode import run_episode

        base = _scenario(spec.scenario)
        if spec.scenario_digest and scenario_digest(base) != spec.scenario_digest:
            raise ScenarioError(f"{spec.scenario}: the scenario changed since the sweep was loaded")
        sc = _with_spec(base, spec)
        r = run_episode(sc, planner=spec.planner, seed=spec.seed, log=log, video=video)
        row["planner"] = r.planner  # the agent's own name (spec.planner may be a file.py:Name spec)
        summary = r.summary()
        metrics = {k: v for k, v in summary.items() if k not in _NONDETERMINISTIC}
        row.update(status="done", outcome=r.outcome, metrics=json.dumps(metrics, sort_keys=True),
                   mcap=r.log_path, video=r.video_path, wall_s=r.wall_time)  # fmt: skip
    except Exception as e:  # a failed episode is a row, not the end of the sweep
        row.update(status="failed", error=f"{type(e).__name__}: {e}", wall_s=time.perf_counter() - t0)
    return row


def pending(config: SweepConfig, ledger: Ledger) -> list[EpisodeSpec]:
    """The episodes of ``config`` that the ledger has no ``done`` row for (duplicates dropped)."""
    done = ledger.done_hashes()
    seen: set[str] = set()
    out = []
    for e in config.episodes:
        h = e.hash
        if h not in done and h not in seen:
            seen.add(h)
            out.append(e)
    return out


def make_pool(workers: int, ray_address: str | None = None) -> Any:
    """A pool with ``imap_unordered``: a spawned local :class:`multiprocessing.pool.Pool`, or Ray's.

    Args:
        workers: Processes (local) or Ray actors.
        ray_address: Ray cluster address (``auto``, ``ray://host:port``, ...) or ``local`` for a fresh local
            Ray with ``workers`` CPUs; a Ray already initialised in this process is used as it is.

    Raises:
        IacoDwaError: if Ray is asked for but not installed (install the ``ray`` extra).
    """
    if ray_address is None:
        return mp.get_context("spawn").Pool(workers)
    try:
        import ray
        from ray.util.multiprocessing import Pool as RayPool
    except ImportError:
        raise IacoDwaError("--ray needs Ray: pip install 'iaco-dwa[ray]'") from None
    if not ray.is_initialized():
        if ray_address == "local":
            # address="local": always a new local cluster, never one that RAY_ADDRESS (left by an earlier
            # connection in this process) points at
            ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=ray_address, log_to_driver=False)
    return RayPool(processes=workers)


@dataclass(frozen=True)
class SweepStats:
    """What a call of :func:`run_sweep` did.

    Attributes:
        total: Episodes in the sweep.
        skipped: Already ``done`` in the ledger before this call.
        done: Finished now with an outcome.
        failed: Raised now (recorded as ``failed``).
        wall_s: Wall-clock time of the call [s].
        held: Pending, but claimed by another sweep running on the same ledger (left to it).
        errors: The distinct errors of the failed episodes with their counts, most frequent first.
    """

    total: int
    skipped: int
    done: int
    failed: int
    wall_s: float
    held: int = 0
    errors: tuple[tuple[str, int], ...] = ()


def run_sweep(
    config: SweepConfig,
    ledger_path: str | Path,
    workers: int = 1,
    ray_address: str | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> SweepStats:
    """Run every episode of ``config`` that the ledger does not hold as ``done``; record each as it ends.

    ``workers == 1`` without Ray runs in this process, one episode after the other. MCAP logs and videos (if
    the sweep asks) go to ``<ledger stem>_files/<hash>.mcap|.mp4`` beside the ledger.
    """
    if workers < 1:
        raise IacoDwaError(f"--workers must be >= 1, got {workers}")
    t0 = time.perf_counter()
    lp = Path(ledger_path)
    files = lp.with_name(lp.stem + "_files")
    errors: Counter[str] = Counter()
    with Ledger(lp) as ledger:
        todo = pending(config, ledger)
        skipped = len({e.hash for e in config.episodes}) - len(todo)
        mine = set(ledger.claim([e.hash for e in todo]))  # another sweep on this ledger keeps the rest
        held = len(todo) - len(mine)
        todo = [e for e in todo if e.hash in mine]
        if config.log or config.video:
            files.mkdir(parents=True, exist_ok=True)
        jobs = [
            (e, str(files / f"{e.hash}.mcap") if config.log else None,
             str(files / f"{e.hash}.mp4") if config.video else None)
            for e in todo
        ]  # fmt: skip
        n_done = n_failed = 0

        def take(rows: Iterator[dict[str, Any]]) -> None:
            nonlocal n_done, n_failed
            for row in rows:
                ledger.record(row)
                n_done += row["status"] == "done"
                n_failed += row["status"] == "failed"
                if row["status"] == "failed":
                    errors[str(row.get("error", "")).splitlines()[0] if row.get("error") else "?"] += 1
                if on_row is not None:
                    on_row(row)

        try:
            if not jobs:
                pass
            elif workers == 1 and ray_address is None:
                take(run_spec(j) for j in jobs)
            else:
                pool = make_pool(workers, ray_address)
                try:
                    take(pool.imap_unordered(run_spec, jobs))
                finally:
                    pool.terminate()
                    pool.join()
        finally:
            ledger.release()
    return SweepStats(len(config.episodes), skipped, n_done, n_failed, time.perf_counter() - t0, held,
                      tuple(errors.most_common()))  # fmt: skip


def ray_address_from(arg: str | None) -> str | None:
    """``--ray ADDRESS`` wins, else ``$RAY_ADDRESS``, else None (the local pool)."""
    return arg or os.environ.get("RAY_ADDRESS") or None


# ---------------------------------------------------------------------- summary
def summary_rows(rows: Sequence[LedgerRow]) -> list[dict[str, object]]:
    """Grouped by scenario, planner and parameter overrides: episodes, failed, success rate, mean time and
    driven length of the reached episodes, collisions."""
    groups: dict[tuple[str, str, str, str, str], list[LedgerRow]] = {}
    for r in rows:
        groups.setdefault((r.scenario, r.planner, r.params, r.sweep, r.settings or ""), []).append(r)
    out: list[dict[str, object]] = []
    for (scen, planner, params, sweep, settings), rs in sorted(groups.items()):
        done = [r for r in rs if r.status == "done"]
        reached = [r.metrics_dict for r in done if r.outcome == "reached"]
        out.append(
            {
                "scenario": Path(scen).stem if scen.endswith(".toml") else scen,
                "planner": planner,
                "params": "" if params == "{}" else params,
                "settings": _settings_label(sweep, settings),
                "episodes": len(rs),
                "failed": len(rs) - len(done),
                "success": len(reached) / len(done) if done else math.nan,
                "collision": sum(r.outcome == "collision" for r in done) / len(done) if done else math.nan,
                "mean_time_s": _mean([m["time_s"] for m in reached]),
                "mean_length_m": _mean([m["path_length_m"] for m in reached]),
            }
        )
    return out


def _settings_label(sweep: str, settings: str) -> str:
    """The sweep, the scenario's content digest (first 8 digits) and the time limit of a summary group."""
    try:
        doc = json.loads(settings) if settings else {}
    except ValueError:
        doc = {}
    parts = [sweep]
    if doc.get("scenario_digest"):
        parts.append(f"scenario {str(doc['scenario_digest'])[:8]}")
    if doc.get("time_limit") is not None:
        parts.append(f"limit {doc['time_limit']:g} s")
    return ", ".join(parts)


def _mean(v: Sequence[float]) -> float:
    return float(sum(v) / len(v)) if v else math.nan


def summary_figure(summary: Sequence[Mapping[str, object]]) -> Any:
    """Bars of success rate and mean time per group."""
    import matplotlib.pyplot as plt

    labels = [
        f"{s['scenario']}\n{s['planner']}" + (f"\n{s['params']}" if s["params"] else "") for s in summary
    ]
    fig, (a, b) = plt.subplots(2, 1, figsize=(max(6.0, 1.2 * len(labels)), 7.0), sharex=True)
    x = range(len(labels))
    a.bar(x, [float(s["success"]) for s in summary], color="tab:green")  # type: ignore[arg-type]
    a.set_ylabel("success rate")
    a.set_ylim(0, 1.05)
    b.bar(x, [float(s["mean_time_s"]) for s in summary], color="tab:blue")  # type: ignore[arg-type]
    b.set_ylabel("mean time of successes [s]")
    b.set_xticks(list(x), labels, fontsize=7, rotation=30, ha="right")
    fig.tight_layout()
    return fig
