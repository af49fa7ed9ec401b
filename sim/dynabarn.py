"""DynaBARN worlds as scenarios: an open 20 x 20 m arena with cylinders on keyframed looping paths.

A world (:func:`iaco_dwa.benchmarks.load_dynabarn`) becomes a :class:`sim.scenarios.Scenario` whose grid holds
the arena's three walls (0.5 m boxes at x = -10, y = +10 and y = -10; open at x = +10) at 0.25 m a cell, east
to 1.25 m past the start, and whose cylinders are keyframed movers (``moving.keyframed``,
:mod:`sim.keyframes`). The robot starts 1 m outside the open side facing in and must come within 1 m of the
goal, 19 m across. The registered name is ``dynabarn:ID`` (``iaco-dwa run dynabarn:12``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from iaco_dwa.errors import ParameterError, ScenarioError

__all__ = ["DYNABARN_PARAMS", "QBOT_LIMITS", "dynabarn_by_name", "dynabarn_scenario", "keyframed_tables"]

#: The QBot 2e's real limits (``shared/docs/FACTS.md``): top speed 0.7 m/s (Quanser, Kobuki), the Kobuki
#: velocity smoother's largest linear acceleration 0.5 m/s^2, the Kobuki's top turn rate 180 deg/s and its
#: angular acceleration limit 3.5 rad/s^2. The default profile (:data:`sim.agents.config.QBOT_DWA`) drives
#: at Table 3's 0.5 m/s, 0.2 m/s^2, 90 deg/s, 180 deg/s^2.
QBOT_LIMITS: dict[str, Any] = {
    "dwa.v_max": 0.7,
    "dwa.accel_v": 0.5,
    "dwa.w_max": math.pi,
    "dwa.accel_w": 3.5,
}

#: Parameters of every DynaBARN scenario: only the benchmark's rule, the QBot at its real limits
#: (:data:`QBOT_LIMITS`). The robot's behaviour is the default profile's (clusters up to 1.2 m wide tracked as
#: possibly moving, ``agent.predict_extent``, is in it: a 0.5 m cylinder shows a silhouette up to 1 m wide).
DYNABARN_PARAMS: dict[str, Any] = {**QBOT_LIMITS}


def keyframed_tables(world: Any, time_scale: float = 1.0) -> list[dict[str, Any]]:
    """The world's cylinders as ``moving.keyframed`` tables, with every waypoint time divided by
    ``time_scale`` (0.7: the obstacles at 0.7 of their speed; the paths are the same)."""
    if not (math.isfinite(time_scale) and time_scale > 0):
        raise ParameterError(f"time scale must be a positive factor, got {time_scale!r}")
    return [
        {"waypoints": [[t / time_scale, x, y] for t, x, y in o.waypoints], "radius": o.radius, "loop": o.loop,
         "interpolation": o.interpolation}
        for o in world.obstacles
    ]  # fmt: skip


def dynabarn_scenario(
    world: Any, time_scale: float = 1.0, planner: str = "iaco-dwa", time_limit: float | None = None
) -> Any:
    """One DynaBARN world (:class:`iaco_dwa.benchmarks.DynaBarnWorld`) as a scenario.

    Args:
        world: The world.
        time_scale: Obstacle speed factor (1: as published; 0.7: slowed to the QBot's 0.7 m/s against the
            Jackal's 1.0 m/s).
        planner: Agent name.
        time_limit: Simulated seconds (default: the world's 100 s plus 10 s, so that a trial whose clock
            starts late, at 0.1 m of motion, still gets its 100 s; see ``experiments/bench/dynabarn.py``).
    """
    from sim.scenarios import MOVING_WORLD, Scenario

    x, y, yaw = world.start
    scaled = "" if time_scale == 1.0 else f" (obstacles at {time_scale:g} x speed)"
    return Scenario(
        name=f"dynabarn_{world.id:02d}" + ("" if time_scale == 1.0 else f"_x{time_scale:g}"),
        description=f"DynaBARN world {world.id}: {len(world.obstacles)} moving cylinders{scaled}",
        grid=world.grid(0.25), start=(x, y, yaw), goal=world.goal, goal_tolerance=1.0,
        time_limit=world.timeout_s + 10.0 if time_limit is None else time_limit, planner=planner, walls=False,
        params={**MOVING_WORLD, **DYNABARN_PARAMS, "moving.keyframed": keyframed_tables(world, time_scale)},
        source=f"dynabarn world {world.id}",
    )  # fmt: skip


def dynabarn_by_name(name: str, folder: str | Path | None = None) -> Any:
    """``dynabarn:ID`` (or ``dynabarn:ID@F`` with obstacles at F x speed) as a scenario.

    Raises:
        ScenarioError: for a malformed name or an unknown world.
    """
    from iaco_dwa.benchmarks import load_dynabarn

    body = name.split(":", 1)[1]
    wid_text, _, scale_text = body.partition("@")
    try:
        wid, scale = int(wid_text), float(scale_text) if scale_text else 1.0
    except ValueError:
        raise ScenarioError(f"scenario {name!r}: expected dynabarn:ID or dynabarn:ID@SCALE") from None
    worlds = {w.id: w for w in load_dynabarn(folder)}
    if wid not in worlds:
        raise ScenarioError(
            f"scenario {name!r}: no DynaBARN world {wid} (known: {', '.join(map(str, worlds))})"
        )
    try:
        return dynabarn_scenario(worlds[wid], time_scale=scale)
    except ParameterError as e:
        raise ScenarioError(f"scenario {name!r}: {e}") from None
