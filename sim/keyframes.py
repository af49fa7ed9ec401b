"""Keyframed movers: cylinders that follow time-stamped waypoints, as exact functions of simulated time.

This is the motion of DynaBARN's obstacle plugin (``shared/benchmarks/README.md``, section DynaBARN), usable in
any scenario through ``moving.keyframed`` (:class:`sim.moving.MovingParams`)::

    "moving.keyframed" = [{waypoints = [[0.0, 1.0, 2.0], [2.5, 3.0, 2.0], ...],   # [t s, x m, y m], ...
                           radius = 0.5, loop = true, interpolation = "spline"}]

With ``interpolation = "spline"`` the path between waypoints ``i`` and ``i + 1`` is the cubic Hermite curve
(Catmull-Rom, tension 0), with ``s = (t - t_i) / (t_{i+1} - t_i)``::

    p(s) = (2s^3 - 3s^2 + 1) p_i + (-2s^3 + 3s^2) p_{i+1} + (s^3 - 2s^2 + s) m_i + (s^3 - s^2) m_{i+1}

and tangents ``m_i = (p_{i+1} - p_{i-1}) / 2`` inside, half the chord to the neighbour at the two ends of an
open curve, and ``(p_1 - p_{n-2}) / 2`` at both ends of a closed one (first and last waypoints equal). With
``"linear"``: straight segments. With ``loop`` the motion repeats with the period of the last waypoint's time
(it jumps back to the first waypoint; it does not reverse); without it the mover stays at the last waypoint.
Before ``t = 0`` it stands at the first.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import numpy as np

from iaco_dwa.errors import ParameterError

__all__ = ["INTERPOLATIONS", "KeyframedMover", "keyframed_positions", "parse_keyframed", "spline_tangents"]

INTERPOLATIONS = ("spline", "linear")


def spline_tangents(points: np.ndarray) -> np.ndarray:
    """``(n, 2)`` Catmull-Rom tangents of the waypoints ``points`` ``(n, 2)`` [m] (per unit of ``s``).

    Inner waypoints: ``(p_{i+1} - p_{i-1}) / 2``; ends of an open curve: half the chord to the neighbour; a
    closed curve (first == last): ``(p_1 - p_{n-2}) / 2`` at both ends.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    n = len(p)
    m = np.zeros_like(p)
    if n < 2:
        return m
    m[1:-1] = (p[2:] - p[:-2]) / 2.0
    if n > 2 and np.array_equal(p[0], p[-1]):
        m[0] = m[-1] = (p[1] - p[-2]) / 2.0
    else:
        m[0] = (p[1] - p[0]) / 2.0
        m[-1] = (p[-1] - p[-2]) / 2.0
    return m


@dataclass(frozen=True)
class KeyframedMover:
    """One cylinder on time-stamped waypoints.

    Attributes:
        waypoints: ``((t, x, y), ...)``: time [s] from 0, strictly increasing, and world position [m].
        radius: Cylinder radius [m].
        loop: Repeat with the period of the last waypoint's time [s].
        interpolation: ``"spline"`` (Catmull-Rom cubic Hermite) or ``"linear"``.
    """

    waypoints: tuple[tuple[float, float, float], ...]
    radius: float = 0.5  # [m]
    loop: bool = True
    interpolation: str = "spline"
    _t: list[float] = field(init=False, repr=False, compare=False)  # [s]
    _p: np.ndarray = field(init=False, repr=False, compare=False)  # [m]
    _m: np.ndarray = field(init=False, repr=False, compare=False)  # [m] per unit of s

    def __post_init__(self) -> None:
        wp = tuple(tuple(float(v) for v in w) for w in self.waypoints)
        if not wp or not all(len(w) == 3 and all(math.isfinite(v) for v in w) for w in wp):
            raise ParameterError(
                f"KeyframedMover.waypoints must be [[t s, x m, y m], ...], got {self.waypoints!r}"
            )
        ts = [w[0] for w in wp]
        if ts[0] != 0.0 or any(b <= a for a, b in pairwise(ts)):
            raise ParameterError(
                f"KeyframedMover.waypoints: times must start at 0 and increase strictly, got {ts}"
            )
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ParameterError(f"KeyframedMover.radius must be positive [m], got {self.radius!r}")
        if self.interpolation not in INTERPOLATIONS:
            raise ParameterError(
                f"KeyframedMover.interpolation must be one of {', '.join(INTERPOLATIONS)}, got {self.interpolation!r}"
            )
        object.__setattr__(self, "waypoints", wp)
        object.__setattr__(self, "radius", float(self.radius))
        arr = np.array(wp, dtype=float)
        object.__setattr__(self, "_t", [float(v) for v in arr[:, 0]])
        object.__setattr__(self, "_p", arr[:, 1:3].copy())
        object.__setattr__(self, "_m", spline_tangents(arr[:, 1:3]))

    @property
    def period(self) -> float:
        """The time of the last waypoint [s]: the loop's period."""
        return self.waypoints[-1][0]

    @property
    def moves(self) -> bool:
        """Whether the waypoints are not all the same point."""
        p: np.ndarray = self._p
        return bool(np.any(p != p[0]))

    def local_time(self, t: float) -> float:
        """Time [s] within the waypoints' span for simulated time ``t`` [s] (looping or held at the ends)."""
        end = self.period
        if t <= 0.0 or end <= 0.0:
            return 0.0
        if t < end:
            return t
        return math.fmod(t, end) if self.loop else end

    def position(self, t: float) -> tuple[float, float]:
        """World position (x, y) [m] at simulated time ``t`` [s]."""
        ts: list[float] = self._t
        p: np.ndarray = self._p
        tau = self.local_time(t)
        if len(ts) == 1 or tau >= ts[-1]:
            return float(p[-1, 0]), float(p[-1, 1])
        i = min(bisect.bisect_right(ts, tau) - 1, len(ts) - 2)
        s = (tau - ts[i]) / (ts[i + 1] - ts[i])
        if self.interpolation == "linear":
            q = p[i] + s * (p[i + 1] - p[i])
        else:
            m: np.ndarray = self._m
            s2, s3 = s * s, s * s * s
            q = (
                (2 * s3 - 3 * s2 + 1) * p[i]
                + (-2 * s3 + 3 * s2) * p[i + 1]
                + (s3 - 2 * s2 + s) * m[i]
                + (s3 - s2) * m[i + 1]
            )
        return float(q[0]), float(q[1])


def keyframed_positions(movers: Sequence[KeyframedMover], t: float) -> np.ndarray:
    """``(K, 2)`` world positions [m] of ``movers`` at simulated time ``t`` [s]."""
    out = np.zeros((len(movers), 2))
    for k, mv in enumerate(movers):
        out[k] = mv.position(t)
    return out


def parse_keyframed(items: Sequence[Any]) -> tuple[KeyframedMover, ...]:
    """Movers from ``moving.keyframed`` entries: each a :class:`KeyframedMover` or a table ``{waypoints,
    radius, loop, interpolation}`` (only ``waypoints`` required).

    Raises:
        ParameterError: naming the entry at fault.
    """
    out: list[KeyframedMover] = []
    keys = {"waypoints", "radius", "loop", "interpolation"}
    for k, item in enumerate(items):
        if isinstance(item, KeyframedMover):
            out.append(item)
            continue
        if not isinstance(item, Mapping) or "waypoints" not in item or set(item) - keys:
            raise ParameterError(
                f"moving.keyframed[{k}] must be a table with 'waypoints' (and optional radius, loop, "
                f"interpolation), got {item!r}"
            )
        try:
            out.append(KeyframedMover(waypoints=tuple(tuple(w) for w in item["waypoints"]),
                                      **{f: item[f] for f in ("radius", "loop", "interpolation") if f in item}))  # fmt: skip
        except (TypeError, ValueError) as e:
            raise ParameterError(f"moving.keyframed[{k}]: {e}") from None
        except ParameterError as e:
            raise ParameterError(f"moving.keyframed[{k}]: {e}") from None
    return tuple(out)
