"""The IDWA agents share one ``FuzzyWeights()`` (made once a process, not at every reset): the same answers as a
fresh one, and no evaluation changes it."""

from __future__ import annotations

import numpy as np

from iaco_dwa.fuzzy import FuzzyWeights
from sim.agents.idwa import IdwaAgent


def test_agents_share_the_default_fuzzy_weights() -> None:
    a, b = IdwaAgent("dwa", None), IdwaAgent("dwa", None)
    fa, fb = a._local_planner().fuzzy, b._local_planner().fuzzy
    assert fa is fb  # made once
    fresh = FuzzyWeights()
    assert fa == fresh  # the default parameters
    rng = np.random.default_rng(4)
    for _ in range(300):
        gd, hd, od = (
            rng.uniform(0, 12),
            rng.uniform(-3.2, 3.2),
            float(rng.choice([rng.uniform(0, 3), np.inf])),
        )
        assert np.array_equal(fa.raw_outputs(gd, hd, od), fresh.raw_outputs(gd, hd, od))
    assert all(np.array_equal(x, y) for x, y in zip(fa._kernel_args, fresh._kernel_args, strict=True))
