"""``--set GROUP.FIELD=VALUE`` on the command line (``iaco-dwa run``, ``iaco-dwa bench barn``): scenario overrides."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from iaco_dwa.errors import ParameterError

__all__ = ["SET_METAVAR", "parse_sets"]

SET_METAVAR = "GROUP.FIELD=VALUE"


def parse_sets(items: Sequence[str] | None) -> dict[str, Any]:
    """``["group.field=value", ...]`` -> overrides; values are read as TOML (numbers, true/false, "text").

    Raises:
        ParameterError: naming the item that is not ``group.field=value``.
    """
    import tomllib

    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or "." not in key:
            raise ParameterError(f"--set needs group.field=value, got {item!r}")
        try:
            out[key.strip()] = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            raise ParameterError(
                f"--set {item!r}: the value is not a number, true/false or a quoted text"
            ) from None
    return out
