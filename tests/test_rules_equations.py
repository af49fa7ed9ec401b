"""The colony's equations by hand: Eq (1) both readings (angle and line factor), Eq (8)'s adaptive rho,
Eqs (5)-(7)'s reward and punishment and the classic ant-system update, each with numbers worked out here."""

from __future__ import annotations

import numpy as np
import pytest

from iaco_dwa.colony.equations import (
    adaptive_rho,
    angle_factor,
    ant_system_update,
    line_factor,
    reward_punish_update,
)


def test_angle_factor_is_east_offset_over_distance_floored() -> None:
    goal = (5, 1)  # (row, col)
    cells = np.array([[2, 5], [5, 1], [1, 1], [4.5, 1.5]])
    # (2, 5): 4 columns east, 3 rows: 4 / 5; the goal itself: 1; due north of it: 0, floored; half a cell
    # diagonally: 0.5 / 0.707
    assert angle_factor(cells, goal, 0.1) == pytest.approx([0.8, 1.0, 0.1, 0.5 / np.hypot(0.5, 0.5)])


def test_line_factor_is_the_cosine_to_the_start_goal_line_floored() -> None:
    start, goal = (1, 2), (4, 6)  # S -> T is (3, 4), 5 long
    cells = np.array([[1, 2], [4, 2], [0, 6], [4, 5], [4, 5.5], [4, 6], [7, 6]])
    expect = [1.0, 0.8, 0.6, 0.8, 0.8, 1.0, 0.05]  # ..., 1 cell and 0.5 cell west of T, T itself, behind T
    assert line_factor(cells, start, goal, 0.05) == pytest.approx(expect)
    # a start 1 cell from the goal: a cell beside the goal is at right angles
    assert line_factor(np.array([[3, 6]]), (4, 5), goal, 0.05) == pytest.approx([0.05])
    # start = goal: no line, every cell 1
    assert line_factor(np.array([[0, 0], [3, 6]]), goal, goal, 0.05).tolist() == [1.0, 1.0]


def test_adaptive_rho_follows_eq_8_and_starts_at_rho_min() -> None:
    assert adaptive_rho(5, 10, 0.1, 0.5, 3.0, 4.0) == pytest.approx(0.1 + 0.4 * 0.5 * 0.75)
    assert adaptive_rho(5, 10, 0.1, 0.5, 0.25, 0.5) == pytest.approx(0.1 + 0.4 * 0.5 * 0.5)  # lengths under 1
    assert adaptive_rho(5, 10, 0.1, 0.5, 6.0, 4.0) == pytest.approx(
        0.1 + 0.4 * 0.5
    )  # L_sg / L_gb capped at 1
    assert adaptive_rho(5, 10, 0.1, 0.5, 3.0, float("inf")) == 0.1  # no best yet
    assert adaptive_rho(5, 10, 0.1, 0.5, 3.0, 0.0) == 0.1


def test_reward_and_punishment_by_hand() -> None:
    tau = np.ones((3, 8))
    best, worst = (np.array([0]), np.array([1])), (np.array([2]), np.array([3]))
    reward_punish_update(tau, 0.5, 2.0, best, 4.0, worst, 6.0, 0.0, 10.0)
    # evaporate to 0.5; best += 0.5 * 2 / 4; worst -= 0.5 * 2 * 2 / (4 + 6)
    assert tau[0, 1] == pytest.approx(0.75) and tau[2, 3] == pytest.approx(0.3) and tau[1, 0] == 0.5
    tau = np.ones((3, 8))
    reward_punish_update(tau, 0.5, 2.0, best, 4.0, None, 6.0, 0.4, 0.6)  # no punishment; both bounds
    assert tau[0, 1] == 0.6 and tau[2, 3] == 0.5 and tau.min() == 0.5
    tau = np.ones((3, 8))
    reward_punish_update(tau, 0.5, 2.0, best, 4.0, worst, 6.0, 0.45, 1.0)
    assert tau[2, 3] == 0.45  # clamped from below in place


def test_ant_system_update_by_hand() -> None:
    tau = np.ones((2, 8))
    e1, e2 = (np.array([0, 0]), np.array([1, 1])), (np.array([1]), np.array([2]))  # e1 visits (0, 1) twice
    ant_system_update(tau, 0.5, 2.0, [e1, e2], [4.0, 8.0], 0.3, 10.0)
    assert tau[0, 1] == pytest.approx(0.5 + 2 * 0.5) and tau[1, 2] == pytest.approx(0.75) and tau[0, 0] == 0.5
    ant_system_update(tau, 0.5, 2.0, [e1], [1.0], 0.3, 1.2)
    assert tau[0, 1] == 1.2 and tau[1, 0] == 0.3  # clamped both ways, in place
    with pytest.raises(ValueError):
        ant_system_update(tau, 0.5, 2.0, [e1, e2], [4.0], 0.3, 10.0)  # a length for every path


# -- ACOParams: each check at its edge, with its message ------------------------------------------------------


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(n_ants=True), "ACOParams.n_ants must be a whole number >= 1, got True"),
        (dict(Q=float("inf")), "ACOParams.Q must be finite, got inf"),
        (dict(alpha=-1e-9), "ACOParams.alpha must be >= 0, got -1e-09"),
        (dict(lam=-1.0), "ACOParams.lam must be >= 0, got -1.0"),
        (dict(rho=0.0), "ACOParams.rho must lie in (0, 1), got 0.0"),
        (dict(rho_max=1.0), "ACOParams.rho_max must lie in (0, 1), got 1.0"),
        (dict(rho=1.5), "ACOParams.rho must lie in (0, 1), got 1.5"),
        (dict(Q=0.0), "ACOParams.Q must be > 0, got 0.0"),
        (dict(q0=1.5), "ACOParams.q0 must lie in [0, 1], got 1.5"),
        (dict(tau0=-1.0), "ACOParams.tau0 must be > 0 (or None), got -1.0"),
        (dict(tau0=0.0), "ACOParams.tau0 must be > 0 (or None), got 0.0"),
        (dict(tau_min=0.0), "ACOParams needs 0 < tau_min <= 1 <= tau_max (multiples of tau0), got 0.0, "),
        (
            dict(tau_min=1.5, tau_max=2.0),
            "ACOParams needs 0 < tau_min <= 1 <= tau_max (multiples of tau0), got 1.5",
        ),
        (
            dict(tau_max=0.5, tau_min=0.1),
            "ACOParams needs 0 < tau_min <= 1 <= tau_max (multiples of tau0), got 0.1",
        ),
        (dict(mu_min=0.0), "ACOParams.mu_min must lie in (0, 1], got 0.0"),
        (dict(mu_min=1.5), "ACOParams.mu_min must lie in (0, 1], got 1.5"),
        (dict(robot_radius=-0.1), "ACOParams.robot_radius must be >= 0 m, got -0.1"),
        (dict(smoothing="spline?"), "ACOParams.smoothing must be one of "),
        (dict(mu_mode="LINE"), "ACOParams.mu_mode must be x_axis or line, got 'LINE'"),
        (dict(dead_end="PUNISH"), "ACOParams.dead_end must be drop, punish or backtrack, got 'PUNISH'"),
    ],
)
def test_aco_params_reject_each_bad_value(kw: dict[str, object], message: str) -> None:
    from iaco_dwa.colony.params import ACOParams
    from iaco_dwa.errors import ParameterError

    with pytest.raises(ParameterError) as e:
        ACOParams(**kw)  # type: ignore[arg-type]
    assert str(e.value).startswith(message), str(e.value)


def test_aco_params_accept_the_edges_and_the_presets_differ_as_documented() -> None:
    from dataclasses import replace

    from iaco_dwa.colony.params import HAVE_NUMBA, ACOParams
    from iaco_dwa.smoothing import METHODS

    ok = ACOParams(rho_min=0.3, rho_max=0.3, q0=1.0, tau_min=1.0, tau_max=1.0, mu_min=1.0, robot_radius=0.0,
                   alpha=0.0, mu_mode="line", dead_end="punish", smoothing=METHODS[-1])  # fmt: skip
    assert (ok.rho_min, ok.q0, ok.tau_min, ok.mu_min, ok.mu_mode, ok.dead_end) == (
        0.3,
        1.0,
        1.0,
        1.0,
        "line",
        "punish",
    )
    assert ACOParams(backend="numpy").backend == "numpy"
    if HAVE_NUMBA:
        assert ACOParams(backend="numba").backend == "numba"
    c = ACOParams.classic()
    assert (c.angle_heuristic, c.adaptive_q0, c.reward_punish, c.adaptive_rho, c.optimise_path, c.q0) == (
        False, False, False, False, False, 0.0)  # fmt: skip
    assert all(type(x) is bool for x in (c.angle_heuristic, c.adaptive_q0, c.reward_punish, c.adaptive_rho))
    assert ACOParams.classic(n_ants=7).n_ants == 7 and ACOParams.classic(n_ants=7).q0 == 0.0
    s1 = ACOParams.simulation1(n_ants=9)
    assert (
        s1.optimise_path is False
        and s1.n_ants == 9
        and s1 == replace(ACOParams(), optimise_path=False, n_ants=9)
    )


def test_a_numba_backend_without_numba_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    import iaco_dwa.colony.params as params
    from iaco_dwa.errors import ParameterError

    monkeypatch.setattr(params, "HAVE_NUMBA", False)
    with pytest.raises(ParameterError, match="^ACOParams.backend='numba' but numba is not installed$"):
        params.ACOParams(backend="numba")
    assert params.ACOParams(backend="numpy").backend == "numpy" and params.ACOParams().backend == "auto"
