"""The hybrid IACO-DWA sub-goal logic (paper section 3.3).

The key nodes of the optimised IACO path become virtual sub-goals ("local target points") for the local
planner. The robot drives to the current sub-goal and switches to the next one when it comes within a
switching radius; the last sub-goal is the goal itself, which counts as reached only within its own
(usually tighter) tolerance.

Readings where the paper is silent (section 3.3 names no rule for switching):

* The start point is not a sub-goal; the first sub-goal is the first key node after it.
* Switching radius: a parameter (default 0.4 m, a little over two robot radii), so the robot cuts the corner
  at a key node instead of stopping on it.
* A sub-goal is also passed once the robot, within twice the switching radius of it, has gone beyond it along
  the next segment and is nearer the next sub-goal than the sub-goal itself is; a sub-goal skirted just
  outside the radius then does not pull the robot back.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from iaco_dwa.dots import vdot
from iaco_dwa.errors import ParameterError
from iaco_dwa.limits import WHY_DISTANCE, check_limits, limited
from iaco_dwa.sight import Sight

__all__ = ["SubgoalParams", "SubgoalTracker", "SubgoalUpdate"]


def _look_ahead() -> Callable[..., Any]:
    """The compiled look-ahead (:func:`iaco_dwa._sight_kernels.look_ahead`), without the per-call check: every
    array :meth:`SubgoalTracker._target_compiled` passes is made there or by :class:`~iaco_dwa.sight.Sight`."""
    from iaco_dwa._sight_kernels import look_ahead

    return look_ahead.direct()


@dataclass(frozen=True)
class SubgoalParams:
    """Sub-goal switching.

    Attributes:
        switch_radius: Distance [m] to an intermediate sub-goal at which the next one becomes current.
        goal_tolerance: Distance [m] to the final goal at which it counts as reached.
        pass_by: Also switch when the robot has gone past an intermediate sub-goal (see module docstring).
        lookahead: Distance [m] along the sub-goal path to the point the local planner aims at (see
            :meth:`SubgoalTracker.target`); 0 aims at the current sub-goal itself, as the paper reads.
        reacquire: When the current sub-goal is out of sight, aim at the furthest visible point of its leg
            (:meth:`SubgoalTracker.target`), not at the sub-goal behind the obstacle; off as the paper reads.
            Only for a route that is a global plan (the agents turn it off on the straight line of a planner
            without one: there is no plan to return to).
    """

    switch_radius: float = limited(0.4, 0, 100, "m", WHY_DISTANCE, open_lo=True)  # [m]
    goal_tolerance: float = limited(0.2, 0, 100, "m", WHY_DISTANCE, open_lo=True)  # [m]
    pass_by: bool = True
    lookahead: float = limited(1.5, 0, 100, "m", WHY_DISTANCE)  # [m]
    reacquire: bool = False

    def __post_init__(self) -> None:
        for name in ("switch_radius", "goal_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(f"SubgoalParams.{name} must be a positive number of metres, got {v!r}")
        if not (math.isfinite(self.lookahead) and self.lookahead >= 0):
            raise ParameterError(f"SubgoalParams.lookahead must be >= 0 m, got {self.lookahead!r}")
        check_limits(self)


@dataclass(frozen=True)
class SubgoalUpdate:
    """What :meth:`SubgoalTracker.update` decided this tick.

    Attributes:
        index: Index of the current sub-goal in the tracker's sub-goal list.
        subgoal: The current sub-goal ``(x, y)`` world [m].
        switched: True if the current sub-goal changed during this update.
        is_final: True if the current sub-goal is the goal.
        reached: True if the goal is reached (within ``goal_tolerance``).
    """

    index: int
    subgoal: tuple[float, float]
    switched: bool
    is_final: bool
    reached: bool


@dataclass
class SubgoalTracker:
    """Follows a polyline of key nodes, one sub-goal at a time.

    Args:
        waypoints: ``(M, 2)`` world [m], the global path including its start point.
        params: Switching parameters.
    """

    waypoints: np.ndarray
    params: SubgoalParams = field(default_factory=SubgoalParams)
    index: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        # a copy: the caches below are keyed on the sub-goals' identity, so the caller's array changed in place
        # must not be the tracker's
        wp = np.array(self.waypoints, dtype=float).reshape(-1, 2)
        if wp.shape[0] == 0 or not np.isfinite(wp).all():
            raise ParameterError("a sub-goal path needs at least one finite waypoint")
        self._route = wp  # the start and the key nodes: subgoal i's leg starts at _route[i]
        # sub-goals: every key node after the start (a one-point path is its own goal)
        self.subgoals = wp[1:] if wp.shape[0] > 1 else wp
        self.index = 0
        self._tail: tuple[int, np.ndarray | None, float] = (-1, None, 0.0)  # (index, of subgoals, length)
        # remaining's last answer: (index, of subgoals, x, y, distance)
        self._remaining: tuple[int, np.ndarray | None, float, float, float] = (-1, None, 0.0, 0.0, 0.0)
        self._legs: tuple[int, np.ndarray | None, list[tuple[float, float]], list[float]] = (-1, None, [], [])
        # _target_compiled's (index, of subgoals, the sub-goals from index (M, 2), their segments' lengths (M - 1,))
        self._leg_arrays: tuple[int, np.ndarray | None, np.ndarray, np.ndarray] = (
            -1,
            None,
            wp[:0],
            wp[:0, 0],
        )

    @property
    def goal(self) -> tuple[float, float]:
        """The final goal ``(x, y)`` [m]."""
        g = self.subgoals[-1]
        return (float(g[0]), float(g[1]))

    def target(
        self,
        xy: tuple[float, float] | np.ndarray,
        can_see: Callable[[np.ndarray, np.ndarray], bool] | None = None,
        step: float = 0.1,
    ) -> tuple[float, float]:
        """The point the local planner aims at: ``lookahead`` metres along robot -> sub-goals -> goal.

        A DWA whose heading critic scores the end of a 3 s rollout slows down for any target nearer than
        that rollout (it would overshoot it), so aiming at each key node makes the robot crawl up to every
        one of them. Aiming ``lookahead`` along the sub-goal path instead keeps it moving, and the point is
        pulled back along the path (bisection to within ``step`` [m]) until ``can_see`` confirms a clear line to it, so
        it never lies round a corner: at a key node that hides the next leg, the target is the key node
        itself. The last point is the goal: the robot slows down for it as the paper's phase 3 intends.
        """
        p = np.asarray(xy, dtype=float)
        if self.params.lookahead <= 0:
            return self.current
        # only Sight itself: a subclass's own __call__ is asked (as update asks it); non-finite positions take the
        # Python path, whose line of sight decides them
        if type(can_see) is Sight and can_see.kernel is not None and math.isfinite(float(p[0]) + float(p[1])):
            return self._target_compiled(p, can_see, step)
        pts, seg, cum = self._polyline(p)
        s = min(self.params.lookahead, cum[-1])
        first = cum[1]  # arc length at the current sub-goal

        def point(at: float) -> np.ndarray:
            k = min(max(bisect.bisect_right(cum, at) - 1, 0), len(seg) - 1)  # np.searchsorted(side="right")
            t = (at - cum[k]) / seg[k] if seg[k] > 0 else 0.0
            f = min(max(t, 0.0), 1.0)
            (ax, ay), (bx, by) = pts[k], pts[k + 1]
            return np.array([ax + f * (bx - ax), ay + f * (by - ay)])

        if s > first and can_see is not None and not can_see(p, point(s)):
            if self.params.reacquire and not can_see(p, self.subgoals[self.index]):
                return self._back_on_leg(p, can_see, step)
            # bisect for the furthest visible point between the sub-goal (visible) and s
            lo, hi = first, s
            while hi - lo > step:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if can_see(p, point(mid)) else (lo, mid)
            s = lo
        elif (
            s <= first
            and self.params.reacquire
            and can_see is not None
            and not can_see(p, self.subgoals[self.index])
        ):
            return self._back_on_leg(p, can_see, step)
        q = point(s) if s > first else self.subgoals[self.index]
        return (float(q[0]), float(q[1]))

    def _target_compiled(self, p: np.ndarray, sight: Sight, step: float) -> tuple[float, float]:
        """:meth:`target` with ``can_see`` a compiled :class:`~iaco_dwa.sight.Sight`: the same point, by one
        compiled call (:func:`iaco_dwa._sight_kernels.look_ahead`) instead of a Python bisection around 3-6."""
        index, of, tail, tail_seg = self._leg_arrays
        if index != self.index or of is not self.subgoals:
            rest = self.subgoals[self.index :]
            tail = np.ascontiguousarray(rest, dtype=np.float64)
            # the same lengths as _polyline's (np.hypot of the differences)
            tail_seg = np.ascontiguousarray(np.hypot(*np.diff(tail, axis=0).T), dtype=np.float64)
            self._leg_arrays = (self.index, self.subgoals, tail, tail_seg)
        wp = self._route
        leg = wp.shape[0] >= 2
        a = wp[self.index] if leg else tail[0]  # _back_on_leg's leg start
        out = np.empty(2)
        _look_ahead()(float(p[0]), float(p[1]), tail, tail_seg, float(self.params.lookahead), float(step),
                      bool(self.params.reacquire), leg, float(a[0]), float(a[1]), sight.margin, *sight.args,
                      out)  # fmt: skip
        return (float(out[0]), float(out[1]))

    def _polyline(self, p: np.ndarray) -> tuple[list[tuple[float, float]], list[float], list[float]]:
        """The look-ahead's polyline robot -> sub-goals -> goal: its points, its segments' lengths and the arc
        length at each point, as floats; the sub-goals' part is made once a sub-goal. The same numbers as
        ``np.hypot`` of the differences and ``np.cumsum`` (a running sum) of them."""
        index, of, tail_pts, tail_seg = self._legs
        if index != self.index or of is not self.subgoals:
            rest = self.subgoals[self.index :]
            tail_pts = [(float(x), float(y)) for x, y in rest]
            tail_seg = [float(d) for d in np.hypot(*np.diff(rest, axis=0).T)] if len(rest) > 1 else []
            self._legs = (self.index, self.subgoals, tail_pts, tail_seg)
        x, y = float(p[0]), float(p[1])
        gx, gy = tail_pts[0]
        seg = [float(np.hypot(gx - x, gy - y)), *tail_seg]
        cum, run = [0.0], 0.0
        for k, d in enumerate(seg):
            run = d if k == 0 else run + d
            cum.append(run)
        return [(x, y), *tail_pts], seg, cum

    def _back_on_leg(
        self, p: np.ndarray, can_see: Callable[[np.ndarray, np.ndarray], bool], step: float
    ) -> tuple[float, float]:
        """The aim when the current sub-goal is out of sight (the robot was pushed off its leg, e.g. round an
        obstacle the plan did not know): the furthest visible point of the leg from the previous key node to
        the sub-goal, searched from the robot's foot on the leg forwards (never back along it), so the robot
        returns to the plan instead of steering at a point behind an obstacle; the sub-goal itself if that
        foot is out of sight too (nothing better is known)."""
        wp = self._route
        cur = self.subgoals[self.index]
        if wp.shape[0] < 2:
            return (float(cur[0]), float(cur[1]))
        a = wp[self.index]
        ln = float(np.hypot(*(cur - a)))
        # never back along the leg: from the robot's foot on it towards the sub-goal
        lo = min(max(vdot(p - a, cur - a) / (ln * ln), 0.0), 1.0) if ln > 0 else 1.0
        if not can_see(p, a + lo * (cur - a)):
            return (float(cur[0]), float(cur[1]))
        hi = 1.0  # fractions of the leg: lo (visible) .. cur (not)
        while (hi - lo) * ln > step:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if can_see(p, a + mid * (cur - a)) else (lo, mid)
        q = a + lo * (cur - a)
        return (float(q[0]), float(q[1]))

    def remaining(self, xy: tuple[float, float] | np.ndarray) -> float:
        """Distance [m] from ``xy`` to the current sub-goal, then along the path to the goal."""
        x, y = float(xy[0]), float(xy[1])
        key = (self.index, self.subgoals, x, y)
        last = self._remaining
        if last[0] == key[0] and last[1] is key[1] and last[2] == x and last[3] == y:
            return last[4]  # asked again this tick (the re-plan check and the DWA ask it both)
        g = self.subgoals[self.index]
        d = float(np.hypot(g[0] - x, g[1] - y))  # np.hypot(*(g - p)): the same differences, the same hypot
        if len(self.subgoals) - self.index > 1:
            d += self._tail_length()
        self._remaining = (*key, d)
        return d

    def _tail_length(self) -> float:
        """Length [m] of the path from the current sub-goal to the goal (the same sum, made once a sub-goal)."""
        index, of, length = self._tail
        if index != self.index or of is not self.subgoals:
            rest = self.subgoals[self.index :]
            length = float(np.hypot(*np.diff(rest, axis=0).T).sum())
            self._tail = (self.index, self.subgoals, length)
        return length

    @property
    def current(self) -> tuple[float, float]:
        """The current sub-goal ``(x, y)`` [m]."""
        g = self.subgoals[self.index]
        return (float(g[0]), float(g[1]))

    def update(
        self,
        xy: tuple[float, float] | np.ndarray,
        can_see: Callable[[np.ndarray, np.ndarray], bool] | None = None,
    ) -> SubgoalUpdate:
        """Advance past every sub-goal the robot at ``xy`` (world [m]) has reached; return the current one.

        Args:
            xy: The robot's position [m].
            can_see: Optional test ``can_see(xy, subgoal)``: the robot switches inside the switching radius only
                if it can see the next sub-goal (a clear straight line for its body), so that it never cuts a
                corner into the obstacle the key node goes round. Within a quarter of the radius it switches
                regardless.
        """
        p = np.asarray(xy, dtype=float)
        start = self.index
        last = len(self.subgoals) - 1
        while self.index < last:
            g = self.subgoals[self.index]
            d = float(np.hypot(*(p - g)))
            far = d > 2 * self.params.switch_radius if self.params.pass_by else d > self.params.switch_radius
            if far:
                break  # too far to switch either way: no need to test the line of sight
            nxt = self.subgoals[self.index + 1]
            visible = can_see is None or d <= self.params.switch_radius / 4 or can_see(p, nxt)
            if d <= self.params.switch_radius and visible:
                self.index += 1
                continue
            if self.params.pass_by and visible:
                seg = nxt - g
                # past g along the next segment, and nearer the next sub-goal than g is
                beyond = vdot(p - g, seg) > 0.0
                if (
                    beyond
                    and d <= 2 * self.params.switch_radius
                    and float(np.hypot(*(p - nxt))) < float(np.hypot(*seg))
                ):
                    self.index += 1
                    continue
            break
        g = self.subgoals[self.index]
        final = self.index == last
        reached = final and float(np.hypot(*(p - g))) <= self.params.goal_tolerance
        return SubgoalUpdate(
            index=self.index,
            subgoal=(float(g[0]), float(g[1])),
            switched=self.index != start,
            is_final=final,
            reached=reached,
        )
