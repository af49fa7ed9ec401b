"""Wait before a narrow passage a standing person could walk into (:class:`HoldBeforeNarrow`; not in the paper).

A person standing near the robot's way may set off towards it at any moment, and the scripted walker does not
yield. Where the robot has room beside the person's line it can step aside (:class:`sim.agents.passing.KeepSide`
and the DWA's moving check), but in a narrow passage (the carton room's 1 m gap, where a person walking through
leaves no robot width beside them) it can only back off, at ``dwa.v_min`` (-0.2 m/s), slower than a walker, and
was run into (issue 19: carton_headon with the walker setting off 10-14 s late, 7 of 24 runs). So before such a
passage the robot asks whether it could get through it before the person, had they set off just as it enters,
reaches its far end; if not, it waits beside the way before the passage, out of the person's line, until they
have set off (the moving walker is then :class:`KeepSide`'s and the DWA's) or gone.

With what the robot senses only (the tracked still clusters that ask for a berth, :attr:`MovingPoints.berth`,
and the planning grid), along the way ahead (the straight line to the aim point, then on along the route's
sub-goals beyond it, as far as the farthest person plus the room below), sampled every :data:`STEP`:

1. a point ``q`` of the way is *narrow* for a standing person ``p`` (the nearest such hit ahead) when the
   robot's disc can slide from ``q`` to neither side of the line ``q -> p`` by ``robot_radius + gap +
   person_radius`` (their line passes through the robot, and there is no room to leave it);
2. the passage is the first run of narrow points ahead, counted for the people beyond its entry only (who
   could come through it head-on; one standing behind, on the robot's side, cannot); the robot needs
   ``length / v`` to drive through it, ``v`` the speed it can count on there (``dwa.v_max``, or with the
   occlusion slowdown on its floor ``agent.occlusion_floor``: a passage's ends are corners it slows for, the
   carton room's gap held the robot at 0.15 m/s on every tick; the cap of this tick, at the robot's place,
   says nothing of the passage), the person ``(|p - exit| - robot_radius - person_radius) / person_speed``
   to reach its exit (their plausible speed: the occlusion part's ``phantom_speed``, the walker stepping out
   from behind a corner);
3. if the robot is slower (or the passage runs on past the way's end), the aim point becomes the last point
   before the passage that, moved ``robot_radius + gap + person_radius`` aside on a side the disc can slide to
   (the preferred ``pass_side`` first), is not narrow itself; once the robot is in a passage, it goes on. The
   wait point is kept ``hold`` after the last tick that saw a standing person (the tracker loses them or calls
   them moving for a scan or two): a person who sets off releases it then, and the walker coming through the
   passage is :class:`KeepSide`'s and the DWA's.

Issue 19's late walkers (``bench late``): with the way seen only to the aim point, and the go decision at the
tick's cap, the part let the robot go whenever the aim point (the key node at the cartons' corner, 0.3-0.4 m
ahead) lay short of the gap or no corner was in view; the robot crept into the gap over such ticks, at
0.15 m/s, and the walker setting off 18-22 s late ran into it there (20 of 90 runs; which runs depended on the
last bits of the arithmetic).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from iaco_dwa.dots import dot, vdot
from iaco_dwa.dwa import MovingPoints, RobotState
from sim.agents.passing import standing

__all__ = ["STEP", "HoldBeforeNarrow", "NarrowConfig"]

#: Sample spacing [m] along the way: the planning grid's 0.05 m cells twice (a passage is a robot width long).
STEP = 0.1


@dataclass(frozen=True)
class NarrowConfig:
    """Wait before a narrow passage a standing person could walk into (:class:`HoldBeforeNarrow`).

    Attributes:
        on: The part acts (``agent.pass_narrow``).
        robot_radius: The robot's body radius [m] (``agent.robot_radius``).
        gap: Room [m] between the robot's body and the person (``agent.pass_gap``).
        person_radius: A person's radius [m] (``agent.phantom_radius``).
        person_speed: A person's plausible walking speed [m/s] once they set off (``agent.phantom_speed``).
        v_max: The robot's top speed [m/s] through the passage (``dwa.v_max``).
        side: The preferred side to wait on, ``"right"`` / ``"left"`` / ``"off"`` (``agent.pass_side``).
        extent: Still hits within this [m] of a still hit of the tick before are the same standing person
            (``agent.predict_extent``).
        hold: The wait point is kept this long [s] after the last tick that saw a standing person (the tracker
            loses them or calls them moving for a scan or two; as :attr:`sim.agents.passing.PassingConfig.hold`).
        v_sure: The speed [m/s] the robot can count on through a passage: with the occlusion slowdown on
            (``agent.occlusion_reaction`` > 0) its floor ``agent.occlusion_floor``, as a passage's ends are corners
            it holds the robot at its floor for (the carton room's gap: 0.15 m/s on every tick in it), else
            ``v_max``.
    """

    on: bool = False
    robot_radius: float = 0.175  # [m]
    gap: float = 0.15  # [m]
    person_radius: float = 0.2  # [m]
    person_speed: float = 0.5  # [m/s]
    v_max: float = 0.5  # [m/s]
    side: str = "right"
    extent: float = 0.8  # [m]
    hold: float = 1.0  # [s]
    v_sure: float = math.inf  # [m/s]


@dataclass
class HoldBeforeNarrow:
    """Move the aim point beside the way before a narrow passage a standing person could walk into (module doc).

    Attributes:
        config: The parameters.
        free: ``free(p, q)``: can the robot's disc slide from world point ``p`` to ``q`` on the planning grid.
        holding: The robot waits now (the aim point was moved on the last tick).
    """

    config: NarrowConfig
    free: Callable[[np.ndarray, np.ndarray], bool]
    holding: bool = False
    name: str = "hold_before_narrow"
    _last: np.ndarray | None = None  # the still hits of the tick before
    _wait: np.ndarray | None = None  # the wait point now
    _since: float = -math.inf  # [s] the last tick a wait point was found

    def aim(
        self,
        t: float,
        state: RobotState,
        aim: tuple[float, float],
        moving: MovingPoints | None,
        v_cap: float,
        route: np.ndarray | None = None,
    ) -> tuple[float, float]:
        """The aim point at time ``t`` [s]: ``aim``, or the wait point beside the way before a narrow passage
        (module doc); ``v_cap`` [m/s] is the speed cap of this tick (the occlusion slowdown's); ``route``
        ``(K, 2)`` [m]: the sub-goals still ahead, the way on beyond the aim point."""
        c = self.config
        people = self._standing(moving) if c.on else None
        speed = min(c.v_max, v_cap, c.v_sure)
        wait = None if people is None else self._wait_point(state, aim, people, speed, route)
        if wait is not None:
            self._wait, self._since = wait, t
        elif people is not None or t - self._since > self.config.hold:
            self._wait = None  # (kept ``hold`` after the last standing sight: the tracker loses them or calls
            # them moving for a scan or two)
        self.holding = self._wait is not None
        return aim if self._wait is None else (float(self._wait[0]), float(self._wait[1]))

    def _wait_point(
        self,
        state: RobotState,
        aim: tuple[float, float],
        people: np.ndarray,
        speed: float,
        route: np.ndarray | None = None,
    ) -> np.ndarray | None:
        """Where to wait before the first narrow passage on the way (to ``aim``, then on along ``route`` as far
        as the people) that the robot at ``speed`` [m/s] is not through before a person setting off now
        reaches its far end; None: go on."""
        r = np.array([state.x, state.y])
        to_aim = np.asarray(aim, dtype=float) - r
        d_aim = float(np.hypot(*to_aim))
        if d_aim < STEP:
            return None
        e = to_aim / d_aim
        people = people[dot(people - r, e) > 0.0]  # ahead of the robot
        if not len(people):
            return None
        reach = float(np.hypot(*(people - r).T).max()) + self._clear()
        q = _samples(_way(r, np.asarray(aim, dtype=float), route), reach)
        for _ in range(2):  # (the second pass with the people beyond the passage's entry only)
            narrow = np.array([self._narrow(qi, people) for qi in q])
            if narrow[0] or not narrow.any():
                return None  # in a passage (go on), or none ahead
            i = int(np.argmax(narrow))
            ei = q[i] - q[i - 1]
            ei = ei / max(float(np.hypot(*ei)), 1e-9)
            beyond = dot(people - q[i], ei) > 0.0  # who could come through it head-on
            if beyond.all():
                break
            if not beyond.any():
                return None
            people = people[beyond]
        out = np.flatnonzero(~narrow[i:])
        if len(out) and self._in_time(q[i], q[i + int(out[0])], people, speed):
            return None
        return self._aside(q[:i][::-1], q[i], ei, people)

    def _standing(self, moving: MovingPoints | None) -> np.ndarray | None:
        """The still hits that ask for a berth and were seen still on the tick before too (a new track has no
        velocity yet), or None."""
        last, self._last = self._last, None
        if moving is None or not len(moving.points) or moving.berth is None:
            return None
        still = np.asarray(moving.points, dtype=float)[standing(moving)]
        self._last = still
        if last is None or not len(still) or not len(last):
            return None
        seen = np.hypot(*(still[:, None, :] - last[None, :, :]).transpose(2, 0, 1)).min(axis=1)
        settled = still[seen <= self.config.extent]
        return settled if len(settled) else None

    def _clear(self) -> float:
        """How far [m] the robot's centre must be from a person's line to leave them room."""
        c = self.config
        return c.robot_radius + c.gap + c.person_radius

    def _sides(self, q: np.ndarray, people: np.ndarray) -> list[np.ndarray]:
        """The points ``_clear()`` beside ``q`` across the line to the nearest person that the disc can slide
        to, the preferred side first."""
        p = people[int(np.argmin(np.hypot(*(people - q).T)))]
        u = (p - q) / max(float(np.hypot(*(p - q))), 1e-9)
        n = np.array([-u[1], u[0]])  # left of the line
        first = 1 if self.config.side == "left" else -1
        cands = (q + first * n * self._clear(), q - first * n * self._clear())
        return [c for c in cands if self.free(q, c)]

    def _narrow(self, q: np.ndarray, people: np.ndarray) -> bool:
        """No room beside ``q`` to leave the nearest person's line towards it."""
        return not self._sides(q, people)

    def _in_time(self, entry: np.ndarray, exit_: np.ndarray, people: np.ndarray, speed: float) -> bool:
        """The robot at ``speed`` [m/s] is through the passage before a person setting off now reaches its
        exit."""
        c = self.config
        reach = float(np.hypot(*(people - exit_).T).min()) - c.robot_radius - c.person_radius
        return speed * max(reach, 0.0) >= c.person_speed * float(np.hypot(*(exit_ - entry)))

    def _aside(
        self, before: np.ndarray, entry: np.ndarray, e: np.ndarray, people: np.ndarray
    ) -> np.ndarray | None:
        """The wait point: of the way's points ``before`` the passage (nearest first), the first that, moved
        ``_clear()`` off the person's line (from the nearest person straight through the passage's ``entry``,
        as people walk on; right of the way ``e`` first, with ``pass_side`` right), is not in a passage itself
        (None: there is none)."""
        p = people[int(np.argmin(np.hypot(*(people - entry).T)))]
        u = (entry - p) / max(float(np.hypot(*(entry - p))), 1e-9)
        n = np.array([-u[1], u[0]])
        right = -1.0 if self.config.side != "left" else 1.0
        n = n if vdot(n, np.array([-e[1], e[0]])) * right > 0 else -n  # the preferred side of the way first
        for q in before:
            foot = p + u * vdot(q - p, u)
            for c in (foot + n * self._clear(), foot - n * self._clear()):
                if self.free(q, c) and not self._narrow(c, people):
                    return c
        return None


def _way(r: np.ndarray, aim: np.ndarray, route: np.ndarray | None) -> np.ndarray:
    """The way ahead as a polyline: the robot ``r``, the aim point, then the sub-goals of ``route`` beyond it
    (those nearer the robot than the aim point, which the aim point is already past, dropped)."""
    pts = [r, aim]
    if route is not None and len(route):
        rest = np.asarray(route, dtype=float).reshape(-1, 2)
        d_aim = float(np.hypot(*(aim - r)))
        beyond = np.flatnonzero(np.hypot(*(rest - r).T) > d_aim + 1e-9)
        if len(beyond):
            pts += list(rest[int(beyond[0]) :])
    return np.array(pts)


def _samples(way: np.ndarray, length: float) -> np.ndarray:
    """Points every :data:`STEP` along the polyline ``way`` from its start, at most ``length`` [m] on (and
    never beyond its end)."""
    seg = np.hypot(*np.diff(way, axis=0).T)
    s_end = min(float(seg.sum()), length)
    s = np.arange(0.0, s_end + 1e-9, STEP)
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    f = (s - cum[k]) / np.maximum(seg[k], 1e-12)
    return way[k] + np.minimum(f, 1.0)[:, None] * (way[k + 1] - way[k])
