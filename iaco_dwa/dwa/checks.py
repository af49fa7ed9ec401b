"""The admissibility checks (:class:`~iaco_dwa.dwa.parts.Check`): a candidate that fails one is rejected,
not scored (section 3.2).

The paper's: :class:`StaticClearance` (the robot's disc stays clear of every still obstacle along the whole
continuous path) and :class:`BrakingCondition` (Fox et al.: the robot can stop within the checked free
distance). Not the paper's: :class:`SpeedCap` (a per-tick speed limit, passes everything without one) and,
for the braking paths added with moving obstacles, :class:`BackOffClearance` and :class:`Retreat`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from iaco_dwa.dwa.obstacles import Obstacles
from iaco_dwa.dwa.params import DWAParams
from iaco_dwa.dwa.parts import Admissibility, Rollouts, Verdict
from iaco_dwa.dwa.trajectories import rollout

__all__ = [
    "BackOffClearance",
    "BrakingCondition",
    "Retreat",
    "SpeedCap",
    "StaticClearance",
    "sampled_clearance",
]


@dataclass(frozen=True)
class StaticClearance:
    """A candidate whose predicted disc (robot radius) touches a still obstacle anywhere along its continuous
    path over the horizon is rejected; its clearance is the smallest robot-surface-to-obstacle distance [m].

    Exact point-to-arc distances (:meth:`Obstacles.arc_distance`, no sampling error, cost independent of
    ``dt``) for arcs sweeping less than pi; the others are sampled every ``clearance_stride`` steps with a
    KD-tree (:func:`sampled_clearance`).
    """

    name: str = "static clearance"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        p, state, obstacles = rollouts.params, rollouts.state, rollouts.inputs.obstacles
        v, w, geo, horizon = rollouts.v, rollouts.w, rollouts.geo, rollouts.horizon
        r = p.robot_radius
        small = np.abs(w) * horizon < math.pi
        if small.all():
            clearance = obstacles._arc_distance(state, v, w, horizon, r + p.clearance_cap, geo) - r
            collision = clearance <= 0.0
        elif not small.any():
            clearance, collision = sampled_clearance(rollouts.trajectories(), v, w, obstacles, p)
        else:
            # Mixed window (fast turns on a long horizon): exact arcs where they sweep less than pi, sampled
            # rollouts only for the others.
            clearance = np.empty(v.shape[0])
            collision = np.empty(v.shape[0], dtype=bool)
            geo_s = tuple(g[small] for g in geo)
            clearance[small] = (
                obstacles._arc_distance(state, v[small], w[small], horizon, r + p.clearance_cap, geo_s) - r
            )
            collision[small] = clearance[small] <= 0.0
            big = ~small
            traj = rollouts.known_trajectories
            tr_b = traj[big] if traj is not None else rollout(state, v[big], w[big], p)
            clearance[big], collision[big] = sampled_clearance(tr_b, v[big], w[big], obstacles, p)
        return Verdict(self.name, ~collision, clearance)


def sampled_clearance(
    traj: np.ndarray, v: np.ndarray, w: np.ndarray, obstacles: Obstacles, params: DWAParams
) -> tuple[np.ndarray, np.ndarray]:
    """Clearance [m] at every ``clearance_stride``-th rollout sample (KD-tree), for sweeps of pi or more.

    Returns:
        ``(clearance, collision)``, each ``(N,)``: the smallest sampled clearance, and True where the whole
        swept path may touch an obstacle.
    """
    p = params
    r = p.robot_radius
    pts = traj[:, p.clearance_stride - 1 :: p.clearance_stride, :2]
    if p.clearance_stride > 1 and (p.steps % p.clearance_stride):
        pts = np.concatenate([pts, traj[:, -1:, :2]], axis=1)
    clearance = obstacles.distance(pts, upper_bound=r + p.clearance_cap).min(axis=1) - r
    # Between two checked samples the path can come closer than both: a chord of length L dips up to
    # L^2 / (8 r) towards a point at distance r, and the arc of radius |v / w| bulges up to its sagitta
    # L |w| h / 8 (h = sample spacing in time) off the chord. Require that much more, so the whole swept path
    # stays out of every obstacle disc.
    h = p.dt * p.clearance_stride
    chord = np.abs(v) * h
    margin = chord * chord / (8.0 * max(r, 1e-3)) + chord * np.abs(w) * h / 8.0
    return clearance, clearance <= margin


@dataclass(frozen=True)
class BrakingCondition:
    """Fox et al.'s braking condition: the robot must be able to stop within the checked free distance,
    ``v^2 / (2 a) <= |v| T``, i.e. ``|v| <= 2 a T`` (``a = accel_v``, ``T`` the horizon)."""

    name: str = "braking condition"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        brake = np.abs(rollouts.v) > 2.0 * rollouts.params.accel_v * rollouts.horizon
        return Verdict(self.name, ~brake)


@dataclass(frozen=True)
class SpeedCap:
    """The tick's speed limit ``v_cap`` (not part of the paper; e.g. near an occlusion): a command faster than
    ``v_cap``, or than the window's slowest if that is faster (the robot brakes as hard as it can), is
    rejected. Without a limit (``v_cap = inf``) every candidate passes."""

    name: str = "speed cap"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        cmd_v, v_cap = rollouts.candidates.cmd_v, rollouts.inputs.v_cap
        if math.isfinite(v_cap) and cmd_v.size:
            return Verdict(self.name, cmd_v <= max(v_cap, float(cmd_v.min())) + 1e-9)
        return Verdict(self.name, np.ones(cmd_v.shape, dtype=bool))


@dataclass(frozen=True)
class BackOffClearance:
    """A path that stops and then backs off (:class:`~iaco_dwa.dwa.trajectories.BrakingPaths`) is checked by
    :class:`StaticClearance` as its backward arc; this checks its forward stretch too, on the same circle.

    A forward stretch sweeping pi or more (not with Eq (10)'s curvatures) is rejected unchecked. Candidates
    that do not back off pass.
    """

    name: str = "back-off clearance"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        braking, n = rollouts.candidates.braking, len(rollouts.candidates)
        ok, clearance = np.ones(n, dtype=bool), np.full(n, math.inf)
        if braking is not None and np.isfinite(braking.ahead).any():
            p, v, w, horizon = rollouts.params, rollouts.v, rollouts.w, rollouts.horizon
            r = p.robot_radius
            fw = np.flatnonzero(np.isfinite(braking.ahead))
            v_f = braking.ahead[fw] / horizon
            w_f = w[fw] / np.where(np.abs(v[fw]) > 1e-12, v[fw], 1e-12) * v_f
            wide = np.abs(w_f) * horizon >= math.pi
            c_f = np.full(fw.size, -math.inf)
            c_f[~wide] = (
                rollouts.inputs.obstacles.arc_distance(
                    rollouts.state, v_f[~wide], w_f[~wide], horizon, r + p.clearance_cap
                )
                - r
            )
            clearance[fw] = c_f
            ok[fw] = ~(c_f <= 0.0)
        return Verdict(self.name, ok, clearance)


@dataclass(frozen=True)
class Retreat:
    """Paths that stop and back off are ways out (the evasion fallback), not ways to drive: with them a
    robot creeping at a carton could always promise to back off later. They are rejected here."""

    name: str = "retreat"

    def check(self, rollouts: Rollouts, so_far: Admissibility) -> Verdict:
        braking = rollouts.candidates.braking
        if braking is None:
            return Verdict(self.name, np.ones(len(rollouts.candidates), dtype=bool))
        return Verdict(self.name, ~np.isfinite(braking.ahead))
