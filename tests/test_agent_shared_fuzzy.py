"""The IDWA agents share one ``FuzzyWeights()`` (made once a process, not at every reset): the same answers as a
fresh one, and no evaluation changes it."""

from __future__ import annotations

import numpy as np
import pytest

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


def test_an_agent_subclasss_old_can_see_hook_is_still_asked(monkeypatch: pytest.MonkeyPatch) -> None:
    """Review s10 F3: ``IdwaAgent._can_see`` (the sub-goals' line of sight before the compiled Sight) may still
    be defined by a subclass: it is asked, not silently skipped (here set on the class the scenario's agent is)."""
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    sc = get_scenario("carton_room")
    plain = run_episode(sc)
    calls: list[int] = []

    def can_see(self: IdwaAgent, p: object, q: object) -> bool:
        calls.append(1)
        return self._route.grid.line_of_sight(p, q, clearance=self.cfg.robot_radius + self.cfg.aim_margin)

    monkeypatch.setattr(IdwaAgent, "_can_see", can_see, raising=False)
    mine = run_episode(sc)
    assert calls and mine.reached
    assert (mine.time, mine.path_length) == (plain.time, plain.path_length)  # the same rule: the same run
