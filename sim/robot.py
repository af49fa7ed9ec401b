"""The QBot 2e in a running simulation: its parameters and named access to its state.

Everything is looked up by MJCF name (never by raw ``qpos`` offsets), so the same code works on a model
loaded from ``models/scenes/*.xml`` (robot names unprefixed), on one built by :func:`sim.scene.build_scene`
(robot names prefixed with :data:`ROBOT_PREFIX`), and on a dm_control ``Physics`` (pass ``physics.model`` and
``physics.data``: their ``.ptr`` is used).

Frames: world x east, y north, z up [m]; the robot's body frame has x forward, y left, z up, its origin on
the floor below the middle of the wheel axle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from iaco_dwa.errors import ParameterError
from iaco_dwa.limits import SPEED, TURN, WHY_SIZE, WHY_SPEED, WHY_TURN, check_limits, limited

WHY_MASS = "a forklift's order; MuJoCo's contacts need masses within a few decades of each other"

__all__ = ["ROBOT_PREFIX", "QBot", "RobotParams", "element_id", "raw_mujoco", "robot_prefix", "yaw_quat"]

ROBOT_PREFIX = "qbot/"
"""Prefix of every robot element in scenes built by :func:`sim.scene.build_scene`."""


@dataclass(frozen=True)
class RobotParams:
    """Geometry and limits of the QBot 2e (sources: ``models/README.md``).

    The values are those of ``models/qbot2e.xml``; :func:`sim.scene.build_scene` writes them into the model it
    builds, so a changed field changes the simulated robot.

    Attributes:
        radius: Radius of the round body [m] (Quanser: 35 cm diameter).
        height: Height to the top of the Kinect [m] (Quanser: 27 cm).
        wheel_radius: Drive wheel radius [m] (Kobuki: 35 mm).
        track: Distance between the wheel contact points [m] (Quanser's kinematics; Yujin documents 0.230).
        max_speed: Top forward speed [m/s] (Quanser and Kobuki: 0.7 m/s).
        max_yaw_rate: Top turning rate [rad/s] (Kobuki: 180 deg/s).
        mass: Total mass [kg]; not published, chosen (see ``models/README.md``).
        wheel_mass: Mass of one drive wheel [kg] (part of ``mass``); chosen.
        torque_limit: Largest wheel torque either motor gives [N m]; chosen (see ``models/README.md``).
    """

    radius: float = limited(0.175, 0, 5, "m", WHY_SIZE, open_lo=True)  # [m]
    height: float = limited(0.27, 0, 5, "m", "taller than any indoor ceiling", open_lo=True)  # [m]
    wheel_radius: float = limited(0.035, 0, 5, "m", WHY_SIZE, open_lo=True)  # [m]
    track: float = limited(0.235, 0, 10, "m", WHY_SIZE, open_lo=True)  # [m]
    max_speed: float = limited(0.7, 0, SPEED, "m/s", WHY_SPEED, open_lo=True)  # [m/s]
    max_yaw_rate: float = limited(math.pi, 0, TURN, "rad/s", WHY_TURN, open_lo=True)  # [rad/s]
    mass: float = limited(3.5, 0, 10_000, "kg", WHY_MASS, open_lo=True)  # [kg]
    wheel_mass: float = limited(0.1, 0, 1000, "kg", WHY_MASS, open_lo=True)  # [kg]
    torque_limit: float = limited(
        0.35, 0, 10_000, "N m", "a motor's stall torque, 30,000x the QBot's", open_lo=True
    )

    def __post_init__(self) -> None:
        for name in (
            "radius",
            "height",
            "wheel_radius",
            "track",
            "max_speed",
            "max_yaw_rate",
            "mass",
            "wheel_mass",
            "torque_limit",
        ):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0.0:
                raise ParameterError(f"RobotParams.{name} must be a positive finite number, got {value!r}")
        if self.track >= 2.0 * self.radius:
            raise ParameterError(
                f"RobotParams.track ({self.track} m) must be smaller than the body diameter ({2 * self.radius} m)"
            )
        if self.wheel_radius >= self.radius:
            raise ParameterError(
                f"RobotParams.wheel_radius ({self.wheel_radius} m) must be smaller than the body radius"
            )
        if 2.0 * self.wheel_mass >= self.mass:
            raise ParameterError(
                f"RobotParams.mass ({self.mass} kg) must exceed the two wheels ({2 * self.wheel_mass} kg)"
            )
        check_limits(self)

    @property
    def max_wheel_speed(self) -> float:
        """Wheel speed at top forward speed [rad/s]: ``max_speed / wheel_radius``."""
        return self.max_speed / self.wheel_radius


def raw_mujoco(obj: Any) -> Any:
    """The ``mujoco.MjModel``/``MjData`` behind a dm_control wrapper (its ``.ptr``), or ``obj`` itself."""
    return getattr(obj, "ptr", obj)


def robot_prefix(model: Any) -> str:
    """The name prefix of the robot in ``model``: :data:`ROBOT_PREFIX` or ``""``.

    Raises:
        ParameterError: if the model has no body ``base`` or ``qbot/base``.
    """
    m = raw_mujoco(model)
    for prefix in (ROBOT_PREFIX, ""):
        if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, prefix + "base") >= 0:
            return prefix
    raise ParameterError("the model holds no QBot 2e (no body named 'base' or 'qbot/base')")


def element_id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = int(mujoco.mj_name2id(model, kind, name))
    if i < 0:
        raise ParameterError(f"the model has no {kind.name[6:].lower()} named {name!r}")
    return i


def yaw_quat(yaw: float) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` of a rotation by ``yaw`` [rad] about world z."""
    return np.array([math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)])


class QBot:
    """Named access to one QBot 2e in a model.

    Args:
        model: ``mujoco.MjModel`` (or dm_control ``physics.model``).
        data: ``mujoco.MjData`` (or dm_control ``physics.data``).
        prefix: Name prefix of the robot's elements; ``None`` finds it (:func:`robot_prefix`).

    Raises:
        ParameterError: if an element the wrapper needs is missing (naming it).
    """

    def __init__(self, model: Any, data: Any, prefix: str | None = None) -> None:
        self.model: mujoco.MjModel = raw_mujoco(model)
        self.data: mujoco.MjData = raw_mujoco(data)
        m = self.model
        self.prefix = robot_prefix(m) if prefix is None else prefix
        obj = mujoco.mjtObj
        self.base_id = element_id(m, obj.mjOBJ_BODY, self.prefix + "base")
        root = element_id(m, obj.mjOBJ_JOINT, self.prefix + "root")
        self._qadr = int(m.jnt_qposadr[root])
        self._dadr = int(m.jnt_dofadr[root])
        wheels = [element_id(m, obj.mjOBJ_JOINT, self.prefix + n) for n in ("wheel_left", "wheel_right")]
        self._wheel_dof = np.array([m.jnt_dofadr[j] for j in wheels], dtype=np.int64)
        self._wheel_qpos = np.array([m.jnt_qposadr[j] for j in wheels], dtype=np.int64)
        root_body = int(m.body_rootid[self.base_id])
        self._robot_geom = np.asarray(m.body_rootid[m.geom_bodyid] == root_body)
        self._floor_geom = np.asarray(m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)
        # per geom: 1 robot, 2 floor, 0 anything else (plain lists: touching_obstacle runs every physics step)
        self._geom_kind: list[int] = [
            1 if r else 2 if f else 0
            for r, f in zip(self._robot_geom.tolist(), self._floor_geom.tolist(), strict=True)
        ]
        self._z0 = float(m.qpos0[self._qadr + 2])
        self._rot = np.empty(9)  # velocity()'s rotation matrix, filled in place

    # ------------------------------------------------------------------ state
    def pose(self) -> tuple[float, float, float]:
        """Planar pose ``(x [m], y [m], yaw [rad])`` of the body frame in the world, yaw in (-pi, pi]."""
        a = self._qadr  # plain floats: the same products as numpy's scalars
        x, y, _, w, qx, qy, qz = self.data.qpos[a : a + 7].tolist()
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        return x, y, yaw

    def velocity(self) -> tuple[float, float]:
        """Body-frame forward speed ``v`` [m/s] and yaw rate ``w`` [rad/s].

        From the free joint: its linear velocity is in the world frame (rotated into the body frame here),
        its angular velocity already in the body frame.
        """
        d, rot = self.data, self._rot
        mujoco.mju_quat2Mat(rot, d.qpos[self._qadr + 3 : self._qadr + 7])
        r00, _, _, r10, _, _, r20, _, _ = rot.tolist()
        vx, vy, vz, _, _, wz = d.qvel[self._dadr : self._dadr + 6].tolist()
        # (R^T v)[0] summed left to right in plain floats, each product and sum rounded once: the bits of
        # iaco_dwa.dots.dot (the same on every CPU), without its arrays
        return r00 * vx + r10 * vy + r20 * vz, wz

    def wheel_speeds(self) -> tuple[float, float]:
        """Wheel speeds ``(left, right)`` [rad/s]; positive drives the robot forward."""
        w = self.data.qvel[self._wheel_dof]
        return float(w[0]), float(w[1])

    def wheel_angles(self) -> tuple[float, float]:
        """Wheel angles ``(left, right)`` [rad] (the encoders), from the joint positions."""
        a = self.data.qpos[self._wheel_qpos]
        return float(a[0]), float(a[1])

    def touching_obstacle(self) -> bool:
        """True if any robot geom is in contact with a geom that is neither the robot's nor a floor plane.

        Plain Python over the few contacts of a step (about 2 us with three wheel and caster contacts, against
        11 us for the same test in numpy): it runs after every physics step.
        """
        if self.data.ncon == 0:
            return False
        kind = self._geom_kind
        for a, b in self.data.contact.geom.tolist():
            ka, kb = kind[a], kind[b]
            if (ka == 1 and kb == 0) or (kb == 1 and ka == 0):
                return True
        return False

    # ------------------------------------------------------------------ reset
    def set_pose(self, x: float, y: float, yaw: float) -> None:
        """Place the robot at rest at ``(x, y)`` [m] with heading ``yaw`` [rad] and recompute kinematics.

        The height is the model's resting height; the robot's velocities and wheel speeds are zeroed.
        """
        for what, value in (("x", x), ("y", y), ("yaw", yaw)):
            if not math.isfinite(value):
                raise ParameterError(f"set_pose: {what} must be finite, got {value!r}")
        d = self.data
        d.qpos[self._qadr : self._qadr + 3] = (x, y, self._z0)
        d.qpos[self._qadr + 3 : self._qadr + 7] = yaw_quat(yaw)
        d.qvel[self._dadr : self._dadr + 6] = 0.0
        d.qvel[self._wheel_dof] = 0.0
        mujoco.mj_forward(self.model, d)
