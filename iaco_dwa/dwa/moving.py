"""The DWA against obstacles moving at constant velocity (not part of the paper): an addition to the paper's
parts, used when :meth:`DWAPlanner.plan <iaco_dwa.dwa.DWAPlanner.plan>` is given moving obstacles.

:data:`MOVING_OBSTACLE_PARTS` adds, after the paper's parts:

* the braking and back-off paths (:class:`~iaco_dwa.dwa.generators.BrakingGenerator`): a constant-``(v, w)``
  rollout cannot stop, so moving fast, an obstacle crossing ahead would leave no candidate admissible;
* the checks :class:`~iaco_dwa.dwa.checks.BackOffClearance` (the forward stretch of a path that backs off),
  :class:`MovingClearance` (clear of where the moving obstacles will be at every moment of the horizon,
  :func:`moving_clearance`), :class:`~iaco_dwa.dwa.checks.Retreat` (backing off is a way out, not a way to
  drive) and :class:`Berth` (keep ``MovingPoints.berth`` while a candidate that keeps it can still drive on);
* the fallback :class:`Evade`, asked before the paper's stop: drive the way out whose first contact comes
  latest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA, moving_gap_mins
from iaco_dwa.dwa.checks import BackOffClearance, BrakingCondition, Retreat, StaticClearance
from iaco_dwa.dwa.generators import BrakingGenerator
from iaco_dwa.dwa.obstacles import MovingPoints, Obstacles
from iaco_dwa.dwa.params import DWAParams, RobotState
from iaco_dwa.dwa.parts import Admissibility, DWADecision, DWAParts, Evaluation, Rollouts, Verdict
from iaco_dwa.dwa.trajectories import BrakingPaths, _arcs, _arcs_at, _reverse_length, _single_arc

__all__ = [
    "MOVING_OBSTACLE_PARTS",
    "Berth",
    "Evade",
    "MovingClearance",
    "MovingVerdict",
    "moving_clearance",
    "ramped_first_contact",
]


def moving_clearance(
    state: RobotState,
    v: np.ndarray,
    w: np.ndarray,
    params: DWAParams,
    moving: MovingPoints,
    braking: BrakingPaths | None = None,
    with_berth: bool = False,
) -> tuple[np.ndarray, ...]:
    """Clearance of each candidate path against obstacles moving at constant velocity.

    The robot follows the exact arc of :func:`rollout` (or, for the braking paths of ``braking``, the same
    circle with the braking timing), obstacle point ``k`` the line ``p_k + t u_k``; both are
    sampled every ``h = params.moving_step`` over ``[0, horizon]`` (``t = 0`` included). Between two samples
    ``d_j``, ``d_{j+1}`` of their distance the relative position moves at most ``S h`` with
    ``S = |v| + |u_k|`` (``|v|``: the path's top speed; ``|u_k|`` is 0 in intervals after it stopped), so by
    the triangle inequality the distance over the interval is at least ``(d_j + d_{j+1} - S h) / 2``: the
    result is a lower bound of the true continuous clearance (never optimistic; at most ``S h / 2``
    pessimistic, 2.5 cm at 0.5 + 0.5 m/s and h = 0.05 s, and exact when the distance changes at the full
    rate ``S``, as head-on).

    Args:
        state: Start pose.
        v, w: ``(N,)`` commands [m/s], [rad/s].
        params: ``horizon``, ``moving_step``, ``accel_v``, ``mover_radius`` and ``moving_rest`` (the check
            goes on this long past the horizon for the points of ``moving.rest_check``, the robot standing
            where its path ended).
        moving: The moving obstacles (each stops at its ``stop_after``, or turns back with ``turn_back``).
        braking: Which candidates are braking paths (:func:`braking_candidates`; see :func:`_robot_path`).
        with_berth: Also return the clearance less each point's ``moving.berth``.

    Returns:
        ``(clearance, first_contact)``, each ``(N,)``: the smallest robot-surface-to-disc-surface distance
        bound [m] (``inf`` without moving obstacles), and the start time [s] of the first interval whose bound
        reaches 0 (``inf``: no contact within the horizon); with ``with_berth``, a third ``(N,)``: the
        smallest of those bounds less the point's berth.
    """
    v = np.asarray(v, dtype=float)
    w = np.asarray(w, dtype=float)
    n = v.size
    if not len(moving) or n == 0:
        none = np.full(n, math.inf)
        return (none, none.copy(), none.copy()) if with_berth else (none, none.copy())
    horizon = params.steps * params.dt
    k = max(1, math.ceil(horizon / params.moving_step - 1e-9))
    h = horizon / k
    k_rest = math.ceil(params.moving_rest / h - 1e-9) if params.moving_rest > 0 else 0
    t = h * np.arange(k + 1)  # (K+1,)
    robot, vmax = _robot_path(state, v, w, t, params.accel_v, braking)
    robot_speed = np.repeat(vmax[:, None], k, axis=1)  # (N, K) the path's top speed in each interval
    every = np.ones(len(moving), dtype=bool)
    # clearance (N,), hits (N, K), each point's smallest gap (N, M): the minima of _moving_gaps, compiled
    clearance, hit, gap_by_point = _gap_minima(robot, robot_speed, t, h, moving, params.mover_radius, every)
    by_point = gap_by_point if with_berth else None
    rest = np.asarray(moving.rest_check, dtype=bool)
    if k_rest and rest.any():
        # past the horizon the robot stands where its path ended while the obstacles go on
        t = h * np.arange(k + k_rest + 1)
        c_r, h_r, b_r = _gap_minima(
            robot[:, -1:], np.zeros((n, k_rest)), t[k:], h, moving, params.mover_radius, rest
        )
        clearance, hit = _with_rest(clearance, hit, by_point, (c_r, h_r, b_r), rest)
    first = np.where(hit.any(axis=1), t[np.argmax(hit, axis=1)], math.inf)
    if by_point is not None:
        return clearance, first, (by_point - np.asarray(moving.berth)[None, :]).min(axis=1)
    return clearance, first


def ramped_first_contact(
    state: RobotState, cmd_v: np.ndarray, cmd_w: np.ndarray, params: DWAParams, moving: MovingPoints,
    obstacles: Obstacles | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """``(first_contact, clearance)``, each ``(N,)``: the start time [s] of the first contact (``inf``: none
    within the horizon) and the smallest clearance bound [m] to the moving obstacles of each candidate's
    ramped rollout: the acceleration its command asks of this tick, ``a_v = (cmd_v - v) / dt`` and
    ``a_w = (cmd_w - w) / dt`` clipped to ``accel_v``, ``accel_w``, held over the horizon (the speed braking to
    a stand unless the command already backs off, ``|w|`` up to ``w_max``), against the moving obstacles
    (:func:`moving_clearance`'s bound) and, given ``obstacles``, the still ones.

    A constant arc holds ``w``, but one tick changes ``w`` by only ``accel_w dt``: the way out of a mover
    may be a turn that keeps tightening over several ticks, which no constant arc within the window shows
    (DynaBARN world 54 as published). This is what the robot can do by holding the command's direction.
    """
    cmd_v = np.asarray(cmd_v, dtype=float)
    cmd_w = np.asarray(cmd_w, dtype=float)
    n = cmd_v.size
    if n == 0 or not len(moving):
        return np.full(n, math.inf), np.full(n, math.inf)
    p = params
    horizon = p.steps * p.dt
    k = max(1, math.ceil(horizon / p.moving_step - 1e-9))
    h = horizon / k
    t = h * np.arange(k + 1)
    a_v = np.clip((cmd_v - state.v) / p.dt, -p.accel_v, p.accel_v)[:, None]
    a_w = np.clip((cmd_w - state.w) / p.dt, -p.accel_w, p.accel_w)[:, None]
    lo = np.minimum(np.minimum(cmd_v, 0.0), state.v)[:, None]
    vel = np.clip(state.v + a_v * t[None, :], np.maximum(lo, p.v_min), p.v_max)  # (N, K+1)
    om = np.clip(state.w + a_w * t[None, :], -p.w_max, p.w_max)
    yaw = state.yaw + np.concatenate(
        [np.zeros((n, 1)), np.cumsum(0.5 * (om[:, 1:] + om[:, :-1]) * h, axis=1)], 1
    )
    ds = 0.5 * (vel[:, 1:] + vel[:, :-1]) * h  # (N, K) arc length of each interval
    ym = 0.5 * (yaw[:, 1:] + yaw[:, :-1])
    x = state.x + np.concatenate([np.zeros((n, 1)), np.cumsum(ds * np.cos(ym), axis=1)], 1)
    y = state.y + np.concatenate([np.zeros((n, 1)), np.cumsum(ds * np.sin(ym), axis=1)], 1)
    robot = np.stack([x, y], axis=-1)  # (N, K+1, 2)
    speed = np.maximum(np.abs(vel[:, 1:]), np.abs(vel[:, :-1]))
    every = np.ones(len(moving), dtype=bool)
    clearance, hit, _ = _gap_minima(robot, speed, t, h, moving, p.mover_radius, every)
    tree = obstacles.tree() if obstacles is not None else None
    if obstacles is not None and tree is not None:
        d, _ = tree.query(robot.reshape(-1, 2))
        still = (np.asarray(d).reshape(n, k + 1) <= p.robot_radius + obstacles.radius)[:, 1:]
        hit = hit | still
    return np.where(hit.any(axis=1), t[np.argmax(hit, axis=1)], math.inf), clearance


def _gap_minima(
    robot: np.ndarray, robot_speed: np.ndarray, t: np.ndarray, h: float, moving: MovingPoints,
    robot_radius: float, which: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """``gap.min(axis=(1, 2))``, ``(gap <= 0).any(axis=1)`` and ``gap.min(axis=2)`` of :func:`_moving_gaps`'s
    gaps, by :func:`iaco_dwa._kernels.moving_gap_mins` (the same gaps bit for bit, without the (N, M, K)
    arrays); numpy's without numba."""
    if not HAVE_NUMBA:
        gap = _moving_gaps(robot, robot_speed, t, h, moving, robot_radius, which)
        return gap.min(axis=(1, 2)), np.asarray(np.asarray(gap <= 0.0).any(axis=1)), gap.min(axis=2)
    c = np.ascontiguousarray
    n, k, sel = robot.shape[0], len(t) - 1, int(np.count_nonzero(which))
    clearance, hit, by_point = np.empty(n), np.empty((n, k), dtype=bool), np.empty((n, sel))
    moving_gap_mins(c(robot, dtype=float), c(robot_speed, dtype=float), c(t, dtype=float), float(h),
                    c(moving.points[which]), c(moving.velocities[which]),
                    c(np.asarray(moving.stop_after, dtype=float)[which]),
                    c(np.asarray(moving.turn_back, dtype=bool)[which]), float(robot_radius), float(moving.radius),
                    clearance, hit, by_point)  # fmt: skip
    return clearance, hit, by_point


def _robot_path(
    state: RobotState, v: np.ndarray, w: np.ndarray, t: np.ndarray, a: float, braking: BrakingPaths | None
) -> tuple[np.ndarray, np.ndarray]:
    """``(N, K+1, 2)`` the robot's positions [m] at the times ``t`` ``(K+1,)`` [s] and ``(N,)`` each path's
    top speed [m/s].

    A constant arc runs at ``|v|``; braking path ``i`` of ``braking`` brakes from ``b`` at ``a`` (``accel_v``),
    then backs off to ``reverse_to``: its arc length at ``t`` is ``b t' - a t'^2 / 2`` (``t' = min(t, b / a)``)
    less what it backed off since the stop, on the circle of curvature ``w / v``.
    """
    robot = _arcs(state, v, w, t)[..., :2]  # (N, K+1, 2)
    vmax = np.abs(v)
    if braking is not None and np.isfinite(braking.brake_from).any():
        br = np.isfinite(braking.brake_from)
        b, vr = braking.brake_from[br, None], braking.reverse_to[br, None]
        ts = np.minimum(t[None, :], b / a)
        arc_len = b * ts - 0.5 * a * ts * ts - _reverse_length(t[None, :] - b / a, vr, a)
        vb = np.where(np.abs(v[br]) > 1e-12, v[br], 1e-12)
        robot[br] = _arcs_at(state, np.ones(int(br.sum())), w[br] / vb, arc_len)[..., :2]
        vmax = vmax.copy()
        vmax[br] = np.maximum(b[:, 0], vr[:, 0])
    return robot, vmax


def _with_rest(
    clearance: np.ndarray,
    hit: np.ndarray,
    by_point: np.ndarray | None,
    minima_r: tuple[np.ndarray, np.ndarray, np.ndarray],
    rest: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The clearance ``(N,)`` and the hits ``(N, K)`` of the horizon with the minima past it (:func:`_gap_minima`
    of the points ``rest`` ``(M,)`` bool: clearance ``(N,)``, hits ``(N, K_rest)``, per point ``(N, M')``);
    ``by_point`` ``(N, M)`` is updated in place."""
    c_r, h_r, b_r = minima_r
    clearance = np.minimum(clearance, c_r)
    hit = np.concatenate([hit, h_r], axis=1)
    if by_point is not None:
        by_point[:, rest] = np.minimum(by_point[:, rest], b_r)
    return clearance, hit


def _moving_gaps(
    robot: np.ndarray,
    robot_speed: np.ndarray,
    t: np.ndarray,
    h: float,
    moving: MovingPoints,
    robot_radius: float,
    which: np.ndarray,
) -> np.ndarray:
    """``(N, M', K)`` lower bound of the gap [m] between robot and each chosen point (``which``, ``(M,)`` bool)
    over the ``K`` intervals of the times ``t`` ``(K+1,)`` [s]; ``robot`` ``(N, K+1, 2)`` (or ``(N, 1, 2)``: it
    stands) and ``robot_speed`` ``(N, K)`` its top speed in each interval (see :func:`moving_clearance`)."""
    pts, vel = moving.points[which], moving.velocities[which]
    stop = np.asarray(moving.stop_after, dtype=float)[which, None]
    back = np.asarray(moving.turn_back, dtype=bool)[which, None]
    # (M', K+1) signed travel time: forward until stop_after, then standing, or walking back with turn_back
    tm = np.minimum(t[None, :], stop) - np.where(back, np.maximum(t[None, :] - stop, 0.0), 0.0)
    obs = pts[:, None, :] + vel[:, None, :] * tm[..., None]  # (M', K+1, 2)
    d = np.hypot(robot[:, None, :, 0] - obs[None, :, :, 0], robot[:, None, :, 1] - obs[None, :, :, 1])
    # (M', K) obstacle speed in each interval: 0 once it stands still at stop_after
    standing = ~back & (t[None, :-1] >= stop - 1e-12)
    u_speed = np.where(standing, 0.0, np.hypot(*vel.T)[:, None])
    speed = robot_speed[:, None, :] + u_speed[None]  # (N, M', K)
    low = 0.5 * (d[..., :-1] + d[..., 1:] - speed * h)  # (N, M', K)
    low = np.minimum(low, np.minimum(d[..., :-1], d[..., 1:]))  # never above a sampled distance
    return np.asarray(low - robot_radius - moving.radius)


# ---------------------------------------------------------------------------------------------- parts
@dataclass(frozen=True, eq=False, kw_only=True)
class MovingVerdict(Verdict):
    """:class:`MovingClearance`'s verdict, with what the berth check and the evasion read.

    Attributes:
        first_contact: ``(N,)`` start time [s] of each candidate's first contact (``inf``: none), see
            :func:`moving_clearance`.
        berth: ``(N,)`` the clearance less each point's ``MovingPoints.berth`` [m], or None when no point
            asks for one.
    """

    first_contact: np.ndarray
    berth: np.ndarray | None = None


def moving_verdict(admissibility: Admissibility) -> MovingVerdict | None:
    """The :class:`MovingClearance` verdict among ``admissibility``'s, None if there is none."""
    return next((v for v in admissibility.verdicts if isinstance(v, MovingVerdict)), None)


@dataclass(frozen=True)
class MovingClearance:
    """A candidate is admissible only if it also keeps clear of where the moving obstacles will be at every
    moment of the horizon (:func:`moving_clearance`, with the braking paths' true timing); its clearance is
    the smaller of the two. Without moving obstacles every candidate passes."""

    name: str = "moving clearance"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        moving = rollouts.inputs.moving
        if moving is None or not len(moving):
            return Verdict(self.name, np.ones(len(rollouts.candidates), dtype=bool))
        args = (rollouts.state, rollouts.v, rollouts.w, rollouts.params, moving, rollouts.candidates.braking)
        berth: np.ndarray | None = None
        if (np.asarray(moving.berth) > 0).any():
            mc, first_contact, berth = moving_clearance(*args, with_berth=True)
        else:
            mc, first_contact = moving_clearance(*args)
        return MovingVerdict(self.name, ~(mc <= 0.0), mc, first_contact=first_contact, berth=berth)


@dataclass(frozen=True)
class Berth:
    """Keep each point's ``MovingPoints.berth`` while a candidate that keeps it also gets on (is admissible so
    far and at least ``params.berth_speed`` fast): a preference, not a limit. It must come after the other
    checks."""

    name: str = "berth"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        mv = moving_verdict(so_far)
        if mv is not None and mv.berth is not None:
            berth_ok = mv.berth > 0.0
            if (so_far.mask & berth_ok & (rollouts.v >= rollouts.params.berth_speed)).any():
                return Verdict(self.name, berth_ok)
        return Verdict(self.name, np.ones(len(rollouts.candidates), dtype=bool))


@dataclass(frozen=True)
class Evade:
    """When nothing is admissible among moving obstacles, evade instead of stopping: of the candidates that
    pass the checks ``honours`` (clear of the still obstacles, able to brake) drive the one whose first
    contact with a moving one comes latest (ties: the larger clearance), reported as ``admissible=False``
    with reason ``"evade: ..."``. Without a :class:`MovingClearance` verdict it does not apply.

    Contacts after the horizon (``DWAParams.moving_rest``) assumed the robot would stand still there; an
    evading robot goes on evading, so they do not rank the ways out (they made head-on walkers worse).

    With ``ramped`` (off by default), the ways out are first ranked by the latest first contact of each one's
    ramped rollout (:func:`ramped_first_contact`: the acceleration its command starts, held, so a turn keeps
    tightening at up to ``accel_w``), and the constant arcs' ranking only breaks the ties. Measured
    (issue 19, seed 0, default profile): DynaBARN as published 0.45 -> 0.60 success,
    closing in 1 -> 1 (world 54, later); at time scale 0.7 0.60 -> 0.50, hence off.
    """

    name: str = "evade"
    honours: tuple[str, ...] = (StaticClearance().name, BackOffClearance().name, BrakingCondition().name)
    ramped: bool = False

    def decide(self, evaluation: Evaluation) -> DWADecision | None:
        adm, r = evaluation.admissibility, evaluation.rollouts
        mv = moving_verdict(adm)
        ok = adm.passed(self.honours)
        if mv is None or not ok.any():
            return None
        first_contact = mv.first_contact
        within = np.where(first_contact <= r.horizon + 1e-9, first_contact, math.inf)
        key = np.where(ok, within, -np.inf)
        if self.ramped and r.inputs.moving is not None:
            # first the latest contact of what the robot can do by holding the command's direction, then the arc's
            idx = np.flatnonzero(ok)
            ramp = np.full(len(key), -np.inf)
            ramp[idx], _ = ramped_first_contact(
                r.state, r.candidates.cmd_v[idx], r.candidates.cmd_w[idx], r.params, r.inputs.moving,
                r.inputs.obstacles,
            )  # fmt: skip
            # among the ramps that meet a mover latest, the constant arcs' ranking
            key = np.where(ramp == ramp.max(), key, -np.inf)
        best = np.flatnonzero(key == key.max())
        i = int(best[np.argmax(adm.clearance[best])])
        reason = f"evade: every candidate meets a moving obstacle, the latest after {first_contact[i]:.2f} s"
        trajectory = _single_arc(r.state, float(r.v[i]), float(r.w[i]), r.params)
        cmd = r.candidates
        return evaluation.decision(i, float(cmd.cmd_v[i]), float(cmd.cmd_w[i]), False, reason, trajectory)


#: The parts added to the paper's when there are moving obstacles, in the order they run.
MOVING_OBSTACLE_PARTS = DWAParts(
    generators=(BrakingGenerator(),),
    checks=(BackOffClearance(), MovingClearance(), Retreat(), Berth()),
    fallbacks=(Evade(),),
)
