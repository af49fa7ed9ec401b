"""IACO-DWA: improved ant colony optimisation and fuzzy dynamic window approach for indoor AGVs.

The planning core. It knows nothing of MuJoCo, files of results or plots: see ``sim`` and ``experiments``.
"""

from iaco_dwa.errors import IacoDwaError, MapError, ParameterError, PlanningError, ScenarioError
from iaco_dwa.grid import GridMap

__all__ = ["GridMap", "IacoDwaError", "MapError", "ParameterError", "PlanningError", "ScenarioError"]
__version__ = "0.1.0"
