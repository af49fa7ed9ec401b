"""What the DWA sees of the scan: still obstacles (remembered hits) and moving ones (tracked clusters).

Not a behaviour (it never drives): every IDWA agent perceives first, then its behaviours choose the command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA
from iaco_dwa._map_kernels import on_map as compiled_on_map
from iaco_dwa.dwa import DWAParams, MovingPoints, Obstacles
from iaco_dwa.grid import GridMap
from sim.agents.config import AgentConfig, PredictionConfig
from sim.agents.confirm import HitConfirmation
from sim.agents.memory import ObstacleMemory

__all__ = ["Percept", "Perception"]


@dataclass(frozen=True, eq=False)
class Percept:
    """What one scan shows the local planner.

    Attributes:
        obstacles: The still obstacles for the DWA (remembered hits, plus the predicted strips in ``"strip"``
            mode).
        remembered: ``(K, 2)`` the remembered still hits, world [m].
        seen: ``(J, 2)`` this scan's still hits that entered the memory now (confirmed, not in a moving cluster),
            world [m]: what is there now (what a re-plan with ``agent.replan_unmapped`` adds to the grid).
        moving: The tracked moving hits for the DWA (``"velocity"`` mode), or None.
        mover_hits: ``(N,)`` bool over the scan's hits: which belong to moving clusters (``"velocity"`` mode),
            or None.
    """

    obstacles: Obstacles
    remembered: np.ndarray
    seen: np.ndarray
    moving: MovingPoints | None = None
    mover_hits: np.ndarray | None = None


class Perception:
    """Scan -> :class:`Percept`: the obstacle memory and, with ``agent.predict_s`` > 0, the motion predictor.

    Args:
        cfg: The agent's parameters (:attr:`AgentConfig.prediction_config`, the memory's, the robot radius).
        grid: The planning grid (its obstacles, within ``predict_map_margin``, are never tracked as moving).
    """

    def __init__(self, cfg: AgentConfig, grid: GridMap) -> None:
        self.config: PredictionConfig = cfg.prediction_config
        self._dwa: DWAParams = cfg.dwa
        self._robot_radius = cfg.robot_radius
        self._grid = grid
        self._predictor: Any = None
        self._no_movers: MovingPoints | None = None
        if self.config.horizon > 0:
            from sim.moving import MotionPredictor

            self._predictor = MotionPredictor(
                horizon=self.config.horizon,
                max_extent=self.config.extent,
                speed_max=self.config.speed_max,
                first_measured=self.config.first_measured,
            )
        self._memory = ObstacleMemory(keep_s=cfg.memory_s, blind=cfg.memory_blind_radius)
        # the map's obstacles are there for good: the clearing never forgets their hits (a ray grazing past a
        # box's corner returns beyond the corner's hit; forgetting such hits let BARN's dwa-fixed graze boxes)
        self._clear = cfg.memory_clear
        if self._predictor is not None or self._clear:  # the tracker's and the clearing's "on the map"
            self._mapped = mapped_occupancy(grid, self.config.map_margin)
            # on_map's arguments as its compiled loop reads them (made once; _on_map and the memory's tick)
            self._map_args = (float(grid.origin[0]), float(grid.origin[1]), float(grid.resolution), int(grid.height),
                              np.ascontiguousarray(self._mapped, dtype=bool))  # fmt: skip
        self._confirm = (
            None if cfg.confirm_k <= 1 else HitConfirmation(cfg.confirm_k, cfg.confirm_n, cfg.confirm_cell)
        )

    def perceive(
        self, t: float, scan_points: np.ndarray, xy: tuple[float, float], subgoal: tuple[float, float]
    ) -> Percept:
        """The percept of the scan ``scan_points`` ``(N, 2)`` taken at ``t`` [s] from ``xy`` (world [m])."""
        if self._predictor is not None and self.config.mode == "velocity":
            return self._moving_percept(t, scan_points, xy, subgoal)
        now, remembered = self._remember(t, xy, scan_points, scan_points)
        seen = remembered
        if self._predictor is not None:
            keep_out = self._robot_radius + 0.05
            ahead = self._predictor.update(t, scan_points, xy, keep_out)
            seen = np.concatenate([remembered, ahead]) if len(ahead) else remembered
        return Percept(Obstacles.from_points(seen), remembered, now)

    def _moving_percept(
        self, t: float, scan_points: np.ndarray, xy: tuple[float, float], subgoal: tuple[float, float]
    ) -> Percept:
        """``"velocity"`` mode: hits off the map that move are tracked (and kept out of the memory)."""
        x, y = xy
        pts = np.asarray(scan_points, dtype=float).reshape(-1, 2)
        off = ~self._on_map(pts)
        from sim.moving import occluded_ends

        occl = None
        if self.config.occlusion:  # (the occlusion of no hit off the map is no work)
            occl = occluded_ends(pts, (x, y))[off] if off.any() else np.zeros((0, 2), dtype=bool)
        hits, vel, is_moving = self._predictor.moving_points(t, pts[off], occl)
        keep = np.ones(len(pts), dtype=bool)
        keep[np.flatnonzero(off)[is_moving]] = False
        # every return, a mover's too, shows the free space in front of it (the clearing)
        now, remembered = self._remember(t, (x, y), pts, pts[keep])
        still = pts[off][self._predictor.standing] if self.config.standing_berth > 0 else np.zeros((0, 2))
        if not len(hits) and not len(still):  # nothing moves and nobody stands off the map
            none = np.zeros(0, dtype=bool)
            moving = self._moving_points(hits, vel, np.zeros(0), none, none, still)  # the one empty set
            return Percept(Obstacles.from_points(remembered), remembered, now, moving, ~keep)
        stop = self._stop_at_map(hits, vel)
        # at a wall a walker stops or turns back: check the candidates against both
        # (a point that meets no wall within the horizon needs no turning-back copy: it is the same)
        wall = np.isfinite(stop)
        # walkers coming head-on down the robot's way to its sub-goal are left out of the check past the
        # horizon: anywhere the robot stood in a corridor they would reach it, so every path was refused
        way = math.atan2(subgoal[1] - y, subgoal[0] - x)
        along = vel[:, 0] * math.cos(way) + vel[:, 1] * math.sin(way)
        not_head_on = along > -math.cos(math.radians(45.0)) * np.hypot(vel[:, 0], vel[:, 1])
        # the parts: the hits as tracked, their turning-back copies at a wall, and (with a standing berth, ``still``)
        # the still clusters off the map: whoever stands there may start to walk, keep a berth from them
        moving = self._moving_points(hits, vel, stop, wall, not_head_on, still)
        return Percept(Obstacles.from_points(remembered), remembered, now, moving, ~keep)

    def _moving_points(self, hits: np.ndarray, vel: np.ndarray, stop: np.ndarray, wall: np.ndarray,
                       not_head_on: np.ndarray, still: np.ndarray) -> MovingPoints:  # fmt: skip
        """The :class:`MovingPoints` of the parts (see :meth:`_moving_percept`): the hits (going on), their
        copies that meet a wall (``wall``, turning back there), the still points (standing, with the berth);
        the one empty set, made once, when there are none."""
        n0, n1, n2 = len(hits), int(np.count_nonzero(wall)), len(still)
        if n0 + n1 + n2 == 0:
            if self._no_movers is None:
                self._no_movers = MovingPoints(np.zeros((0, 2)), np.zeros((0, 2)), self.config.margin,
                                               np.zeros(0), np.zeros(0, dtype=bool), np.zeros(0),
                                               np.zeros(0, dtype=bool))  # fmt: skip
            return self._no_movers
        turn_back = np.zeros(n0 + n1 + n2, dtype=bool)
        turn_back[n0 : n0 + n1] = True
        berth = np.zeros(n0 + n1 + n2)
        berth[n0 + n1 :] = self.config.standing_berth
        return MovingPoints(np.concatenate([hits, hits[wall], still]),
                            np.concatenate([vel, vel[wall], np.zeros_like(still)]), self.config.margin,
                            np.concatenate([stop, stop[wall], np.full(n2, math.inf)]), turn_back, berth,
                            np.concatenate([not_head_on, not_head_on[wall], np.ones(n2, dtype=bool)]))  # fmt: skip

    def _remember(
        self, t: float, xy: tuple[float, float], hits: np.ndarray, kept: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The memory's tick: cleared by the scan's ``hits`` (``agent.memory_clear``), then the confirmed hits of
        ``kept`` added; returns ``(confirmed, remembered)``. Clearing and adding by one compiled call
        (:meth:`ObstacleMemory.clear_update`; the confirmation, which reads nothing of the memory, first)."""
        now = self._confirmed(kept)
        if self._clear:
            return now, self._memory.clear_update(t, xy, hits, now, self._map_args)
        return now, self._memory.update(t, now, xy)

    def _confirmed(self, pts: np.ndarray) -> np.ndarray:
        """The hits that may enter the memory: all of them, or those :class:`HitConfirmation` confirms."""
        return pts if self._confirm is None else self._confirm.filter(pts)

    def _on_map(self, pts: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: which world points lie off the map or within ``predict_map_margin`` of its obstacles
        (the tracker leaves them to the memory, the clearing keeps them)."""
        if HAVE_NUMBA and len(pts):  # on_map's compiled loop with the arguments made once
            p = np.ascontiguousarray(pts, dtype=float).reshape(-1, 2)
            hit = np.empty(len(p), dtype=bool)
            compiled_on_map.direct()(p, *self._map_args, hit)
            return hit
        return on_map(self._grid, self._mapped, pts)

    def _stop_at_map(self, hits: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """``(K,)`` time [s] at which each moving hit's straight path first meets the map's obstacles (within
        ``predict_map_margin``; ``inf``: not within the DWA's horizon): people do not walk through walls, they
        stop or turn there, so the DWA lets them stand there rather than vanish into the wall."""
        p = self._dwa
        times = p.dt * np.arange(p.steps + 1)
        if not len(hits):
            return np.zeros(0)
        path = hits[:, None, :] + vel[:, None, :] * times[None, :, None]  # (K, T+1, 2)
        blocked = self._on_map(path.reshape(-1, 2)).reshape(len(hits), -1)
        return np.where(blocked.any(axis=1), times[np.argmax(blocked, axis=1)], math.inf)


def mapped_occupancy(grid: GridMap, margin: float) -> np.ndarray:
    """The cells within ``margin`` [m] of the grid's obstacles, and at least the cells beside them (the scan's hits
    on an obstacle's face fall into those: on the 1 m grids of classic20 and table5 a 0.1 m margin marked none,
    and the walls' faces were tracked as movers)."""
    return grid.inflate(max(margin, 0.5 * grid.resolution + 1e-9)).occupancy


def on_map(grid: GridMap, mapped: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """``(N,)`` bool: which world points ``(N, 2)`` lie off the grid or in a cell of ``mapped``
    (:func:`mapped_occupancy`)."""
    if HAVE_NUMBA and len(pts):  # the same answer by one compiled loop (iaco_dwa._map_kernels.on_map)
        p = np.ascontiguousarray(pts, dtype=float).reshape(-1, 2)
        hit = np.empty(len(p), dtype=bool)
        compiled_on_map(p, float(grid.origin[0]), float(grid.origin[1]), float(grid.resolution), int(grid.height),
                        np.ascontiguousarray(mapped, dtype=bool), hit)  # fmt: skip
        return hit
    return _on_map_numpy(grid, mapped, pts)


def _on_map_numpy(grid: GridMap, mapped: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """:func:`on_map` in numpy (without numba; the compiled loop is tested against it)."""
    cells = grid.world_to_cell(pts).reshape(-1, 2)
    h, w = mapped.shape
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
    out = np.ones(len(cells), dtype=bool)
    out[inside] = mapped[cells[inside, 0], cells[inside, 1]]
    return out
