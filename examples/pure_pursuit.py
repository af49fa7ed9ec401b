"""A planner of your own (docs/agents.md): A* on the inflated map, pure pursuit along it, stop for the scan.

Run it with ``iaco-dwa run carton_room --planner examples/pure_pursuit.py:PurePursuit`` (``--set
planner.speed=0.3`` changes a field of its ``Params``), or beside IACO-DWA on BARN with ``iaco-dwa bench barn
--planners iaco-dwa,examples/pure_pursuit.py:PurePursuit``, or in a sweep: ``examples/pure_pursuit_sweep.toml``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from iaco_dwa.plan import get_planner
from sim.agents import Action, EpisodeStart, Observation


class PurePursuit:
    """A* path, pure pursuit (turn rate 2 v sin(alpha) / L), stop when the scan shows an obstacle ahead."""

    @dataclass(frozen=True)
    class Params:
        speed: float = 0.4  # [m/s] cruise speed
        lookahead: float = 0.5  # [m] distance of the pursued point along the path
        margin: float = 0.1  # [m] the A* path keeps robot radius + margin from obstacles (0 if it must)
        stop_distance: float = 0.4  # [m] ahead of the body's edge, the scan stops the robot
        turn_rate: float = 1.5  # [rad/s] turning on the spot when the path lies more than 60 deg off

    name = "pure-pursuit"

    def reset(self, episode: EpisodeStart) -> None:
        self.p, self.radius, self.k = episode.params, episode.robot.radius, 0
        for margin in (self.p.margin, 0.0):  # A* from the registry of global planners, on free cells
            grid = episode.grid.inflate(self.radius + margin)
            s, g = (tuple(int(v) for v in grid.world_to_cell(xy)) for xy in (episode.start[:2], episode.goal))
            occ = grid.occupancy.copy()
            occ[s] = occ[g] = False
            self.plan = get_planner("astar")(grid.with_occupancy(occ), s, g)
            if self.plan.success:
                break
        cells = grid.cell_to_world(self.plan.cells) if self.plan.success else np.empty((0, 2))
        self.path = np.vstack([episode.start[:2], cells, episode.goal])

    def act(self, obs: Observation) -> Action:
        (x, y, yaw), p = obs.pose, self.p
        d = np.hypot(self.path[:, 0] - x, self.path[:, 1] - y)
        self.k += int(np.argmin(d[self.k : self.k + 20]))  # progress along the path, never back
        ahead = np.flatnonzero(d[self.k :] >= p.lookahead)
        tx, ty = self.path[self.k + ahead[0]] if ahead.size else self.path[-1]
        alpha = math.remainder(math.atan2(ty - y, tx - x) - yaw, math.tau)
        if abs(alpha) > math.pi / 3:
            v, w = 0.0, math.copysign(p.turn_rate, alpha)
        else:
            v, w = p.speed, 2.0 * p.speed * math.sin(alpha) / max(math.hypot(tx - x, ty - y), 1e-6)
        rel = np.asarray(obs.scan_points, dtype=float).reshape(-1, 2) - (x, y)
        # (written out, not ``rel @ ...``: BLAS sums in an order that depends on the CPU)
        fwd = rel[:, 0] * math.cos(yaw) + rel[:, 1] * math.sin(yaw)
        side = rel[:, 1] * math.cos(yaw) - rel[:, 0] * math.sin(yaw)
        blocked = bool(
            np.any((fwd > 0) & (fwd < self.radius + p.stop_distance) & (abs(side) < self.radius + 0.05))
        )
        return Action(v=0.0 if blocked else v, w=w, subgoal=(float(tx), float(ty)),
                      behaviour="stop_for_obstacle" if blocked else "pure_pursuit")  # fmt: skip
