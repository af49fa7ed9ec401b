"""Passing people head-on: keep to a side that leaves room (:class:`KeepSide`; not part of the paper).

A walker coming towards the robot down its way does not yield (people do, a scripted walker does not), and the
DWA alone reacts only when the walker's predicted line enters its 3 s horizon: at 0.5 + 0.35 m/s that is
2.5 m, too late for a robot whose turn rate Eq (10) ties to its speed to get a body width aside, so it braked
in the walker's line and was run into. People choose a side early and keep to it. :class:`KeepSide` does
that with what the robot senses only (the tracked moving hits of the scan, :class:`iaco_dwa.dwa.MovingPoints`,
and the planning grid), never the scenario:

1. the *head-on* hits: moving (at least :data:`MIN_SPEED`), within 45 deg of straight against the robot's
   way to its aim point (the same cone as :class:`sim.agents.perception.Perception`'s past-horizon rule),
   and ahead of the robot;
2. the *lane* beside them, across the robot's way as they are now: the robot's centre
   ``robot_radius + gap + MovingPoints.radius`` beyond their outermost hit, on the preferred ``side`` (keep
   right, as people do in most countries), or on the other side when the preferred lane is not free on the
   grid (the side with room);
3. the DWA's aim point is moved onto that lane, halfway to the nearest head-on hit (about where they would
   meet at equal speeds) but never nearer than ``reach`` (beyond the DWA's rollouts), until the walker has
   passed; the DWA's moving-obstacle check (:func:`iaco_dwa.dwa.moving_clearance`) still refuses every path
   that meets it, and slows the robot when the lane cannot be reached in time.

The side, once chosen, is kept while a head-on walker is ahead and ``hold`` after the last head-on hit (no
switching sides in front of someone).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from iaco_dwa.dots import dot, vdot
from iaco_dwa.dwa import MovingPoints, RobotState
from iaco_dwa.errors import ParameterError

__all__ = ["MIN_SPEED", "KeepSide", "PassingConfig", "standing"]

#: Hits slower than this [m/s] are not walkers for the side choice: the tracker's velocity noise on still
#: things stays below it, the slowest walk (0.2 m/s in the robust bench) above it.
MIN_SPEED = 0.1
#: The head-on cone [rad]: a walker's velocity within this of straight against the robot's way.
HEAD_ON = math.radians(45.0)


@dataclass(frozen=True)
class PassingConfig:
    """Keep to a side of walkers coming head-on (:class:`KeepSide`).

    Attributes:
        side: ``"off"``, or the preferred side ``"right"`` / ``"left"`` (``agent.pass_side``).
        gap: Room [m] kept between the robot's body and the walker's outermost hit when passing
            (``agent.pass_gap``).
        reach: How far ahead [m] the moved aim point lies: beyond the DWA's rollouts (``dwa.v_max`` times
            ``dwa.horizon``), whose heading critic otherwise rates slow paths best (an aim 1 m ahead made the
            robot stop and turn on the spot in front of the walker).
        robot_radius: The robot's body radius [m] (``agent.robot_radius``).
        hold: The side is kept this long [s] after the last head-on hit (the tracker loses a walker for a scan
            or two while the robot turns).
        standing: Also keep to a side of people *standing* in the robot's way (``agent.pass_standing``,
            :meth:`KeepSide._beside_standing`): they may start to walk towards it at any moment.
        extent: A person's width [m]: the still hits within it of those in the robot's way are the same person
            (``agent.predict_extent``, the widest cluster that may move).
    """

    side: str = "off"
    gap: float = 0.15  # [m]
    reach: float = 1.5  # [m]
    robot_radius: float = 0.175  # [m]
    hold: float = 1.0  # [s]
    standing: bool = False
    extent: float = 0.8  # [m]

    def __post_init__(self) -> None:
        if self.side not in ("off", "right", "left"):
            raise ParameterError(f"AgentConfig.pass_side must be 'off', 'right' or 'left', got {self.side!r}")
        for name, value in (("pass_gap", self.gap), ("reach", self.reach), ("hold", self.hold)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ParameterError(f"AgentConfig.{name} must be a finite number >= 0 m, got {value!r}")


@dataclass
class KeepSide:
    """Move the aim point onto a lane beside walkers coming head-on (module docstring).

    Attributes:
        config: The parameters.
        free: ``free(p, q)``: can the robot's disc slide from world point ``p`` to ``q`` on the planning grid.
        side: The side kept now: +1 left, -1 right, 0 none.
        goal: The robot's goal, world [m] (None: unknown; someone standing on it is waited for, not passed).
    """

    config: PassingConfig
    free: Callable[[np.ndarray, np.ndarray], bool]
    side: int = 0
    name: str = "keep_side"
    _seen: float = -math.inf  # [s] the last tick with a head-on hit
    goal: tuple[float, float] | None = None
    _way: np.ndarray | None = None  # the way's direction kept while passing someone standing (unit vector)
    _still: bool = False  # someone stood in the way on the last tick

    def aim(
        self, t: float, state: RobotState, aim: tuple[float, float], moving: MovingPoints | None
    ) -> tuple[float, float]:
        """The aim point at time ``t`` [s]: ``aim`` moved onto the lane beside the head-on walkers, or ``aim``."""
        if self.config.side == "off":
            return aim
        r = np.array([state.x, state.y])
        to_aim = np.asarray(aim, dtype=float) - r
        d_aim = float(np.hypot(*to_aim))
        lane = None if d_aim < 1e-9 else self._lane(r, to_aim / d_aim, moving)
        p = None
        if lane is not None:
            e, n, ahead, offset = lane
            # on the lane halfway to the walker (about where they would meet), never nearer than ``reach``
            p = r + e * max(self.config.reach, min(0.5 * ahead, d_aim)) + n * offset
        elif self.config.standing and d_aim >= 1e-9:
            p = self._beside_standing(r, to_aim, moving)
        if p is not None:
            self._seen = t
        elif t - self._seen > self.config.hold:
            self.side = 0
            self._way = None
        if p is None:
            return aim
        return float(p[0]), float(p[1])

    def _beside_standing(
        self, r: np.ndarray, to_aim: np.ndarray, moving: MovingPoints | None
    ) -> np.ndarray | None:
        """The aim point on the lane beside people standing in the robot's way (:class:`PassingConfig`
        ``standing``), or None when nobody stands in it.

        A person standing in the robot's way may start to walk towards it at any moment, and a robot in their
        line then needs the time to turn and drive a body width aside, which at the QBot's limits is longer than
        a walker needs to cover the berth it could keep in a 2 m corridor (the robot crept to 0.17 m of a person
        standing on its goal, who then walked into it). So the robot takes the lane beside them
        before they walk, as for a walker coming head-on. Standing people are the still points that ask for a
        berth (:attr:`MovingPoints.berth` > 0, the perception's ``standing_berth``), seen still on two successive
        ticks. The way is the direction to the aim point. The aim point lies on the lane as far ahead as the
        person (at least ``reach``), but never beyond the aim point's own distance along the way. When the aim
        point is the goal and the robot cannot stand there without passing them nearer than ``gap`` (a person
        standing on the goal), it waits on the lane where it keeps their berth (``MovingPoints.berth`` beyond
        body and point radius): beside them it would wait inside the sensor's blind range, never see them
        leave, and its memory would keep them there. The way is then kept until the side is released: the
        direction to the goal turns towards the person as the robot comes onto the lane.
        """
        if moving is None or not len(moving.points) or moving.berth is None:
            return None
        e = self._way if self._way is not None else to_aim / float(np.hypot(*to_aim))
        n = np.array([-e[1], e[0]])
        pts = np.asarray(moving.points, dtype=float)
        still = standing(moving)
        along, across = dot(pts - r, e), dot(pts - r, n)
        half = self.config.robot_radius + self.config.gap + float(moving.radius)
        # in the way: the robot going straight on would pass them nearer than ``gap``; once a side is kept,
        # within ``gap`` more (the robot on its lane is just outside the band)
        band = half if self.side == 0 else half + self.config.gap
        in_way = still & (along > 0.0) & (np.abs(across) < band)
        aim_along = vdot(to_aim, e)
        # a cluster seen for the first time has no velocity yet (the tracker needs two scans): still only if
        # someone stood in the way on the tick before too (a cylinder at 2 m/s was "standing" for one scan)
        settled, self._still = self._still, bool(in_way.any())
        if not in_way.any() or aim_along <= 0.0 or not (settled or self.side):
            return None
        # the whole person: the still hits ahead within a person's width of those in the way
        near = still & (along > 0.0)
        d = np.hypot(*(pts[near][:, None, :] - pts[in_way][None, :, :]).transpose(2, 0, 1)).min(axis=1)
        ahead = float(along[in_way].min())
        offset = self._offset(r, e, n, across[near][d <= self.config.extent], ahead, half)
        if offset is None:
            return None
        go = min(max(self.config.reach, ahead), aim_along)
        person = np.flatnonzero(near)[d <= self.config.extent]
        # their berth, centre to hit: MovingPoints.berth beyond the body and the point's radius
        berth = (
            float(np.asarray(moving.berth)[person].max()) + self.config.robot_radius + float(moving.radius)
        )
        on_goal = self.goal is not None and float(np.hypot(*(r + to_aim - np.asarray(self.goal)))) < 1e-6
        if on_goal and float(np.hypot(*(pts[person] - (r + to_aim)).T).min()) < half:
            # the robot cannot stand at its goal beside them (they stand on it): wait on the lane outside
            # their berth (someone standing on a waypoint is passed)
            rest = np.sqrt(np.maximum(berth**2 - (across[person] - offset) ** 2, 0.0))
            go = max(0.0, min(go, float((along[person] - rest).min())))
            self._way = e
        return r + e * go + n * offset

    def _lane(
        self, r: np.ndarray, e: np.ndarray, moving: MovingPoints | None
    ) -> tuple[np.ndarray, np.ndarray, float, float] | None:
        """``(e, n, ahead, offset)``: the way's direction, its left normal, how far ahead [m] the nearest
        head-on hit is and the lateral offset [m] of the lane from the robot (0 where the robot already clears
        it); None when no walker comes head-on (the side is then released)."""
        if moving is None or not len(moving.points):
            return None
        pts, vel = np.asarray(moving.points, dtype=float), np.asarray(moving.velocities, dtype=float)
        speed = np.hypot(vel[:, 0], vel[:, 1])
        n = np.array([-e[1], e[0]])
        along, across = dot(pts - r, e), dot(pts - r, n)
        towards = -dot(vel, e)
        mine = (speed >= MIN_SPEED) & (towards >= math.cos(HEAD_ON) * speed) & (along > 0.0)
        if moving.turn_back is not None:
            mine &= ~np.asarray(moving.turn_back, dtype=bool)  # the copies turning back at a wall
        if not mine.any():
            return None  # (the side is released after ``hold``)
        # across the way as they are now: their drift until the meeting is left to the DWA's check (each hit's
        # velocity is the tracker's estimate, and its sideways part over a long time to meet swung the lane by
        # metres from one scan to the next)
        half = self.config.robot_radius + self.config.gap + float(moving.radius)
        ahead = float(along[mine].min())
        offset = self._offset(r, e, n, across[mine], ahead, half)
        return None if offset is None else (e, n, ahead, offset)

    def _offset(
        self, r: np.ndarray, e: np.ndarray, n: np.ndarray, lateral: np.ndarray, ahead: float, half: float
    ) -> float | None:
        """The lane's lateral offset [m] from the robot beside the hits at ``lateral`` (across the way, the
        nearest ``ahead`` [m] along it), ``half`` [m] beyond the outermost on the side kept (chosen now if none
        is kept yet); None when no side is free."""
        lanes = {-1: float(lateral.min()) - half, 1: float(lateral.max()) + half}
        if self.side == 0:
            self.side = self._choose(r, e, n, ahead, lanes)
        if self.side == 0:
            return None
        # already beyond the lane: keep straight on (never pull the robot back towards them)
        return min(lanes[self.side], 0.0) if self.side < 0 else max(lanes[self.side], 0.0)

    def _choose(
        self, r: np.ndarray, e: np.ndarray, n: np.ndarray, ahead: float, lanes: dict[int, float]
    ) -> int:
        """The side to keep: the preferred one if the robot's disc can slide from where it is to its lane point
        ``max(reach, ahead)`` ahead on the grid, else the other if it can, else none (0: the DWA slows or stops
        as without this part)."""
        first = -1 if self.config.side == "right" else 1
        for side in (first, -first):
            reach = max(self.config.reach, ahead)
            p = r + e * reach + n * lanes[side]
            if self.free(r, p):
                return side
        return 0


def standing(moving: MovingPoints) -> np.ndarray:
    """``(M,)`` bool over ``moving``'s points: the still ones (slower than :data:`MIN_SPEED`) that ask for a berth
    (:attr:`MovingPoints.berth` > 0, the perception's ``standing_berth``): people standing, who may set off."""
    vel = np.asarray(moving.velocities, dtype=float)
    return (np.hypot(vel[:, 0], vel[:, 1]) < MIN_SPEED) & (np.asarray(moving.berth) > 0)
