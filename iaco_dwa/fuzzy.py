"""Fuzzy weights of the dynamic window (paper section 3.2.1, Figure 4).

Three Mamdani controllers set the weights of Eq (9):

* F1, direction: goal distance ``Gd`` and heading error ``Hd`` -> heading weight ``alpha1``, speed weight ``gamma1``;
* F2, safety: goal distance ``Gd`` and obstacle distance ``Od`` -> clearance weight ``beta2``, speed weight ``gamma2``;
* F3, fusion: heading error ``Hd`` and obstacle distance ``Od`` -> adjustment coefficient ``c``;

combined as ``alpha = c*alpha1``, ``beta = (1-c)*beta2``, ``gamma = c*gamma1 + (1-c)*gamma2`` (DESIGN.md).

Figure 5 (membership functions and rule tables) is not in the text. The membership functions and the three
3x3 rule tables below are derived from the three phases of section 3.2.1; ``docs/fuzzy_rules.md`` gives them
as tables with the reasoning. Inference is Mamdani: AND = min, implication = min (clipping), aggregation = max,
centroid defuzzification over a sampled output universe: exactly what ``skfuzzy.control`` does. The membership
functions are scikit-fuzzy's ``trimf``/``trapmf`` on sampled universes, by :func:`trimf` and :func:`trapmf`: the
same arithmetic in the same order (tested equal to the bit against scikit-fuzzy's), so that running the planner
does not import scikit-fuzzy, whose package import loads scipy's linalg and spatial modules (~0.3 s of every
``iaco-dwa run``; issue 17: no import the command does not need). The rule base is evaluated
without ``skfuzzy.control`` (the fast path, :meth:`FuzzyWeights.evaluate`: rule strengths as Python floats,
clipping, aggregation and the centroid as three numpy operations on all five outputs at once), and
:func:`build_skfuzzy_controllers` builds the same rule base with ``skfuzzy.control`` for the cross-check tests. Every breakpoint lies on its universe's
grid, so interpolating the sampled memberships is exact and both paths agree to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA
from iaco_dwa.errors import ParameterError

__all__ = [
    "F1_ALPHA1",
    "F1_GAMMA1",
    "F2_BETA2",
    "F2_GAMMA2",
    "F3_C",
    "TERMS",
    "FuzzyOutput",
    "FuzzyWeights",
    "MembershipSet",
    "build_skfuzzy_controllers",
    "default_memberships",
]

#: Linguistic terms of every variable, in this order: Small, Medium, Large.
TERMS: tuple[str, str, str] = ("S", "M", "L")

# Rule tables: row = first input's term (S, M, L), column = second input's term (S, M, L), entry = output term.
#: F1: rows Gd, columns Hd -> alpha1 (heading weight).
F1_ALPHA1: tuple[str, ...] = ("LLM", "LMS", "MSS")
#: F1: rows Gd, columns Hd -> gamma1 (speed weight of the direction controller).
F1_GAMMA1: tuple[str, ...] = ("SSM", "LMM", "LLM")
#: F2: rows Gd, columns Od -> beta2 (clearance weight).
F2_BETA2: tuple[str, ...] = ("MSS", "LMS", "LMS")
#: F2: rows Gd, columns Od -> gamma2 (speed weight of the safety controller).
F2_GAMMA2: tuple[str, ...] = ("MSS", "MML", "MML")
#: F3: rows Hd, columns Od -> c (share of the direction controller).
F3_C: tuple[str, ...] = ("MLL", "SML", "SSM")


@dataclass(frozen=True)
class MembershipSet:
    """Universes and S/M/L membership functions of every variable (units in the field comments).

    Each membership is given by its scikit-fuzzy shape: 3 points = ``trimf``, 4 points = ``trapmf``.
    Every breakpoint must lie on its universe grid (then interpolation of the sampled function is exact).
    """

    gd_max: float = 12.0  # [m] goal distance universe [0, gd_max]
    gd_step: float = 0.05  # [m] sampling of the Gd universe
    gd_terms: tuple[tuple[float, ...], ...] = ((0, 0, 1, 3), (1, 3, 5), (3, 5, 12, 12))  # [m]
    hd_max: float = 180.0  # [deg] heading-error universe [0, hd_max]
    hd_step: float = 1.0  # [deg]
    hd_terms: tuple[tuple[float, ...], ...] = ((0, 0, 15, 45), (15, 45, 90), (45, 90, 180, 180))  # [deg]
    od_max: float = 3.0  # [m] obstacle clearance universe [0, od_max]
    od_step: float = 0.01  # [m]
    od_terms: tuple[tuple[float, ...], ...] = (
        (0, 0, 0.25, 0.75),
        (0.25, 0.75, 1.5),
        (0.75, 1.5, 3, 3),
    )  # [m]
    out_step: float = 0.01  # [-] sampling of every output universe [0, 1]
    out_terms: tuple[tuple[float, ...], ...] = ((0, 0, 0.5), (0, 0.5, 1), (0.5, 1, 1))  # [-]

    def __post_init__(self) -> None:
        for name in ("gd", "hd", "od", "out"):
            top = 1.0 if name == "out" else getattr(self, f"{name}_max")
            step = getattr(self, f"{name}_step")
            terms = getattr(self, f"{name}_terms")
            if not (math.isfinite(top) and top > 0):
                raise ParameterError(f"MembershipSet.{name}_max must be positive, got {top!r}")
            if not (math.isfinite(step) and 0 < step < top):
                raise ParameterError(f"MembershipSet.{name}_step must lie in (0, {top}), got {step!r}")
            if len(terms) != 3:
                raise ParameterError(f"MembershipSet.{name}_terms needs 3 terms (S, M, L), got {len(terms)}")
            for t in terms:
                if len(t) not in (3, 4) or list(t) != sorted(t) or t[0] < 0 or t[-1] > top + 1e-12:
                    raise ParameterError(
                        f"MembershipSet.{name}_terms: {t!r} is not a sorted trimf/trapmf inside [0, {top}]"
                    )
                for b in t:
                    if abs(b / step - round(b / step)) > 1e-9:
                        raise ParameterError(
                            f"MembershipSet.{name}_terms: breakpoint {b} is not on the {step} grid"
                        )

    def universe(self, name: str) -> np.ndarray:
        """The sampled universe of ``gd``, ``hd``, ``od`` or ``out``."""
        top = 1.0 if name == "out" else float(getattr(self, f"{name}_max"))
        step = float(getattr(self, f"{name}_step"))
        n = round(top / step) + 1
        return np.linspace(0.0, top, n)

    def curves(self, name: str) -> np.ndarray:
        """``(3, U)`` sampled S, M, L memberships of ``name`` (skfuzzy's trimf/trapmf: :func:`trimf`)."""
        u = self.universe(name)
        rows = []
        for t in getattr(self, f"{name}_terms"):
            rows.append(trimf(u, list(t)) if len(t) == 3 else trapmf(u, list(t)))
        return np.vstack(rows).astype(float)


def trimf(x: np.ndarray, abc: Any) -> np.ndarray:
    """``skfuzzy.trimf``: the triangle ``abc`` (a <= b <= c) sampled at ``x``, computed as scikit-fuzzy computes it
    (same operations, same order, so the same bits; ``tests/test_rules_fuzzy.py`` checks it against skfuzzy)."""
    a, b, c = np.r_[abc]
    if not (a <= b <= c):
        raise ParameterError(f"trimf: {abc!r} needs a <= b <= c")
    y = np.zeros(len(x))
    if a != b:
        idx = np.nonzero(np.logical_and(a < x, x < b))[0]
        y[idx] = (x[idx] - a) / float(b - a)
    if b != c:
        idx = np.nonzero(np.logical_and(b < x, x < c))[0]
        y[idx] = (c - x[idx]) / float(c - b)
    y[np.nonzero(x == b)] = 1
    return y


def trapmf(x: np.ndarray, abcd: Any) -> np.ndarray:
    """``skfuzzy.trapmf``: the trapezoid ``abcd`` (a <= b <= c <= d) sampled at ``x``, as scikit-fuzzy computes it
    (two :func:`trimf` shoulders on a plateau of ones)."""
    a, b, c, d = np.r_[abcd]
    if not (a <= b <= c <= d):
        raise ParameterError(f"trapmf: {abcd!r} needs a <= b <= c <= d")
    y = np.ones(len(x))
    idx = np.nonzero(x <= b)[0]
    y[idx] = trimf(x[idx], np.r_[a, b, b])
    idx = np.nonzero(x >= c)[0]
    y[idx] = trimf(x[idx], np.r_[c, c, d])
    y[np.nonzero(x < a)[0]] = 0.0
    y[np.nonzero(x > d)[0]] = 0.0
    return y


def default_memberships() -> MembershipSet:
    """The membership functions of ``docs/fuzzy_rules.md``."""
    return MembershipSet()


@dataclass(frozen=True)
class FuzzyOutput:
    """One fuzzy weight update.

    Attributes:
        alpha: Heading weight of Eq (9), ``c * alpha1`` [-].
        beta: Clearance weight of Eq (9), ``(1 - c) * beta2`` [-].
        gamma: Velocity weight of Eq (9), ``c * gamma1 + (1 - c) * gamma2`` [-].
        alpha1: F1's heading weight [-], in [0, 1].
        gamma1: F1's speed weight [-].
        beta2: F2's clearance weight [-].
        gamma2: F2's speed weight [-].
        c: F3's share of the direction controller [-].
    """

    alpha: float
    beta: float
    gamma: float
    alpha1: float
    gamma1: float
    beta2: float
    gamma2: float
    c: float


def _check_table(table: tuple[str, ...]) -> None:
    """Raise :class:`ParameterError` unless ``table`` is 3 rows of 3 terms from :data:`TERMS`."""
    if len(table) != 3 or any(len(r) != 3 or set(r) - set(TERMS) for r in table):
        raise ParameterError(f"a rule table needs 3 rows of 3 terms from {TERMS}, got {table!r}")


@dataclass(frozen=True)
class FuzzyWeights:
    """The three fuzzy controllers F1, F2, F3 and their combination (section 3.2.1).

    Attributes:
        memberships: Universes and membership functions.
        f1_alpha1, f1_gamma1: F1 rule tables (rows Gd S/M/L, columns Hd S/M/L).
        f2_beta2, f2_gamma2: F2 rule tables (rows Gd, columns Od).
        f3_c: F3 rule table (rows Hd, columns Od).
    """

    memberships: MembershipSet = field(default_factory=default_memberships)
    f1_alpha1: tuple[str, ...] = F1_ALPHA1
    f1_gamma1: tuple[str, ...] = F1_GAMMA1
    f2_beta2: tuple[str, ...] = F2_BETA2
    f2_gamma2: tuple[str, ...] = F2_GAMMA2
    f3_c: tuple[str, ...] = F3_C
    # Precomputed at construction (not part of the value): sampled input memberships, the rules that conclude
    # each output term, the output memberships and the centroid weights.
    _inputs: dict[str, tuple[tuple[tuple[float, ...], ...], float, float]] = field(
        init=False, repr=False, compare=False
    )
    _rules: tuple[tuple[tuple[tuple[int, int], ...], ...], ...] = field(init=False, repr=False, compare=False)
    _out_curves: np.ndarray = field(init=False, repr=False, compare=False)
    _centroid_w: np.ndarray = field(init=False, repr=False, compare=False)
    _kernel_args: tuple[Any, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        ms = self.memberships
        inputs = {}
        for name in ("gd", "hd", "od"):
            curves = ms.curves(name)
            if (curves.max(axis=0) <= 0).any():
                raise ParameterError(f"FuzzyWeights: the {name} terms leave part of the universe uncovered")
            rows = tuple(tuple(float(x) for x in row) for row in curves)
            inputs[name] = (rows, float(ms.universe(name)[-1]), float(getattr(ms, f"{name}_step")))
        object.__setattr__(self, "_inputs", inputs)
        # Outputs in this order: alpha1, gamma1 (F1), beta2, gamma2 (F2), c (F3); for each output term the rules
        # (i, j) that conclude it.
        for t in self._tables():
            _check_table(t)
        rules = tuple(
            tuple(tuple((i, j) for i in range(3) for j in range(3) if t[i][j] == term) for term in TERMS)
            for t in self._tables()
        )
        object.__setattr__(self, "_rules", rules)
        out_u = ms.universe("out")
        object.__setattr__(self, "_out_curves", ms.curves("out")[None])  # (1, 3, U)
        dx = np.diff(out_u)
        moment = np.zeros_like(out_u)
        area = np.zeros_like(out_u)
        # Segment [x_i, x_i+1]: area dx (y_i + y_i+1) / 2, moment x_i * area + dx^2 (y_i + 2 y_i+1) / 6.
        moment[:-1] += 0.5 * dx * out_u[:-1] + dx * dx / 6.0
        moment[1:] += 0.5 * dx * out_u[:-1] + dx * dx / 3.0
        area[:-1] += 0.5 * dx
        area[1:] += 0.5 * dx
        object.__setattr__(self, "_centroid_w", np.stack([moment, area]))  # (2, U)
        object.__setattr__(self, "_kernel_args", self._compiled_args())

    def _compiled_args(self) -> tuple[Any, ...]:
        """The arguments of :func:`iaco_dwa._dwa_kernels.fuzzy_raw` after the inputs: the sampled memberships,
        universes, rule tables and centroid weights as arrays; ``()`` without numba or for an output universe of
        more than 128 samples (numpy then sums the centroid in more than one block)."""
        if not HAVE_NUMBA or self._out_curves.shape[-1] > 128:
            return ()
        names = ("gd", "hd", "od")
        rows = tuple(np.ascontiguousarray(self._inputs[n][0], dtype=float) for n in names)
        tops = np.array([self._inputs[n][1] for n in names])
        steps = np.array([self._inputs[n][2] for n in names])
        pair = np.array(
            [[0, 1], [0, 1], [0, 2], [0, 2], [1, 2]], dtype=np.int64
        )  # (g, h), (g, h), (g, o), ...
        rules = np.zeros((5, 3, 9, 2), dtype=np.int64)
        counts = np.zeros((5, 3), dtype=np.int64)
        for k, out_rules in enumerate(self._rules):
            for t, term_rules in enumerate(out_rules):
                counts[k, t] = len(term_rules)
                for r, ij in enumerate(term_rules):
                    rules[k, t, r] = ij
        curves = np.ascontiguousarray(self._out_curves[0], dtype=float)
        return (*rows, tops, steps, pair, rules, counts, curves, np.ascontiguousarray(self._centroid_w),
                float(np.finfo(float).eps))  # fmt: skip

    def _tables(self) -> tuple[tuple[str, ...], ...]:
        return (self.f1_alpha1, self.f1_gamma1, self.f2_beta2, self.f2_gamma2, self.f3_c)

    def _mu(self, name: str, x: float) -> tuple[float, ...]:
        """Memberships (S, M, L) of a crisp input (clamped to its universe), by linear interpolation."""
        rows, top, step = self._inputs[name]
        x = min(max(x, 0.0), top)
        s = x / step
        i = min(int(s), len(rows[0]) - 2)
        f = s - i
        return tuple(r[i] + (r[i + 1] - r[i]) * f for r in rows)

    def raw_outputs(self, gd: float, hd: float, od: float) -> np.ndarray:
        """``(5,)`` defuzzified ``alpha1, gamma1, beta2, gamma2, c`` (see :meth:`evaluate` for the inputs)."""
        # the same numbers by one compiled call (iaco_dwa._dwa_kernels.fuzzy_raw); a NaN input takes numpy's
        # path and its error (the kernel's int() of NaN is undefined: review s9 F3)
        if self._kernel_args and gd == gd and hd == hd and od == od:
            out = np.empty(5)
            _fuzzy_raw().direct()(float(gd), math.degrees(abs(hd)), float(od), *self._kernel_args, out)
            return out
        return self._raw_outputs_numpy(gd, hd, od)

    def _raw_outputs_numpy(self, gd: float, hd: float, od: float) -> np.ndarray:
        """:meth:`raw_outputs` in Python floats and numpy (without numba; the reference of the compiled call)."""
        g = self._mu("gd", gd)
        h = self._mu("hd", math.degrees(abs(hd)))
        o = self._mu("od", od)
        pairs = ((g, h), (g, h), (g, o), (g, o), (h, o))
        # Rule strength = min of the two memberships (AND); each output term takes the max over its rules.
        term_act = [
            [max([min(a[i], b[j]) for i, j in rules]) if rules else 0.0 for rules in out_rules]
            for (a, b), out_rules in zip(pairs, self._rules, strict=True)
        ]
        # Implication = min (clip each output term), aggregation = max over terms.
        agg = np.minimum(np.array(term_act)[:, :, None], self._out_curves).max(axis=1)
        # Centroid of the piecewise-linear aggregate as skfuzzy.defuzzify.centroid integrates it: moment and area
        # are linear in the samples, so both are one product with precomputed weights.
        # (summed by numpy over the last axis, not by BLAS, whose order depends on the CPU: iaco_dwa.dots)
        ma = (agg[:, None, :] * self._centroid_w).sum(axis=2)  # (5, 2)
        return ma[:, 0] / np.maximum(ma[:, 1], np.finfo(float).eps)

    def evaluate(self, gd: float, hd: float, od: float) -> FuzzyOutput:
        """One weight update: F1, F2, F3 and the combination.

        Args:
            gd: Distance from the robot to the goal [m] (clamped to [0, gd_max]).
            hd: Heading error, angle between the robot's heading and the direction to the goal [rad]; its
                absolute value is used (clamped to [0, hd_max]).
            od: Clearance to the nearest obstacle (surface to robot surface) [m] (clamped to [0, od_max];
                ``inf`` when no obstacle is seen).

        Returns:
            The combined weights and the five controller outputs.
        """
        a1, g1, b2, g2, c = (float(v) for v in self.raw_outputs(float(gd), float(hd), float(od)))
        return FuzzyOutput(
            alpha=c * a1,
            beta=(1.0 - c) * b2,
            gamma=c * g1 + (1.0 - c) * g2,
            alpha1=a1,
            gamma1=g1,
            beta2=b2,
            gamma2=g2,
            c=c,
        )


def build_skfuzzy_controllers(fw: FuzzyWeights | None = None) -> dict[str, Any]:
    """The same rule base as ``skfuzzy.control`` systems (slow; for cross-checks and comparisons).

    Returns:
        ``{"F1": sim, "F2": sim, "F3": sim}`` of ``ControlSystemSimulation``; inputs ``gd`` [m], ``hd`` [deg],
        ``od`` [m]; outputs ``alpha1, gamma1`` / ``beta2, gamma2`` / ``c``.
    """
    from skfuzzy import control as ctrl

    fw = fw or FuzzyWeights()
    ms = fw.memberships

    def antecedent(name: str) -> Any:
        a = ctrl.Antecedent(ms.universe(name), name)
        for term, curve in zip(TERMS, ms.curves(name), strict=True):
            a[term] = curve
        return a

    def consequent(name: str) -> Any:
        c = ctrl.Consequent(ms.universe("out"), name, defuzzify_method="centroid")
        for term, curve in zip(TERMS, ms.curves("out"), strict=True):
            c[term] = curve
        return c

    def system(in1: str, in2: str, outs: dict[str, tuple[str, ...]]) -> Any:
        a, b = antecedent(in1), antecedent(in2)
        cons = {n: consequent(n) for n in outs}
        rules = []
        for i, ti in enumerate(TERMS):
            for j, tj in enumerate(TERMS):
                rules.append(ctrl.Rule(a[ti] & b[tj], [cons[n][t[i][j]] for n, t in outs.items()]))
        return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)

    return {
        "F1": system("gd", "hd", {"alpha1": fw.f1_alpha1, "gamma1": fw.f1_gamma1}),
        "F2": system("gd", "od", {"beta2": fw.f2_beta2, "gamma2": fw.f2_gamma2}),
        "F3": system("hd", "od", {"c": fw.f3_c}),
    }


def _fuzzy_raw() -> Any:
    """:data:`iaco_dwa._dwa_kernels.fuzzy_raw` (imported at first use; its arrays are
    :meth:`FuzzyWeights._compiled_args`'s, of the types it was built for)."""
    from iaco_dwa._dwa_kernels import fuzzy_raw

    return fuzzy_raw
