"""The critics of Eq (9) (:class:`~iaco_dwa.dwa.parts.Critic`) and the total ``G``.

``G(v, w) = alpha * delta(P) + beta * delta(Dist) + gamma * delta(Vel)``: heading ``P``, clearance ``Dist``
and velocity ``Vel`` each score all candidates in one call; ``delta`` is the classic DWA normalisation of
each term over the admissible candidate set (each raw score divided by the sum over the set, as in the MATLAB
DWA code the paper's Table 3 comes from; ``minmax`` is available as an option). Each critic takes its weight
(``alpha``, ``beta``, ``gamma``) from the step's :class:`~iaco_dwa.dwa.params.DWAWeights`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA
from iaco_dwa._kernels import normalise as kernel_normalise
from iaco_dwa.dots import dot
from iaco_dwa.dwa.params import DWAWeights, wrap_angle
from iaco_dwa.dwa.parts import Admissibility, Critic, CriticContext, CriticScore, Evaluation, Rollouts

__all__ = ["ClearanceCritic", "HeadingCritic", "VelocityCritic", "evaluate", "normalise"]


@dataclass(frozen=True)
class HeadingCritic:
    """``P(v, w)`` of Eq (9), weight ``alpha``: ``pi - |angle|`` between the trajectory's end heading and the
    goal [rad].

    The angle is between the heading at the trajectory's end and the bearing of the goal seen from there, as in
    the classic DWA; aligned scores ``pi``, facing away scores 0.
    """

    name: str = "heading"

    def weight(self, weights: DWAWeights) -> float:
        return weights.alpha

    def score(self, ctx: CriticContext) -> np.ndarray:
        end = ctx.end_poses
        bearing = np.arctan2(ctx.goal[1] - end[:, 1], ctx.goal[0] - end[:, 0])
        return math.pi - np.abs(wrap_angle(bearing - end[:, 2]))


@dataclass(frozen=True)
class ClearanceCritic:
    """``Dist(v, w)`` of Eq (9), weight ``beta``: smallest predicted clearance [m], saturated at
    ``params.clearance_cap``."""

    name: str = "dist"

    def weight(self, weights: DWAWeights) -> float:
        return weights.beta

    def score(self, ctx: CriticContext) -> np.ndarray:
        return np.minimum(ctx.clearance, ctx.params.clearance_cap)


@dataclass(frozen=True)
class VelocityCritic:
    """``Vel(v, w)`` of Eq (9), weight ``gamma``: the candidate's linear speed ``|v|`` [m/s].

    With ``params.velocity_score = "forward"`` it is ``max(v, 0)``: a window that reaches into reversing
    (``v_min < 0``) then offers backing off as a way out, never as progress.
    """

    name: str = "velocity"

    def weight(self, weights: DWAWeights) -> float:
        return weights.gamma

    def score(self, ctx: CriticContext) -> np.ndarray:
        if ctx.params.velocity_score == "forward":
            return np.maximum(ctx.v, 0.0)
        return np.abs(ctx.v)


def normalise(raw: np.ndarray, mask: np.ndarray, mode: str) -> np.ndarray:
    """``delta`` of Eq (9): every row of ``raw`` ``(K, N)`` over the admissible candidates (0 for the others)."""
    out = np.zeros_like(raw)
    if not mask.any():
        return out
    if (
        HAVE_NUMBA
        and raw.ndim == 2
        and raw.shape[0] >= 2
        and raw.dtype == np.float64
        and raw.flags.c_contiguous
    ):
        # the same numbers by one compiled loop (iaco_dwa._kernels.normalise: numpy's order of the sums)
        kernel_normalise(raw, np.ascontiguousarray(mask, dtype=bool), mode == "sum", out)
        return out
    return _normalise_numpy(raw, mask, mode, out)


def _normalise_numpy(raw: np.ndarray, mask: np.ndarray, mode: str, out: np.ndarray) -> np.ndarray:
    """:func:`normalise` in numpy (without numba, and for one row): ``out`` (zeros) filled and returned."""
    r = raw[:, mask]
    if mode == "sum":
        s = r.sum(axis=1, keepdims=True)
        out[:, mask] = np.divide(r, s, out=np.zeros_like(r), where=s > 0)
    else:
        lo, hi = r.min(axis=1, keepdims=True), r.max(axis=1, keepdims=True)
        out[:, mask] = np.divide(r - lo, hi - lo, out=np.zeros_like(r), where=hi > lo)
    return out


def evaluate(
    critics: Sequence[Critic], weights: DWAWeights, rollouts: Rollouts, admissibility: Admissibility
) -> Evaluation:
    """Eq (9) over the candidates: every critic's raw score, ``delta`` over the admissible ones, the weighted
    total ``G`` (``-inf`` for rejected candidates, whose raw scores become NaN)."""
    inp, mask = rollouts.inputs, admissibility.mask
    ctx = CriticContext(
        inp.state, inp.goal, rollouts.v, rollouts.w, rollouts.end_poses, admissibility.clearance,
        inp.params, rollouts.known_trajectories,
    )  # fmt: skip
    wts = tuple(critic.weight(weights) for critic in critics)
    raw = np.stack([critic.score(ctx) for critic in critics])  # (K, N)
    norm = normalise(raw, mask, inp.params.normalisation)
    total = dot(norm.T, np.asarray(wts))  # sum_k w_k norm_k, as on every CPU (iaco_dwa.dots)
    total[~mask] = -np.inf
    raw[:, ~mask] = np.nan
    scores = tuple(
        CriticScore(c.name, float(wt), raw[k], norm[k])
        for k, (c, wt) in enumerate(zip(critics, wts, strict=True))
    )
    return Evaluation(rollouts, admissibility, scores, total)
