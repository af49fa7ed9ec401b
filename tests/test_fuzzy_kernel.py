"""The compiled fuzzy weight update (:func:`iaco_dwa._dwa_kernels.fuzzy_raw`) gives the Python/numpy update's
numbers to the bit (issue 17): the weights enter the behaviour fingerprint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iaco_dwa._kernels import HAVE_NUMBA
from iaco_dwa.fuzzy import FuzzyWeights, MembershipSet

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="the compiled update needs numba")


def _inputs(rng: np.random.Generator, n: int) -> list[tuple[float, float, float]]:
    edges = [0.0, -0.0, -1.0, 1e-12, 0.05, 3.0, 12.0, 12.5, math.inf]
    out = []
    for k in range(n):
        gd = float(rng.choice(edges)) if k % 4 == 0 else float(rng.uniform(0, 14))
        hd = (
            float(rng.choice([0.0, math.pi, -2.0, math.radians(45.0)]))
            if k % 5 == 0
            else float(rng.uniform(-4, 4))
        )
        od = (
            float(rng.choice([0.0, 0.25, 0.75, 3.0, 7.0, math.inf]))
            if k % 3 == 0
            else float(rng.uniform(0, 3.5))
        )
        if k % 7 == 0:  # on the universes' grids
            gd, od = round(gd / 0.05) * 0.05 if math.isfinite(gd) else gd, round(min(od, 5.0) / 0.01) * 0.01
        out.append((gd, hd, od))
    return out


@pytest.mark.parametrize("seed", range(3))
def test_the_compiled_update_is_the_numpy_update(seed: int) -> None:
    fw = FuzzyWeights()
    assert fw._kernel_args  # the default rule base is compiled
    rng = np.random.default_rng(seed)
    for gd, hd, od in _inputs(rng, 3000):
        got, want = fw.raw_outputs(gd, hd, od), fw._raw_outputs_numpy(gd, hd, od)
        assert got.dtype == want.dtype and got.tobytes() == want.tobytes(), (gd, hd, od)


def test_another_rule_base_and_a_fine_output_universe() -> None:
    """Other tables and memberships are compiled too; an output universe of more than 128 samples (numpy sums
    it in two blocks) takes the numpy update."""
    other = FuzzyWeights(f1_alpha1=("SSS", "MML", "LLL"), f3_c=("SMS", "LLS", "MSM"),
                         memberships=MembershipSet(od_max=4.0, od_terms=((0, 0, 0.5, 1), (0.5, 1, 2), (1, 2, 4, 4))))  # fmt: skip
    assert other._kernel_args
    rng = np.random.default_rng(7)
    for gd, hd, od in _inputs(rng, 1000):
        assert other.raw_outputs(gd, hd, od).tobytes() == other._raw_outputs_numpy(gd, hd, od).tobytes()
    fine = FuzzyWeights(memberships=MembershipSet(out_step=0.005))
    assert not fine._kernel_args
    assert fine.raw_outputs(2.0, 0.3, 0.4).tobytes() == fine._raw_outputs_numpy(2.0, 0.3, 0.4).tobytes()


def test_a_nan_input_is_numpys_error() -> None:
    """NaN in any input: the compiled path raises numpy's error, it does not index its tables with the int of
    NaN (review s9 F3); inf is clamped by both."""
    fw = FuzzyWeights()
    for args in ((math.nan, 0.1, 0.5), (2.0, math.nan, 0.5), (2.0, 0.1, math.nan)):
        with pytest.raises(ValueError, match="cannot convert float NaN to integer"):
            fw._raw_outputs_numpy(*args)
        with pytest.raises(ValueError, match="cannot convert float NaN to integer"):
            fw.raw_outputs(*args)
        with pytest.raises(ValueError, match="cannot convert float NaN to integer"):
            fw.evaluate(*args)
