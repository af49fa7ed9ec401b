"""The agents' parameters: one flat :class:`AgentConfig` (the ``agent.*`` names a scenario overrides) and the
frozen config group of each behaviour, built from it.

The flat fields are the parameter surface: scenarios, TOML files, sweeps and the logs' metadata name them
(``agent.sharp_turn``, ``agent.replan_after``, ...). Each behaviour reads its own group
(:attr:`AgentConfig.sharp_turn_config`, ...), whose fields are short names for the flat ones; a group's
errors name the flat field (the ``agent.*`` parameter) that sets the value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from iaco_dwa.dwa import DWAParams
from iaco_dwa.errors import ParameterError
from iaco_dwa.follower import FollowerParams
from iaco_dwa.hybrid import SubgoalParams

if TYPE_CHECKING:
    from sim.agents.narrow import NarrowConfig
    from sim.agents.passing import PassingConfig
from iaco_dwa.limits import (
    SPEED,
    WHY_ANGLE,
    WHY_DISTANCE,
    WHY_SIZE,
    WHY_SPEED,
    WHY_TIME,
    check_limits,
    limited,
)

#: Why ``agent.predict_s`` is at most 10 s: a walker's straight line is a guess beyond a few seconds (2 s is
#: used), and in ``"strip"`` mode every hit is copied once per 0.25 s of it.
WHY_PREDICT = "a walker's straight line is a guess beyond seconds; strips copy every hit per 0.25 s"

__all__ = [
    "QBOT_DWA",
    "AgentConfig",
    "OcclusionConfig",
    "PredictionConfig",
    "RecoveryConfig",
    "ReplanConfig",
    "SharpTurnConfig",
]

#: The DWA limits used on the simulated QBot 2e: Table 3's, but for the turn rate. With Table 3's
#: w_max = 20 deg/s, Eq (10) (w' = v / v_max * w) makes every turn at least v_max / w_max = 1.43 m in radius,
#: wider than the carton room's passages; the Kobuki base turns at up to 180 deg/s. 90 deg/s and
#: 180 deg/s^2 give a tightest turn of 0.32 m and keep the candidate set small (5 x 37). The DWA's collision
#: radius is the body's 0.175 m plus 2 cm (carton room, 6 seeds each): without the margin a robot skidding on
#: a slip patch (friction 0.05) hits a carton (0/6 reached, 6 collisions; with it 6/6 reached), while any
#: margin lets heavy range noise (5 cm, 30 % dropout) silt up the passage (6/6 reached without, 2/6 with, the
#: rest stuck, none colliding). Safety first: the margin stays; moving scenes drop it (sim/scenarios.py).
QBOT_DWA = DWAParams(w_max=math.radians(90.0), accel_w=math.radians(180.0), robot_radius=0.175 + 0.02)


def _check_nonneg(value: Any, param: str, unit: str = " m") -> None:
    """Raise unless ``value`` is a finite number >= 0; the message names ``AgentConfig.param``."""
    if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
        raise ParameterError(f"AgentConfig.{param} must be a finite number >= 0{unit}, got {value!r}")


@dataclass(frozen=True)
class SharpTurnConfig:
    """Turn on the spot towards the aim point (:class:`sim.agents.behaviours.SharpTurn`).

    Attributes:
        angle: Start the turn when the aim point lies more than this [rad] off the heading (0: off;
            ``agent.sharp_turn``).
        exit: End it once the aim point lies within this [rad] (``agent.sharp_turn_exit``).
        crawl_speed: Below this DWA speed [m/s] the turn already starts at ``crawl_turn`` (0: never;
            ``agent.crawl_speed``).
        crawl_turn: The starting angle [rad] while crawling (``agent.crawl_turn``).
        moving_gap: No turn while a moving hit lies within this distance [m] (0: no such check;
            ``agent.sharp_turn_moving_gap``).
    """

    angle: float = 0.0  # [rad]
    exit: float = math.radians(5.0)  # [rad]
    crawl_speed: float = 0.0  # [m/s]
    crawl_turn: float = math.radians(20.0)  # [rad]
    moving_gap: float = 0.0  # [m]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.angle) and 0.0 <= self.angle <= math.pi):
            raise ParameterError(f"AgentConfig.sharp_turn must lie in [0, pi] rad, got {self.angle!r}")
        if not (math.isfinite(self.exit) and self.exit > 0.0):
            raise ParameterError(f"AgentConfig.sharp_turn_exit must be > 0 rad, got {self.exit!r}")
        if self.angle > 0.0 and self.exit >= self.angle:
            raise ParameterError(
                f"AgentConfig.sharp_turn_exit ({self.exit!r} rad) must be below sharp_turn ({self.angle!r} rad)"
            )
        if not (math.isfinite(self.crawl_speed) and self.crawl_speed >= 0.0):
            raise ParameterError(f"AgentConfig.crawl_speed must be >= 0 m/s, got {self.crawl_speed!r}")
        crawling = self.angle > 0.0 and self.crawl_speed > 0.0
        if crawling and not (self.exit < self.crawl_turn <= self.angle):
            raise ParameterError(
                f"AgentConfig.crawl_turn ({self.crawl_turn!r} rad) must lie above sharp_turn_exit "
                f"({self.exit!r} rad) and not above sharp_turn ({self.angle!r} rad)"
            )
        _check_nonneg(self.moving_gap, "sharp_turn_moving_gap")


@dataclass(frozen=True)
class PredictionConfig:
    """How moving clusters of scan hits are shown to the DWA (:class:`sim.agents.perception.Perception`).

    Attributes:
        horizon: Predict this far ahead [s] (0: off; ``agent.predict_s``).
        mode: ``"strip"`` or ``"velocity"`` (``agent.predict_mode``).
        margin: Radius [m] of every moving hit in ``"velocity"`` mode (``agent.predict_margin``).
        map_margin: Hits this close [m] to the map's obstacles are never tracked (``agent.predict_map_margin``).
        occlusion: Track a partly hidden cluster by its free end (``agent.predict_occlusion``).
        standing_berth: Extra berth [m] from people standing off the map (0: off; ``agent.standing_berth``).
        extent: Widest cluster of hits [m] that is tracked as possibly moving
            (:attr:`sim.moving.MotionPredictor.max_extent`; ``agent.predict_extent``).
        speed_max: The fastest mover expected [m/s] (:attr:`sim.moving.MotionPredictor.speed_max`;
            ``agent.predict_speed_max``; 0: the fixed gate).
        first_measured: A new track's first velocity is its measured shift, not half of it
            (:attr:`sim.moving.MotionPredictor.first_measured`; ``agent.predict_first_measured``).
    """

    horizon: float = 0.0  # [s]
    mode: str = "strip"
    margin: float = 0.05  # [m]
    map_margin: float = 0.1  # [m]
    occlusion: bool = False
    standing_berth: float = 0.0  # [m]
    extent: float = 0.8  # [m]
    speed_max: float = 0.0  # [m/s]
    first_measured: bool = False

    def __post_init__(self) -> None:
        if self.mode not in ("strip", "velocity"):
            raise ParameterError(f"AgentConfig.predict_mode must be 'strip' or 'velocity', got {self.mode!r}")
        _check_nonneg(self.margin, "predict_margin")
        _check_nonneg(self.map_margin, "predict_map_margin")
        _check_nonneg(self.standing_berth, "standing_berth")
        _check_nonneg(self.horizon, "predict_s", unit="")
        _check_nonneg(self.extent, "predict_extent")

    @property
    def velocity(self) -> bool:
        """True if moving hits are shown as moving points (``"velocity"`` mode, with a horizon)."""
        return self.horizon > 0 and self.mode == "velocity"


@dataclass(frozen=True)
class OcclusionConfig:
    """Slow down where something may step out from behind a corner (:class:`sim.agents.behaviours.OcclusionSlowdown`).

    Attributes:
        reaction: Reaction time [s] of the speed cap (0: off; ``agent.occlusion_reaction``).
        floor: The cap never goes below this [m/s] (``agent.occlusion_floor``).
        jump: Smallest range jump [m] between adjacent rays that counts as an occlusion
            (``agent.occlusion_jump``).
        phantom_speed: Walking speed [m/s] of the phantom (``agent.phantom_speed``).
        phantom_radius: Radius [m] of the phantom (``agent.phantom_radius``).
        by_movers: A moving cluster hides what is behind it too (``agent.occlusion_by_movers``).
        movers_seen: Only once something was seen moving (``agent.occlusion_movers_seen``).
    """

    reaction: float = 0.0  # [s]
    floor: float = 0.15  # [m/s]
    jump: float = 0.6  # [m]
    phantom_speed: float = 0.5  # [m/s]
    phantom_radius: float = 0.2  # [m]
    by_movers: bool = True
    movers_seen: bool = False

    def __post_init__(self) -> None:
        _check_nonneg(self.reaction, "occlusion_reaction")
        _check_nonneg(self.floor, "occlusion_floor")
        _check_nonneg(self.jump, "occlusion_jump")
        _check_nonneg(self.phantom_speed, "phantom_speed")
        _check_nonneg(self.phantom_radius, "phantom_radius")


@dataclass(frozen=True)
class ReplanConfig:
    """Re-plan the global path when it is blocked (:class:`sim.agents.behaviours.Replan`).

    Attributes:
        after: No progress for this long [s] with hits on the path ahead starts a re-plan (0: never;
            ``agent.replan_after``).
        progress: Getting this much nearer [m] (path distance to the goal) counts as progress
            (``agent.replan_progress``).
        near: Hits within robot radius plus this [m] of the path ahead block it (``agent.replan_near``).
        heading: After a re-plan, turn on the spot until the sub-goal lies within this angle [rad] of the
            heading (``agent.recovery_heading``, shared with the standstill recovery).
        unmapped: Only hits this scan sees now (confirmed, not moving) that the map does not hold (off its
            obstacles by more than ``map_margin`` or half a cell) and that are not on the goal block the path
            (``agent.replan_unmapped``): a re-plan on the same map finds the same path, a walker who stood
            somewhere is remembered there after they left, and no path leads round what stands on the goal.
        map_margin: That margin [m] (``agent.predict_map_margin``, the tracker's test of "on the map").
    """

    after: float = 0.0  # [s]
    progress: float = 0.3  # [m]
    near: float = 0.1  # [m]
    heading: float = math.radians(15.0)  # [rad]
    unmapped: bool = False
    map_margin: float = 0.1  # [m]

    def __post_init__(self) -> None:
        _check_nonneg(self.after, "replan_after", unit="")
        _check_nonneg(self.progress, "replan_progress", unit="")
        _check_nonneg(self.near, "replan_near", unit="")


@dataclass(frozen=True)
class RecoveryConfig:
    """Rotate in place after standing still away from the goal (:class:`sim.agents.behaviours.StandstillRecovery`).

    Attributes:
        after: Standing still this long [s] starts the recovery (``agent.recovery_after``).
        heading: It turns until the sub-goal lies within this angle [rad] of the heading
            (``agent.recovery_heading``).
        target: What it turns towards: ``"subgoal"`` or ``"aim"``, the point the DWA and the turn on the spot
            aim at (``agent.recovery_target``). Towards the sub-goal it can undo the turn on the spot: right
            at a key node the sub-goal's bearing and the aim's differ by up to 90 deg, and the two turned the
            robot to and fro in a door for 15 s (rooms world 6).
    """

    after: float = 1.5  # [s]
    heading: float = math.radians(15.0)  # [rad]
    target: str = "subgoal"

    def __post_init__(self) -> None:
        if not self.after >= 0.0:  # inf: never
            raise ParameterError(f"AgentConfig.recovery_after must be >= 0 s, got {self.after!r}")
        if not (math.isfinite(self.heading) and 0.0 <= self.heading <= math.pi):
            raise ParameterError(
                f"AgentConfig.recovery_heading must lie in [0, pi] rad, got {self.heading!r}"
            )
        if self.target not in ("subgoal", "aim"):
            raise ParameterError(
                f"AgentConfig.recovery_target must be 'subgoal' or 'aim', got {self.target!r}"
            )


@dataclass(frozen=True)
class AgentConfig:
    """Parameters of every agent (overridable from a scenario as ``group.field``), by behaviour group.

    Attributes:
        aco: Overrides of :class:`iaco_dwa.aco.ACOParams` (a mapping, applied by the planner).
        dwa: Local planner limits and resolutions.
        subgoal: Sub-goal switching.
        follower: The pure follower's gains.
        robot_radius: Radius [m] the global planner inflates obstacles by.
        max_candidates_logged: Candidate trajectories kept per tick for the log.

    Global path (:func:`sim.agents.planning.plan_global`):
        safety_margin: Extra inflation [m] on top of the radius for the global path.
        shortcut_slack: Share of ``safety_margin`` that key-node shortcuts may give up [-]: the grid path keeps
            the full margin, shortcuts ``radius + (1 - slack) * margin``.
        door_margin: A smaller margin [m] tried when no path keeps ``safety_margin`` before the bare radius (0:
            none, only the radius). A 0.6 m door is closed on the grid for any clearance above 0.25 m (its cells'
            centres lie 0.05-0.25 m from a jamb), so with ``safety_margin`` 0.1 m every plan through a door
            fell back to the bare radius and its key-node shortcuts grazed the jambs.
        global_fallback: A planner (``astar``, ...) that plans on the same inflated grid when the agent's own
            finds no path there (""): the colony can lose every ant in the dead ends of large maps where A*
            finds a path.

    Sub-goals (:class:`iaco_dwa.hybrid.SubgoalTracker`):
        aim_margin: The line of sight that lets the robot switch to the next key node and that places its
            look-ahead aim point keeps the body plus this margin [m] from the map's obstacles (0: the body
            alone). With the body alone the aim line grazed a carton's corner and the DWA, steering straight
            for it, passed at its own collision radius (carton room: 0.028 m clearance; with 0.05 m: 0.062).

    Obstacle memory (:class:`sim.agents.memory.ObstacleMemory`):
        memory_s: How long scan hits are remembered [s]; 10 s: long enough to cover the 0.5 m blind zone
            while passing an obstacle, short enough that range noise (5 cm, 30 % dropout) does not silt up a
            passage with phantom hits (30 s: 0 of 10 noisy carton-room runs reached, 10 s: 10 of 10).
        memory_blind: Remembered hits this close to the robot [m] are kept whatever their age (the sensor's
            0.5 m blind zone plus 0.1 m): forgetting them made the DWA drive into walls it sat next to. With
            ``memory_blind_sensor`` it is counted beyond the range sensor's minimum range instead.
        memory_blind_sensor: Keep hits whatever their age within ``sensor_min_range + memory_blind`` [m]: the
            zone the sensor cannot see again follows the sensor (the Kinect's 0.5 m, a laser ring's 0.15 m),
            so a walker that passed 0.3 m from a robot with a laser ring is not remembered there for ever.
        memory_clear: Forget a remembered hit that a ray of the current scan passes (a return more than a
            memory cell beyond it, within half a cell of the ray's line; :mod:`sim.agents.clearing`), at any
            age and distance, as an occupancy grid clears the cells a beam crossed. A ray without a return
            clears nothing (a dropout, nothing in range and an obstacle nearer than the minimum range look
            the same), and hits on the map's obstacles (within ``predict_map_margin``) are never cleared: they
            are there for good, and a ray grazing past a box's corner returns beyond the corner's hit
            (clearing those too let BARN's ``dwa-fixed`` graze boxes: 2 -> 12 collisions in 50).
        sensor_min_range: The range sensor's minimum range [m] (set by the episode from ``scan.min_range``,
            as ``robot_radius`` from the robot).
        confirm_k: A hit enters the memory only once its cell of ``confirm_cell`` [m] or a neighbour held a hit
            in ``confirm_k`` of the last ``confirm_n`` scans (1: every hit, the default;
            :class:`sim.agents.confirm.HitConfirmation`): phantom returns are not seen twice in one place.
        confirm_n: The scans that test looks at, this one included.
        confirm_cell: The cell size [m] of that test.

    Standstill recovery (:class:`RecoveryConfig`, behaviour ``standstill_recovery``):
        recovery_after: Standing still this long [s] away from the goal starts a rotate-in-place recovery.
        recovery_heading: The recovery turns until the sub-goal lies within this angle [rad] of the heading
            (the turn after a re-plan too).

    Re-plan (:class:`ReplanConfig`, behaviour ``replan``):
        replan_after: Re-plan the global path when the robot has come no nearer its goal along the path for
            this long [s] and scan hits lie on the path ahead (0: never). The re-plan is on the grid plus the
            remembered hits; see :class:`sim.agents.behaviours.Replan`.
        replan_progress: Getting this much nearer [m] (path distance to the goal) counts as progress.
        replan_near: Hits within robot radius plus this [m] of the path ahead block it.
        replan_unmapped: Only hits the scan sees now, off the map and off the goal, block it (a door frame's
            hits do not: the same map gives the same path; with them, ``replan_after = 3`` cost rooms 5 and 3
            of 20 worlds; nor hits remembered where a walker stood, nor a person standing on the goal).

    Turn on the spot (:class:`SharpTurnConfig`, behaviour ``turn_on_spot``):
        sharp_turn: Turn on the spot when the point the DWA aims at lies more than this angle [rad] off the
            heading (0: off, the default). A departure from the paper, whose IDWA never turns in place: Eq
            (10) scales every candidate's turn rate by ``v / v_max`` and the window is centred on the turn
            rate just driven, so below full speed the turn rate cannot build up (the tightest reachable
            circle is about ``v_max (1 - v / v_max) / (accel_w dt)`` in radius: 1.3 m at 0.1 m/s), and near
            obstacles the fuzzy weights give the heading almost no weight; after a key node that needs a
            sharp turn the robot then drifts on into a pocket (BARN worlds 138, 192, 258). Only agents with a
            global path use it: their aim point is on a line of sight with the robot (free for its body on
            the map), so facing it is safe; an agent aimed at the final goal (``dwa``, ``dwa-fixed``) would
            turn back into the obstacle it goes round. See :class:`sim.agents.behaviours.SharpTurn`. Off by
            default (on in ``sim.scenarios.BARN_PARAMS``): switched on everywhere (60 deg, ``crawl_speed``
            0.1), the carton room with a slip patch went from 20/20 reached to 20/20 collisions (the robot,
            turned on the spot at the start, enters the patch straight at 0.39 m/s instead of 0.14 and cannot
            stop on it), and corridor_blocked's smallest clearance fell from 0.20 m to 0.01 m.
        sharp_turn_exit: The turn on the spot ends, and the DWA takes over again, once the aim point lies
            within this angle [rad] of the heading (must be below ``sharp_turn``). Small, because the DWA
            starts from rest where Eq (10) allows almost no turn: what is left of the error is driven as a
            straight line for the first metre. 5 deg (9 cm off after 1 m); with 15 deg BARN world 228 ended
            stuck, its straight line after the turn grazing an obstacle.
        crawl_speed: With ``sharp_turn`` on, the turn on the spot also starts at the smaller angle
            ``crawl_turn`` while the DWA's chosen speed is below this [m/s] (0: never). Below 0.1 m/s Eq (10)
            leaves at most a fifth of the window's turn rate (about 4 deg/s at the fixed point), so a DWA
            that crawls because every faster arc would collide cannot steer out of the heading it is in
            (BARN world 294: 20-40 deg off the aim, crawling for 15 s into a corner).
        crawl_turn: The angle [rad] between the aim point and the heading that starts a turn on the spot
            while crawling (between ``sharp_turn_exit`` and ``sharp_turn``).
        sharp_turn_moving_gap: No turn on the spot (``sharp_turn``) while a moving hit lies within this
            distance [m] of the robot (0: no such check): it ignores the moving obstacles, and a robot turning
            on the spot in a walker's way is run into (carton_crossing, 0.35 m/s).

    Moving obstacles (:class:`PredictionConfig`, :class:`sim.agents.perception.Perception`):
        predict_s: Predict where moving clusters of scan hits go this far ahead [s] and show the DWA the
            strip they sweep (:class:`sim.moving.MotionPredictor`; 0: off).
        predict_mode: How the DWA sees moving clusters (with ``predict_s > 0``): ``"strip"`` as still copies
            of their hits along the predicted path up to ``predict_s``; ``"velocity"`` as points moving at
            their estimated constant velocity, checked against every candidate at every moment of the DWA's
            horizon (:func:`iaco_dwa.dwa.moving_clearance`, not part of the paper); their hits are then kept
            out of the still obstacles' memory, and when no candidate keeps clear the DWA evades (see
            :meth:`iaco_dwa.dwa.DWAPlanner.plan`).
        predict_margin: Radius [m] of every moving hit in ``"velocity"`` mode (a margin for the error of the
            velocity estimate).
        predict_extent: Widest cluster of scan hits [m] that may be a moving thing (wider ones are walls);
            0.8 m fits people, DynaBARN's 1 m cylinders need more.
        predict_map_margin: In ``"velocity"`` mode, hits within this distance [m] of an obstacle of the map
            (or of its edge, or off it) are still obstacles and never tracked: as the robot moves, the visible
            part of a carton shifts and its cluster seems to move.
        predict_occlusion: In ``"velocity"`` mode, a cluster partly hidden behind something nearer (an end of
            it next to a nearer hit, :func:`sim.moving.occluded_ends`) is tracked by its free end instead of
            its centroid: a walker stepping out from behind a carton shows more of itself every scan, and its
            centroid runs towards the robot (carton_crossing at 0.5 m/s: first estimates of (-0.4, +0.25)
            m/s for a walker going (0, +0.5)).
        predict_speed_max: The fastest thing expected to move [m/s]: a cluster is the same as one of the
            previous scan when its centroid lies within ``predict_speed_max * dt + `` the cluster gap of it
            (what it can have moved in the scan interval ``dt``, plus the jump of a centroid when a hit is
            gained or lost at an end; :attr:`sim.moving.MotionPredictor.speed_max`). 0 (the default, and
            qbot's): the fixed 0.3 m gate (a 2.2 m/s cylinder, 0.22 m a scan, was lost and taken up again
            standing, DynaBARN world 42). 2.5 m/s (a person hurrying, above DynaBARN's fastest cylinder):
            DynaBARN 0.55 as published (0.45) but 2 collisions with the robot closing in (1) and one with a
            wall, 0.60 at time scale 0.7 (0.60), so it stays off.
        predict_first_measured: A track's first velocity is the centroid's first measured shift over the scan
            interval instead of that shift averaged with the zero the tracker holds for a cluster it has just
            begun to follow (:attr:`sim.moving.MotionPredictor.first_measured`): the zero is no measurement,
            and averaging with it showed every newly followed mover (or one lost for a scan and taken up
            again) at half its speed for the first scan and three quarters for the next. Off (the default, and
            qbot's): on DynaBARN (seed 0, iaco-dwa) it gave 0.55 as published (0.45) with 0 collisions with the
            robot closing in (1), but 0.50 at time scale 0.7 (0.60), so the default profile keeps it off
            (issue 19, w19p's report).
        standing_berth: In ``"velocity"`` mode, keep this much further [m] from the still clusters off the map
            that could move (:attr:`sim.moving.MotionPredictor.standing`: a person standing) while some
            candidate that keeps it drives on at ``dwa.berth_speed`` or faster (0: off; not part of the
            paper; :attr:`iaco_dwa.dwa.MovingPoints.berth`). Someone who starts to walk is seen moving a scan
            or two later; a robot passing close by is then already in their way and, at the paper's
            0.2 m/s^2, cannot get out of it (corridor_crossing at 0.5 m/s, walker starting at 9.5 s: the
            robot passed 0.75 m from the standing walker and was hit).

    Keep to a side of walkers coming head-on (:class:`sim.agents.passing.PassingConfig`, behaviour
    ``keep_side``; needs ``predict_mode = "velocity"``):
        pass_side: ``"off"``, or the side to pass them on, ``"right"`` or ``"left"`` (the other where that
            side's lane is not free on the grid).
        pass_gap: Room [m] between the robot's body and the walker's outermost hit (plus ``predict_margin``)
            when passing.
        pass_standing: Also keep to a side of people standing in the robot's way (the still clusters of
            ``standing_berth``, which must be > 0), who may start to walk towards it (not part of the paper).
        pass_narrow: Wait beside the way before a narrow passage a person standing ahead could walk into before
            the robot is through it (:class:`sim.agents.narrow.HoldBeforeNarrow`, behaviour
            ``hold_before_narrow``; the person's speed and radius are ``phantom_speed`` and ``phantom_radius``).

    Slow for occlusions (:class:`OcclusionConfig`, behaviour ``slow_for_occlusion``):
        occlusion_reaction: Occlusion-aware speed (the "phantom obstacle"; 0: off): where the scan jumps by
            more than ``occlusion_jump`` [m] between adjacent rays, something may stand hidden behind the
            nearer hit (a carton's corner). A phantom walker of ``phantom_radius`` [m] stepping out from it at
            ``phantom_speed`` [m/s] must not meet the robot: unless the robot at ``dwa.v_max`` would be past
            the corner before the phantom reaches its way, its speed is capped so that, after a reaction
            time of ``occlusion_reaction`` [s] (the tracker needs a few scans), it can stop before the corner
            (``v t_r + v^2 / (2 a) <= x - r``, ``x`` the corner's distance ahead, ``r`` the two radii), but
            never below ``occlusion_floor`` [m/s]. See :meth:`sim.agents.behaviours.OcclusionSlowdown.cap`.
        occlusion_floor: The occlusion cap never goes below this [m/s] (a robot stopped at every corner would
            never get round it).
        occlusion_jump: Smallest range jump [m] between adjacent rays that counts as an occlusion (room for a
            walker behind).
        phantom_speed: Walking speed [m/s] of the phantom behind an occlusion.
        phantom_radius: Radius [m] of the phantom.
        occlusion_by_movers: A moving cluster (a walker) hides what is behind it too, so the robot also
            slows next to a walker; off, only still things count as occluders.
        occlusion_movers_seen: The occlusion-aware speed acts only once the scan has shown something moving
            (a tracked cluster at 0.1 m/s or faster, :class:`sim.agents.occlusion.MoversSeen`; needs
            ``predict_mode = "velocity"``), and from then on for the rest of the run: where nothing walks, the
            robot drives as on a static map (off: at every corner from the start).

    With ``dwa.moving_rest`` > 0, walkers that come head-on down the robot's way (within 45 deg of the
    direction from its sub-goal to it) are left out of the check past the horizon
    (:attr:`iaco_dwa.dwa.MovingPoints.rest_check`): in a corridor they would reach the robot wherever it
    stood, so that check refused every path (head-on, seeds 0..14: 22 collisions in 90 runs with it, 14 without;
    18 before either).
    """

    aco: dict[str, Any] = field(default_factory=dict)
    dwa: DWAParams = field(default_factory=lambda: QBOT_DWA)
    subgoal: SubgoalParams = field(default_factory=SubgoalParams)
    follower: FollowerParams = field(default_factory=FollowerParams)
    robot_radius: float = limited(0.175, 0, 5, "m", WHY_SIZE, open_lo=True)  # [m]
    safety_margin: float = limited(0.10, 0, 5, "m", WHY_SIZE)  # [m]
    max_candidates_logged: int = limited(40, 0, 10_000, "-", "every one is written to the log each tick")
    shortcut_slack: float = limited(0.5, 0, 1, "-", "a share of safety_margin")  # [-]
    door_margin: float = limited(0.0, 0, 5, "m", WHY_SIZE)  # [m]
    global_fallback: str = ""
    aim_margin: float = limited(0.0, 0, 5, "m", WHY_SIZE)  # [m]
    memory_s: float = limited(10.0, 0, 3600, "s", WHY_TIME)  # [s]
    memory_blind: float = limited(0.6, 0, 100, "m", WHY_DISTANCE)  # [m]
    memory_blind_sensor: bool = False
    memory_clear: bool = False
    sensor_min_range: float = limited(0.5, 0, 100, "m", WHY_DISTANCE)  # [m]
    confirm_k: int = limited(1, 1, 100, "-", "scans of 10 s at 10 Hz")
    confirm_n: int = limited(1, 1, 100, "-", "scans of 10 s at 10 Hz")
    confirm_cell: float = limited(0.1, 0, 5, "m", WHY_SIZE, open_lo=True)  # [m]
    recovery_after: float = limited(1.5, 0, math.inf, "s", "inf: never")  # [s]
    recovery_heading: float = limited(math.radians(15.0), 0, math.pi, "rad", WHY_ANGLE)  # [rad]
    recovery_target: str = "subgoal"
    replan_after: float = limited(0.0, 0, 3600, "s", WHY_TIME)  # [s]
    replan_progress: float = limited(0.3, 0, 100, "m", WHY_DISTANCE)  # [m]
    replan_near: float = limited(0.1, 0, 100, "m", WHY_DISTANCE)  # [m]
    replan_unmapped: bool = False
    predict_s: float = limited(0.0, 0, 10, "s", WHY_PREDICT)  # [s]
    sharp_turn: float = limited(0.0, 0, math.pi, "rad", WHY_ANGLE)  # [rad]
    sharp_turn_exit: float = limited(math.radians(5.0), 0, math.pi, "rad", WHY_ANGLE, open_lo=True)  # [rad]
    crawl_speed: float = limited(0.0, 0, SPEED, "m/s", WHY_SPEED)  # [m/s]
    crawl_turn: float = limited(math.radians(20.0), 0, math.pi, "rad", WHY_ANGLE)  # [rad]
    sharp_turn_moving_gap: float = limited(0.0, 0, 100, "m", WHY_DISTANCE)  # [m]
    predict_mode: str = "strip"
    predict_margin: float = limited(0.05, 0, 10, "m", WHY_SIZE)  # [m]
    predict_extent: float = limited(0.8, 0, 10, "m", WHY_SIZE)  # [m]
    predict_map_margin: float = limited(0.1, 0, 10, "m", WHY_SIZE)  # [m]
    predict_occlusion: bool = False
    predict_speed_max: float = limited(0.0, 0, 20, "m/s", WHY_SPEED)  # [m/s]
    predict_first_measured: bool = False
    occlusion_reaction: float = limited(
        0.0, 0, 60, "s", "a reaction time of a minute stops the robot at every corner"
    )
    occlusion_floor: float = limited(0.15, 0, SPEED, "m/s", WHY_SPEED)  # [m/s]
    occlusion_jump: float = limited(0.6, 0, 100, "m", WHY_DISTANCE)  # [m]
    phantom_speed: float = limited(
        0.5, 0, 10, "m/s", "faster than a sprinting person (about 10 m/s)"
    )  # [m/s]
    phantom_radius: float = limited(0.2, 0, 10, "m", WHY_SIZE)  # [m]
    occlusion_by_movers: bool = True
    occlusion_movers_seen: bool = False
    standing_berth: float = limited(0.0, 0, 10, "m", WHY_SIZE)  # [m]
    pass_side: str = "off"
    pass_gap: float = limited(0.15, 0, 5, "m", WHY_SIZE)  # [m]
    pass_standing: bool = False
    pass_narrow: bool = False

    def __post_init__(self) -> None:
        self.groups()  # every behaviour's group validates its own fields
        if not (math.isfinite(self.memory_blind) and self.memory_blind >= 0):
            raise ParameterError(f"memory_blind must be >= 0 m, got {self.memory_blind!r}")
        if not (math.isfinite(self.shortcut_slack) and 0.0 <= self.shortcut_slack <= 1.0):
            raise ParameterError(f"shortcut_slack must lie in [0, 1], got {self.shortcut_slack!r}")
        _check_nonneg(self.memory_s, "memory_s", unit="")
        if not (math.isfinite(self.robot_radius) and self.robot_radius > 0):
            raise ParameterError(f"robot_radius must be positive, got {self.robot_radius!r}")
        if not (math.isfinite(self.safety_margin) and self.safety_margin >= 0):
            raise ParameterError(f"safety_margin must be >= 0, got {self.safety_margin!r}")
        _check_nonneg(self.door_margin, "door_margin")
        _check_nonneg(self.aim_margin, "aim_margin")
        if not (
            isinstance(self.confirm_k, int)
            and isinstance(self.confirm_n, int)
            and 1 <= self.confirm_k <= self.confirm_n
        ):
            raise ParameterError(
                f"AgentConfig.confirm_k and confirm_n must be whole numbers with 1 <= confirm_k <= confirm_n, "
                f"got {self.confirm_k!r} and {self.confirm_n!r}"
            )
        if self.global_fallback not in ("", "astar", "iaco-bt", "iaco-ls", "anyangle"):
            raise ParameterError(
                f"AgentConfig.global_fallback must be '', astar, iaco-bt, iaco-ls or anyangle, got {self.global_fallback!r}"
            )
        check_limits(self)

    @property
    def memory_blind_radius(self) -> float:
        """The radius [m] within which remembered hits are kept whatever their age (``memory_blind``, beyond
        ``sensor_min_range`` with ``memory_blind_sensor``)."""
        return self.sensor_min_range + self.memory_blind if self.memory_blind_sensor else self.memory_blind

    def groups(self) -> tuple[object, ...]:
        """Every behaviour's config group, built (and so validated) from the flat fields."""
        return (self.sharp_turn_config, self.prediction_config, self.occlusion_config, self.replan_config,
                self.recovery_config, self.passing_config)  # fmt: skip

    @property
    def sharp_turn_config(self) -> SharpTurnConfig:
        """The turn on the spot's group (``sharp_turn``, ``sharp_turn_exit``, ``crawl_*``, ``sharp_turn_moving_gap``)."""
        return SharpTurnConfig(
            self.sharp_turn,
            self.sharp_turn_exit,
            self.crawl_speed,
            self.crawl_turn,
            self.sharp_turn_moving_gap,
        )

    @property
    def prediction_config(self) -> PredictionConfig:
        """The moving obstacles' group (``predict_*``, ``standing_berth``)."""
        return PredictionConfig(
            self.predict_s, self.predict_mode, self.predict_margin, self.predict_map_margin,
            self.predict_occlusion, self.standing_berth, self.predict_extent, self.predict_speed_max,
            self.predict_first_measured,
        )  # fmt: skip

    @property
    def passing_config(self) -> PassingConfig:
        """Keeping to a side of walkers coming head-on (``pass_side``, ``pass_gap``; the aim lies beyond the
        DWA's rollouts, ``dwa.v_max * dwa.horizon``)."""
        from sim.agents.passing import PassingConfig

        return PassingConfig(
            self.pass_side, self.pass_gap, self.dwa.v_max * self.dwa.horizon, self.robot_radius,
            standing=self.pass_standing, extent=self.predict_extent,
        )  # fmt: skip

    @property
    def narrow_config(self) -> NarrowConfig:
        """Waiting before a narrow passage (``pass_narrow``, ``pass_gap``, ``pass_side``, ``phantom_*``)."""
        from sim.agents.narrow import NarrowConfig

        return NarrowConfig(
            self.pass_narrow, self.robot_radius, self.pass_gap, self.phantom_radius, self.phantom_speed,
            self.dwa.v_max, self.pass_side, self.predict_extent,
            v_sure=self.occlusion_floor if self.occlusion_reaction > 0 else self.dwa.v_max,
        )  # fmt: skip

    @property
    def occlusion_config(self) -> OcclusionConfig:
        """The occlusion slowdown's group (``occlusion_*``, ``phantom_*``)."""
        return OcclusionConfig(
            self.occlusion_reaction, self.occlusion_floor, self.occlusion_jump, self.phantom_speed,
            self.phantom_radius, self.occlusion_by_movers, self.occlusion_movers_seen,
        )  # fmt: skip

    @property
    def replan_config(self) -> ReplanConfig:
        """The re-plan's group (``replan_*``, and ``recovery_heading`` for the turn to the new path)."""
        return ReplanConfig(self.replan_after, self.replan_progress, self.replan_near, self.recovery_heading,
                            self.replan_unmapped, self.predict_map_margin)  # fmt: skip

    @property
    def recovery_config(self) -> RecoveryConfig:
        """The standstill recovery's group (``recovery_after``, ``recovery_heading``)."""
        return RecoveryConfig(self.recovery_after, self.recovery_heading, self.recovery_target)
