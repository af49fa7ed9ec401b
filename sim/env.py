"""Any scenario as a dm_env environment: :func:`make_env` (reinforcement learning, your own control loops).

``make_env(scenario, seed=..., params=...)`` builds the same world :func:`sim.episode.run_episode` drives
(:func:`sim.episode.build_world`: scene, :class:`~sim.episode.NavigationPhysics` with the wheel PID,
:class:`~sim.episode.NavigationTask` with its termination rules, and the scenario's faults and moving
obstacles as hooks) and hands the control loop to you. ``scenario`` is a registered name, a ``.toml`` path,
``barn:ID`` (a BARN world) or a :class:`~sim.scenarios.Scenario`; ``params`` overrides ``"group.field"``
values as a TOML ``[params]`` table or ``--set`` does (``fault.*`` and ``moving.*`` included).

Specs exist before :meth:`NavigationEnv.reset`. Observations, an ``OrderedDict`` of float64 arrays of
fixed shapes, each inside its declared :class:`dm_env.specs.BoundedArray` (values clipped to it):

| key        | shape   | what                                                                                  |
|------------|---------|---------------------------------------------------------------------------------------|
| `scan`     | `(N,)`  | range of every beam [m], in the order of `sim.sensors.ring_angles` (N = `scan.count`); |
|            |         | a beam without a hit (beyond `max_range`, inside `min_range`, dropped out, a dead       |
|            |         | sector) reads `max_range`: in [0, max_range]                                           |
| `goal`     | `(2,)`  | the goal in the body frame (x forward, y left) [m]                                     |
| `plan`     | `(2,)`  | the global plan's next point (the current sub-goal) in the body frame [m]              |
| `velocity` | `(2,)`  | body forward speed v [m/s], yaw rate w [rad/s]; bounded by twice the robot's limits    |
| `pose`     | `(3,)`  | x, y [m] world, yaw [rad] in [-pi, pi]                                                 |

Positions are bounded by the arena: the map, grown by 1 m where the scene has walls, and by
``max_speed * time_limit`` where it has none (BARN: open ground beyond the map edge); vectors in the body
frame by the arena's diagonal. The bounds hold by construction in every real episode; the clip makes them
hold for a robot a fault pushes faster than its limits too.

The global plan is the one ``astar-dwa`` follows (:func:`sim.agents.planning.plan_global` with ``"astar"``:
A* from :mod:`iaco_dwa.plan` on the map inflated by the robot radius plus ``agent.safety_margin``, key-node
optimised; with ``scenario.mapping`` on the grid scanned at reset), made once (again at every reset when
mapping). Its next point is the current sub-goal of :class:`iaco_dwa.hybrid.SubgoalTracker` with
``subgoal.*`` (switch within 0.4 m, or once past it); without a path (``env.plan.success`` False) the plan
is the straight line to the goal.

Action: ``(v [m/s], w [rad/s])``, the body-frame command of every agent, within the robot's limits
(``robot.max_speed``, ``robot.max_yaw_rate``; values outside are clipped, non-finite ones rejected); the
wheel PID tracks it for one control period (0.1 s, 50 physics steps).

Reward (:class:`RewardParams`): ``"sparse"`` (as the task: 1 on reaching the goal, else 0) or ``"progress"``
(per metre by which the remaining plan length shrank, a time penalty per simulated second, and terminal
rewards for reached, collision and stuck). Termination as in episodes (:attr:`NavigationEnv.outcome`):
``reached``, ``collision``, ``stuck`` end the episode with discount 0; ``timeout`` (the scenario's time
limit) is a truncation with the step's discount. Every other step has discount ``discount`` (default 1).

``reset(seed=S)`` starts again from the seed ``S`` (sensor noise, dropout); ``reset()`` goes on with the
generator (the first episode uses ``seed``, default the scenario's). The model is restored at every reset
(faults change friction, torque limits and damping in it). Same seed, same observations.
"""

from __future__ import annotations

import collections
import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import dm_env
import numpy as np
from dm_env import specs

import sim.render  # noqa: F401  (first: headless MUJOCO_GL=egl by default, before mujoco is imported)
from iaco_dwa.errors import ParameterError
from iaco_dwa.hybrid import SubgoalTracker
from iaco_dwa.plan import PlanResult
from sim.agents.planning import plan_global, route_waypoints
from sim.episode import EpisodeWorld, build_world, planning_grid
from sim.scenarios import Scenario, get_scenario

__all__ = [
    "OBSERVATION_KEYS",
    "REWARD_MODES",
    "NavigationEnv",
    "RewardParams",
    "make_env",
    "resolve_scenario",
]

OBSERVATION_KEYS = ("scan", "goal", "plan", "velocity", "pose")
REWARD_MODES = ("sparse", "progress")


@dataclass(frozen=True)
class RewardParams:
    """What a step earns.

    Attributes:
        mode: ``"sparse"``: ``reached`` when the goal is reached, else 0 (the task's reward, as in episodes).
            ``"progress"``: ``per_metre * (remaining plan length before - after) + per_second * dt``, plus
            ``reached``, ``collision`` or ``stuck`` on the step that ends the episode so.
        reached: Reward for reaching the goal [-].
        collision: Reward for a collision [-] (progress only).
        stuck: Reward for ending stuck [-] (progress only).
        per_metre: Reward per metre of progress along the global plan [1/m] (progress only).
        per_second: Reward per simulated second [1/s] (progress only; negative: a time penalty).
    """

    mode: str = "sparse"
    reached: float = 1.0  # [-]
    collision: float = -1.0  # [-]
    stuck: float = -1.0  # [-]
    per_metre: float = 1.0  # [1/m]
    per_second: float = -0.05  # [1/s]

    def __post_init__(self) -> None:
        if self.mode not in REWARD_MODES:
            raise ParameterError(
                f"RewardParams.mode must be one of {', '.join(REWARD_MODES)}, got {self.mode!r}"
            )
        for name in ("reached", "collision", "stuck", "per_metre", "per_second"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v)):
                raise ParameterError(f"RewardParams.{name} must be a finite number, got {v!r}")

    def reward(self, outcome: str | None, progress: float, dt: float) -> float:
        """The reward of one step that made ``progress`` [m] along the plan in ``dt`` [s] and ended as
        ``outcome`` (None while the episode runs)."""
        if self.mode == "sparse":
            return self.reached if outcome == "reached" else 0.0
        r = self.per_metre * progress + self.per_second * dt
        terminal = {"reached": self.reached, "collision": self.collision, "stuck": self.stuck}
        return r + terminal.get(outcome or "", 0.0)


def resolve_scenario(scenario: str | Path | Scenario) -> Scenario:
    """A :class:`Scenario` from a registered name, a ``.toml`` path, ``barn:ID`` or a Scenario itself.

    Raises:
        ScenarioError: an unknown name, a bad file, or no BARN world of that id.
    """
    if isinstance(scenario, Scenario):
        return scenario
    return get_scenario(str(scenario))  # names, .toml paths and barn:ID (sim.scenarios)


@dataclass(frozen=True)
class _Bounds:
    """The declared range of every observation (see the module docstring)."""

    lo: dict[str, np.ndarray]
    hi: dict[str, np.ndarray]

    @classmethod
    def of(cls, world: EpisodeWorld) -> _Bounds:
        sc, robot = world.scenario, world.robot
        x0, x1, y0, y1 = sc.grid.extent
        grow = 1.0 if sc.walls else robot.max_speed * sc.time_limit
        x0, x1, y0, y1 = x0 - grow, x1 + grow, y0 - grow, y1 + grow
        reach = math.hypot(x1 - x0, y1 - y0)
        v, w = 2.0 * robot.max_speed, 2.0 * robot.max_yaw_rate
        n = world.scan.count
        lo = {"scan": np.zeros(n), "goal": np.full(2, -reach), "plan": np.full(2, -reach),
              "velocity": np.array([-v, -w]), "pose": np.array([x0, y0, -math.pi])}  # fmt: skip
        hi = {"scan": np.full(n, world.scan.max_range), "goal": np.full(2, reach), "plan": np.full(2, reach),
              "velocity": np.array([v, w]), "pose": np.array([x1, y1, math.pi])}  # fmt: skip
        return cls(lo, hi)

    def spec(self) -> collections.OrderedDict[str, specs.BoundedArray]:
        return collections.OrderedDict(
            (k, specs.BoundedArray(self.lo[k].shape, np.float64, self.lo[k], self.hi[k], name=k))
            for k in OBSERVATION_KEYS
        )


def _restore(model: Any, pristine: Any) -> None:
    """Copy every array of ``pristine`` into ``model`` (undo what hooks changed in the model)."""
    for name in dir(pristine):
        if name.startswith("_"):
            continue
        src = getattr(pristine, name)
        if isinstance(src, np.ndarray) and src.size:
            np.copyto(getattr(model, name), src)


class NavigationEnv(dm_env.Environment):
    """A dm_env environment around an :class:`~sim.episode.EpisodeWorld` (see the module docstring).

    Attributes:
        world: The world (scenario, parameter groups, physics, task, hooks).
        reward_params: The reward.
        outcome: How the current episode ended (``reached``, ``collision``, ``stuck``, ``timeout``), or None.
        plan: The global plan of the current episode (:class:`iaco_dwa.plan.PlanResult`).
        events: The hooks' events ``(t, name, text)`` of the last step or reset (faults, obstacles starting).
    """

    def __init__(self, world: EpisodeWorld, reward: RewardParams, discount: float = 1.0) -> None:
        if not (isinstance(discount, int | float) and 0.0 <= discount <= 1.0):
            raise ParameterError(f"discount must be a number in [0, 1], got {discount!r}")
        self.world = world
        self.reward_params = reward
        self._discount = float(discount)
        self._bounds = _Bounds.of(world)
        self._obs_spec = self._bounds.spec()
        self._act_spec = world.task.action_spec(world.physics)
        self._pristine = copy.copy(world.physics.model.ptr)  # hooks change the model: restored at reset
        self._fixed_plan = None if world.scenario.mapping else self._plan(world.scenario.grid)
        self.plan: PlanResult | None = self._fixed_plan
        self.outcome: str | None = None
        self.events: list[tuple[float, str, str]] = []
        self._tracker: SubgoalTracker | None = None
        self._remaining = 0.0

    # -- dm_env API
    def observation_spec(self) -> collections.OrderedDict[str, specs.BoundedArray]:
        return self._obs_spec

    def action_spec(self) -> specs.BoundedArray:
        return self._act_spec

    def reward_spec(self) -> specs.Array:
        return specs.Array((), np.float64, name="reward")

    def discount_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((), np.float64, 0.0, 1.0, name="discount")

    def reset(self, seed: int | None = None) -> dm_env.TimeStep:
        """Start an episode (from generator seed ``seed`` if given, else going on with the generator)."""
        w = self.world
        if seed is not None:
            w.rng = w.task.rng = np.random.default_rng(seed)
        _restore(w.physics.model.ptr, self._pristine)
        w.env.reset()
        sc = w.scenario
        self.plan = (
            self._fixed_plan if self._fixed_plan is not None else self._plan(planning_grid(sc, w.task))
        )
        self._tracker = SubgoalTracker(route_waypoints(self.plan, sc.start, sc.goal), w.cfg.subgoal)
        x, y, _ = w.task.qbot.pose()
        self._tracker.update((x, y))
        self._remaining = self._tracker.remaining((x, y))
        self.outcome = None
        self.events = self._drain_events()
        return dm_env.restart(self._observation())

    def step(self, action: Any) -> dm_env.TimeStep:
        """Drive ``(v, w)`` for one control period (a first call, or one after the last step, resets)."""
        if self._tracker is None or self.outcome is not None:
            return self.reset()
        w = self.world
        ts = w.env.step(self._action(action))
        self.events = self._drain_events()
        x, y, _ = w.task.qbot.pose()
        self._tracker.update((x, y))
        remaining = self._tracker.remaining((x, y))
        progress, self._remaining = self._remaining - remaining, remaining
        if ts.last():
            self.outcome = w.task.outcome or "timeout"
        r = self.reward_params.reward(self.outcome, progress, w.opts.control_dt)
        obs = self._observation()
        if self.outcome is None:
            return dm_env.transition(r, obs, self._discount)
        if self.outcome == "timeout":
            return dm_env.truncation(r, obs, self._discount)
        return dm_env.termination(r, obs)

    # -- parts
    def _plan(self, grid: Any) -> PlanResult:
        sc = self.world.scenario
        # A* draws nothing from the generator; a fixed one keeps the episode's untouched all the same
        return plan_global("astar", grid, sc.start[:2], sc.goal, self.world.cfg, np.random.default_rng(0))

    def _drain_events(self) -> list[tuple[float, str, str]]:
        events = [e for h in self.world.hooks for e in h.events]
        for h in self.world.hooks:
            h.events.clear()
        return events

    def _action(self, action: Any) -> np.ndarray:
        try:
            a = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            a = np.empty(0)
        if a.shape != (2,) or not np.isfinite(a).all():
            raise ParameterError(f"an action is (v [m/s], w [rad/s]), two finite numbers; got {action!r}")
        return np.clip(a, self._act_spec.minimum, self._act_spec.maximum)

    def _observation(self) -> collections.OrderedDict[str, np.ndarray]:
        task, sc, b = self.world.task, self.world.scenario, self._bounds
        assert self._tracker is not None
        x, y, yaw = task.qbot.pose()
        v, w = task.qbot.velocity()
        c, s = math.cos(yaw), math.sin(yaw)

        def body(p: tuple[float, float]) -> list[float]:
            dx, dy = p[0] - x, p[1] - y
            return [c * dx + s * dy, -s * dx + c * dy]

        ranges = np.asarray(task.last_scan.ranges, dtype=np.float64)
        raw = {"scan": np.where(np.isfinite(ranges), ranges, self.world.scan.max_range), "goal": body(sc.goal),
               "plan": body(self._tracker.current), "velocity": [v, w], "pose": [x, y, yaw]}  # fmt: skip
        return collections.OrderedDict(
            (k, np.clip(np.asarray(raw[k], dtype=np.float64), b.lo[k], b.hi[k])) for k in OBSERVATION_KEYS
        )

    def close(self) -> None:
        self._tracker = None


def make_env(
    scenario: str | Path | Scenario,
    seed: int | None = None,
    params: Mapping[str, Any] | None = None,
    reward: str | RewardParams = "sparse",
    discount: float = 1.0,
) -> NavigationEnv:
    """A dm_env environment of ``scenario`` (see the module docstring).

    Args:
        scenario: A registered name, a ``.toml`` path, ``barn:ID``, or a :class:`Scenario`.
        seed: Seed of the first episode (default: the scenario's).
        params: Overrides ``{"group.field": value}`` on top of the scenario's own.
        reward: ``"sparse"``, ``"progress"`` or a :class:`RewardParams`.
        discount: Discount of every step that does not end the episode, in [0, 1].

    Raises:
        IacoDwaError: an unknown scenario, a bad parameter or reward (before anything is simulated).
    """
    sc = resolve_scenario(scenario)
    if params:
        sc = sc.with_(params={**dict(sc.params), **dict(params)})
    rp = reward if isinstance(reward, RewardParams) else RewardParams(mode=str(reward))
    s = sc.seed if seed is None else int(seed)
    if s < 0:
        raise ParameterError(f"seed must be a whole number >= 0, got {s}")
    return NavigationEnv(build_world(sc, s), rp, discount)
