"""Whether the scan has shown anything that walks (:class:`MoversSeen`, ``agent.occlusion_movers_seen``).

The occlusion-aware speed (:class:`sim.agents.behaviours.OcclusionSlowdown`) slows the robot wherever a
phantom walker could step out from behind a corner. With ``agent.occlusion_movers_seen`` it does so only once
the robot has seen something walk: where every hit is on the map or still, it drives as on a static map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from iaco_dwa.dwa import MovingPoints
from sim.agents.passing import MIN_SPEED

__all__ = ["MoversSeen"]


@dataclass
class MoversSeen:
    """Once the scan has shown a tracked cluster moving at :data:`sim.agents.passing.MIN_SPEED` or faster, the
    robot expects people here for the rest of the run (``agent.occlusion_movers_seen``).

    The phantom behind a corner stands for a person who may step out; where nothing has ever been seen to move
    (every hit on the map or still), the robot drives as on a static map. The speed threshold is the one the
    side choice for walkers uses: the tracker's velocity noise on still things stays below it, the slowest
    walk (0.2 m/s) above it.

    Attributes:
        seen: Something was seen moving.
    """

    seen: bool = False

    def update(self, moving: MovingPoints | None) -> bool:
        """True once ``moving`` (this tick's tracked hits, or None) has held a hit moving at ``MIN_SPEED`` or
        faster, at this tick or before."""
        if not self.seen and moving is not None and len(moving.points):
            v = np.asarray(moving.velocities, dtype=float).reshape(-1, 2)
            self.seen = bool((np.hypot(v[:, 0], v[:, 1]) >= MIN_SPEED).any())
        return self.seen
