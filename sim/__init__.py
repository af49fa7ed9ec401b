"""The MuJoCo side of the testbed: scenes, the QBot 2e, sensors, wheel control, episodes, logs and video.

``sim.make_env`` (:func:`sim.env.make_env`, a dm_env environment of any scenario) is imported on first use,
so ``import sim`` stays cheap.
"""

from __future__ import annotations

from typing import Any

from sim.gl_env import normalise_mujoco_gl

normalise_mujoco_gl()  # before any module of sim imports mujoco or dm_control (sim/gl_env.py)

__all__ = ["make_env"]


def __getattr__(name: str) -> Any:
    if name == "make_env":
        from sim.env import make_env

        return make_env
    raise AttributeError(f"module 'sim' has no attribute {name!r}")
