"""Episode logs: one MCAP file per episode, in Foxglove's well-known schemas.

Open the file in Foxglove (3D panel, fixed frame ``world``) and the run plays back: the map, the global path,
the sub-goals and the goal, the robot's frames and footprint, its range scan, the chosen and candidate DWA
trajectories, the DWA's obstacle memory and the tracked movers; the Plot panel shows the velocity and the
fuzzy weights; the Log panel the events. ``docs/foxglove_layout.json`` is a layout that opens all of it
(Foxglove: Layouts -> Import from file).

Why ``foxglove-schemas-protobuf`` + ``mcap-protobuf-support`` rather than ``foxglove-sdk``: both are pinned
in ``pyproject.toml``; this pair is pure Python (the SDK is a 52 MB native wheel), lets one process write any
number of files at once without the SDK's per-file ``foxglove.Context`` bookkeeping, and ships the decoder
that :func:`read_log` uses, so what is written and what the tests read back go through the same schemas.
It is about 2x slower per message than the SDK (FACTS.md: 40k messages in 0.35 s against 0.16 s); the bulk
of a tick, the 40 candidate line strips (``agent.max_candidates_logged``), is therefore encoded with numpy
instead of protobuf objects (:mod:`sim.log.encoding`: 4x less per tick); a control tick of the bench (pose,
180-beam scan, 40 trajectories, weights) costs about 0.3 ms with lz4 chunks (``python -m experiments.bench
log``; an episode's tick also writes the frames, the hit points, the memory and the movers).

Topics (all times are simulated: ``log_time`` = ``t`` in nanoseconds since the episode started, so the
Foxglove timeline starts at 1970-01-01 00:00:00 and reads as simulated seconds):

==================== =========================== ===========================================================
topic                schema                      content
==================== =========================== ===========================================================
``/robot/pose``      foxglove.PoseInFrame        base_link pose in ``world`` (x, y [m], yaw as quaternion)
``/tf``              foxglove.FrameTransform     ``world`` -> ``base_link``, the same pose; and every tick the
                                                 fixed ``base_link`` -> ``laser`` (the ring, 0.251 m up) and
                                                 ``base_link`` -> ``head_camera`` (the Kinect, optical axes),
                                                 at the offsets of the compiled model
``/robot/velocity``  JSON ``{v, w}``             body velocity as given: v [m/s], w [rad/s] (Plot panel)
``/robot/footprint`` foxglove.SceneUpdate        the robot's disc and heading in ``base_link`` (frame-locked)
``/scan``            foxglove.LaserScan          range scan in ``laser``; out-of-range readings as in
                                                 ROS REP 117: ``-inf`` below ``range_min``, ``+inf`` beyond
                                                 ``range_max`` or no hit (MuJoCo's rangefinder reads -1),
                                                 NaN stays NaN; the limits are in the channel's metadata
``/scan/points``     foxglove.PointCloud         the same scan's hits within range only, in ``laser`` (what
                                                 the 3D panel should draw: no point at infinity)
``/map``             foxglove.Grid               the map, coloured: fields ``red``, ``green``, ``blue``,
                                                 ``alpha``, ``rgba`` and ``occupancy`` (``uint8``, 0 free,
                                                 100 occupied); :mod:`sim.log.scene`
``/plan/global``     foxglove.SceneUpdate        the global path, one line strip in ``world``
``/plan/subgoals``   foxglove.SceneUpdate        every sub-goal, one sphere each, at t = 0 and again on every
                                                 switch with the current one larger and magenta
``/plan/goal``       foxglove.SceneUpdate        the goal and its tolerance circle
``/dwa/trajectories`` foxglove.SceneUpdate       entity ``candidates`` (one line strip each, grey) and
                                                 entity ``chosen`` (one line strip, green)
``/dwa/memory``      foxglove.PointCloud         the still obstacle points the DWA remembers, ``world``
``/dwa/movers``      foxglove.SceneUpdate        tracked moving hits and their predicted paths (2 s)
``/fuzzy/weights``   JSON ``{alpha, beta, ...}`` the fuzzy DWA weights of eq (9) and any extra numbers
``/events``          foxglove.Log                sub-goal switches, outcome, warnings
==================== =========================== ===========================================================

:data:`TOPICS` are the topics of :class:`EpisodeLog`'s core samples; :data:`EPISODE_TOPICS` adds those an
episode writes besides (:func:`sim.outputs.open_log`, :func:`sim.outputs.log_tick`).

The Grid row order: a foxglove Grid stores row 0 at its ``pose`` origin, i.e. the *south* edge with +y going
up the rows, while a :class:`~iaco_dwa.grid.GridMap` stores row 0 at the *top* (north). The writer therefore
flips the rows (``occupancy[::-1]``) and puts the pose at the GridMap's south-west corner ``origin``;
:func:`grid_from_message` flips them back.

Metadata records: ``episode`` (written first: scenario, parameters, seed as given by the caller, plus
``version.*`` for Python, numpy, mujoco, mcap and this package) and ``outcome`` (written by
:meth:`EpisodeLog.close`). MCAP metadata values are strings; :func:`read_log` turns outcome values that
parse as JSON numbers/booleans back into numbers/booleans.

Crash safety: the log is written to a temporary file beside its target, ``.STEM.partial.mcap``
(:func:`partial_log_path`: ``runs/run.mcap`` -> ``runs/.run.partial.mcap``), and renamed into place when
:meth:`EpisodeLog.close` has finished it, so an earlier file of that name stays whole until the new one is
complete (a rerun with ``--force`` that is killed, or hits a full disk, loses nothing). A half-written log
is worth more than none: the partial file is left behind, and ``iaco-dwa inspect run.mcap --recover`` finds
it. Messages are collected in compressed chunks (lz4 by default) and the open chunk is written out
(``mcap.Writer.flush``) at least once per ``flush_every_s`` of simulated time, so a process killed at any
moment leaves a file whose completed chunks :func:`recover` reads back; only the last, unflushed chunk is
lost. ``flush`` does not
``fsync``: a killed process keeps what it wrote (the kernel holds it), a power cut may not.
"""

from sim.log.common import BASE_FRAME, EPISODE_TOPICS, TOPICS, WORLD_FRAME, LogError
from sim.log.reader import Event, LogData, grid_from_message, read_log
from sim.log.recovery import RecoverReport, recover
from sim.log.writer import EpisodeLog, episode_metadata, partial_log_path

__all__ = [
    "BASE_FRAME",
    "EPISODE_TOPICS",
    "TOPICS",
    "WORLD_FRAME",
    "EpisodeLog",
    "Event",
    "LogData",
    "LogError",
    "RecoverReport",
    "episode_metadata",
    "grid_from_message",
    "partial_log_path",
    "read_log",
    "recover",
]
