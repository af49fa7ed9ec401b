"""IACO-DWA: improved ant colony optimisation and fuzzy dynamic window approach for indoor AGVs.

The planning core. It knows nothing of MuJoCo, files of results or plots: see ``sim`` and ``experiments``.
"""

from typing import TYPE_CHECKING, Any

from iaco_dwa.errors import IacoDwaError, MapError, ParameterError, PlanningError, ScenarioError

if TYPE_CHECKING:
    from iaco_dwa.grid import GridMap

__all__ = ["GridMap", "IacoDwaError", "MapError", "ParameterError", "PlanningError", "ScenarioError"]
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    """``GridMap`` is imported on first use, so ``import iaco_dwa`` (and its errors) stays cheap: the grid
    pulls in numpy, scipy and numba, which a command line that only prints its help does not need."""
    if name == "GridMap":
        from iaco_dwa.grid import GridMap

        return GridMap
    raise AttributeError(f"module 'iaco_dwa' has no attribute {name!r}")
