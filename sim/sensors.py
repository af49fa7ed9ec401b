"""Range sensing: the planar ring of rays that stands in for the QBot 2e's Kinect.

The paper's robot senses obstacles with a Kinect (0.5-6 m, section 5). Here a ring of rays is cast from the
site ``scan_origin`` (the Kinect's height, on the robot's vertical axis), horizontally in the body frame.
Two ways give the same numbers:

* ``method="multiray"`` (the default): one ``mujoco.mj_multiRay`` call when a scan is asked for, i.e. at
  control rate: about 0.05 ms per scan of 72 rays in the carton room, Python included.
* ``method="sensors"``: read the rangefinder ring of ``models/qbot2e.xml``. MuJoCo computes those at every
  physics step (72 of them add 8-16 us to an 11 us step in the carton room, 27-57 us in a BARN world,
  i.e. 0.5-2.9 ms per 10 Hz control tick) and they describe the state before the last integration step.

``experiments/bench/bench_sim.py`` measures both; ``multiray`` is far cheaper at 500 Hz physics and 10 Hz
control, which is why generated scenes leave the rangefinder ring out unless asked for.

Readings closer than ``min_range`` or at/over ``max_range`` are "no hit", as a Kinect gives none there.
Gaussian noise and dropouts come from a ``numpy.random.Generator``: same seed, same scans.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Literal

import mujoco
import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA, scan_hits
from iaco_dwa.dots import matvec_rows
from iaco_dwa.errors import ParameterError
from iaco_dwa.limits import WHY_DISTANCE, check_limits, limited
from sim.robot import element_id, raw_mujoco, robot_prefix

__all__ = ["RangeRingParams", "RangeScanner", "Scan", "ring_angles"]

_RING_NAME = re.compile(r"range(\d+)")
#: Why a ring has at most 4096 rays: 0.09 deg apart, finer than planar lidars (0.25 deg and coarser) and than
#: the Kinect's 640 columns over 58.5 deg; every ray is cast at control rate and logged each tick.
WHY_RAYS = "0.09 deg apart, finer than any planar lidar; every ray is cast and logged each tick"


@dataclass(frozen=True)
class RangeRingParams:
    """A planar ring of range rays.

    The Kinect's own horizontal field of view is 58.5 deg (``fov=math.radians(58.5)``); the default is a full
    circle, so that the local planner also sees what is beside and behind the robot while it turns (the
    paper's robot scans its surroundings first, section 5 step 1). The ring of ``models/qbot2e.xml`` matches the
    defaults (72 rays every 5 deg from -180 deg).

    Attributes:
        count: Number of rays.
        fov: Angular field of view [rad], centred on the body's x axis; ``2 pi`` for a full ring.
        min_range: Readings below this are no hit [m] (Kinect: 0.5 m).
        max_range: Readings at or beyond this are no hit [m] (Kinect: 6 m).
        noise_std: Standard deviation of additive Gaussian range noise [m].
        dropout: Probability that a ray returns nothing [-].
    """

    count: int = limited(72, 1, 4096, "-", WHY_RAYS)  # [-]
    fov: float = limited(
        2.0 * math.pi, 0, 2.0 * math.pi + 1e-12, "rad", "at most a full circle", open_lo=True
    )
    min_range: float = limited(0.5, 0, 100, "m", WHY_DISTANCE)  # [m]
    max_range: float = limited(6.0, 0, 100, "m", WHY_DISTANCE, open_lo=True)  # [m]
    noise_std: float = limited(0.0, 0, 10, "m", "noise of 10 m hides every indoor obstacle")  # [m]
    dropout: float = limited(0.0, 0, 1, "-", "a probability; 1 would be a blind sensor", open_hi=True)  # [-]

    def __post_init__(self) -> None:
        if not isinstance(self.count, int) or isinstance(self.count, bool) or self.count < 1:
            raise ParameterError(f"RangeRingParams.count must be a whole number >= 1, got {self.count!r}")
        if not math.isfinite(self.fov) or not 0.0 < self.fov <= 2.0 * math.pi + 1e-12:
            raise ParameterError(f"RangeRingParams.fov must lie in (0, 2 pi] rad, got {self.fov!r}")
        if not math.isfinite(self.min_range) or self.min_range < 0.0:
            raise ParameterError(f"RangeRingParams.min_range must be >= 0 m, got {self.min_range!r}")
        if not math.isfinite(self.max_range) or self.max_range <= self.min_range:
            raise ParameterError(
                f"RangeRingParams.max_range ({self.max_range!r} m) must be finite and above min_range ({self.min_range} m)"
            )
        if not math.isfinite(self.noise_std) or self.noise_std < 0.0:
            raise ParameterError(f"RangeRingParams.noise_std must be >= 0 m, got {self.noise_std!r}")
        if not math.isfinite(self.dropout) or not 0.0 <= self.dropout < 1.0:
            raise ParameterError(f"RangeRingParams.dropout must lie in [0, 1), got {self.dropout!r}")
        check_limits(self)

    @property
    def full_circle(self) -> bool:
        """True if the rays go all the way round."""
        return self.fov >= 2.0 * math.pi - 1e-9


def ring_angles(params: RangeRingParams) -> np.ndarray:
    """Ray angles in the body frame [rad], ``(count,)``, counter-clockwise from the body's x axis.

    A full ring starts at -pi with steps of ``2 pi / count`` (no ray twice); a partial one spans
    ``[-fov/2, fov/2]`` end to end (a single ray points straight ahead).
    """
    n = params.count
    if params.full_circle:
        return -math.pi + np.arange(n) * (2.0 * math.pi / n)
    if n == 1:
        return np.zeros(1)
    return np.linspace(-params.fov / 2.0, params.fov / 2.0, n)


@dataclass(frozen=True, eq=False)
class Scan:
    """One range scan.

    Attributes:
        time: Simulation time of the scan [s].
        origin: World ``(x, y)`` of the ray origin [m].
        yaw: Robot heading at the scan [rad].
        angles: ``(N,)`` ray angles in the body frame [rad].
        ranges: ``(N,)`` distances from the origin [m], noise included; ``inf`` where not valid.
        valid: ``(N,)`` bool, True where the ray hit something within ``[min_range, max_range)`` and did not drop out.
        points_world: ``(K, 2)`` world ``(x, y)`` of the valid hits [m], K = ``valid.sum()``, in ray order.
    """

    time: float
    origin: tuple[float, float]
    yaw: float
    angles: np.ndarray
    ranges: np.ndarray
    valid: np.ndarray
    points_world: np.ndarray


class RangeScanner:
    """Casts the range ring of one robot and returns :class:`Scan` values.

    Args:
        model: ``mujoco.MjModel`` (or dm_control ``physics.model``).
        data: ``mujoco.MjData`` (or dm_control ``physics.data``).
        params: The ring.
        prefix: Name prefix of the robot; ``None`` finds it.
        method: ``"multiray"`` (cast now with ``mj_multiRay``) or ``"sensors"`` (read the rangefinder ring,
            whose count, angles and cutoff must match ``params``).
        seed: Seed or Generator for noise and dropout.

    Raises:
        ParameterError: unknown method, missing sites, or a rangefinder ring that does not match ``params``.
    """

    def __init__(
        self,
        model: Any,
        data: Any,
        params: RangeRingParams | None = None,
        *,
        prefix: str | None = None,
        method: Literal["multiray", "sensors"] = "multiray",
        seed: int | np.random.Generator | None = None,
    ) -> None:
        self.model: mujoco.MjModel = raw_mujoco(model)
        self.data: mujoco.MjData = raw_mujoco(data)
        self.params = RangeRingParams() if params is None else params
        self.prefix = robot_prefix(self.model) if prefix is None else prefix
        if method not in ("multiray", "sensors"):
            raise ParameterError(f"RangeScanner: method must be 'multiray' or 'sensors', got {method!r}")
        self.method = method
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        m = self.model
        self.base_id = element_id(m, mujoco.mjtObj.mjOBJ_BODY, self.prefix + "base")
        self.origin_site = element_id(m, mujoco.mjtObj.mjOBJ_SITE, self.prefix + "scan_origin")
        self.angles = ring_angles(self.params)
        self._dirs_body = np.stack(
            [np.cos(self.angles), np.sin(self.angles), np.zeros_like(self.angles)], axis=1
        )
        n = self.params.count
        self._geomid = np.zeros(n, dtype=np.int32)
        self._dist = np.zeros(n)
        if method == "sensors":
            self._sensor_adr, self._sensor_site = self._find_ring()

    def _find_ring(self) -> tuple[np.ndarray, np.ndarray]:
        m = self.model
        found: list[tuple[int, int, int, int]] = []
        for s in range(m.nsensor):
            if m.sensor_type[s] != mujoco.mjtSensor.mjSENS_RANGEFINDER:
                continue
            name = m.sensor(s).name
            if not name.startswith(self.prefix):
                continue
            match = _RING_NAME.fullmatch(name[len(self.prefix) :])
            if match:
                found.append((int(match.group(1)), int(m.sensor_adr[s]), int(m.sensor_objid[s]), s))
        if not found:
            raise ParameterError(
                "RangeScanner(method='sensors'): the model has no rangefinder ring "
                "(generated scenes need build_scene(..., rangefinders=True))"
            )
        found.sort()
        if len(found) != self.params.count:
            raise ParameterError(
                f"RangeScanner: the model's ring has {len(found)} rangefinders, params.count is {self.params.count}"
            )
        sites = np.array([f[2] for f in found], dtype=np.int64)
        # Ray directions in the body frame: each site's +z axis.
        z_axis = np.empty((len(found), 3))
        for k, sid in enumerate(sites.tolist()):
            mat = np.empty(9)
            mujoco.mju_quat2Mat(mat, m.site_quat[sid])
            z_axis[k] = mat.reshape(3, 3)[:, 2]
        angles = np.arctan2(z_axis[:, 1], z_axis[:, 0])
        diff = np.angle(np.exp(1j * (angles - self.angles)))
        if np.max(np.abs(diff)) > 1e-6:
            raise ParameterError(
                "RangeScanner: the model's rangefinder angles do not match params (count, fov)"
            )
        cutoff = float(np.min(m.sensor_cutoff[[f[3] for f in found]]))
        if 0.0 < cutoff < self.params.max_range:
            raise ParameterError(
                f"RangeScanner: the rangefinders' cutoff ({cutoff:g} m) is below params.max_range ({self.params.max_range:g} m)"
            )
        return np.array([f[1] for f in found], dtype=np.int64), sites

    def raw_ranges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Noise-free ranges now: ``(dist, origin, dirs_world)``; ``dist`` is -1 where nothing is hit.

        Returns:
            ``(N,)`` distances [m], ``(3,)`` world origin [m], ``(N, 3)`` unit world ray directions.
        """
        d = self.data
        rot = d.xmat[self.base_id].reshape(3, 3)
        dirs = matvec_rows(self._dirs_body, rot.T)  # as on every CPU (iaco_dwa.dots)
        origin = d.site_xpos[self.origin_site].copy()
        if self.method == "multiray":
            mujoco.mj_multiRay(
                self.model,
                d,
                origin,
                dirs.ravel(),
                None,
                1,
                self.base_id,
                self._geomid,
                self._dist,
                None,
                self.params.count,
                self.params.max_range,
            )
            dist = self._dist.copy()
        else:
            dist = np.asarray(d.sensordata[self._sensor_adr], dtype=float).copy()
        return dist, origin, dirs

    def scan(self) -> Scan:
        """Cast the ring now (or read the sensors) and apply range limits, noise and dropout."""
        p = self.params
        dist, origin, dirs = self.raw_ranges()
        draw, u = self.rng.standard_normal(p.count), self.rng.random(p.count)
        if (
            HAVE_NUMBA and dist.shape == (p.count,) and dirs.flags.c_contiguous
        ):  # one compiled loop, same numbers
            ranges, valid, pts = np.empty(p.count), np.empty(p.count, dtype=bool), np.empty((p.count, 2))
            k = scan_hits(dist, draw, float(p.noise_std), u, float(p.dropout), float(p.min_range),
                          float(p.max_range), float(origin[0]), float(origin[1]), dirs, ranges, valid, pts)  # fmt: skip
            pts = pts[:k]
        else:
            noise = draw * p.noise_std
            keep = u >= p.dropout
            hit = (dist >= p.min_range) & (dist < p.max_range)
            ranges = np.maximum(dist + noise, 0.0)
            valid = hit & keep
            ranges = np.where(valid, ranges, np.inf)
            pts = origin[None, :2] + ranges[valid, None] * dirs[valid, :2]
        rot = self.data.xmat[self.base_id]
        yaw = math.atan2(rot[3], rot[0])
        for arr in (ranges, valid, pts):
            arr.setflags(write=False)
        angles = self.angles.copy()
        angles.setflags(write=False)
        return Scan(
            time=float(self.data.time),
            origin=(float(origin[0]), float(origin[1])),
            yaw=yaw,
            angles=angles,
            ranges=ranges,
            valid=valid,
            points_world=pts,
        )
