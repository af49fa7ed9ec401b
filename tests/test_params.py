"""Named parameter overrides."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from iaco_dwa.errors import ParameterError
from iaco_dwa.params import replace_checked, split_overrides


@dataclass(frozen=True)
class P:
    speed: float = 1.0
    count: int = 3
    on: bool = True
    pair: tuple[float, float] = (0.0, 1.0)

    def __post_init__(self) -> None:
        if self.speed < 0:
            raise ParameterError("P.speed must be >= 0")


def test_replace_checked_converts_and_validates() -> None:
    p = replace_checked(P(), {"speed": 2, "count": 5.0, "on": False, "pair": [1, 2]})
    assert p == P(2.0, 5, False, (1, 2))
    assert isinstance(p.speed, float) and isinstance(p.count, int)
    with pytest.raises(ParameterError, match=r"P has no parameter 'sped' \(known: count, on, pair, speed\)"):
        replace_checked(P(), {"sped": 1})
    with pytest.raises(ParameterError, match="P.speed must be a number"):
        replace_checked(P(), {"speed": "fast"})
    with pytest.raises(ParameterError, match="NaN"):
        replace_checked(P(), {"speed": float("nan")})
    with pytest.raises(ParameterError, match="whole number"):
        replace_checked(P(), {"count": 2.5})
    with pytest.raises(ParameterError, match="true or false"):
        replace_checked(P(), {"on": 1})
    with pytest.raises(ParameterError, match=">= 0"):
        replace_checked(P(), {"speed": -1})


def test_split_overrides() -> None:
    assert split_overrides({"a.x": 1, "b.y": 2}, {"a", "b", "c"}) == {"a": {"x": 1}, "b": {"y": 2}, "c": {}}
    with pytest.raises(ParameterError, match="unknown group 'z'"):
        split_overrides({"z.x": 1}, {"a"})
    with pytest.raises(ParameterError, match="'group.name'"):
        split_overrides({"x": 1}, {"a"})
