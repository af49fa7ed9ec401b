"""The MuJoCo side of the testbed: scenes, the QBot 2e, sensors, wheel control, episodes, logs and video."""

from sim.gl_env import normalise_mujoco_gl

normalise_mujoco_gl()  # before any module of sim imports mujoco or dm_control (sim/gl_env.py)
