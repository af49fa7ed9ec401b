"""Documented limits of every numeric parameter, declared on the dataclass field and checked by one helper.

A field with limits is declared as ``dt: float = limited(0.1, 1e-3, 1.0, "s", "why")``: a dataclass field
whose ``metadata["limits"]`` is a :class:`Limit`. The dataclass's ``__post_init__`` ends with
:func:`check_limits`, so a value outside its range is refused when the parameters are built, i.e. when a
scenario, a TOML file, a sweep or the command line is loaded, before anything is simulated or written.

The limits are practical bounds (say why in ``why``), far outside every value the project's scenarios,
benchmarks and tests use; they keep a typo (``1e6`` for ``1e-6``) from running out of memory or for hours.
The finer rules (positive, ``v_min <= 0``, ``rho_min <= rho_max``, ...) stay in each ``__post_init__``
with their own messages; those run first. ``docs/parameters.md`` lists every limit
(:func:`limits_markdown`, ``python -m iaco_dwa.limits > docs/parameters.md``; a test checks it is current).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

from iaco_dwa.errors import ParameterError

__all__ = ["Limit", "check_limits", "field_limits", "limited", "limits_markdown"]

# The reasons shared by many fields (each field may give its own instead).
SPEED = 5.0  # [m/s]
WHY_SPEED = "7x the QBot's 0.7 m/s top speed: no indoor AGV drives faster"
TURN = 4.0 * math.pi  # [rad/s]
WHY_TURN = "two turns a second, 4x the Kobuki's 180 deg/s"
WHY_ACCEL = "5x what wheel grip allows (about 1 g)"
WHY_RES = "a finer grid only multiplies the window's candidates (see the work limits)"
WHY_DT = "from 20x finer than the 2 ms physics step to 10x the 0.1 s control period"
WHY_HORIZON = "a minute at 0.5 m/s is 30 m, 5x the 6 m range of the sensor"
WHY_SIZE = "a 10 m wide robot fits no indoor passage (the QBot: 0.35 m)"
WHY_DISTANCE = "larger than every indoor scene (BARN 4.5 x 9 m, the 20 x 20 m maps)"
WHY_TIME = "an hour of simulated time: longer than any episode (the longest default: 240 s)"
WHY_ANGLE = "half a turn: an angle between two directions"
WHY_GAIN = "1000x the defaults' order: a controller gain beyond it only saturates"


@dataclass(frozen=True)
class Limit:
    """The range ``[lo, hi]`` of one numeric field, in ``unit``, and why it ends there (``open_lo``,
    ``open_hi``: that end is excluded, as in ``(0, 5]``).

    ``inf`` as ``hi`` means "no upper limit" (a time at which something happens, ``inf``: never).
    """

    lo: float
    hi: float
    unit: str
    why: str
    open_lo: bool = False
    open_hi: bool = False

    def holds(self, value: float) -> bool:
        """True if ``value`` lies in the range (NaN never does)."""
        above = self.lo < value if self.open_lo else self.lo <= value
        below = value < self.hi if self.open_hi else value <= self.hi
        return bool(above and below)

    def text(self) -> str:
        """``[lo, hi] unit`` (``(`` for an open end) as written in the messages and the docs."""
        unit = f" {self.unit}" if self.unit and self.unit != "-" else ""
        left, right = "(" if self.open_lo else "[", ")" if self.open_hi else "]"
        return f"{left}{_num(self.lo)}, {_num(self.hi)}{right}{unit}"


def _num(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:g}"


def limited(
    default: Any, lo: float, hi: float, unit: str, why: str, open_lo: bool = False, open_hi: bool = False
) -> Any:
    """A dataclass field with ``default`` and the limits ``[lo, hi]`` (``unit``, reason ``why``; an open end
    with ``open_lo``/``open_hi``)."""
    lim = Limit(float(lo), float(hi), unit, why, open_lo, open_hi)
    return dataclasses.field(default=default, metadata={"limits": lim})


def field_limits(cls: Any) -> Iterator[tuple[str, Limit]]:
    """``(field name, Limit)`` of every field of the dataclass ``cls`` that has limits, in field order."""
    for f in dataclasses.fields(cls):
        lim = f.metadata.get("limits")
        if isinstance(lim, Limit):
            yield f.name, lim


def check_limits(obj: Any, label: str | None = None) -> None:
    """Raise :class:`ParameterError` naming the first field of ``obj`` outside its limits.

    ``label`` is the name the message gives the class (default: the class's own). Values that are not numbers
    (``None`` for "derived", strings) are left to the class's own checks.

    Raises:
        ParameterError: ``"DWAParams.dt must lie in [0.001, 1] s (why), got 1e-09"``.
    """
    cls = label or type(obj).__name__
    for name, lim in field_limits(type(obj)):
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, int | float):
            continue
        if not lim.holds(v):
            raise ParameterError(f"{cls}.{name} must lie in {lim.text()} ({lim.why}), got {v!r}")


def limits_markdown(groups: Iterable[tuple[str, Any]]) -> str:
    """A Markdown section per ``(group, defaults)`` (a dataclass instance: the values a run starts from):
    every limited field, its range, default and reason."""
    out: list[str] = []
    for group, defaults in groups:
        cls = type(defaults)
        out += [f"## `{group}.*` (`{cls.__module__}.{cls.__name__}`)", ""]
        out += ["| parameter | range | default | why |", "|---|---|---|---|"]
        for name, lim in field_limits(cls):
            d = getattr(defaults, name)
            shown = _num(d) if isinstance(d, float) else repr(d)
            out.append(f"| `{group}.{name}` | {lim.text()} | {shown} | {lim.why} |")
        out.append("")
    return "\n".join(out)
