"""Overriding fields of frozen parameter dataclasses by name, with clear errors.

Scenario files and sweeps name parameters as ``"group.field"`` (``"aco.n_ants"``, ``"dwa.v_max"``); this
module applies such overrides to the right dataclass and rejects unknown names and wrong types.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, TypeVar

from iaco_dwa.errors import ParameterError

__all__ = ["replace_checked", "split_overrides"]

T = TypeVar("T")


def replace_checked(obj: T, overrides: Mapping[str, Any], where: str = "") -> T:
    """``dataclasses.replace`` that names the unknown field or the bad value.

    Ints are accepted for float fields, and lists for tuple fields. Validation of the values themselves is the
    dataclass's own ``__post_init__``.

    Raises:
        ParameterError: for a field the dataclass does not have, or a value of the wrong type.
    """
    if not overrides:
        return obj
    if not dataclasses.is_dataclass(obj) or isinstance(obj, type):
        raise TypeError("replace_checked needs a dataclass instance")
    cls = type(obj).__name__
    prefix = f"{where}: " if where else ""
    fields = {f.name: f for f in dataclasses.fields(obj)}
    clean: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in fields:
            known = ", ".join(sorted(n for n in fields if not n.startswith("_")))
            raise ParameterError(f"{prefix}{cls} has no parameter {key!r} (known: {known})")
        current = getattr(obj, key)
        if isinstance(current, bool):
            if not isinstance(value, bool):
                raise ParameterError(f"{prefix}{cls}.{key} must be true or false, got {value!r}")
        elif isinstance(current, float):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(f"{prefix}{cls}.{key} must be a number, got {value!r}")
            value = float(value)
            if math.isnan(value):
                raise ParameterError(f"{prefix}{cls}.{key} must be a number, got NaN")
        elif isinstance(current, int):
            if isinstance(value, bool) or not (
                isinstance(value, int) or (isinstance(value, float) and value.is_integer())
            ):
                raise ParameterError(f"{prefix}{cls}.{key} must be a whole number, got {value!r}")
            value = int(value)
        elif isinstance(current, tuple) and isinstance(value, list):
            value = tuple(value)
        clean[key] = value
    try:
        return dataclasses.replace(obj, **clean)
    except ParameterError as e:
        # the dataclass's own validation does not know where the values came from: say so
        if prefix and not str(e).startswith(prefix):
            raise ParameterError(f"{prefix}{e}") from None
        raise


def split_overrides(
    params: Mapping[str, Any], groups: set[str] | frozenset[str]
) -> dict[str, dict[str, Any]]:
    """Split ``{"group.field": value}`` into ``{group: {field: value}}``, rejecting unknown groups."""
    out: dict[str, dict[str, Any]] = {g: {} for g in groups}
    for key, value in params.items():
        group, dot, name = str(key).partition(".")
        if not dot or not name:
            raise ParameterError(
                f"parameter {key!r} must be written 'group.name' (groups: {', '.join(sorted(groups))})"
            )
        if group not in groups:
            raise ParameterError(
                f"parameter {key!r}: unknown group {group!r} (groups: {', '.join(sorted(groups))})"
            )
        out[group][name] = value
    return out
