"""A new track's first velocity is its measured shift (agent.predict_first_measured, issue 19): the traced world."""

from __future__ import annotations

import math

import pytest

from experiments.escape import dynabarn_escape
from iaco_dwa.benchmarks import load_dynabarn
from sim.dynabarn import dynabarn_scenario
from sim.episode import run_episode


def test_world_54_as_published_was_avoidable_where_the_default_profile_closed_in() -> None:
    # the traced state of main's default profile, seed 0: 0.8 s before the touch, the tracker has caught up with
    # the cylinder's speed-up at its keyframe corner (22.2 s), every DWA candidate is inadmissible and the
    # evasion drives on at 0.41 m/s turning left; the oracle still finds a way out (a hard left turn)
    e = dynabarn_escape(54, 1.0, 22.7, (3.20, 1.85, math.radians(-165.0), 0.46, 0.54), max_states=5000)
    assert e.escaped


@pytest.mark.parametrize("first_measured", [False, True])
def test_world_54_as_published_no_longer_ends_with_the_robot_closing_in(first_measured: bool) -> None:
    world = {w.id: w for w in load_dynabarn()}[54]
    sc = dynabarn_scenario(world)
    sc = sc.with_(params={**sc.params, "agent.predict_first_measured": first_measured})
    r = run_episode(sc, seed=0)
    if first_measured:  # (a cylinder still runs into the robot: a collision, but not one it drove into)
        assert r.contact is None or r.contact.robot_not_closing
    else:  # the default profile's (issue 19's trace): touched at 22.8 s of the trial, closing at 0.27 m/s
        assert r.outcome == "collision" and r.contact is not None and not r.contact.robot_not_closing
