"""What the writer, the reader and the recovery of the episode logs share: topics, frames, levels, errors."""

from __future__ import annotations

from foxglove_schemas_protobuf.Log_pb2 import Log

from iaco_dwa.errors import IacoDwaError

__all__ = ["BASE_FRAME", "EPISODE_TOPICS", "TOPICS", "WORLD_FRAME", "LogError"]

#: The topics :class:`EpisodeLog` writes, with their schema names.
TOPICS: dict[str, str] = {
    "/robot/pose": "foxglove.PoseInFrame",
    "/tf": "foxglove.FrameTransform",
    "/robot/velocity": "iaco_dwa.Velocity",
    "/scan": "foxglove.LaserScan",
    "/map": "foxglove.Grid",
    "/plan/global": "foxglove.SceneUpdate",
    "/plan/subgoals": "foxglove.SceneUpdate",
    "/dwa/trajectories": "foxglove.SceneUpdate",
    "/fuzzy/weights": "iaco_dwa.FuzzyWeights",
    "/events": "foxglove.Log",
}

#: The topics an episode's log holds besides :data:`TOPICS` (:func:`sim.outputs.log_tick`, :func:`open_log`).
EPISODE_TOPICS: dict[str, str] = {
    **TOPICS,
    "/plan/goal": "foxglove.SceneUpdate",
    "/robot/footprint": "foxglove.SceneUpdate",
    "/scan/points": "foxglove.PointCloud",
    "/dwa/memory": "foxglove.PointCloud",
    "/dwa/movers": "foxglove.SceneUpdate",
}

WORLD_FRAME = "world"
BASE_FRAME = "base_link"
_OCCUPIED = 100  # the map's occupancy field: 0 free .. 100 occupied (ROS OccupancyGrid values)
_LINE_Z = 0.02  # height of drawn paths and trajectories above the floor [m]
_LEVELS = {
    "debug": Log.DEBUG,
    "info": Log.INFO,
    "warning": Log.WARNING,
    "error": Log.ERROR,
    "fatal": Log.FATAL,
}
_LEVEL_NAMES = {v: k for k, v in _LEVELS.items()}


class LogError(IacoDwaError):
    """An episode log cannot be written or read (missing, truncated or not an MCAP file)."""
