"""The escape oracle (experiments.escape): could any command sequence within the limits avoid the true motion?"""

from __future__ import annotations

import math

import numpy as np

from experiments.escape import EscapeLimits, dynabarn_escape, escape_exists


def _one(p0: tuple[float, float], vel: tuple[float, float], r: float = 0.5):  # type: ignore[no-untyped-def]
    return lambda t: np.array([[p0[0] + vel[0] * t, p0[1] + vel[1] * t]]), np.array([r])


def test_nothing_around_is_an_escape() -> None:
    e = escape_exists(
        lambda t: np.zeros((0, 2)), np.zeros(0), 0.0, (0.0, 0.0, 0.0, 0.5, 0.0), horizon=0.3, rest=1.0
    )
    assert e.escaped and e.exhaustive and e.survivors > 0


def test_a_fast_cylinder_head_on_at_half_a_metre_cannot_be_escaped() -> None:
    # 0.2 m between the surfaces, closing at 2 m/s: 0.1 s, and the robot backs off at most 0.2 m/s
    pos, radii = _one((0.875, 0.0), (-2.0, 0.0))
    e = escape_exists(pos, radii, 0.0, (0.0, 0.0, 0.0, 0.0, 0.0), horizon=1.0, rest=1.0)
    assert not e.escaped and e.exhaustive and e.survived_s < 0.5


def test_a_cylinder_crossing_ahead_is_escaped_by_braking_but_not_at_full_speed_without_braking() -> None:
    # the robot at 0.5 m/s east; a cylinder crosses its line 1.2 m ahead at 1 m/s, reaching it at t = 1 s
    pos, radii = _one((1.2, -1.0), (0.0, 1.0))
    state = (0.0, 0.0, 0.0, 0.5, 0.0)
    assert escape_exists(
        pos, radii, 0.0, state, horizon=2.0, rest=2.0, max_states=2000
    ).escaped  # (an escape need not be exhaustive)
    no_brake = EscapeLimits(accel_v=1e-6, accel_w=1e-6, v_min=0.5)  # it can only drive on as it goes
    assert not escape_exists(pos, radii, 0.0, state, limits=no_brake, horizon=2.0, rest=0.0).escaped


def test_the_escape_must_also_stop_and_stand_clear_after_the_horizon() -> None:
    # a cylinder standing 1.0 m ahead of a robot at 0.7 m/s: with full braking (0.49 m) it stops short
    pos, radii = _one((1.0 + 0.675, 0.0), (0.0, 0.0))
    assert escape_exists(
        pos, radii, 0.0, (0.0, 0.0, 0.0, 0.7, 0.0), horizon=0.5, rest=2.0, max_states=2000
    ).escaped
    weak = EscapeLimits(accel_v=0.1, accel_w=0.1)  # 2.45 m to stop, and turning away is too slow
    assert not escape_exists(
        pos, radii, 0.0, (0.0, 0.0, 0.0, 0.7, 0.0), limits=weak, horizon=0.5, rest=4.0
    ).escaped


def test_a_margin_asks_the_way_out_to_keep_that_clearance() -> None:
    # a robot that can hardly move, 0.125 m from the surface of a cylinder passing beside it at 1 m/s:
    # it escapes by standing, with a margin of 0.1 m, but not with 0.15 m
    pos, radii = _one((-2.0, 0.8), (1.0, 0.0))
    still = {"accel_v": 1e-6, "accel_w": 1e-6, "v_min": 0.0}
    state = (0.0, 0.0, 0.0, 0.0, 0.0)
    for margin, escaped in ((0.0, True), (0.1, True), (0.15, False)):
        lim = EscapeLimits(radius=0.175 + margin, **still)  # type: ignore[arg-type]
        e = escape_exists(pos, radii, 0.0, state, limits=lim, horizon=4.0, rest=0.5)
        assert e.escaped is escaped and e.exhaustive, margin


def test_dynabarn_world_24_at_0_7_is_unavoidable_once_the_cylinder_turns_back() -> None:
    # the traced state of main's default profile, seed 0 (issue 19): cylinder 3 reverses at its keyframe
    # corner between 37.0 and 37.1 s (true velocity y -0.39 -> +0.06 m/s) and runs north at up to 2 m/s
    # through the robot's way; from 37.1 s no sequence within the QBot's limits avoids it
    e = dynabarn_escape(24, 0.7, 37.1, (-2.89, 0.14, math.radians(177.0), 0.44, 0.18))
    assert not e.escaped and e.exhaustive and e.survived_s < 1.0


def test_the_command_line_ends_a_wrong_input_with_one_line_and_exit_2(capsys) -> None:  # type: ignore[no-untyped-def]
    from experiments.escape import main

    for argv in (["dynabarn:99", "1", "1,2,3,4,5"], ["rooms:3", "1", "1,2,3,4,5"], ["dynabarn:24@0", "1", "1,2,3,4,5"],
                 ["dynabarn:24", "-5", "1,2,3,4,5"], ["dynabarn:24", "1", "1,2"], ["dynabarn:24", "1", "1,2,3,nan,5"],
                 ["dynabarn:24", "1", "--horizon", "1e9", "1,2,3,4,5"],
                 ["dynabarn:24", "1", "--margin", "-0.1", "1,2,3,4,5"],
                 ["dynabarn:24", "1", "--margin", "nan", "1,2,3,4,5"]):  # fmt: skip
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("escape: error: ") and err.count("\n") == 1, (argv, err)


def test_the_answer_is_one_line_that_says_how_sure_it_is() -> None:
    from experiments.escape import Escape, describe

    assert describe(Escape(False, 0.9, 0, True, None), 37.1).startswith("no escape from 37.1 s")
    assert "not shown" in describe(Escape(False, 2.0, 0, False, None), 5.0)
    assert "dw/dt -3.5" in describe(Escape(True, 3.0, 12, True, (-0.5, -3.5)), 37.0)
