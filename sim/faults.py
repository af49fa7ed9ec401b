"""Faults injected into an episode: sensor noise and dropout, a dead sector, wheel slip, a torque cut, a push,
a stalled wheel.

A scenario asks for faults through the parameter group ``fault`` (``"fault.push_force" = 20.0``); the episode
builds a :class:`FaultSchedule` from them and calls it through the task's hooks (:class:`EpisodeHook`):

* ``scan_params(ring)`` and ``add_to_spec(spec)`` once, before the scene is compiled,
* ``attach(physics, task)`` once after the robot is placed,
* ``before_step(physics)`` at every control tick, before the physics steps,
* ``filter_scan(scan)`` on every range scan the agent gets,
* ``events``: what happened, ``(t [s], name, text)``, drained into the MCAP log as events.

What each fault does to the model (all in the MuJoCo model or data, so that the physics sees them):

| fault        | parameters                                | effect                                               |
|--------------|-------------------------------------------|------------------------------------------------------|
| range noise  | ``range_noise``, ``range_dropout``        | added to the ring's noise (in quadrature) and dropout |
| phantom hits | ``range_spurious``                        | rays return a phantom range short of the truth (:mod:`sim.spurious`) |
| dead sector  | ``dead_centre``, ``dead_width``, ``dead_from`` | rays within the sector (body frame) return nothing |
| wheel slip   | ``slip_patches``, ``slip_friction``       | the wheels' sliding friction drops on floor patches   |
| torque cut   | ``torque_cut_at``, ``torque_cut_factor``  | both motors' force limit drops to a fraction          |
| push         | ``push_at``, ``push_force``, ``push_direction``, ``push_duration`` | a world-frame force on the base |
| stalled wheel| ``stall_wheel``, ``stall_at``             | the wheel's joint is locked (very high damping)       |

Wheel slip: contact friction is the larger of the two geoms' unless one has the higher ``priority``
(``docs/FACTS.md``); the wheels get a priority above the floor's so that their own friction, lowered on a
patch, is the contact's. The patch test is on the robot's centre at control rate (10 Hz, at most 5 cm apart).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import mujoco
import numpy as np

from iaco_dwa.errors import ParameterError
from iaco_dwa.limits import WHY_TIME, check_limits, limited
from sim.robot import element_id, raw_mujoco
from sim.sensors import RangeRingParams, Scan

__all__ = ["EpisodeHook", "FaultParams", "FaultSchedule"]

#: Damping [N m s/rad] that locks a stalled wheel (the implicit integrator keeps it stable).
STALL_DAMPING = 5.0


class EpisodeHook(Protocol):
    """What the navigation task calls during an episode (see the module docstring)."""

    events: list[tuple[float, str, str]]

    def scan_params(self, ring: RangeRingParams) -> RangeRingParams: ...

    def add_to_spec(self, spec: mujoco.MjSpec) -> None: ...

    def attach(self, physics: Any, task: Any) -> None: ...

    def before_step(self, physics: Any) -> None: ...

    def filter_scan(self, scan: Scan) -> Scan: ...


WHOLE_TURN = 2.0 * math.pi  # [rad]
WHY_DIRECTION = "a direction: within one turn either way"
WHY_AT = "a time in the episode (inf: never; a time past its end never comes)"


@dataclass(frozen=True)
class FaultParams:
    """Faults of one episode (group ``fault``); the defaults inject none.

    Attributes:
        range_noise: Extra Gaussian range noise, standard deviation [m].
        range_dropout: Extra probability that a ray returns nothing [-].
        range_spurious: Probability that a ray returns a phantom hit short of the truth [-] (:mod:`sim.spurious`).
        dead_centre: Centre of the dead sector of the range ring, body frame [rad] (0 = straight ahead).
        dead_width: Angular width of the dead sector [rad] (0: none).
        dead_from: Time the sector dies [s].
        slip_patches: Floor patches ``(x0, y0, x1, y1)`` world frame [m] where the wheels slip.
        slip_friction: Sliding friction coefficient of the wheels on a patch [-] (the wheels' own: 1.0).
        torque_cut_at: Time the motor torque limit is cut [s] (inf: never).
        torque_cut_factor: Fraction of the torque limit left after the cut [-].
        push_at: Time a push on the robot starts [s] (inf: never).
        push_force: Magnitude of the push [N].
        push_direction: Direction of the push, world frame [rad].
        push_duration: How long the push lasts [s].
        stall_wheel: ``"left"``, ``"right"`` or ``""`` (none).
        stall_at: Time the wheel stalls [s].
    """

    range_noise: float = limited(0.0, 0, 10, "m", "noise of 10 m hides every indoor obstacle")  # [m]
    range_dropout: float = limited(0.0, 0, 1, "-", "a probability; 1 would be a blind sensor", open_hi=True)
    range_spurious: float = limited(
        0.0, 0, 1, "-", "a probability; 1 would make every ray a phantom", open_hi=True
    )
    dead_centre: float = limited(0.0, -WHOLE_TURN, WHOLE_TURN, "rad", WHY_DIRECTION)  # [rad]
    dead_width: float = limited(0.0, 0, WHOLE_TURN, "rad", "at most the whole ring")  # [rad]
    dead_from: float = limited(0.0, 0, math.inf, "s", WHY_AT)  # [s]
    slip_patches: tuple[tuple[float, float, float, float], ...] = ()  # [m]
    slip_friction: float = limited(0.05, 0, 1, "-", "the wheels' own friction is 1")  # [-]
    torque_cut_at: float = limited(math.inf, 0, math.inf, "s", WHY_AT)  # [s]
    torque_cut_factor: float = limited(1.0, 0, 1, "-", "a share of the torque limit")  # [-]
    push_at: float = limited(math.inf, 0, math.inf, "s", WHY_AT)  # [s]
    push_force: float = limited(0.0, 0, 10_000, "N", "a tonne-force, 300x the QBot's weight")  # [N]
    push_direction: float = limited(0.0, -WHOLE_TURN, WHOLE_TURN, "rad", WHY_DIRECTION)  # [rad]
    push_duration: float = limited(0.3, 0, 3600, "s", WHY_TIME, open_lo=True)  # [s]
    stall_wheel: str = ""
    stall_at: float = limited(0.0, 0, math.inf, "s", WHY_AT)  # [s]

    def __post_init__(self) -> None:
        def check(name: str, ok: bool, what: str) -> None:
            if not ok:
                raise ParameterError(f"FaultParams.{name} must be {what}, got {getattr(self, name)!r}")

        def finite(name: str) -> bool:
            v = getattr(self, name)
            return isinstance(v, int | float) and math.isfinite(v)

        for name in ("range_noise", "push_force", "dead_width", "dead_from"):
            check(name, finite(name) and getattr(self, name) >= 0, "a finite number >= 0")
        check("range_dropout", finite("range_dropout") and 0 <= self.range_dropout < 1, "in [0, 1)")
        check("range_spurious", finite("range_spurious") and 0 <= self.range_spurious < 1, "in [0, 1)")
        check("dead_width", self.dead_width <= 2 * math.pi, "at most 2 pi rad")
        check("dead_centre", finite("dead_centre"), "a finite angle [rad]")
        check("push_direction", finite("push_direction"), "a finite angle [rad]")
        check("slip_friction", finite("slip_friction") and 0 <= self.slip_friction <= 1, "in [0, 1]")
        check(
            "torque_cut_factor", finite("torque_cut_factor") and 0 <= self.torque_cut_factor <= 1, "in [0, 1]"
        )
        check(
            "push_duration",
            finite("push_duration") and self.push_duration > 0,
            "a positive number of seconds",
        )
        for name in ("torque_cut_at", "push_at", "stall_at"):
            v = getattr(self, name)
            check(
                name,
                isinstance(v, int | float) and not math.isnan(v) and v >= 0,
                "a time >= 0 s (inf: never)",
            )
        check("stall_wheel", self.stall_wheel in ("", "left", "right"), "'left', 'right' or ''")
        patches = tuple(tuple(float(v) for v in p) for p in self.slip_patches)
        for p in patches:
            ok = len(p) == 4 and all(math.isfinite(v) for v in p) and p[0] < p[2] and p[1] < p[3]
            if not ok:
                raise ParameterError(
                    f"FaultParams.slip_patches: each patch is (x0, y0, x1, y1) with x0 < x1, y0 < y1, got {p!r}"
                )
        object.__setattr__(self, "slip_patches", patches)
        check_limits(self)

    @property
    def any(self) -> bool:
        """True if any fault is asked for."""
        return self != FaultParams()

    def scan_params(self, ring: RangeRingParams) -> RangeRingParams:
        """The ring with this fault's noise added in quadrature and its dropout combined independently."""
        if self.range_noise == 0 and self.range_dropout == 0:
            return ring
        noise = math.hypot(ring.noise_std, self.range_noise)
        dropout = 1.0 - (1.0 - ring.dropout) * (1.0 - self.range_dropout)
        return replace(ring, noise_std=noise, dropout=dropout)


@dataclass
class FaultSchedule:
    """Applies :class:`FaultParams` to a running episode (an :class:`EpisodeHook`)."""

    params: FaultParams
    events: list[tuple[float, str, str]] = field(default_factory=list)

    def scan_params(self, ring: RangeRingParams) -> RangeRingParams:
        """The range ring with the fault's noise and dropout (:meth:`FaultParams.scan_params`)."""
        self._ring = ring  # its range limits bound the phantom hits
        return self.params.scan_params(ring)

    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        """Draw the slip patches on the floor (visual only: no contacts, below the range ring)."""
        for k, (x0, y0, x1, y1) in enumerate(self.params.slip_patches):
            spec.worldbody.add_geom(
                name=f"slip_patch_{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[(x0 + x1) / 2, (y0 + y1) / 2, 0.0005], size=[(x1 - x0) / 2, (y1 - y0) / 2, 0.0005],
                contype=0, conaffinity=0, group=1, rgba=[0.3, 0.5, 0.9, 0.5],
            )  # fmt: skip

    def attach(self, physics: Any, task: Any) -> None:
        """Find the robot's elements and reset the fault state (called once the robot is placed)."""
        m: mujoco.MjModel = raw_mujoco(physics.model)
        self._m, self._d = m, raw_mujoco(physics.data)
        prefix = task.qbot.prefix
        self._qbot = task.qbot
        obj = mujoco.mjtObj
        self._wheel_geom = np.array(
            [element_id(m, obj.mjOBJ_GEOM, prefix + n) for n in ("wheel_left", "wheel_right")]
        )
        self._wheel_joint = {
            n: element_id(m, obj.mjOBJ_JOINT, prefix + "wheel_" + n) for n in ("left", "right")
        }
        self._motors = np.array(
            [element_id(m, obj.mjOBJ_ACTUATOR, prefix + n) for n in ("wheel_left", "wheel_right")]
        )
        self._friction = float(m.geom_friction[self._wheel_geom[0], 0])
        self._base = task.qbot.base_id
        if self.params.slip_patches:
            floor_priority = int(m.geom_priority[m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE].max(initial=0))
            m.geom_priority[self._wheel_geom] = floor_priority + 1
        self._slipping = False
        self._cut = False
        self._pushing = False
        self._pushed = False
        self._stalled = False
        self._dead = False
        self._rng = task.rng  # the episode's: phantom hits are drawn from it only when asked for
        self.events.clear()

    def _event(self, name: str, text: str) -> None:
        self.events.append((float(self._d.time), name, text))

    def before_step(self, physics: Any) -> None:
        """Switch faults on and off at the current time (control rate)."""
        p, m, d = self.params, self._m, self._d
        t = float(d.time) + 1e-9  # the tick times are sums of 0.1 s steps: 4.999999... counts as 5
        if p.slip_patches:
            x, y, _ = self._qbot.pose()
            on = any(x0 <= x <= x1 and y0 <= y <= y1 for x0, y0, x1, y1 in p.slip_patches)
            if on != self._slipping:
                self._slipping = on
                m.geom_friction[self._wheel_geom, 0] = p.slip_friction if on else self._friction
                self._event("fault_slip", f"wheel slip {'on' if on else 'off'} at ({x:.2f}, {y:.2f}) m "
                            f"(friction {p.slip_friction if on else self._friction:g})")  # fmt: skip
        if not self._cut and t >= p.torque_cut_at:
            self._cut = True
            limit = np.abs(m.actuator_ctrlrange[self._motors]).max(axis=1) * p.torque_cut_factor
            m.actuator_forcelimited[self._motors] = 1
            m.actuator_forcerange[self._motors, 0] = -limit
            m.actuator_forcerange[self._motors, 1] = limit
            self._event("fault_torque_cut", f"motor torque limit cut to {p.torque_cut_factor:.0%} "
                        f"({limit[0]:.3f} N m)")  # fmt: skip
        if p.push_force > 0 and not self._pushed and t >= p.push_at:
            self._pushed = self._pushing = True
            f = p.push_force
            d.xfrc_applied[self._base, :3] = (
                f * math.cos(p.push_direction),
                f * math.sin(p.push_direction),
                0.0,
            )
            self._event("fault_push", f"push of {f:g} N towards {math.degrees(p.push_direction):.0f} deg "
                        f"for {p.push_duration:g} s")  # fmt: skip
        if self._pushing and t >= p.push_at + p.push_duration:
            self._pushing = False
            d.xfrc_applied[self._base, :] = 0.0
            self._event("fault_push_end", "push ended")
        if p.stall_wheel and not self._stalled and t >= p.stall_at:
            self._stalled = True
            j = self._wheel_joint[p.stall_wheel]
            m.dof_damping[m.jnt_dofadr[j]] = STALL_DAMPING
            self._event("fault_stall", f"{p.stall_wheel} wheel stalled")
        if p.dead_width > 0 and not self._dead and t >= p.dead_from:
            self._dead = True
            self._event("fault_dead_sector", f"range ring dead over {math.degrees(p.dead_width):.0f} deg "
                        f"around {math.degrees(p.dead_centre):.0f} deg")  # fmt: skip

    def filter_scan(self, scan: Scan) -> Scan:
        """The scan with phantom hits (``range_spurious``), then the dead sector's rays returning nothing (once
        the sector has died)."""
        p = self.params
        if p.range_spurious > 0:
            from sim.spurious import add_spurious

            ring = self._ring
            scan = add_spurious(scan, p.range_spurious, ring.min_range, ring.max_range, self._rng)
        if p.dead_width <= 0 or scan.time + 1e-9 < p.dead_from:
            return scan
        off = np.abs((np.asarray(scan.angles) - p.dead_centre + math.pi) % (2 * math.pi) - math.pi)
        dead = off <= p.dead_width / 2
        valid = np.asarray(scan.valid) & ~dead
        ranges = np.where(valid, scan.ranges, np.inf)
        # points_world holds the valid hits in ray order: keep those whose ray still counts
        pts = np.asarray(scan.points_world)[~dead[np.asarray(scan.valid)]]
        for arr in (valid, ranges, pts):
            arr.setflags(write=False)
        return replace(scan, valid=valid, ranges=ranges, points_world=pts)
