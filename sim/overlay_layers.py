"""The names of the video overlay's layers (:mod:`sim.overlay` draws them).

Their own module, free of numpy and MuJoCo, so that ``iaco-dwa run --help`` lists them without importing
what draws them.
"""

from __future__ import annotations

__all__ = ["DEFAULT_LAYERS", "LAYERS"]

LAYERS = ("trail", "path", "goal", "scan", "rays", "candidates", "chosen", "movers", "hud")
DEFAULT_LAYERS = frozenset(LAYERS) - {"rays"}
