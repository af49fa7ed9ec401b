"""Both stuck rules with the exact outcome and time: 0.1 m in 15 s (standing still), 0.3 m in 30 s (confined).

The rule is fed positions once a control tick (t = 0.1, 0.2, ... s, as ``after_step`` does), so a robot that
never moves is ``stuck`` at the first tick at which 15 s of samples lie behind the first one: t = 15.1 s.
"""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace

import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from sim.episode import EpisodeOptions, NavigationTask, run_episode
from sim.robot import RobotParams
from sim.scenarios import get_scenario
from sim.sensors import RangeRingParams

DT = 0.1


def _end(path: Callable[[float], tuple[float, float]], until: float = 60.0, **opts: float) -> float | None:
    """Feed ``path(t)`` once a tick until the task says ``stuck``; the time it did, or None."""
    task = NavigationTask(get_scenario("carton_room"), RobotParams(), RangeRingParams(), EpisodeOptions(**opts),
                          np.random.default_rng(0))  # fmt: skip
    for k in range(1, round(until / DT) + 1):
        t = k * DT
        task._check_stuck(t, *path(t))
        if task.outcome is not None:
            assert task.outcome == "stuck"
            return t
    return None


def test_standing_still_is_stuck_after_exactly_the_first_window() -> None:
    assert _end(lambda t: (1.0, 2.0)) == pytest.approx(15.1, abs=1e-9)
    assert _end(lambda t: (1.0, 2.0), stuck_window=20.0) == pytest.approx(20.1, abs=1e-9)
    assert _end(lambda t: (1.0, 2.0), stuck_window=20.0, confined_window=18.0) == pytest.approx(
        18.1, abs=1e-9
    )


def test_creeping_inside_the_first_disc_is_caught_by_the_second_rule() -> None:
    # 0.1 m every 14 s: it leaves each 0.1 m disc within 15 s, but covers only 0.214 m in 30 s
    assert _end(lambda t: (t * 0.1 / 14.0, 0.0)) == pytest.approx(30.1, abs=1e-9)
    # 0.1 m every 16 s: it stays 15 s within 0.1 m, so the first rule ends it (at 15.1 s)
    assert _end(lambda t: (t * 0.1 / 16.0, 0.0)) == pytest.approx(15.1, abs=1e-9)


def test_moving_on_is_never_stuck() -> None:
    assert _end(lambda t: (t * 0.3 / 28.0, 0.0), until=90.0) is None  # 0.3 m every 28 s
    assert _end(lambda t: (t * 0.1 / 14.0, 0.0), until=90.0, confined_window=0.0) is None  # second rule off


def test_reaching_the_disc_edge_counts_as_leaving_it() -> None:
    # hopping between x = 0 and x = 0.1 m: every 15 s window has a sample exactly 0.1 m from its first one, so
    # the first rule never fires; all within 0.3 m, the second one does
    assert _end(lambda t: (0.1 * (round(t / DT) % 2), 0.0)) == pytest.approx(30.1, abs=1e-9)
    # and exactly 0.3 m apart, neither does
    assert _end(lambda t: (0.3 * (round(t / DT) % 2), 0.0), until=90.0) is None


def test_sideways_moves_count_like_forward_ones() -> None:
    # the disc is round in y too: jitter of 0.05 m in y stays inside the 0.1 m disc (stuck at 15.1 s) ...
    assert _end(lambda t: (1.0, 2.0 + 0.05 * (round(t / DT) % 2))) == pytest.approx(15.1, abs=1e-9)
    # ... and 0.15 m in y leaves it at every tick, but stays inside the 0.3 m disc (confined at 30.1 s)
    assert _end(lambda t: (1.0, 2.0 + 0.15 * (round(t / DT) % 2))) == pytest.approx(30.1, abs=1e-9)
    assert _end(lambda t: (1.0, 2.0 - 0.15 * (round(t / DT) % 2))) == pytest.approx(30.1, abs=1e-9)


def _outcomes(samples: list[tuple[float, float, float]], **opts: float) -> list[str | None]:
    """Feed the samples ``(t, x, y)`` as given (any times); the outcome after each."""
    task = NavigationTask(get_scenario("carton_room"), RobotParams(), RangeRingParams(), EpisodeOptions(**opts),
                          np.random.default_rng(0))  # fmt: skip
    out = []
    for t, x, y in samples:
        task._check_stuck(t, x, y)
        out.append(task.outcome)
    return out


def test_the_window_starts_at_the_first_sample_inside_it() -> None:
    # at t = 20 s the 15 s window starts at t = 5 s: a far sample 0.5 s before that is left out (stuck) ...
    still = [(float(t), 1.0, 1.0) for t in range(5, 21)]
    assert _outcomes([(4.5, 0.0, 0.0), *still]) == [None] * 16 + ["stuck"]
    # ... one exactly at its start (up to the rule's 1e-9 s tolerance) is in it (it left: not stuck)
    edge = 20.0 - 15.0 - 1e-9
    assert _outcomes([(edge, 0.0, 0.0), *still[1:]]) == [None] * 16


def test_a_window_is_full_at_its_length_up_to_1e_9_s() -> None:
    w = 15.0 - 1e-9  # the age at which the rule (t - first >= window - 1e-9) first looks
    assert _outcomes([(0.0, 1.0, 1.0), (w, 1.0, 1.0)]) == [None, "stuck"]
    assert _outcomes([(0.0, 1.0, 1.0), (w - 1e-6, 1.0, 1.0)]) == [None, None]
    # the second rule: it left the 0.1 m disc (to x = 1.2) but stayed within 0.3 m for 30 s - 1e-9
    moved = [(0.0, 1.0, 1.0), (15.0, 1.2, 1.0)]
    assert _outcomes([*moved, (30.0 - 1e-9, 1.0, 1.0)]) == [None, None, "stuck"]
    assert _outcomes([*moved, (30.0 - 1e-9 - 1e-6, 1.0, 1.0)]) == [None, None, None]


def test_a_robot_that_cannot_drive_ends_stuck_at_15_1_s() -> None:
    # every motor cut to zero torque from the start: the first rule, at its exact time
    s = get_scenario("carton_room").with_(params={"fault.torque_cut_at": 0.0, "fault.torque_cut_factor": 0.0},
                                          time_limit=40.0)  # fmt: skip
    r = run_episode(s)
    assert r.outcome == "stuck" and r.time == pytest.approx(15.1, abs=1e-6)
    r = run_episode(s.with_(params={**dict(s.params), "episode.stuck_window": 12.0}))
    assert r.outcome == "stuck" and r.time == pytest.approx(12.1, abs=1e-6)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(physics_dt=0.0), "physics_dt must be positive"),
        (dict(control_dt=-0.1), "control_dt must be positive"),
        (dict(video_fps=float("nan")), "video_fps must be positive"),
        (dict(stuck_distance=0.0), "stuck_distance must be positive"),
        (dict(confined_distance=float("inf")), "confined_distance must be positive"),
        (dict(stuck_window=-1.0), "stuck_window must be >= 0"),
        (dict(confined_window=float("inf")), "confined_window must be >= 0"),
        (dict(control_dt=0.105), "control_dt must be a whole multiple of physics_dt"),
    ],
)
def test_episode_options_reject_each_bad_value(kw: dict[str, float], message: str) -> None:
    with pytest.raises(ParameterError, match=f"^EpisodeOptions\\.{message}"):
        EpisodeOptions(**kw)


def test_a_ratio_off_by_exactly_the_tolerance_is_whole() -> None:
    # control_dt / physics_dt = 1e-8 / 0.01 = 1e-6 exactly, off a whole number by the 1e-6 the check allows:
    # it passes as whole, and the range check names the real fault
    with pytest.raises(ParameterError, match="^EpisodeOptions.control_dt must lie in"):
        EpisodeOptions(control_dt=1e-8, physics_dt=0.01)


def test_episode_options_accept_the_edges() -> None:
    EpisodeOptions(stuck_window=0.0, confined_window=0.0)  # 0 disables the rules
    EpisodeOptions(control_dt=0.05, physics_dt=0.002)  # 25 steps a tick
    EpisodeOptions(control_dt=0.01, physics_dt=0.01)  # one step a tick (0.01 s: the coarsest physics_dt)


class _Bot:
    """A stand-in for the QBot: a pose set by the test, a contact flag."""

    def __init__(self) -> None:
        self.xy = (0.0, 0.0)
        self.touching = False

    def pose(self) -> tuple[float, float, float]:
        return (*self.xy, 0.0)

    def touching_obstacle(self) -> bool:
        return self.touching


def _task(**opts: float) -> tuple[NavigationTask, _Bot]:
    sc = get_scenario("carton_room").with_(goal=(3.0, 1.0), goal_tolerance=0.5)
    task = NavigationTask(
        sc, RobotParams(), RangeRingParams(), EpisodeOptions(**opts), np.random.default_rng(0)
    )
    bot = _Bot()
    task.qbot = bot  # type: ignore[assignment]
    task.scanner = SimpleNamespace(scan=lambda: "scan")  # type: ignore[assignment]
    return task, bot


def _tick(task: NavigationTask, t: float) -> str | None:
    task.after_step(SimpleNamespace(data=SimpleNamespace(time=t)))  # type: ignore[arg-type]
    return task.outcome


def test_reached_is_within_the_goal_tolerance_in_both_axes() -> None:
    task, bot = _task()  # goal (3, 1), tolerance 0.5 m
    for xy in ((3.0, 1.6), (2.4, 1.0), (3.4, 1.4)):  # 0.6 m off in y, in x; 0.57 m off diagonally
        bot.xy = xy
        assert _tick(task, 0.1) is None, xy
    for xy in ((3.5, 1.0), (3.0, 1.5)):  # exactly on the tolerance circle, in x and in y
        task, bot = _task()
        bot.xy = xy
        assert _tick(task, 0.1) == "reached" and task.last_scan == "scan"


def test_contact_is_a_collision_and_counts_each_tick() -> None:
    task, bot = _task()
    bot.xy, bot.touching = (3.0, 1.0), True  # touching beats being at the goal
    assert _tick(task, 0.1) == "collision" and task.collision_ticks == 1
    assert _tick(task, 0.2) == "collision" and task.collision_ticks == 2


def test_the_stuck_rules_run_from_after_step_unless_disabled() -> None:
    task, bot = _task(stuck_window=0.5, confined_window=0.0)  # a window under a second still counts
    bot.xy = (1.0, 1.0)
    outcomes = [_tick(task, k * DT) for k in range(1, 8)]
    assert outcomes == [None] * 5 + ["stuck", "stuck"]  # 0.5 s after the first sample at 0.1 s
    task, bot = _task(stuck_window=0.0)  # 0 disables both rules, the confined one too
    bot.xy = (1.0, 1.0)
    assert all(_tick(task, k * DT) is None for k in range(1, 400))
    task, bot = _task(stuck_window=0.5, confined_window=0.0)
    for k in range(1, 8):  # moving 0.1 m a tick in x, or in y: never stuck
        bot.xy = (0.1 * k, 1.0) if k % 2 else (1.0, 0.1 * k)
        assert _tick(task, k * DT) is None
