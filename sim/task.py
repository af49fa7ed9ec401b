"""The dm_control side of an episode: its options, the Physics (the wheel PID at every physics step) and the
navigation Task (observation, contacts, the stuck rules, the outcome).

:func:`sim.episode.run_episode` builds a ``control.Environment`` from these; :func:`sim.env.make_env` too.
"""

from __future__ import annotations

import collections
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_env import specs

from iaco_dwa.errors import ParameterError
from iaco_dwa.limits import WHY_DISTANCE, WHY_TIME, check_limits, limited
from sim.control import PYTHON_UPDATE, WheelPID
from sim.faults import EpisodeHook
from sim.robot import QBot, RobotParams
from sim.scenarios import Scenario
from sim.sensors import RangeRingParams, RangeScanner, Scan

__all__ = ["EPISODE_SCAN", "PARAM_GROUPS", "EpisodeOptions", "NavigationPhysics", "NavigationTask"]

#: The range ring an episode casts (mj_multiRay at control rate): 180 rays, every 2 degrees, 0.5-6 m. Denser
#: than the model's 72 rangefinders (every 5 degrees) so that box corners are seen within about 2 cm at 0.5 m;
#: the Kinect it stands in for resolves 640 columns over 58.5 degrees.
EPISODE_SCAN = RangeRingParams(count=180)
#: Why ``episode.physics_dt`` lies in [0.1 ms, 10 ms]: 10 kHz is 5x finer than the 2 ms the wheel PID and
#: the contacts are tuned at (a finer step only multiplies the steps: 1e-9 s would be 1e11 steps a minute);
#: beyond 10 ms a step moves the robot at top speed 7 mm, a third of its 2 cm collision margin.
WHY_PHYSICS_DT = "5x finer to 5x coarser than the 2 ms the wheel PID and the contacts are tuned at"
#: Why ``episode.control_dt`` lies in [1 ms, 1 s]: the range ring and the DWA run once a period; at 1 s the
#: robot drives 0.7 m blind between two decisions, more than its 0.35 m body.
WHY_CONTROL_DT = "at 1 s the robot drives 0.7 m blind between two decisions, twice its body"
#: The environment variable that chooses the physics loop (``native`` or ``python``, see NavigationPhysics).
STEPPING_ENV = "IACO_DWA_STEPPING"
#: The contact check the native loop reproduces (taken when this module is imported, before any patch).
_TOUCHING = QBot.touching_obstacle
PARAM_GROUPS = frozenset(
    {"aco", "dwa", "subgoal", "follower", "robot", "scan", "agent", "episode", "fault", "moving", "planner"}
)


@dataclass(frozen=True)
class EpisodeOptions:
    """How an episode is run (not what is driven).

    Attributes:
        physics_dt: Physics time step [s] (500 Hz).
        control_dt: Control period [s] (10 Hz).
        stuck_window: Time [s] within which the robot must leave a disc of radius ``stuck_distance``
            centred where it was at the start of that time, or be ``stuck`` (0 disables both rules).
        stuck_distance: Radius [m] of that disc: 0.1 m in 15 s catches a robot standing still.
        confined_window: A longer time [s] for the second rule: the robot must leave a disc of radius
            ``confined_distance`` within it.
        confined_distance: Radius [m] of the second rule's disc. 0.3 m in 30 s catches a QBot 2e with a stalled
            wheel: pivoting about that wheel it is never still, yet never more than one track width (0.235 m)
            from where it was. 15 s at 0.3 m would cut short a BARN run (A*+DWA, world 228) that escapes a
            pocket after 15 s of turning in it.
        video_fps: Frames per second of the video, a divisor of the physics rate.
    """

    physics_dt: float = limited(0.002, 1e-4, 0.01, "s", WHY_PHYSICS_DT)  # [s]
    control_dt: float = limited(0.1, 1e-3, 1.0, "s", WHY_CONTROL_DT)  # [s]
    stuck_window: float = limited(15.0, 0, 3600, "s", WHY_TIME)  # [s]
    stuck_distance: float = limited(0.10, 0, 100, "m", WHY_DISTANCE, open_lo=True)  # [m]
    confined_window: float = limited(30.0, 0, 3600, "s", WHY_TIME)  # [s]
    confined_distance: float = limited(0.30, 0, 100, "m", WHY_DISTANCE, open_lo=True)  # [m]
    video_fps: float = limited(20.0, 0, 240, "Hz", "the video encoder's limit (sim/render.py)", open_lo=True)

    def __post_init__(self) -> None:
        for name in ("physics_dt", "control_dt", "video_fps", "stuck_distance", "confined_distance"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"EpisodeOptions.{name} must be positive, got {v!r}")
        for name in ("stuck_window", "confined_window"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"EpisodeOptions.{name} must be >= 0, got {v!r}")
        ratio = self.control_dt / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-6:
            raise ParameterError("EpisodeOptions.control_dt must be a whole multiple of physics_dt")
        check_limits(self)


def stepping_mode(stepping: str) -> str:
    """``stepping`` ("native" or "python"), or if it is "" ``$IACO_DWA_STEPPING``, else "native".

    Raises:
        ParameterError: for any other value (naming where it came from).
    """
    mode = stepping or os.environ.get(STEPPING_ENV, "") or "native"
    if mode not in ("native", "python"):
        where = "NavigationPhysics.stepping" if stepping else f"${STEPPING_ENV}"
        raise ParameterError(f"{where} must be 'native' or 'python', got {mode!r}")
    return mode


class NavigationPhysics(dm_mujoco.Physics):
    """A dm_control Physics whose ``step`` runs the wheel PID before every MuJoCo step.

    A frame hook (for video) may be called every ``hook_every`` steps.

    Two loops give the same steps bit for bit: ``native`` (the default) makes a control tick one
    ``mj_step(model, data, nstep)`` call with the PID and the contact check in MuJoCo's control callback
    (:mod:`sim.native`); ``python`` runs them here, one Python call each per step. ``stepping`` chooses
    ("" takes ``$IACO_DWA_STEPPING``, else ``native``); ``native`` falls back to the Python loop, saying why in
    ``python_reason``, where the callback cannot stand in for it (:meth:`_python_reason`).
    """

    wheels: WheelPID | None = None
    hook: Callable[[mujoco.MjModel, mujoco.MjData], object] | None = None
    hook_every: int = 0
    _count: int = 0
    #: Called after every MuJoCo step; True means the robot touches an obstacle (see ``first_contact``).
    contact_check: Callable[[], bool] | None = None
    #: Simulated time [s] of the first physics step at which ``contact_check`` held, or None. Checked on every
    #: step, not once a control tick: a graze shorter than a tick (0.1 s) would otherwise go unseen.
    first_contact: float | None = None
    #: ``native``, ``python`` or "" (``$IACO_DWA_STEPPING``, else ``native``): see the class docstring.
    stepping: str = ""
    #: Why the last ``step`` ran in the Python loop ("" if it ran natively).
    python_reason: str = ""
    #: The build of the native callback that ran the last ``step`` (``c`` or ``numba``, see
    #: :mod:`sim.native`; "" if it ran in the Python loop).
    native_backend: str = ""
    _stepper: Any = None

    def __init__(self, data: Any) -> None:
        super().__init__(data)
        stepping_mode("")  # a bad $IACO_DWA_STEPPING stops the episode before anything is built on it

    def step(self, nstep: int = 1) -> None:
        # dm_control's check_invalid_state() inline (its context manager cost ~5 us a tick): MuJoCo's warning
        # counters before, and after the steps whether one grew; only then its own code runs, to say which
        np.copyto(self._warnings_before, self._warnings)
        why = self._python_reason()
        if not why:
            stepper = self._native_stepper()
            if stepper is None:
                why = "every native stepping slot is in use"
            elif not stepper.tick(self, nstep):
                why = "another mjcb_control callback is installed"
        self.python_reason = why
        self.native_backend = "" if why else stepper.backend
        if why:
            self._python_step(nstep)
        if np.greater(self._warnings, self._warnings_before, out=self._new_warnings).any():
            self._invalid_state()

    def _invalid_state(self) -> None:
        """dm_control's own ending of ``check_invalid_state`` for the steps just run: a ``PhysicsError`` naming
        the warnings that grew (or a logged warning inside ``suppress_physics_errors``)."""
        before = self._warnings_before.copy()
        check = self.check_invalid_state()
        check.__enter__()  # (copies the counters now into the "before" ones: put those of before the steps back)
        np.copyto(self._warnings_before, before)
        check.__exit__(None, None, None)

    def _python_step(self, nstep: int) -> None:
        m, d = self.model.ptr, self.data.ptr
        wheels, hook, every = self.wheels, self.hook, self.hook_every
        check = self.contact_check if self.first_contact is None else None
        for _ in range(nstep):
            if wheels is not None:
                wheels.update(m, d)
            mujoco.mj_step(m, d)
            self._count += 1
            if check is not None and check():
                self.first_contact = float(d.time)
                check = None
            if hook is not None and every and self._count % every == 0:
                hook(m, d)

    def _python_reason(self) -> str:
        """Why this step must run in the Python loop, or "": the native loop reproduces exactly
        :meth:`WheelPID.update` and :meth:`QBot.touching_obstacle` of this physics's data."""
        if stepping_mode(self.stepping) == "python":
            return "stepping is 'python'"
        if self.wheels is not None and type(self.wheels).update is not PYTHON_UPDATE:
            return "WheelPID.update is replaced"
        check = self.contact_check
        if check is not None and not (
            getattr(check, "__func__", None) is _TOUCHING
            and getattr(check.__self__, "data", None) is self.data.ptr  # type: ignore[attr-defined]
        ):
            return "the contact check is not QBot.touching_obstacle of this data"
        stepper = self._stepper
        if stepper is not None and stepper.data is self.data.ptr:
            return stepper.model_problem()
        from sim.native import native_problem

        return native_problem(self.model.ptr)

    def _native_stepper(self) -> Any:
        """This data's :class:`sim.native.NativeStepper` (made at the first native step), or None if every
        slot is taken."""
        d = self.data.ptr
        if self._stepper is None or self._stepper.data is not d:
            from sim.native import NativeStepper, free_slots

            self._stepper = None  # frees the slot of an earlier data
            if not free_slots():
                return None
            self._stepper = NativeStepper(self.model.ptr, d)
        return self._stepper


class NavigationTask(control.Task):
    """Start pose, termination (reached / collision / stuck), observations (pose, velocity, scan)."""

    def __init__(
        self,
        scenario: Scenario,
        robot: RobotParams,
        scan: RangeRingParams,
        options: EpisodeOptions,
        rng: np.random.Generator,
        hooks: Sequence[EpisodeHook] = (),
    ) -> None:
        self.scenario = scenario
        self.hooks = tuple(hooks)
        self.robot_params = robot
        self.scan_params = scan
        self.options = options
        self.rng = rng
        self.outcome: str | None = None
        self.collision_ticks = 0
        self._history: collections.deque[tuple[float, float, float]] = collections.deque()

    # -- dm_control Task API
    def initialize_episode(self, physics: dm_mujoco.Physics) -> None:
        m, d = physics.model.ptr, physics.data.ptr
        self.qbot = QBot(m, d)
        self.scanner = RangeScanner(m, d, self.scan_params, seed=self.rng)
        x, y, yaw = self.scenario.start
        self.qbot.set_pose(x, y, yaw)
        mujoco.mj_forward(m, d)
        self.wheels = WheelPID(m, self.robot_params)
        if isinstance(physics, NavigationPhysics):
            physics.wheels = self.wheels
            physics.contact_check = self.qbot.touching_obstacle
            physics.first_contact = None
        self.outcome = None
        self.collision_ticks = 0
        self._history.clear()
        for h in self.hooks:
            h.attach(physics, self)
        self.last_scan: Scan = self._scan()

    def _scan(self) -> Scan:
        scan = self.scanner.scan()
        for h in self.hooks:
            scan = h.filter_scan(scan)
        return scan

    def before_step(self, action: np.ndarray, physics: dm_mujoco.Physics) -> None:
        self.wheels.set_target(float(action[0]), float(action[1]))
        for h in self.hooks:
            h.before_step(physics)

    def after_step(self, physics: dm_mujoco.Physics) -> None:
        t = float(physics.data.time)
        x, y, _ = self.qbot.pose()
        # NavigationPhysics tests contacts after every physics step; any other Physics only here, once a tick
        if isinstance(physics, NavigationPhysics):
            touched = physics.first_contact is not None
        else:
            touched = self.qbot.touching_obstacle()
        if touched:
            self.collision_ticks += 1
            self.outcome = "collision"
        elif math.hypot(x - self.scenario.goal[0], y - self.scenario.goal[1]) <= self.scenario.goal_tolerance:
            self.outcome = "reached"
        elif self.options.stuck_window > 0:
            self._check_stuck(t, x, y)
        self.last_scan = self._scan()

    def _check_stuck(self, t: float, x: float, y: float) -> None:
        """Sample the position (once a control tick: dm_control calls ``after_step`` after all the physics steps
        of a tick); end the episode as ``stuck`` when every sample of the last
        ``stuck_window`` seconds lies within ``stuck_distance`` of the first of them, or every sample of the last
        ``confined_window`` seconds within ``confined_distance`` (see :class:`EpisodeOptions`)."""
        o = self.options
        h = self._history
        h.append((t, x, y))
        longest = max(o.stuck_window, o.confined_window)
        while len(h) > 1 and h[1][0] <= t - longest + 1e-9:
            h.popleft()
        for window, radius in ((o.stuck_window, o.stuck_distance), (o.confined_window, o.confined_distance)):
            if window <= 0 or t - h[0][0] < window - 1e-9:
                continue
            r2 = radius * radius
            first = None
            for ht, hx, hy in h:
                if first is None:
                    if ht < t - window - 1e-9:
                        continue
                    first = (hx, hy)
                elif (hx - first[0]) ** 2 + (hy - first[1]) ** 2 >= r2:
                    break
            else:
                self.outcome = "stuck"
                return

    def action_spec(self, physics: dm_mujoco.Physics) -> specs.BoundedArray:
        v, w = self.robot_params.max_speed, self.robot_params.max_yaw_rate
        return specs.BoundedArray((2,), np.float64, [-v, -w], [v, w], name="v_w")

    def get_observation(self, physics: dm_mujoco.Physics) -> collections.OrderedDict[str, np.ndarray]:
        x, y, yaw = self.qbot.pose()
        v, w = self.qbot.velocity()
        obs: collections.OrderedDict[str, np.ndarray] = collections.OrderedDict()
        obs["pose"] = np.array([x, y, yaw])
        obs["velocity"] = np.array([v, w])
        obs["scan_ranges"] = np.asarray(self.last_scan.ranges, dtype=float)
        obs["scan_points"] = np.asarray(self.last_scan.points_world, dtype=float)
        return obs

    def get_reward(self, physics: dm_mujoco.Physics) -> float:
        return 1.0 if self.outcome == "reached" else 0.0

    def get_termination(self, physics: dm_mujoco.Physics) -> float | None:
        return 0.0 if self.outcome is not None else None
