"""The work a plan will do, estimated before it starts, and the limits beyond which it is a user error.

Each field of a parameter set has its own range (:mod:`iaco_dwa.limits`); these limits bound what fields do
together: the dynamic window's candidates times its rollout steps, the ant colony's buffers (ants x map
cells). A value past one is a :class:`~iaco_dwa.errors.ParameterError` naming the fields, raised when the
parameters (or the plan) are set up, before any of the work is done. ``docs/parameters.md`` lists them.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from iaco_dwa.errors import ParameterError

if TYPE_CHECKING:
    from iaco_dwa.colony.params import ACOParams
    from iaco_dwa.dwa.params import DWAParams

__all__ = [
    "COLONY_BYTES",
    "COLONY_WALKS",
    "DWA_POINTS",
    "MAP_FILE_BYTES",
    "WORK_LIMITS",
    "check_colony_work",
    "check_dwa_work",
    "colony_bytes",
    "dwa_points",
]

#: Trajectory points of one DWA decision (candidates x rollout steps, and candidates x steps of the check
#: against moving obstacles). One decision costs about 1.5 us a point (measured: 0.9 M points 1.3 s, 4.5 M
#: 6.2 s on this project's 2-core machine), so 250,000 points are about 0.4 s a control tick, 4x slower than
#: real time at 10 Hz; the defaults use 5,550 (5 x 37 candidates x 30 steps).
DWA_POINTS = 250_000
#: Bytes of the ant colony's per-ant buffers (two int64 paths and a visited flag per ant and free cell: 17
#: bytes): 4 GiB, a quarter of a 16 GB machine, leaves room for MuJoCo and a second sweep worker. The
#: defaults on a 1000 x 1000 map need 0.85 GB.
COLONY_BYTES = 4 * 2**30
#: Ant walks of one colony run (ants x iterations): one million, 200x the paper's 50 x 100; a walk costs at
#: least one step per cell of its path (and each iteration a pheromone update of the whole map), so a run at
#: the limit is long even on a 20 x 20 map.
COLONY_WALKS = 1_000_000
#: Bytes read from a map file: 64 MiB, 60x the largest MovingAI map of the benchmarks (1024 x 1024 cells as
#: text is about 1 MB); a larger "map" (``/dev/zero``, a disk image) is refused instead of read into memory.
MAP_FILE_BYTES = 64 * 2**20

#: ``(name, limit, unit, what it bounds)`` for the docs.
WORK_LIMITS: tuple[tuple[str, float, str, str], ...] = (
    ("DWA_POINTS", DWA_POINTS, "trajectory points", "candidates x rollout steps of one DWA decision"),
    ("COLONY_BYTES", COLONY_BYTES, "bytes", "17 bytes x ants x free map cells (aco.n_ants)"),
    ("COLONY_WALKS", COLONY_WALKS, "walks", "aco.n_ants x aco.n_iterations"),
    ("MAP_FILE_BYTES", MAP_FILE_BYTES, "bytes", "bytes read from a map file"),
)


def _samples_bound(span: float, res: float) -> int:
    """The most samples :func:`iaco_dwa.dwa.trajectories._samples` can give on a range of ``span``."""
    return int(math.floor(span / res + 1e-9)) + 2


def dwa_points(p: DWAParams) -> int:
    """An upper bound on the trajectory points of one decision with ``p``: the largest window's candidates
    (the window spans at most ``2 a dt`` within the limits, sampled at the resolution) times the rollout
    steps, or times the steps of the moving-obstacle check (``(horizon + moving_rest) / moving_step``) if
    that is more. Braking paths add one candidate per speed row at most and are counted as one more column.
    """
    nv = _samples_bound(min(p.v_max - p.v_min, 2.0 * p.accel_v * p.dt), p.v_resolution)
    nw = _samples_bound(min(2.0 * p.w_max, 2.0 * p.accel_w * p.dt), p.w_resolution) + 1
    moving_steps = math.ceil((p.steps * p.dt + p.moving_rest) / p.moving_step)
    return nv * nw * max(p.steps, moving_steps)


def check_dwa_work(p: DWAParams) -> None:
    """Raise :class:`ParameterError` if one decision with ``p`` would exceed :data:`DWA_POINTS`."""
    n = dwa_points(p)
    if n > DWA_POINTS:
        raise ParameterError(
            f"DWAParams: one DWA decision would roll out {n:,} trajectory points (limit {DWA_POINTS:,}, about "
            f"0.4 s a tick): raise dwa.v_resolution, dwa.w_resolution, dwa.dt or dwa.moving_step, or shorten "
            f"dwa.horizon (now {p.horizon:g} s, dt {p.dt:g} s, resolutions {p.v_resolution:g} m/s and "
            f"{p.w_resolution:g} rad/s)"
        )


def colony_bytes(n_ants: int, cells: int) -> int:
    """Bytes of the colony's per-ant buffers for ``n_ants`` ants on a graph of ``cells`` nodes."""
    return 17 * int(n_ants) * int(cells)


def check_colony_work(p: ACOParams, cells: int) -> None:
    """Raise :class:`ParameterError` if a colony run with ``p`` on ``cells`` free cells would exceed
    :data:`COLONY_WALKS` or :data:`COLONY_BYTES`."""
    walks = p.n_ants * p.n_iterations
    if walks > COLONY_WALKS:
        raise ParameterError(
            f"ACOParams: aco.n_ants x aco.n_iterations = {p.n_ants:,} x {p.n_iterations:,} = {walks:,} ant walks "
            f"(limit {COLONY_WALKS:,})"
        )
    need = colony_bytes(p.n_ants, cells)
    if need > COLONY_BYTES:
        raise ParameterError(
            f"ACOParams: {p.n_ants:,} ants (aco.n_ants) on {cells:,} free cells need {need / 2**30:.1f} GiB of "
            f"ant buffers (limit {COLONY_BYTES / 2**30:.0f} GiB): use fewer ants or a coarser map"
        )
