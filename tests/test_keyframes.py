"""Keyframed movers (sim/keyframes.py): DynaBARN's Catmull-Rom motion, looping, in the scene and in episodes."""

from __future__ import annotations

from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from sim.episode import run_episode
from sim.keyframes import KeyframedMover, spline_tangents
from sim.moving import MovingObstacles, MovingParams, corridor_grid, positions_at
from sim.robot import element_id
from sim.scenarios import Scenario
from sim.scene import build_scene, compile_scene

WP = ((0.0, 0.0, 0.0), (2.0, 2.0, 0.0), (3.0, 2.0, 2.0), (5.0, -1.0, 3.0))
SQUARE = ((0.0, 0.0, 0.0), (1.0, 2.0, 0.0), (2.0, 2.0, 2.0), (3.0, 0.0, 2.0), (4.0, 0.0, 0.0))


def test_spline_passes_through_every_waypoint_and_loops() -> None:
    mv = KeyframedMover(WP)
    for t, x, y in WP[:-1]:
        assert mv.position(t) == pytest.approx((x, y), abs=1e-12)
    assert mv.position(5.0) == pytest.approx((0.0, 0.0))  # at the period: back to the first waypoint
    assert mv.period == 5.0
    for t in (0.3, 1.7, 2.5, 4.2):
        assert mv.position(t + 5.0) == pytest.approx(mv.position(t), abs=1e-12)
        assert mv.position(t + 15.0) == pytest.approx(mv.position(t), abs=1e-9)
    once = KeyframedMover(WP, loop=False)
    assert once.position(7.0) == (-1.0, 3.0)  # stays at the last waypoint
    assert mv.position(-1.0) == (0.0, 0.0)


def test_tangents_as_in_the_benchmark_readme() -> None:
    p = np.array([w[1:] for w in WP])
    m = spline_tangents(p)
    assert m[1].tolist() == ((p[2] - p[0]) / 2).tolist()
    assert m[2].tolist() == ((p[3] - p[1]) / 2).tolist()
    assert m[0].tolist() == ((p[1] - p[0]) / 2).tolist()  # open: half the chord to the neighbour
    assert m[-1].tolist() == ((p[-1] - p[-2]) / 2).tolist()
    q = np.array([w[1:] for w in SQUARE])
    mq = spline_tangents(q)
    assert mq[0].tolist() == mq[-1].tolist() == ((q[1] - q[-2]) / 2).tolist()  # closed curve


def test_hermite_formula_and_closed_curve_continuity() -> None:
    mv = KeyframedMover(WP)
    p = np.array([w[1:] for w in WP])
    m = spline_tangents(p)
    s = 0.3  # on segment 1 (t 2..3)
    h = (2 * s**3 - 3 * s**2 + 1) * p[1] + (-2 * s**3 + 3 * s**2) * p[2]
    h = h + (s**3 - 2 * s**2 + s) * m[1] + (s**3 - s**2) * m[2]
    assert mv.position(2.3) == pytest.approx(tuple(h), abs=1e-12)
    sq = KeyframedMover(SQUARE)
    eps = 1e-6
    # closed: no jump at the loop's seam, and the same direction of motion on both sides of it
    before, after = np.array(sq.position(4.0 - eps)), np.array(sq.position(4.0 + eps))
    assert np.hypot(*(after - before)) < 1e-5
    v_before = (np.array(sq.position(4.0 - eps)) - np.array(sq.position(4.0 - 2 * eps))) / eps
    v_after = (np.array(sq.position(4.0 + 2 * eps)) - np.array(sq.position(4.0 + eps))) / eps
    assert v_before == pytest.approx(v_after, rel=1e-3)
    lin = KeyframedMover(WP, interpolation="linear")
    assert lin.position(1.0) == pytest.approx((1.0, 0.0))


def test_bad_keyframes_are_refused() -> None:
    with pytest.raises(ParameterError, match="increase strictly"):
        KeyframedMover(((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)))
    with pytest.raises(ParameterError, match="start at 0"):
        KeyframedMover(((1.0, 0.0, 0.0), (2.0, 1.0, 0.0)))
    with pytest.raises(ParameterError, match="interpolation"):
        KeyframedMover(WP, interpolation="cubic")
    with pytest.raises(ParameterError, match=r"keyframed\[0\]"):
        MovingParams(keyframed=({"points": []},))  # type: ignore[arg-type]


def test_tables_become_movers_after_the_scripted_obstacles() -> None:
    p = MovingParams(
        obstacles=((1.0, 1.0, 1.0, 1.0, 0.0, 0.3, 0.0),),
        keyframed=({"waypoints": [list(w) for w in WP], "radius": 0.4},),  # type: ignore[arg-type]
    )
    assert p.radii.tolist() == [0.3, 0.4]
    assert p.moving_indices == [1]
    assert positions_at(p, 2.0).tolist() == [[1.0, 1.0], [2.0, 0.0]]


def test_mocap_body_follows_the_function_in_an_episode() -> None:
    wp = [[0.0, 6.0, 0.5], [2.0, 5.0, 1.5], [4.0, 6.0, 2.5], [6.0, 7.0, 1.5], [8.0, 6.0, 0.5]]
    sc = Scenario(
        name="kf", description="a keyframed mover", grid=corridor_grid(8.0, 3.0), start=(0.5, 1.5, 0.0),
        goal=(2.0, 1.5), goal_tolerance=0.2, time_limit=3.0,
        params={"moving.keyframed": [{"waypoints": wp, "radius": 0.3}]},
    )  # fmt: skip
    hook = MovingObstacles(MovingParams(keyframed=({"waypoints": wp, "radius": 0.3},)))  # type: ignore[arg-type]
    spec = build_scene(sc.grid, sc.start)
    hook.add_to_spec(spec)
    m = compile_scene(spec)
    d = mujoco.MjData(m)
    hook.attach(SimpleNamespace(model=m, data=d), None)
    body = element_id(m, mujoco.mjtObj.mjOBJ_BODY, "moving_0")
    for t in (0.0, 1.3, 3.7, 9.1):
        d.time = t
        hook.before_step(None)
        mujoco.mj_forward(m, d)
        assert d.xpos[body, :2] == pytest.approx(hook.params.keyframed[0].position(t), abs=1e-12)


def test_a_keyframed_mover_in_an_episode_is_a_physical_obstacle_where_the_function_says() -> None:
    # a fast mover (3.5 m/s) runs down the corridor's middle onto the start: no way out of its path
    wp = [[0.0, 4.0, 1.5], [1.0, 0.5, 1.5], [2.0, 4.0, 1.5]]
    sc = Scenario(
        name="kf", description="a keyframed mover", grid=corridor_grid(8.0, 3.0), start=(0.5, 1.5, 0.0),
        goal=(7.0, 1.5), goal_tolerance=0.2, time_limit=5.0,
        params={"moving.keyframed": [{"waypoints": wp, "radius": 0.3, "interpolation": "linear"}]},
    )  # fmt: skip
    r = run_episode(sc, seed=0)
    assert r.outcome == "collision"
    assert r.contact is not None and r.contact.obstacle == 0  # the touch happened where positions_at says
    assert r.contact.gap <= 0.02
    assert r.contact.obstacle_closing > 1.0


def test_keyframed_movers_from_a_toml_scenario(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from sim.episode import scenario_hooks
    from sim.scenarios import get_scenario

    (tmp_path / "c.map").write_text("type octile\nheight 2\nwidth 4\nmap\n....\n....\n")
    (tmp_path / "s.toml").write_text(
        'map = "c.map"\nstart = [0.5, 0.5, 0.0]\ngoal = [3.5, 1.5]\n[params]\n'
        '"moving.keyframed" = [{waypoints = [[0.0, 3.0, 1.0], [2.0, 1.0, 1.0], [4.0, 3.0, 1.0]], '
        'radius = 0.2, interpolation = "linear"}]\n'
    )
    (hook,) = scenario_hooks(get_scenario(tmp_path / "s.toml"))
    mv = hook.params.keyframed[0]
    assert (mv.radius, mv.loop, mv.interpolation) == (0.2, True, "linear")
    assert mv.position(1.0) == (2.0, 1.0)
