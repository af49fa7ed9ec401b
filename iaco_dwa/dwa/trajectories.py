"""Trajectory generation of the DWA (paper section 3.2): the dynamic window, the candidate set with the
angular correction of Eq (10), the exact constant-``(v, w)`` arcs of the unicycle, and the braking and
back-off paths used with moving obstacles (not part of the paper).

Plain functions on arrays; :mod:`iaco_dwa.dwa.generators` wraps them as the planner's trajectory generators.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA, arc_geometry, arcs
from iaco_dwa.dwa.params import DWAParams, RobotState

__all__ = ["BrakingPaths", "braking_candidates", "candidates", "dynamic_window", "rollout"]

_STRAIGHT = 1e-6  # [rad/s] below this |w| a path is a segment (3 s at 0.5 m/s: < 1 um off the arc)


def dynamic_window(state: RobotState, params: DWAParams) -> tuple[float, float, float, float]:
    """The dynamic window ``(v_lo, v_hi, w_lo, w_hi)`` [m/s, rad/s].

    Velocities reachable within one period ``dt`` under ``accel_v``/``accel_w``, intersected with
    ``[v_min, v_max]`` x ``[-w_max, w_max]``. A current velocity outside the limits gives the nearest limit.
    """
    p = params
    v_lo = max(p.v_min, state.v - p.accel_v * p.dt)
    v_hi = min(p.v_max, state.v + p.accel_v * p.dt)
    w_lo = max(-p.w_max, state.w - p.accel_w * p.dt)
    w_hi = min(p.w_max, state.w + p.accel_w * p.dt)
    if v_lo > v_hi:
        v_lo = v_hi = p.v_max if state.v > p.v_max else p.v_min
    if w_lo > w_hi:
        w_lo = w_hi = p.w_max if state.w > p.w_max else -p.w_max
    return v_lo, v_hi, w_lo, w_hi


def sample_counts(lo: float, hi: float, res: float) -> tuple[int, int]:
    """How many of :func:`_samples` lie on the grid ``lo + res k``, and how many in all (one more, ``hi``
    itself, when the grid misses it by more than 1e-9)."""
    n = int(math.floor((hi - lo) / res + 1e-9)) + 1
    return n, n + (1 if hi - (lo + res * (n - 1)) > 1e-9 else 0)


def _samples(lo: float, hi: float, res: float) -> np.ndarray:
    """``lo, lo + res, ...`` up to ``hi`` (and ``hi`` itself when the grid misses it by more than 1e-9)."""
    n, total = sample_counts(lo, hi, res)
    s = lo + res * np.arange(n)
    return np.append(s, hi) if total > n else s


def candidates(
    state: RobotState, params: DWAParams, angular_correction: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The candidate set ``(v, w)`` of the window, each ``(N,)``; with Eq (10) ``w`` is corrected.

    Eq (10): ``w' = (v / v_max) * w``, applied to every candidate before the rollout; ``w'`` is kept inside
    the window's angular range (the acceleration limit still holds for what is driven).
    """
    v_lo, v_hi, w_lo, w_hi = dynamic_window(state, params)
    vs = _samples(v_lo, v_hi, params.v_resolution)
    ws = _samples(w_lo, w_hi, params.w_resolution)
    v = np.repeat(vs, ws.size)
    w = np.repeat(ws[None, :], vs.size, axis=0).reshape(-1)  # np.tile(ws, vs.size), without its overhead
    if angular_correction:
        w = np.clip(np.abs(v) / params.v_max * w, w_lo, w_hi)
    return v, w


def rollout(state: RobotState, v: np.ndarray, w: np.ndarray, params: DWAParams) -> np.ndarray:
    """Predicted poses of constant ``(v, w)`` commands: exact unicycle arcs.

    Args:
        state: Start pose (its velocity is not used: the command is applied at once, as in DWA).
        v, w: ``(N,)`` commands [m/s], [rad/s].
        params: ``dt`` and ``horizon`` give the ``T`` sample times ``dt, 2 dt, ..., T dt``.

    Returns:
        ``(N, T, 3)`` world ``(x, y, yaw)`` [m, m, rad] (yaw not wrapped).
    """
    return _arcs(state, v, w, params.dt * np.arange(1, params.steps + 1))


def _arc_geometry(state: RobotState, v: np.ndarray, w: np.ndarray, t: float) -> tuple[np.ndarray, ...]:
    """Arcs of constant ``(v, w)`` over ``[0, t]``, relative to the start position (the arcs of :func:`rollout`).

    Returns:
        ``(curved, rad, cx, cy, ex, ey)``, each ``(N,)``: True where ``|w|`` is not negligible, the signed
        turning radius ``v / w`` (0 on segments), the circle centre and the end point [m].
    """
    if HAVE_NUMBA and np.ndim(v) == 1 and np.shape(v) == np.shape(w):
        return _arc_geometry_end(state, v, w, t)[0]
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    curved = np.abs(w) >= _STRAIGHT
    rad = np.where(curved, v / np.where(curved, w, 1.0), 0.0)
    cx, cy = -rad * s0, rad * c0
    yaw = state.yaw + w * t
    ex = np.where(curved, cx + rad * np.sin(yaw), v * t * c0)
    ey = np.where(curved, cy - rad * np.cos(yaw), v * t * s0)
    return curved, rad, cx, cy, ex, ey


def _arc_geometry_end(
    state: RobotState, v: np.ndarray, w: np.ndarray, t: float
) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """:func:`_arc_geometry` and the ``(N, 3)`` world end poses ``(x + ex, y + ey, yaw + w t)``, by one compiled
    loop (:func:`iaco_dwa._kernels.arc_geometry`, the same float operations) when numba is there."""
    if not HAVE_NUMBA or np.ndim(v) != 1 or np.shape(v) != np.shape(w):
        geo = _arc_geometry(state, v, w, t)
        return geo, np.stack([state.x + geo[4], state.y + geo[5], state.yaw + w * t], axis=1)
    v, w = np.ascontiguousarray(v, dtype=float), np.ascontiguousarray(w, dtype=float)
    n = v.shape[0]
    curved, rows, end = np.empty(n, dtype=bool), np.empty((5, n)), np.empty((n, 3))
    arc_geometry(v, w, float(t), _STRAIGHT, float(state.x), float(state.y), float(state.yaw),
                 math.sin(state.yaw), math.cos(state.yaw), curved, rows, end)  # fmt: skip
    return (curved, rows[0], rows[1], rows[2], rows[3], rows[4]), end


def _single_arc(state: RobotState, v: float, w: float, params: DWAParams) -> np.ndarray:
    """``(T, 3)`` poses of one constant ``(v, w)`` command: :func:`rollout` for a single candidate."""
    t = params.dt * np.arange(1, params.steps + 1)
    out = np.empty((t.size, 3))
    yaw = out[:, 2]
    np.multiply(t, w, out=yaw)
    yaw += state.yaw
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    if abs(w) < _STRAIGHT:
        out[:, 0] = state.x + v * c0 * t
        out[:, 1] = state.y + v * s0 * t
    else:
        k = v / w
        out[:, 0] = state.x + k * (np.sin(yaw) - s0)
        out[:, 1] = state.y - k * (np.cos(yaw) - c0)
    return out


def _arcs_compiled(state: RobotState, v: np.ndarray, w: np.ndarray, times: np.ndarray) -> np.ndarray | None:
    """``_arcs`` (``times`` ``(K,)``) or ``_arcs_at`` (``(N, K)``) by one compiled loop
    (:func:`iaco_dwa._kernels.arcs`, the same numbers), or None without numba or for other shapes."""
    v, w = np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    t = np.asarray(times, dtype=float)
    t2 = t[None, :] if t.ndim == 1 else t
    if not HAVE_NUMBA or v.ndim != 1 or w.shape != v.shape or t2.ndim != 2 or t2.shape[0] not in (1, len(v)):
        return None
    out = np.empty((len(v), t2.shape[1], 3))
    arcs(np.ascontiguousarray(v), np.ascontiguousarray(w), np.ascontiguousarray(t2), _STRAIGHT, float(state.x),
         float(state.y), float(state.yaw), math.sin(state.yaw), math.cos(state.yaw), out)  # fmt: skip
    return out


def _arcs(state: RobotState, v: np.ndarray, w: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``(N, len(times), 3)`` poses of constant ``(v, w)`` arcs at ``times`` [s]."""
    fast = _arcs_compiled(state, v, w, times) if np.ndim(times) == 1 else None
    if fast is not None:
        return fast
    v = np.asarray(v, dtype=float)[:, None]
    w = np.asarray(w, dtype=float)[:, None]
    t = np.asarray(times, dtype=float)[None, :]
    yaw = state.yaw + w * t
    straight = np.abs(w) < _STRAIGHT
    w_safe = np.where(straight, 1.0, w)  # same split as _arc_geometry
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    sy, cy = np.sin(yaw), np.cos(yaw)
    x = np.where(straight, state.x + v * t * c0, state.x + v / w_safe * (sy - s0))
    y = np.where(straight, state.y + v * t * s0, state.y - v / w_safe * (cy - c0))
    return np.stack([x, y, yaw], axis=-1)


def _arcs_at(state: RobotState, v: np.ndarray, w: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``(N, K, 3)`` poses of constant ``(v, w)`` arcs, candidate ``i`` at its own ``times[i]`` ``(N, K)`` [s]."""
    fast = _arcs_compiled(state, v, w, times) if np.ndim(times) == 2 else None
    if fast is not None:
        return fast
    v = np.asarray(v, dtype=float)[:, None]
    w = np.asarray(w, dtype=float)[:, None]
    t = np.asarray(times, dtype=float)
    yaw = state.yaw + w * t
    straight = np.abs(w) < _STRAIGHT
    w_safe = np.where(straight, 1.0, w)
    s0, c0 = math.sin(state.yaw), math.cos(state.yaw)
    x = np.where(straight, state.x + v * t * c0, state.x + v / w_safe * (np.sin(yaw) - s0))
    y = np.where(straight, state.y + v * t * s0, state.y - v / w_safe * (np.cos(yaw) - c0))
    return np.stack([x, y, yaw], axis=-1)


@dataclass(frozen=True, eq=False)
class BrakingPaths:
    """Which candidates of a set are braking paths (:func:`braking_candidates`), and how they run.

    Attributes:
        brake_from: ``(N,)`` NaN for constant-``(v, w)`` paths, else the speed [m/s] the path brakes from.
        reverse_to: ``(N,)`` reversing speed [m/s] (``>= 0``) the path backs off at after stopping (0: it
            stays stopped).
        ahead: ``(N,)`` for a path that stops and then backs off, the arc length [m] it runs forwards first
            (its candidate ``(v, w)`` is the backward arc; the forward one is checked too); else NaN.
    """

    brake_from: np.ndarray
    reverse_to: np.ndarray
    ahead: np.ndarray


def braking_candidates(
    state: RobotState, params: DWAParams, v: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, BrakingPaths]:
    """Add braking paths to a candidate set (used with moving obstacles; not part of the paper).

    A constant-``(v, w)`` rollout cannot stop: moving fast, every candidate of the window keeps its speed for
    the whole horizon, and an obstacle crossing ahead leaves none admissible. A braking path starts at the
    robot's speed ``b = state.v > 0``, decelerates at ``accel_v`` to a stop and holds the curvature ``w / v``
    of one of the window's slowest candidates (``v = v_lo``). Its first command is that candidate's, and it runs
    along the same circle, so geometrically it *is* the constant arc ``(L / T, (w / v) L / T)`` with ``L`` the
    braking distance (within the horizon ``T``): the static clearance and the critics take it as that arc
    (exact), :func:`moving_clearance` with its true timing. With ``v_min < 0`` and a stop within the horizon,
    a second path per curvature stops and then backs off along the same circle (accelerating at ``accel_v``
    to ``|v_min|``); its ``(v, w)`` is the backward arc from the start to where it ends (what the critics
    score), and the forward arc of length ``L`` is checked for clearance as well.

    Returns:
        ``(v, w, cmd_v, cmd_w, braking)``: the arcs to check and the commands to send, each ``(N + B,)``, and
        which of them brake.
    """
    nan = np.full(v.shape, math.nan)
    v_lo = float(v.min()) if v.size else 0.0
    b = float(state.v)
    if not v.size or v_lo <= 0.0 or b <= 0.0:
        return v, w, v, w, BrakingPaths(nan, np.zeros(v.shape), nan)
    row = np.flatnonzero(v == v_lo)
    kappa = w[row] / v_lo  # [1/m]
    horizon = params.steps * params.dt
    a = params.accel_v
    t_stop = min(b / a, horizon)
    length = b * t_stop - 0.5 * a * t_stop * t_stop
    v_eq = np.full(row.size, length / horizon)
    vs, ws, cv, cw = [v, v_eq], [w, kappa * v_eq], [v, v[row]], [w, w[row]]
    bf, rt, ah = (
        [nan, np.full(row.size, b)],
        [np.zeros(v.shape), np.zeros(row.size)],
        [nan, np.full(row.size, math.nan)],
    )
    vr = -params.v_min
    if vr > 0 and b / a < horizon:
        back = _reverse_length(horizon - b / a, vr, a)  # [m] backed off after the stop
        end = length - back  # arc length at the horizon (negative: behind the start)
        if abs(end) > 1e-9:
            v_b = np.full(row.size, end / horizon)
            vs.append(v_b)
            ws.append(kappa * v_b)
            cv.append(v[row])
            cw.append(w[row])
            bf.append(np.full(row.size, b))
            rt.append(np.full(row.size, vr))
            ah.append(np.full(row.size, length))
    return (
        np.concatenate(vs), np.concatenate(ws), np.concatenate(cv), np.concatenate(cw),
        BrakingPaths(np.concatenate(bf), np.concatenate(rt), np.concatenate(ah)),
    )  # fmt: skip


def _reverse_length(tau: np.ndarray | float, vr: np.ndarray | float, a: float) -> np.ndarray:
    """Distance [m] backed off ``tau`` [s] after a stop, accelerating at ``a`` to the speed ``vr``."""
    tau = np.maximum(np.asarray(tau, dtype=float), 0.0)
    vr = np.asarray(vr, dtype=float)
    ramp = vr / a
    return np.asarray(0.5 * a * np.minimum(tau, ramp) ** 2 + vr * np.maximum(tau - ramp, 0.0))
