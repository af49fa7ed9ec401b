"""The paper's static DWA step (:data:`~iaco_dwa.dwa.PAPER_DWA`, no moving obstacles) by two compiled calls:
:func:`plan_static`, the same decision as the parts pipeline, to the bit (issue 17).

:meth:`DWAPlanner.plan <iaco_dwa.dwa.DWAPlanner.plan>` takes it when its parts are exactly PAPER_DWA's (the
dynamic window, the static clearance, braking and speed-cap checks, the three critics of Eq (9), stop and turn)
and numba is there; any other parts (a user's critic, the moving-obstacle parts) run one by one as before. On
the carton room a step is ~185 candidates and ~400 points: the exact clearance's arithmetic is ~45 us, the
parts' thirty-odd numpy calls and objects around it as much again (~0.16 ms a step; ~0.08 ms here). Here
:func:`iaco_dwa._dwa_kernels.dwa_window` builds the candidates and their arcs, numpy takes the two transcendental functions the parts take from numpy (``tan`` of
the half sweeps, ``arctan2`` of the goal's bearings: numpy's SIMD code and the C library's differ in the last
bit for some arguments), and :func:`iaco_dwa._dwa_kernels.dwa_score` checks, scores and chooses. The decision
carries the same breakdown (candidates, mask, clearance, every critic's raw and normalised scores, totals);
when nothing is admissible the planner's fallbacks decide on an :class:`~iaco_dwa.dwa.parts.Evaluation` made
of the same numbers.
"""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa._dwa_kernels import ROWS, dwa_score, dwa_window
from iaco_dwa.dwa.obstacles import MAX_POINTS, MovingPoints, Obstacles
from iaco_dwa.dwa.params import DWAParams, DWAWeights, RobotState
from iaco_dwa.dwa.parts import (
    Admissibility,
    CandidateSet,
    CriticScore,
    DWADecision,
    DWAParts,
    Evaluation,
    PlanInputs,
    Rollouts,
    Verdict,
)
from iaco_dwa.dwa.trajectories import _STRAIGHT, _single_arc, dynamic_window, rollout, sample_counts

__all__ = ["MAX_POINTS", "plan_static"]

_N_ROWS = len(ROWS)


def plan_static(
    params: DWAParams, parts: DWAParts, state: RobotState, goal_xy: object, obstacles: Obstacles,
    weights: DWAWeights, angular_correction: bool, keep_trajectories: bool, moving: MovingPoints | None,
    v_cap: float,
) -> DWADecision | None:  # fmt: skip
    """:meth:`DWAPlanner.plan`'s decision with ``parts`` equal to PAPER_DWA's and no moving obstacle, or None
    where this path does not apply (more than :data:`MAX_POINTS` points, or an arc sweeping pi or more: the
    sampled clearance): the caller runs the parts."""
    p = params
    pts = obstacles.points
    if len(pts) > MAX_POINTS:
        return None
    window, score = dwa_window.direct(), dwa_score.direct()  # the arrays below are made with the built types
    v_lo, v_hi, w_lo, w_hi = dynamic_window(state, p)
    ngv, nv = sample_counts(v_lo, v_hi, p.v_resolution)
    ngw, nw = sample_counts(w_lo, w_hi, p.w_resolution)
    n = nv * nw
    horizon = p.steps * p.dt
    x, y, yaw = float(state.x), float(state.y), float(state.yaw)
    s0, c0 = math.sin(yaw), math.cos(yaw)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    # every output in four blocks (the decision's arrays are rows of them)
    cand, rows, flags, end = (
        np.empty((n, 2)),
        np.empty((_N_ROWS + 2, n)),
        np.empty((5, n), dtype=bool),
        np.empty((n, 3)),
    )
    curved = flags[4]
    wide = window(float(v_lo), float(p.v_resolution), ngv, nv, float(v_hi), float(w_lo), float(p.w_resolution),
                  ngw, nw, float(w_hi), bool(angular_correction), float(p.v_max), float(horizon), _STRAIGHT, x, y,
                  yaw, s0, c0, float(goal[0]), float(goal[1]), cand, curved, rows, end)  # fmt: skip
    if wide:
        return None
    r = p.robot_radius
    tan_half = np.tan(rows[10])  # numpy's, as Obstacles._arc_distance takes it
    bearing = np.arctan2(rows[8], rows[7])  # numpy's, as HeadingCritic takes it
    clearance, total, ok, mask = rows[_N_ROWS], rows[_N_ROWS + 1], flags[:3], flags[3]
    scored = np.zeros((6, n))
    raw, norm = scored[:3], scored[3:]
    critics = parts.critics
    c_p, c_d, c_v = critics  # PAPER_DWA's three: heading, dist, velocity
    wts = (float(c_p.weight(weights)), float(c_d.weight(weights)), float(c_v.weight(weights)))
    if not (type(pts) is np.ndarray and pts.dtype == np.float64 and pts.flags.c_contiguous):
        pts = np.ascontiguousarray(pts, dtype=float)  # (Obstacles keeps them so: not taken)
    chosen = score(pts, x, y, tan_half, float(r + p.clearance_cap + obstacles.radius), c0, s0, curved, rows,
                   float(horizon), float(obstacles.radius), float(r), float(2.0 * p.accel_v * horizon), float(v_cap),
                   bearing, float(p.clearance_cap), *wts, p.velocity_score == "forward", p.normalisation == "sum",
                   clearance, ok, mask, raw, norm, total)  # fmt: skip
    scores = (CriticScore(c_p.name, wts[0], raw[0], norm[0]), CriticScore(c_d.name, wts[1], raw[1], norm[1]),
              CriticScore(c_v.name, wts[2], raw[2], norm[2]))  # fmt: skip
    v, w = rows[0], rows[1]
    traj = rollout(state, v, w, p) if keep_trajectories else None
    if chosen >= 0:
        i = int(chosen)
        path = traj[i] if traj is not None else _single_arc(state, float(v[i]), float(w[i]), p)
        return DWADecision(float(v[i]), float(w[i]), True, "ok", path, cand, mask, clearance, scores, total, i,
                           traj)  # fmt: skip
    # nothing admissible: the fallbacks decide on the evaluation the parts would have made
    inputs = PlanInputs(state, goal, obstacles, p, angular_correction, keep_trajectories, moving, v_cap)
    geo = (curved, rows[2], rows[3], rows[4], rows[5], rows[6])
    rollouts = Rollouts(inputs, CandidateSet(v, w, v, w), horizon, geo, end, [] if traj is None else [traj])
    checks = parts.checks
    verdicts = (Verdict(checks[0].name, ok[0], clearance), Verdict(checks[1].name, ok[1]),
                Verdict(checks[2].name, ok[2]))  # fmt: skip
    evaluation = Evaluation(rollouts, Admissibility(verdicts, mask, clearance), scores, total)
    for f in parts.fallbacks:
        decision = f.decide(evaluation)
        if decision is not None:
            return decision
    return None
