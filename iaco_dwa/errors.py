"""The project's own exceptions.

Every error a user can cause (a bad map file, a start inside an obstacle, an invalid parameter) is raised as a
subclass of :class:`IacoDwaError`. The command line turns these into one line on stderr and exit code 2.
"""

from __future__ import annotations

__all__ = ["IacoDwaError", "MapError", "ParameterError", "PlanningError", "ScenarioError"]


class IacoDwaError(Exception):
    """Base class of every error the project raises on purpose."""


class MapError(IacoDwaError, ValueError):
    """A map file or grid is malformed, or a cell is outside the map or inside an obstacle."""


class ParameterError(IacoDwaError, ValueError):
    """A parameter set is invalid (out of range, NaN, inconsistent)."""


class PlanningError(IacoDwaError):
    """A planner was asked something it cannot answer (not for an unreachable goal: that is a result)."""


class ScenarioError(IacoDwaError, ValueError):
    """An unknown scenario, planner or experiment name, or a malformed scenario file."""
