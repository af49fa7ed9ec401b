"""Escape oracle: could ANY command sequence within the robot's limits have avoided a moving obstacle, given
the obstacles' TRUE future motion? A tool for telling an avoidable collision from an unavoidable one (issue 19:
"collisions in which the robot was closing in: none we can avoid").

From the robot's state ``(x, y, yaw, v, w)`` at ``t0`` the search holds an acceleration pair
``(dv/dt, dw/dt)`` from a grid (``accel_steps`` x ``turn_steps`` values in ``[-accel_v, accel_v]`` x
``[-accel_w, accel_w]``) for each ``dt`` and integrates the unicycle in ``substeps`` (speeds clipped to
``[v_min, v_max]`` and ``[-w_max, w_max]``), checking the robot's disc against every obstacle's disc (and the
grid's obstacles) at every substep. States are merged on a fine grid (``cell``) after each ``dt``, breadth
first, for ``horizon`` seconds; a state that lives through it must then brake to a stop (at ``accel_v``,
``accel_w``, on its circle) and stand clear for ``rest`` more seconds.

The robot here obeys its limits exactly and at once (the simulated QBot follows its set-points through its
motors, later): the oracle is optimistic about the robot, so "no escape" is a strong claim, "an escape" a weak
one. Merging states is the one approximation on the other side; ``exhaustive`` says whether the search also
had to drop states beyond ``max_states`` (then "no escape" is not shown).

CLI: ``python -m experiments.escape dynabarn:24@0.7 37.1 -- -2.89,0.14,177.0,0.44,0.18`` (yaw in degrees;
``--`` before a state that starts with a minus sign). ``--margin M`` asks for a way out that keeps ``M`` metres
from every obstacle (the robot's disc grown by ``M``): how much room the way out leaves. An escape that exists only
with a margin below the robot's prediction error is one no planner could have relied on; one that keeps several
centimetres is not luck (issue 19: DynaBARN world 54 keeps 5 cm from 22.5 s).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from iaco_dwa.grid import GridMap

__all__ = ["Escape", "EscapeLimits", "describe", "escape_exists", "main"]


@dataclass(frozen=True)
class EscapeLimits:
    """The robot's limits for the search (default: the QBot 2e's real ones, :data:`sim.dynabarn.QBOT_LIMITS`,
    and the default profile's reversing at 0.2 m/s; the body's radius 0.175 m)."""

    v_max: float = 0.7  # [m/s]
    v_min: float = -0.2  # [m/s]
    accel_v: float = 0.5  # [m/s^2]
    w_max: float = math.pi  # [rad/s]
    accel_w: float = 3.5  # [rad/s^2]
    radius: float = 0.175  # [m]


@dataclass(frozen=True)
class Escape:
    """The oracle's answer.

    Attributes:
        escaped: Some sequence lives through ``horizon`` and then stops and stands clear for ``rest``.
        survived_s: How long the longest-living sequences lived [s] (``horizon`` when some lived through it).
        survivors: Merged states alive at the end (0 when none).
        exhaustive: No state had to be dropped for ``max_states`` (a False ``escaped`` is then shown).
        first: ``(dv/dt, dw/dt)`` of the first ``dt`` of a surviving sequence, or None.
    """

    escaped: bool
    survived_s: float
    survivors: int
    exhaustive: bool
    first: tuple[float, float] | None = None


def escape_exists(
    positions: Callable[[float], np.ndarray],
    radii: np.ndarray,
    t0: float,
    state: tuple[float, float, float, float, float],
    limits: EscapeLimits = EscapeLimits(),
    grid: GridMap | None = None,
    horizon: float = 3.0,
    rest: float = 3.0,
    dt: float = 0.1,
    substeps: int = 4,
    accel_steps: int = 3,
    turn_steps: int = 5,
    cell: tuple[float, float, float, float, float] = (0.03, 0.03, 0.06, 0.05, 0.3),
    max_states: int = 200_000,
) -> Escape:
    """Search for a sequence that avoids every obstacle (see the module's docstring).

    Args:
        positions: ``positions(t)`` -> ``(K, 2)`` the obstacles' true centres at time ``t`` [s], world [m].
        radii: ``(K,)`` their radii [m].
        t0: Start time [s].
        state: The robot's ``(x, y, yaw, v, w)`` at ``t0`` [m, m, rad, m/s, rad/s].
        limits: The robot's limits.
        grid: Still obstacles (None: none); a robot disc touching an occupied or off-grid cell collides.
        horizon, rest: Seconds of free driving, then of braking and standing [s].
        dt, substeps: Hold time of one acceleration pair [s] and the integration / check steps in it.
        accel_steps, turn_steps: Values of dv/dt and dw/dt in the grid (odd: 0 is one of them).
        cell: Merge cell of (x, y, yaw, v, w).
        max_states: At most this many states are kept after a step (beyond: an even sample; not exhaustive).
    """
    lim = limits
    radii = np.asarray(radii, dtype=float).reshape(-1)
    h = dt / substeps
    steps = max(1, round(horizon / dt))
    n_rest = max(0, round(rest / h))
    times = t0 + h * np.arange(steps * substeps + n_rest + 1)
    obs = np.stack([np.asarray(positions(float(t)), dtype=float).reshape(-1, 2) for t in times])  # (T, K, 2)
    blocked = None if grid is None else grid.inflate(lim.radius).occupancy

    def clear(s: np.ndarray, k: int) -> np.ndarray:
        p = obs[k]
        d = np.hypot(s[:, None, 0] - p[None, :, 0], s[:, None, 1] - p[None, :, 1]) - radii[None] - lim.radius
        ok = (d > 0).all(axis=1) if len(radii) else np.ones(len(s), dtype=bool)
        if grid is not None and blocked is not None:
            c = grid.world_to_cell(s[:, :2]).reshape(-1, 2)
            hh, ww = blocked.shape
            inside = (c[:, 0] >= 0) & (c[:, 0] < hh) & (c[:, 1] >= 0) & (c[:, 1] < ww)
            free = np.zeros(len(s), dtype=bool)
            free[inside] = ~blocked[c[inside, 0], c[inside, 1]]
            ok &= free
        return ok

    acc = np.array([(a, b) for a in np.linspace(-lim.accel_v, lim.accel_v, accel_steps)
                    for b in np.linspace(-lim.accel_w, lim.accel_w, turn_steps)])  # fmt: skip
    states = np.array([[*state, math.nan, math.nan]], dtype=float)  # x, y, yaw, v, w, first dv, first dw
    exhaustive = True
    scale = np.asarray(cell, dtype=float)
    for k in range(steps):
        s = np.repeat(states, len(acc), axis=0)
        a = np.tile(acc, (len(states), 1))
        if k == 0:
            s[:, 5:7] = a
        ok = np.ones(len(s), dtype=bool)
        for j in range(substeps):
            s[:, 3] = np.clip(s[:, 3] + a[:, 0] * h, lim.v_min, lim.v_max)
            s[:, 4] = np.clip(s[:, 4] + a[:, 1] * h, -lim.w_max, lim.w_max)
            s[:, 2] += s[:, 4] * h
            s[:, 0] += s[:, 3] * np.cos(s[:, 2]) * h
            s[:, 1] += s[:, 3] * np.sin(s[:, 2]) * h
            ok &= clear(s, k * substeps + j + 1)
        s = s[ok]
        if not len(s):
            return Escape(False, k * dt, 0, exhaustive)
        _, idx = np.unique(np.round(s[:, :5] / scale).astype(np.int64), axis=0, return_index=True)
        states = s[np.sort(idx)]
        if len(states) > max_states:
            exhaustive = False
            states = states[np.linspace(0, len(states) - 1, max_states).astype(int)]
    s = states.copy()
    ok = np.ones(len(s), dtype=bool)
    for j in range(n_rest):  # brake to a stop on the circle, then stand
        s[:, 3] = np.sign(s[:, 3]) * np.maximum(np.abs(s[:, 3]) - lim.accel_v * h, 0.0)
        s[:, 4] = np.sign(s[:, 4]) * np.maximum(np.abs(s[:, 4]) - lim.accel_w * h, 0.0)
        s[:, 2] += s[:, 4] * h
        s[:, 0] += s[:, 3] * np.cos(s[:, 2]) * h
        s[:, 1] += s[:, 3] * np.sin(s[:, 2]) * h
        ok &= clear(s, steps * substeps + j + 1)
    alive = int(ok.sum())
    first = (float(s[ok][0, 5]), float(s[ok][0, 6])) if alive else None
    return Escape(alive > 0, steps * dt, alive, exhaustive, first)


def dynabarn_escape(wid: int, time_scale: float, t0: float, state: tuple[float, float, float, float, float],
                    **kw: object) -> Escape:  # fmt: skip
    """:func:`escape_exists` in DynaBARN world ``wid`` (obstacles at ``time_scale`` x speed, the arena's walls)."""
    from iaco_dwa.benchmarks import load_dynabarn
    from sim.dynabarn import dynabarn_scenario
    from sim.moving import MovingParams, positions_at

    world = {w.id: w for w in load_dynabarn()}[wid]
    sc = dynabarn_scenario(world, time_scale=time_scale)
    mp = MovingParams(keyframed=sc.params["moving.keyframed"])
    return escape_exists(lambda t: positions_at(mp, t), mp.radii, t0, state, grid=sc.grid, **kw)  # type: ignore[arg-type]


#: The longest search the command line runs [s]: the DWA looks 3 s ahead; 10 s of breadth-first search already
#: needs ``max_states`` to cap it.
MAX_HORIZON = 10.0
#: The latest start time [s]: a DynaBARN trial lasts 100 s, a slowed world 100 s too (on its own clock).
MAX_T0 = 1000.0
#: The largest margin [m] the command line takes: a cylinder's diameter; beyond it the question is another one.
MAX_MARGIN = 1.0


def _parse(a: argparse.Namespace) -> tuple[int, float, tuple[float, float, float, float, float]]:
    """The world id, the time scale and the state ``(x, y, yaw rad, v, w)``; ValueError with the reason."""
    from iaco_dwa.benchmarks import load_dynabarn

    kind, sep, body = a.world.partition(":")
    wid, _, scale = body.partition("@")
    if kind != "dynabarn" or not sep or not wid.isdigit():
        raise ValueError(f"world must be dynabarn:ID or dynabarn:ID@SCALE, got {a.world!r}")
    ids = sorted(w.id for w in load_dynabarn())
    if int(wid) not in ids:
        raise ValueError(f"no DynaBARN world {wid} (the worlds are {ids[0]}..{ids[-1]}: {len(ids)} in all)")
    ts = float(scale) if scale else 1.0
    if not (math.isfinite(ts) and 0.0 < ts <= 10.0):
        raise ValueError(f"time scale must lie in (0, 10], got {scale}")
    if not (math.isfinite(a.t0) and 0.0 <= a.t0 <= MAX_T0):
        raise ValueError(f"t0 must lie in [0, {MAX_T0:g}] s, got {a.t0}")
    if not (math.isfinite(a.horizon) and 0.0 < a.horizon <= MAX_HORIZON):
        raise ValueError(f"--horizon must lie in (0, {MAX_HORIZON:g}] s, got {a.horizon}")
    if not (math.isfinite(a.margin) and 0.0 <= a.margin <= MAX_MARGIN):
        raise ValueError(f"--margin must lie in [0, {MAX_MARGIN:g}] m, got {a.margin}")
    parts = a.state.split(",")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != 5 or not all(math.isfinite(p) for p in vals):
        raise ValueError(f"state must be five finite numbers x,y,yaw_deg,v,w, got {a.state!r}")
    x, y, yaw, v, w = vals
    return int(wid), ts, (x, y, math.radians(yaw), v, w)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.escape", description=__doc__.split("\n\n")[0])
    ap.add_argument("world", help="dynabarn:ID or dynabarn:ID@SCALE")
    ap.add_argument("t0", type=float, help=f"start time [s], 0..{MAX_T0:g}")
    ap.add_argument("state", help="x,y,yaw_deg,v,w of the robot at t0 (m, m, deg, m/s, rad/s)")
    ap.add_argument(
        "--horizon", type=float, default=3.0, help=f"search horizon [s], up to {MAX_HORIZON:g} (default 3)"
    )
    ap.add_argument(
        "--margin", type=float, default=0.0,
        help=f"clearance the way out must keep from every obstacle [m], 0..{MAX_MARGIN:g} (default 0: touching only)",
    )  # fmt: skip
    a = ap.parse_args(argv)
    try:
        wid, ts, state = _parse(a)
    except ValueError as e:
        print(f"escape: error: {e}", file=sys.stderr)
        return 2
    limits = EscapeLimits(radius=EscapeLimits().radius + a.margin)
    print(describe(dynabarn_escape(wid, ts, a.t0, state, limits=limits, horizon=a.horizon), a.t0))
    return 0


def describe(r: Escape, t0: float) -> str:
    """One line for a person: the answer, how sure it is, and the way out's first action."""
    if r.escaped:
        dv, dw = r.first if r.first is not None else (math.nan, math.nan)
        return (f"escape from {t0:g} s: a way out exists (first 0.1 s: dv/dt {dv:+g} m/s^2, dw/dt {dw:+g} rad/s^2; "
                f"{r.survivors} states alive)")  # fmt: skip
    if not r.exhaustive:
        return f"no escape found from {t0:g} s, but not shown: the search dropped states (max_states)"
    return f"no escape from {t0:g} s: every sequence meets an obstacle within {r.survived_s:g} s (exhaustive search)"


if __name__ == "__main__":
    raise SystemExit(main())
