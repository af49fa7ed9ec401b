"""Fuzzy weights: ranges, the skfuzzy.control cross-check, the phases of section 3.2.1."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from iaco_dwa.errors import ParameterError
from iaco_dwa.fuzzy import FuzzyWeights, MembershipSet, build_skfuzzy_controllers

FW = FuzzyWeights()

# skfuzzy.control 0.5.0 calls np.maximum with three positional arguments (deprecated in numpy 2).
pytestmark = pytest.mark.filterwarnings("ignore:Passing more than 2 positional:DeprecationWarning")


@given(
    gd=st.floats(0.0, 20.0),
    hd=st.floats(-math.pi, math.pi),
    od=st.one_of(st.floats(0.0, 5.0), st.just(math.inf)),
)
def test_outputs_stay_in_range(gd: float, hd: float, od: float) -> None:
    o = FW.evaluate(gd, hd, od)
    for v in (o.alpha1, o.gamma1, o.beta2, o.gamma2, o.c):
        assert 0.0 <= v <= 1.0
    assert o.alpha == pytest.approx(o.c * o.alpha1)
    assert o.beta == pytest.approx((1 - o.c) * o.beta2)
    assert o.gamma == pytest.approx(o.c * o.gamma1 + (1 - o.c) * o.gamma2)
    assert 0.0 <= o.alpha <= 1.0 and 0.0 <= o.beta <= 1.0 and 0.0 <= o.gamma <= 1.0


def test_numpy_path_equals_skfuzzy_control() -> None:
    sims = build_skfuzzy_controllers(FW)
    worst = 0.0
    for gd, hd_deg, od in itertools.product(
        [0.0, 1.7, 4.2, 9.0], [0.0, 30.0, 70.0, 150.0], [0.05, 0.6, 1.1, 2.9]
    ):
        ours = FW.raw_outputs(gd, math.radians(hd_deg), od)
        f1, f2, f3 = sims["F1"], sims["F2"], sims["F3"]
        f1.input["gd"], f1.input["hd"] = gd, hd_deg
        f2.input["gd"], f2.input["od"] = gd, od
        f3.input["hd"], f3.input["od"] = hd_deg, od
        for s in (f1, f2, f3):
            s.compute()
        ref = [
            f1.output["alpha1"],
            f1.output["gamma1"],
            f2.output["beta2"],
            f2.output["gamma2"],
            f3.output["c"],
        ]
        worst = max(worst, float(np.abs(ours - np.array(ref)).max()))
    assert worst < 1e-3


def test_phase1_start_far_from_everything() -> None:
    o = FW.evaluate(gd=11.3, hd=0.0, od=3.0)
    assert o.gamma1 > 0.6 and o.gamma2 > 0.6  # larger speed parameters
    assert o.beta2 < 0.3  # smaller obstacle parameter
    assert o.c > 0.6  # direction preferred


def test_phase2_near_an_obstacle() -> None:
    o = FW.evaluate(gd=7.0, hd=math.radians(100), od=0.1)
    assert o.alpha1 < 0.3  # smaller orientation parameter
    assert o.beta2 > 0.6  # larger obstacle parameter
    assert o.c < 0.4  # safety preferred
    assert o.beta > FW.evaluate(gd=7.0, hd=math.radians(100), od=3.0).beta


def test_phase3_approaching_the_target() -> None:
    free = FW.evaluate(gd=0.8, hd=0.0, od=3.0)
    assert free.alpha1 > 0.6 and free.gamma1 < 0.3 and free.gamma2 < 0.3 and free.beta2 < 0.3
    assert free.c > 0.6
    blocked = FW.evaluate(gd=0.8, hd=0.0, od=0.1)
    assert blocked.alpha1 > 0.6
    assert 0.3 < blocked.gamma2 < 0.7 and 0.3 < blocked.beta2 < 0.7  # appropriate, not large


@pytest.mark.parametrize("hd_deg", [0.0, 20.0, 45.0, 90.0, 170.0])
def test_c_larger_far_from_obstacles(hd_deg: float) -> None:
    near = [FW.evaluate(5.0, math.radians(hd_deg), od).c for od in np.linspace(0.0, 0.25, 6)]
    far = [FW.evaluate(5.0, math.radians(hd_deg), od).c for od in np.linspace(1.5, 3.0, 6)]
    assert min(far) > max(near)


def test_inputs_are_clamped() -> None:
    assert FW.evaluate(50.0, 0.0, math.inf) == FW.evaluate(12.0, 0.0, 3.0)
    assert FW.evaluate(3.0, -0.5, 1.0) == FW.evaluate(3.0, 0.5, 1.0)


def test_memberships_validated() -> None:
    with pytest.raises(ParameterError, match="not on the"):
        MembershipSet(od_terms=((0, 0, 0.255, 0.75), (0.25, 0.75, 1.5), (0.75, 1.5, 3, 3)))
    with pytest.raises(ParameterError, match="uncovered"):
        FuzzyWeights(MembershipSet(od_terms=((0, 0, 0.2, 0.3), (0.5, 0.75, 1.5), (0.75, 1.5, 3, 3))))
    with pytest.raises(ParameterError, match="rule table"):
        FuzzyWeights(f3_c=("MLL", "SML", "SSX"))
