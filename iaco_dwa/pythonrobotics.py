"""PythonRobotics' DWA demo as a kinematic scenario for the IDWA (the :mod:`iaco_dwa.unicycle` simulator).

The field, start, goal and limits of ``PathPlanning/DynamicWindowApproach/dynamic_window_approach.py`` in
AtsushiSakai/PythonRobotics (the version whose ``Config`` has ``max_speed = 1.0``, ``min_speed = -0.5``,
``max_yawrate = max_dyawrate = 40 deg/s``, ``max_accel = 0.2``, ``dt = 0.1``, ``predict_time = 3.0`` and
``robot_radius = 1.0``): 15 point obstacles, the robot at ``(0, 0)`` heading ``pi / 8`` at rest, the goal at
``(10, 10)``, reached within ``robot_radius`` of it (the demo's own test). The demo samples ``v`` every
0.01 m/s and ``w`` every 0.1 deg/s; here the IDWA keeps its own 1 deg/s (a resolution, not a limit: 1/10 of
the candidates).

:func:`run_field` runs an IDWA there; :func:`longest_standstill` measures the deadlock the issue names: the
longest stretch [s] in which the command chosen was ``(0, 0)``, reported admissible, away from the goal.
"""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa.dwa import IDWA, DWAParams, Obstacles, RobotState
from iaco_dwa.unicycle import UnicycleTrace, simulate

__all__ = ["PR_GOAL", "PR_OBSTACLES", "PR_START", "longest_standstill", "pythonrobotics_params", "run_field"]

#: The demo's obstacles (points) [m].
PR_OBSTACLES = np.array(
    [[-1, -1], [0, 2], [4.0, 2.0], [5.0, 4.0], [5.0, 5.0], [5.0, 6.0], [5.0, 9.0], [8.0, 9.0], [7.0, 9.0],
     [8.0, 10.0], [9.0, 11.0], [12.0, 13.0], [12.0, 12.0], [15.0, 15.0], [13.0, 13.0]], dtype=float,
)  # fmt: skip
#: The demo's start: at the origin, heading pi/8, at rest.
PR_START = RobotState(0.0, 0.0, math.pi / 8.0, 0.0, 0.0)
#: The demo's goal [m].
PR_GOAL = (10.0, 10.0)


def pythonrobotics_params(v_min: float = -0.5, **changes: float) -> DWAParams:
    """The demo's ``Config`` limits as :class:`DWAParams` (``v_min`` separately: the demo's is -0.5 m/s)."""
    base = {"v_max": 1.0, "v_min": v_min, "w_max": math.radians(40.0), "accel_v": 0.2,
            "accel_w": math.radians(40.0), "v_resolution": 0.01, "dt": 0.1, "horizon": 3.0, "robot_radius": 1.0}  # fmt: skip
    return DWAParams(**{**base, **changes})  # type: ignore[arg-type]


def run_field(controller: IDWA | None = None, max_time: float = 120.0) -> UnicycleTrace:
    """Run ``controller`` (default: the paper's IDWA with the demo's limits) on the demo field."""
    ctl = controller if controller is not None else IDWA(pythonrobotics_params())
    r = ctl.params.robot_radius
    return simulate(ctl, PR_START, PR_GOAL, Obstacles(PR_OBSTACLES), goal_tolerance=r, max_time=max_time)


def longest_standstill(trace: UnicycleTrace, goal: tuple[float, float], tolerance: float) -> float:
    """The longest run [s] of ticks whose command was ``(0, 0)`` and admissible, farther than ``tolerance``
    from ``goal``."""
    dt = float(trace.times[1] - trace.times[0]) if len(trace.times) > 1 else 0.0
    best = run = 0
    for k, (v, w) in enumerate(trace.commands):
        x, y = trace.states[k, :2]
        still = abs(v) < 1e-9 and abs(w) < 1e-9 and bool(trace.admissible[k])
        if still and math.hypot(goal[0] - x, goal[1] - y) > tolerance:
            run += 1
            best = max(best, run)
        else:
            run = 0
    return best * dt
