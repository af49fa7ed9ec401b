"""The IDWA agents (``iaco-dwa``, ``astar-dwa``, ``dwa``, ``dwa-fixed``): perceive, pick a behaviour, drive."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from iaco_dwa.dwa import IDWA, DWADecision, DWAWeights, IDWAStep, MovingPoints, Obstacles, RobotState
from iaco_dwa.fuzzy import FuzzyWeights
from iaco_dwa.grid import GridMap
from iaco_dwa.hybrid import SubgoalTracker, SubgoalUpdate
from iaco_dwa.plan import PlanResult
from iaco_dwa.sight import Sight
from sim.agents.behaviours import (
    Behaviour,
    Command,
    FollowSubgoals,
    OcclusionSlowdown,
    Replan,
    Route,
    SharpTurn,
    StandstillRecovery,
    Tick,
)
from sim.agents.config import AgentConfig
from sim.agents.narrow import HoldBeforeNarrow
from sim.agents.observation import Action, Observation
from sim.agents.passing import KeepSide
from sim.agents.perception import Perception
from sim.agents.planning import plan_global, route_waypoints

__all__ = ["TABLE2_CASE3", "FixedWeightDwaAgent", "IdwaAgent"]

#: Table 2's Case3 weights (alpha, beta, gamma): the only fixed-weight case that reaches the target in
#: Table 4 (``experiments/table4.py``).
TABLE2_CASE3 = DWAWeights(0.1, 0.1, 0.1)


@dataclass
class IdwaAgent:
    """IDWA through the key nodes of a global path (``iaco-dwa``, ``astar-dwa``) or to the goal (``dwa``).

    At every tick (:meth:`act`): perceive the scan (:class:`sim.agents.perception.Perception`), re-plan if
    the path ahead is blocked (:class:`sim.agents.behaviours.Replan`), get the IDWA's command along the
    sub-goals (:class:`sim.agents.behaviours.FollowSubgoals`, capped by
    :class:`sim.agents.behaviours.OcclusionSlowdown`), then let the overriding behaviours take it over
    (:class:`~sim.agents.behaviours.SharpTurn`, :class:`~sim.agents.behaviours.StandstillRecovery`,
    :class:`~sim.agents.behaviours.Replan`). The :class:`Action` names the behaviour that drove.
    """

    name: str
    global_algo: str | None
    cfg: AgentConfig = field(default_factory=AgentConfig)
    plan: PlanResult | None = field(default=None, init=False)
    log_candidates: bool = field(default=False, init=False)  # set by the episode when it logs

    def reset(
        self,
        grid: GridMap,
        start: tuple[float, float, float],
        goal: tuple[float, float],
        goal_tolerance: float,
        rng: np.random.Generator,
        truth: Obstacles | None,
    ) -> None:
        cfg, algo = self.cfg, self.global_algo
        self._truth = truth
        self._goal = (float(goal[0]), float(goal[1]))
        self._perception = Perception(cfg, grid)
        self._sight_of: Sight | None = None  # made by _sight
        self._idwa = self._local_planner()
        self.plan = None if algo is None else plan_global(algo, grid, start[:2], goal, cfg, rng)
        planned = self.plan is not None and self.plan.success  # else the route is the straight line
        sub = replace(cfg.subgoal, goal_tolerance=goal_tolerance, reacquire=cfg.subgoal.reacquire and planned)
        self._route = Route(grid, self.plan, SubgoalTracker(route_waypoints(self.plan, start, goal), sub))
        self._follow = FollowSubgoals(self._idwa)
        free = Sight(grid, cfg.robot_radius)  # grid.line_of_sight(p, q, clearance=robot_radius), compiled
        self._passing = KeepSide(cfg.passing_config, free, goal=self._goal)
        self._narrow = HoldBeforeNarrow(cfg.narrow_config, free)
        self._occlusion = OcclusionSlowdown.from_config(cfg)
        planner = None if algo is None else (lambda g, xy: plan_global(algo, g, xy, self._goal, cfg, rng))
        self._replan = Replan(cfg.replan_config, cfg.robot_radius, planner, self._goal, cfg.dwa.w_max)
        self._overrides: tuple[Behaviour, ...] = (
            SharpTurn(cfg.sharp_turn_config, cfg.dwa, has_path=algo is not None),
            StandstillRecovery(cfg.recovery_config, cfg.dwa.w_max),
            self._replan,
        )

    def _local_planner(self) -> IDWA:
        """The IDWA this agent drives with (fuzzy weights and Eq 10)."""
        return IDWA(self.cfg.dwa, fuzzy=_default_fuzzy())

    def _sight(self) -> Sight | Callable[[Any, Any], bool]:
        """The sub-goals' line of sight: ``grid.line_of_sight(p, q, clearance=robot_radius + aim_margin)`` of the
        current route's grid, as a compiled :class:`~iaco_dwa.sight.Sight` (the same answers; made again when a
        re-plan brings another grid). This is the hook to override; a subclass that still defines the old hook
        ``_can_see(p, q)`` gets that method asked instead."""
        if hasattr(type(self), "_can_see"):  # the hook before session 10: honoured, not silently skipped
            return self._can_see  # type: ignore[attr-defined]
        grid = self._route.grid
        sight = self._sight_of
        if sight is None or sight.grid is not grid:
            sight = Sight(grid, self.cfg.robot_radius + self.cfg.aim_margin)
            self._sight_of = sight
        return sight

    def act(self, obs: Observation) -> Action:
        x, y, yaw = obs.pose
        see = self._sight()
        upd = self._route.tracker.update((x, y), can_see=see)
        percept = None
        if self._truth is None:
            percept = self._perception.perceive(obs.t, obs.scan_points, (x, y), upd.subgoal)
        new = None if percept is None else self._replan.update(obs.t, (x, y), self._route, percept)
        if new is not None:
            self._route, self.plan = new, new.plan
            see = self._sight()
            upd = replace(new.tracker.update((x, y), can_see=see), switched=True)
        tracker = self._route.tracker
        state = RobotState(x, y, yaw, obs.velocity[0], obs.velocity[1])
        aim = tracker.target((x, y), can_see=see)
        if percept is not None:
            aim = self._passing.aim(obs.t, state, aim, percept.moving)
        v_cap = math.inf if percept is None else self._occlusion.cap(obs, percept.mover_hits, percept.moving)
        if percept is not None:
            aim = self._narrow.aim(
                obs.t, state, aim, percept.moving, v_cap, tracker.subgoals[tracker.index :]
            )
        tick = Tick(obs.t, state, aim, upd.subgoal, None if percept is None else percept.moving)
        obstacles = self._truth if percept is None else percept.obstacles
        assert obstacles is not None
        keep = self.log_candidates and self.cfg.max_candidates_logged > 0
        step = self._follow.step(tick, obstacles, tracker.remaining((x, y)), v_cap, keep)
        cmd = self._drive(tick, step, v_cap)
        if percept is None:
            return self._action(step, upd, cmd, new is not None)
        return self._action(step, upd, cmd, new is not None, percept.remembered, _movers(percept.moving))

    def _drive(self, tick: Tick, step: IDWAStep, v_cap: float) -> Command:
        """The command of the behaviour that drives this tick: the IDWA's, unless one takes it over."""
        d = step.decision
        slowed = v_cap < math.inf and self._occlusion.binds(tick.state, v_cap)
        follow = self._passing.name if self._passing.side else self._follow.name
        follow = self._narrow.name if self._narrow.holding else follow
        cmd = Command(float(d.v), float(d.w), self._occlusion.name if slowed else follow)
        for b in self._overrides:
            cmd = b.drive(tick, cmd) or cmd
        return cmd

    def _action(
        self,
        step: IDWAStep,
        upd: SubgoalUpdate,
        cmd: Command,
        replanned: bool,
        memory: np.ndarray | None = None,
        movers: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> Action:
        """The tick's action; with what the DWA saw (``memory``, ``movers``: see :func:`_movers`), made in one
        go (a ``dataclasses.replace`` of it afterwards cost ~5 us a tick)."""
        d = step.decision
        fuzzy = {"gd": step.gd, "hd": step.hd, "od": step.od}
        if step.fuzzy is not None:
            fz = step.fuzzy
            fuzzy.update(alpha1=fz.alpha1, gamma1=fz.gamma1, beta2=fz.beta2, gamma2=fz.gamma2, c=fz.c)
        return Action(
            v=cmd.v,
            w=cmd.w,
            subgoal=upd.subgoal,
            switched=upd.switched,
            weights=(float(step.weights.alpha), float(step.weights.beta), float(step.weights.gamma)),
            fuzzy={k: float(v) for k, v in fuzzy.items()},
            chosen=np.asarray(d.trajectory)[:, :2],
            candidates=_logged_candidates(d, self.cfg.max_candidates_logged),
            admissible=bool(d.admissible),
            replanned=replanned,
            behaviour=cmd.behaviour,
            reason=str(d.reason),
            memory=memory,
            movers=movers,
        )


_FUZZY: dict[bool, FuzzyWeights] = {}


def _default_fuzzy() -> FuzzyWeights:
    """``FuzzyWeights()``, made once a process (its tables take ~2 ms, every episode's reset paid them): it is
    frozen and its evaluation writes none of its arrays, so every agent can share it. Kept per
    ``iaco_dwa.fuzzy.HAVE_NUMBA`` (its compiled tables are made only with numba)."""
    from iaco_dwa import fuzzy

    key = bool(fuzzy.HAVE_NUMBA)
    if key not in _FUZZY:
        _FUZZY[key] = FuzzyWeights()
    return _FUZZY[key]


def _movers(moving: MovingPoints | None) -> tuple[np.ndarray, np.ndarray] | None:
    """The tracked movers the action carries: the moving points that do move (the standing ones and the
    turning-back copies are left out), or None."""
    if moving is None or not len(moving.points):
        return None
    speed = np.hypot(moving.velocities[:, 0], moving.velocities[:, 1])
    keep = speed > 0
    if moving.turn_back is not None:
        keep &= ~np.asarray(moving.turn_back, dtype=bool)
    return (moving.points[keep], moving.velocities[keep])


def _logged_candidates(d: DWADecision, most: int) -> np.ndarray | None:
    """``(K, T, 2)`` up to ``most`` admissible candidate trajectories, evenly spread (None if none kept)."""
    if d.trajectories is None:
        return None
    ok = np.flatnonzero(d.admissible_mask)
    if not ok.size:
        return None
    idx = ok[np.linspace(0, ok.size - 1, min(ok.size, most)).astype(int)]
    return np.asarray(d.trajectories[idx, :, :2])


@dataclass
class FixedWeightDwaAgent(IdwaAgent):
    """Classic DWA (``dwa-fixed``): constant weights, no fuzzy controllers, no Eq (10); else as ``dwa``."""

    weights: DWAWeights = TABLE2_CASE3

    def _local_planner(self) -> IDWA:
        return IDWA.dwa(self.weights, self.cfg.dwa)
