"""Robot profiles: named sets of ``"group.field"`` overrides for the agent and its DWA, never tied to a scenario.

A scenario describes the world (map, start, goal, sensor facts such as BARN's 360-ray ring); a profile
describes the robot's behaviour (margins, turn on the spot, obstacle memory, prediction of movers). An episode
applies, in this order: the profile's overrides, then the scenario's ``params`` (world facts, moving obstacles,
faults), then what the user sets (``--set``). ``iaco-dwa profiles`` lists them; ``--profile NAME`` (or a
``.toml`` file, below) selects one on ``run``, ``bench barn``, ``bench rooms`` and in sweeps (``profile = ...``).

A profile file::

    name = "my_robot"                 # optional (default: the file's stem)
    description = "slower, wider berth"

    [params]                          # "group.field" = value, as in a scenario file
    "dwa.v_max" = 0.4
    "agent.safety_margin" = 0.15

Profiles (:data:`PROFILES`):

- ``qbot`` (the default): one robot for every map (rooms, BARN, the registered scenarios from any start
  heading, the faults and the moving scenes of ``bench robust``, DynaBARN); see the comments of its overrides
  and the README. Where its values were chosen, and what the other benchmarks showed (issue 14, seed 0 unless
  said):

  * ``safety_margin`` 0.15, ``shortcut_slack`` 0, ``dwa.robot_radius`` 0.2, ``sharp_turn`` 60 deg,
    ``crawl_speed`` 0.1: chosen on BARN (``barn`` profile, see :func:`sim.scenarios.barn_scenario`); alone
    (the ``barn`` profile) they reached 12 of the 20 rooms worlds (8 stuck in doors).
  * ``door_margin`` 0.05: from the geometry of a 0.6 m door on a 0.1 m grid (rooms); ``recovery_target``
    ``"aim"``: chosen on rooms world 6 (the standstill recovery and the turn on the spot turned the robot to
    and fro in a door). With both: rooms 20/20, BARN 50/50 (iaco-dwa and astar-dwa), the start-heading
    sweep 40/40 with driven / plan <= 1.5 (24/24 re-run with the escape: <= 1.0), the faults noise + dropout, slip, dead sector, torque cut and
    push 20/20 each, no collision.
  * ``dwa.deadlock_s`` 1 s, ``dwa.velocity_score`` ``"forward"``: chosen on PythonRobotics' DWA field
    (reached in 74.8 s with its own limits, longest admissible standstill 0.1 s); the QBot never reverses
    (``v_min = 0``), so ``"forward"`` changes nothing there; with the escape the 8 rooms worlds compared
    ran exactly as without it.
  * ``global_fallback`` ``"astar"``: not tuned (a guarantee: a path wherever A* finds one).
  * ``aim_margin`` 0.05 m: the door margin, from the geometry (a 0.6 m door leaves 0.125 m beyond the body;
    the aim line keeps 0.05 m of it); it fixed the carton room's 0.028 m clearance (0.062 m). Rooms 20/20 for
    iaco-dwa and astar-dwa (astar-dwa 19/20 without), mean time 48.6 s instead of 41.9 s (the robot switches
    key nodes later); BARN seeds 0 and 1: astar-dwa 50/50, iaco-dwa 49/50 (world 120 stuck, reached before;
    the aim margin alone or the confirmation alone does it), no collision.
  * ``confirm_k`` 3 of ``confirm_n`` 5 scans: chosen on the carton room's harsh noise (``bench noise``: 10 cm /
    50 % dropout 15/20 -> 19/20; 1 % and 3 % phantom returns 0/20 -> 19/20 each; 5 cm / 30 % unchanged
    20/20; measured without the aim margin); ``bench noise`` with the whole profile, confirmation off -> on:
    10 cm / 50 % 12 -> 16/20, 1 % phantoms 0 -> 20/20, 3 % 0 -> 17/20, 10 cm / 50 % + 2 % 0 -> 19/20, no
    collision; on rooms it changed 10 of the 40 runs, all still reached; on BARN see the line above.
  * the moving parts (``predict_*``, ``occlusion_reaction``, ``sharp_turn_moving_gap``, ``dwa.moving_rest``,
    ``standing_berth``, ``pass_side``, ``dwa.v_min`` -0.2, ``dwa.moving_radius`` 0.175): the ``moving``
    profile's, chosen on the moving scenes (``sim.scenarios.MOVING_WORLD``'s comment, issue 19); the static
    maps' 10 s memory and 0.2 m from still obstacles kept. ``occlusion_movers_seen`` (the occlusion-aware speed
    only once something was seen walking): not a threshold; at every corner from the start it cost BARN (seed
    0, 50 worlds) 22.3 -> 34.8 s mean time (score 0.500 -> 0.456), rooms 48.9 -> 53.6 s, the carton room's
    wheel-slip fault 17.4 -> 28.6 s, with no gain where nothing walks. With all of it: rooms 20/20 both
    planners (49.0 / 49.5 s), BARN seeds 0 and 1 50/50 both planners; with ``pass_standing`` and the
    sensor-relative memory keep radius (``memory_blind_sensor``, below) on top, the final figures: rooms
    20/20 both planners, BARN seeds 0 and 1 50/50 both planners, the heading sweep 80/80 (driven / plan
    <= 0.988); ``bench robust``: faults 20/20, crossing and overtaking 0 collisions in 60 (all reached),
    head-on 0 in 90 (all reached); DynaBARN (20 worlds, iaco-dwa): as published success 0.45 (``moving``:
    0.45), collisions with the robot closing in 0 (4); time scale 0.7: 0.50 (``moving``: 0.60-0.65; worlds 12
    and 18 stuck 0.3 m from the start: hits of a cylinder that went away stay remembered 0.22-0.25 m in
    front of the robot, inside the 0.25 m keep radius; with ``memory_clear``, below: 0.60).
  * ``pass_standing``: chosen on corridor_headon (w19l, issue 19): a person standing on the goal who sets off
    20-22 s late walked into the robot that had crept up to them (15/15); now 30/30 reached in the corridor
    and the carton room at 0.2/0.35/0.5 m/s, and 96/96 for start delays 0-7.5 s.
  * ``pass_narrow``: chosen on carton_headon (w19n, issue 19): the walker standing 1.3 m beyond the carton
    room's 1 m gap who sets off 8-22 s late, at 0.2/0.35/0.5 m/s: 7 collisions in 24 (delays 10-14 s: the robot
    was in the gap, backed off slower than the walker walked) -> 24/24 reached; the price: it waits beside the
    way until they have set off and passed (delays 16-22 s: 22.5-22.8 s before, 44-58 s now); corridor 24/24
    before and after; delays 8.5, 9.5, ..., 21.5 s: 40/42 reached, 0 collisions, 2 ``stuck`` (0.35 m/s, 15.5 and
    16.5 s: the robot stood at its wait point for 15 s, the task's stuck rule). No new number: the person's
    speed and radius are the occlusion part's phantom's, the room beside the line body + ``pass_gap`` + person.
    Those figures were measured where numpy's BLAS ran SkylakeX kernels; on another CPU the same code collided in
    20 of the 90 late runs (a decision on an edge: the passage was looked for only up to the aim point). Since
    session 8 it looks along the route beyond the aim point, counts on ``occlusion_floor`` through the passage and
    waits only for people beyond its entry (w19q): ``python -m experiments.bench late`` 0 collisions in 90, 83
    reached, 7 timeouts (slow walkers setting off 19.5-22 s late: the wait, then 0.15 m/s through the gap).
  * ``memory_blind`` 0.1 beyond the sensor's minimum range (``memory_blind_sensor``): the 0.1 m is the old
    rule's (0.6 m = the Kinect's 0.5 m + 0.1 m), so the static maps keep exactly what they kept; the moving
    scenes' laser ring (0.15 m) keeps 0.25 m instead of 0.6 m (DynaBARN at time scale 0.7: 0.40 -> 0.50).
  * the re-plan (``agent.replan_after`` 3 s, ``agent.replan_unmapped``; before issue 14 closed,
    ``corridor_blocked`` turned it on as a scenario parameter): no progress for 3 s and what the scan sees now
    (confirmed, not moving) off the map and off the goal on the path ahead. The value 3 s is
    ``corridor_blocked``'s; each condition from a run that failed without it: the map's own hits (door frames)
    cost rooms 5 and 3 of 20 worlds (a re-plan on the same map gives the same path); the remembered hits
    where a walker had stood (corridor head-on 0.35 m/s, start delay 5 s, seed 4) and the hits of a person
    standing on the goal (the late walker, start delays 16-22 s) walled the goal in, and the robot ended stuck
    beside it. Tracked clusters standing still cannot be left out instead: ``corridor_blocked``'s cylinder is
    one at close range (it ended stuck with them left out).
    With it and the 1.2 m width below (seed 0): rooms 20/20 both planners (49.0 / 49.5 s, as before), BARN
    seeds 0 and 1 50/50 both planners (the same times), the heading sweep 80/80 (driven / plan <= 0.988),
    ``bench robust`` as before (faults 20/20, crossing and overtaking 0/60, head-on 0/90, all reached),
    PythonRobotics 74.8 s, DynaBARN 0.45 and 0.50 at time scale 0.7 (as before), ``corridor_blocked`` 57.4 s
    (58.0 s with its old parameter); the full fingerprint changes only ``corridor_blocked``'s line.
  * ``predict_extent`` 1.2 m (clusters up to that wide may move; before, DynaBARN's benchmark parameter): a
    0.5 m radius cylinder or a person with a trolley shows the scan up to ~1 m; wider ones are walls.
    DynaBARN ran it before as a benchmark parameter; on the other benchmarks (figures above) it changes no
    outcome, and the fingerprint's static, fault and moving-scene lines stay identical.
  * ``memory_clear`` (issue 19, w19m): free-space clearing, no number of its own (a ray passes a hit when it
    returns more than one 0.05 m memory cell beyond it, within half a cell of the ray's line; hits on the map's
    obstacles are kept). Chosen from DynaBARN's time scale 0.7 diagnosis (worlds 12 and 18 stuck), checked
    everywhere: DynaBARN 0.7 success 0.50 -> 0.60 (robot closing in 1, world 24, as before), as published
    0.45 -> 0.45 (closing in 0 -> 1: world 54, the same cylinder hits it as before, the robot now moving at
    0.27 m/s); rooms (40 runs) and BARN seed 0 (150 runs) exactly as without it (clearing the map's hits too
    cost BARN's ``dwa-fixed`` 2 -> 12 collisions); ``bench robust`` faults 20/20 (stalled wheel 0/20 as
    before), crossing and overtaking 0 in 60, head-on 0 in 90, all reached; ``bench noise``'s 10 cm / 50 %
    dropout 6 -> 12 of 20 (stuck 5 -> 0), with 2 % phantoms 2 -> 3 of 20 (stuck 6 -> 2); the late head-on
    walkers (start delays 8-19.5 s, 144 runs) exactly as without it (31 collisions).
- ``paper``: the paper's IDWA as published (with the QBot's turn-rate limit of
  :data:`sim.agents.config.QBOT_DWA`): no overrides. Tables 1-6 use it.
- ``barn``: what ``sim.scenarios.BARN_PARAMS`` held for the robot (wider plan margin, the turn on the spot).
- ``moving``: what the moving scenes and DynaBARN ran before issue 14 (kept for comparison):
  what ``sim.scenarios.MOVING_PARAMS`` held for the robot (short memory, movers tracked by
  velocity, occlusion-aware speed, reversing), and walkers coming head-on passed on the right
  (``agent.pass_side``, issue 19: corridor head-on at 0.2/0.35/0.5 m/s with the walker setting off 0-7.5 s late,
  48 runs: 10 collisions before, 0 after; carton room 5 before, 0 after); people standing in the robot's way
  get the same lane and one standing on the goal is waited for outside the berth (``agent.pass_standing``:
  corridor walker standing on the goal, setting off 8-22 s late at 0.2/0.35/0.5 m/s, 87 runs: 62 collisions
  and 7 timeouts before, 86 reached and 1 collision after).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from iaco_dwa.errors import ScenarioError

__all__ = ["DEFAULT_PROFILE", "PROFILES", "Profile", "get_profile", "profile_names"]


@dataclass(frozen=True)
class Profile:
    """One robot profile.

    Attributes:
        name: Registry name or file stem.
        description: One line for ``iaco-dwa profiles``.
        params: Overrides ``{"group.field": value}`` (groups ``agent``, ``dwa``, ``aco``, ``subgoal``,
            ``follower``, ``robot``, ``scan``).
        source: ``registry`` or the file it came from.
    """

    name: str
    description: str
    params: Mapping[str, Any] = field(default_factory=dict)
    source: str = "registry"

    def __post_init__(self) -> None:
        for key in self.params:
            group, dot, name = str(key).partition(".")
            if not dot or not name or group not in _ROBOT_GROUPS:
                raise ScenarioError(
                    f"profile {self.name!r}: {key!r} is not a robot parameter "
                    f"(groups: {', '.join(sorted(_ROBOT_GROUPS))})"
                )
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))


#: The parameter groups a profile may set: the robot and its planners, never the world (faults, movers).
_ROBOT_GROUPS = frozenset({"agent", "dwa", "aco", "subgoal", "follower", "robot", "scan"})

_PAPER = Profile("paper", "the paper's IDWA as published (QBot turn-rate limit): Tables 1-6 use it", {})

_BARN = Profile(
    "barn",
    "BARN_PARAMS' robot part: plan margin 0.15 m, DWA margin 0.025 m, turn on the spot beyond 60 deg",
    {
        "agent.safety_margin": 0.15,
        "agent.shortcut_slack": 0.0,
        "dwa.robot_radius": 0.2,
        "agent.sharp_turn": math.radians(60.0),
        "agent.crawl_speed": 0.1,
    },
)

_MOVING = Profile(
    "moving",
    "the moving scenes' and DynaBARN's before issue 14 (MOVING_PARAMS' robot part): 1 s memory, movers tracked "
    "by velocity, occlusion-aware speed, reversing",
    {
        "agent.memory_s": 1.0,
        "agent.memory_blind": 0.2,
        "agent.predict_s": 2.0,
        "dwa.robot_radius": 0.175,
        "agent.predict_mode": "velocity",
        "dwa.v_min": -0.2,
        "dwa.velocity_score": "forward",
        # a walker stepping out from behind a carton: track it by its free edge, and drive slowly enough past
        # corners to stop for one (sim.agents.AgentConfig.occlusion_reaction); crawling round a carton's corner
        # then needs the turn on the spot, but never next to a walker
        "agent.predict_occlusion": True,
        "agent.occlusion_reaction": 0.3,
        "agent.sharp_turn": math.radians(60.0),
        "agent.crawl_speed": 0.1,
        "agent.sharp_turn_moving_gap": 1.0,
        # no path that ends in a walker's way, even where the walker gets there after the 3 s horizon; and keep
        # away from people standing, who may start to walk (crossing and overtaking collisions)
        "dwa.moving_rest": 2.0,
        "agent.standing_berth": 0.9,
        # pass walkers coming head-on on the right, or on the left where the right is not free
        # (sim.agents.passing.KeepSide; issue 19)
        "agent.pass_side": "right",
        # and take that lane already while a person stands in the robot's way, who may start to walk at any
        # moment; wait on it, outside their berth, when they stand on the goal (issue 19's late walker)
        "agent.pass_standing": True,
        # and wait beside the way before a narrow passage such a person could walk into before the robot is
        # through it (sim.agents.narrow; issue 19's carton room walker setting off 10-14 s late)
        "agent.pass_narrow": True,
        # as qbot: a sub-goal out of sight pulls the aim back onto its leg
        "subgoal.reacquire": True,
    },
)

_QBOT = Profile(
    "qbot",
    "one profile for every map: turn on the spot, door and aim margin, deadlock escape, A* fallback, hits "
    "confirmed in 3 of 5 scans; movers tracked by velocity, occlusion-aware speed, head-on walkers passed "
    "on the right; re-plan round what the map lacks",
    {
        # plan: keep 0.15 m beyond the radius where the map allows (BARN's generator keeps 0.375 m), else
        # 0.05 m (a 0.6 m door is closed on the grid above 0.25 m clearance), else the radius alone; key-node
        # shortcuts keep the full margin; where the colony finds no path, A* on the same grid
        "agent.safety_margin": 0.15,
        "agent.door_margin": 0.05,
        "agent.shortcut_slack": 0.0,
        "agent.global_fallback": "astar",
        # the DWA keeps 2.5 cm beyond the body (BARN_PARAMS' 0.2 m; the built-in 0.195 m is 2 cm)
        "dwa.robot_radius": 0.2,
        # turn on the spot when the aim point lies > 60 deg off (> 20 deg while crawling below 0.1 m/s), and
        # let the standstill recovery turn towards the same aim point
        "agent.sharp_turn": math.radians(60.0),
        "agent.crawl_speed": 0.1,
        "agent.recovery_target": "aim",
        # never choose an admissible (0, 0) for more than 1 s away from the goal; reversing earns no score
        "dwa.deadlock_s": 1.0,
        "dwa.velocity_score": "forward",
        # aim only along lines that keep the door margin beyond the body (the DWA steered straight for an aim
        # point whose line grazed a carton's corner, and passed it at its own collision radius)
        "agent.aim_margin": 0.05,
        # remember a hit only once it was seen about there in 3 of the last 5 scans (0.3 s): a phantom return
        # is not seen twice in one place; a still obstacle is
        "agent.confirm_k": 3,
        "agent.confirm_n": 5,
        # a sub-goal out of sight (the robot pushed off its leg) pulls the aim back onto the leg (BARN world 120
        # crept into a pocket steering at the goal behind a box)
        "subgoal.reacquire": True,
        # what the robot senses moving (issue 14: one profile for the moving scenes too; the parts of
        # `moving` that act on tracked movers and occlusions, chosen on the moving scenes): clusters of hits
        # off the map that move are tracked by velocity 2 s ahead (by their free end when partly hidden) and
        # kept out of the memory; the DWA keeps 0.175 m from them (their predicted positions carry the
        # tracker's margin) and 0.2 m from still things
        "agent.predict_s": 2.0,
        "agent.predict_mode": "velocity",
        "agent.predict_occlusion": True,
        "dwa.moving_radius": 0.175,
        # slow past corners a walker could step out from, to a speed at which the robot still stops for one
        # (sim.agents.AgentConfig.occlusion_reaction), once it has seen something walk (before that, every
        # corner of a static map cost time: BARN 22.3 -> 34.8 s mean, rooms 48.9 -> 53.6 s); no turn on the
        # spot within 1 m of a walker
        "agent.occlusion_reaction": 0.3,
        "agent.occlusion_movers_seen": True,
        "agent.sharp_turn_moving_gap": 1.0,
        # no path that ends in a walker's way after the horizon; a berth from people standing off the map;
        # walkers coming head-on passed on the right (sim.agents.passing.KeepSide); back off at up to 0.2 m/s
        # (reversing earns no velocity score)
        "dwa.moving_rest": 2.0,
        "agent.standing_berth": 0.9,
        "agent.pass_side": "right",
        "dwa.v_min": -0.2,
        # take the lane beside a person standing in the robot's way (they may start to walk at any moment),
        # and wait there, outside their berth, when they stand on the goal (issue 19's late walker)
        "agent.pass_standing": True,
        # wait beside the way before a narrow passage a person standing ahead could walk into before the
        # robot is through it (sim.agents.narrow; issue 19's carton room walker setting off 10-14 s late)
        "agent.pass_narrow": True,
        # keep old hits only where the sensor cannot see again: 0.1 m beyond its minimum range (the Kinect's
        # 0.5 m: 0.6 m as before; the moving scenes' laser ring, 0.15 m: 0.25 m). A cylinder that passed
        # 0.3 m from the waiting robot stayed in its memory for ever (DynaBARN at time scale 0.7)
        "agent.memory_blind": 0.1,
        "agent.memory_blind_sensor": True,
        # re-plan when the robot has come no nearer the goal for 3 s and what the scan sees now, off the map,
        # lies on the path ahead (an obstacle the map lacks blocks the way); never for the map's own hits
        # (door frames) nor for hits remembered where a person stood
        "agent.replan_after": 3.0,
        "agent.replan_unmapped": True,
        # clusters up to 1.2 m wide may move: a 0.5 m radius cylinder or a person with a trolley shows the
        # scan up to ~1 m; wider ones are walls (DynaBARN's cylinders)
        "agent.predict_extent": 1.2,
        # forget a remembered hit that a ray of the scan now passes (its return lies beyond it), as an
        # occupancy grid clears the cells a beam crossed; a ray without a return clears nothing. A cylinder's
        # hits left 0.22 m ahead of the robot, inside the keep radius, held it at the start (DynaBARN 0.7,
        # worlds 12 and 18)
        "agent.memory_clear": True,
    },
)

#: Every registered profile, by name.
PROFILES: dict[str, Profile] = {p.name: p for p in (_QBOT, _PAPER, _BARN, _MOVING)}

#: The profile of a scenario that names none (and of ``--profile`` left out).
DEFAULT_PROFILE = "qbot"


def profile_names() -> list[str]:
    """Registered names, default first, then sorted."""
    return [DEFAULT_PROFILE, *sorted(n for n in PROFILES if n != DEFAULT_PROFILE)]


def get_profile(name_or_path: str | Path | None) -> Profile:
    """A registered profile by name (None: :data:`DEFAULT_PROFILE`), or one read from a ``.toml`` file.

    Raises:
        ScenarioError: for an unknown name (listing the known ones) or a bad file.
    """
    s = DEFAULT_PROFILE if name_or_path is None else str(name_or_path)
    if s in PROFILES:
        return PROFILES[s]
    if s.endswith(".toml"):
        return _load_profile_toml(Path(s))
    raise ScenarioError(f"unknown profile {s!r} (known: {', '.join(profile_names())}; or give a .toml file)")


def _load_profile_toml(p: Path) -> Profile:
    """Read a profile file (format in the module docstring)."""
    try:
        doc = tomllib.loads(p.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"{p}: no such profile file") from None
    except OSError as e:
        raise ScenarioError(f"{p}: cannot read the profile file ({e.strerror or e})") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(f"{p}: not a valid TOML file ({e})") from None
    unknown = sorted(set(doc) - {"name", "description", "params"})
    if unknown:
        raise ScenarioError(f"{p}: unknown key(s) {', '.join(repr(k) for k in unknown)}")
    params = doc.get("params", {})
    name, desc = doc.get("name", p.stem), doc.get("description", f"from {p.name}")
    if not isinstance(params, dict) or not isinstance(name, str) or not isinstance(desc, str):
        raise ScenarioError(f'{p}: name and description are texts, [params] a table of "group.field" = value')
    return Profile(name, desc, params, source=str(p))
