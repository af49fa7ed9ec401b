"""The work an episode will do, estimated before its scene is built (:func:`check_episode_work`).

Each parameter has its own range (:mod:`iaco_dwa.limits`) and the DWA's window and the ant colony have
theirs (:mod:`iaco_dwa.work`); these are the episode's: the physics steps of the whole run, the boxes of the
scene, the control period against the time limit, and the colony on this scenario's map. Past one, the
episode is refused with a :class:`~iaco_dwa.errors.ParameterError` naming the field, before anything is
built, simulated or written. ``docs/parameters.md`` lists them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from iaco_dwa.errors import ParameterError
from iaco_dwa.params import replace_checked
from iaco_dwa.work import check_colony_work

if TYPE_CHECKING:
    from sim.agents import AgentConfig
    from sim.episode import EpisodeOptions
    from sim.scenarios import Scenario

__all__ = ["ACO_PLANNERS", "EPISODE_LIMITS", "PHYSICS_STEPS", "SCENE_BOXES", "check_episode_work"]

#: Physics steps of one episode (``time_limit / episode.physics_dt``): 10 million, about 5 minutes of wall
#: time at the 20-30 us a step costs in the project's scenes with the wheel PID in Python (bench_sim), 80x the
#: longest default episode (240 s at 2 ms). A longer study is a sweep of shorter episodes.
PHYSICS_STEPS = 10_000_000
#: Boxes of the scene built from the map (:func:`sim.scene.occupied_rectangles`): 20,000. Building the
#: MjSpec grows faster than linearly (measured: 11,274 boxes 0.7 s, 45,472 boxes 12 s; a 2000 x 2000 map
#: with 5 % obstacles has about 180,000); the largest scene the project builds (a BARN world) has a few
#: hundred.
SCENE_BOXES = 20_000
#: The agents whose global path comes from the ant colony.
ACO_PLANNERS = frozenset({"iaco-dwa", "iaco-pid"})

#: ``(name, limit, unit, what it bounds)`` for the docs.
EPISODE_LIMITS: tuple[tuple[str, float, str, str], ...] = (
    ("PHYSICS_STEPS", PHYSICS_STEPS, "steps", "time_limit / episode.physics_dt"),
    ("SCENE_BOXES", SCENE_BOXES, "boxes", "boxes of the scene built from the map"),
    ("control period", 1, "x time_limit", "episode.control_dt <= time_limit (one control tick at least)"),
)


def check_episode_work(scenario: Scenario, planner: str, cfg: AgentConfig, opts: EpisodeOptions) -> None:
    """Raise :class:`ParameterError` (naming the field) if the episode would exceed a work limit."""
    where = f"scenario {scenario.name}"
    if opts.control_dt > scenario.time_limit:
        raise ParameterError(
            f"{where}: episode.control_dt ({opts.control_dt:g} s) is longer than time_limit "
            f"({scenario.time_limit:g} s): the first control tick would run past the limit"
        )
    steps = scenario.time_limit / opts.physics_dt
    if steps > PHYSICS_STEPS:
        raise ParameterError(
            f"{where}: time_limit / episode.physics_dt = {scenario.time_limit:g} s / {opts.physics_dt:g} s = "
            f"{steps:,.0f} physics steps (limit {PHYSICS_STEPS:,}): raise episode.physics_dt or shorten "
            f"time_limit"
        )
    _check_scene(scenario, where)
    if planner in ACO_PLANNERS:
        from iaco_dwa.aco import ACOParams

        aco = replace_checked(ACOParams.iaco(), dict(cfg.aco), where)
        try:
            check_colony_work(aco, int(np.count_nonzero(~scenario.grid.occupancy)))
        except ParameterError as e:
            raise ParameterError(f"{where}: {e}") from None


def _check_scene(scenario: Scenario, where: str) -> None:
    from sim.scene import occupied_rectangles

    occ = scenario.grid.occupancy
    if occ.size <= SCENE_BOXES:  # never more boxes than cells
        return
    boxes = len(occupied_rectangles(occ))
    if boxes > SCENE_BOXES:
        h, w = occ.shape
        raise ParameterError(
            f"{where}: the {h}x{w} map needs {boxes:,} boxes in the MuJoCo scene (limit {SCENE_BOXES:,}): "
            f"use a coarser map (a larger resolution) or fewer obstacles"
        )
