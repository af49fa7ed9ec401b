"""The MuJoCo side of the testbed: scenes, the QBot 2e, sensors, wheel control, episodes, logs and video."""
