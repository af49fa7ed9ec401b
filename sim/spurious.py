"""Spurious range returns (fault ``range_spurious``): rays that report a phantom obstacle short of the truth.

A depth sensor's speckle, dust or a reflection gives a return where nothing stands; unlike Gaussian range
noise it lies anywhere along the ray, unlike dropout it adds a hit. Each ray of a scan independently becomes
spurious with probability ``p``: its range is drawn uniformly from the sensor's minimum range up to the true
range (up to the maximum range where the ray hit nothing). Used by :meth:`sim.faults.FaultSchedule.filter_scan`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sim.sensors import Scan

__all__ = ["add_spurious"]


def add_spurious(scan: Scan, p: float, min_range: float, max_range: float, rng: np.random.Generator) -> Scan:
    """``scan`` with each ray a phantom return with probability ``p`` [-] (ranges in [m])."""
    angles = np.asarray(scan.angles)
    n = len(angles)
    fake = rng.random(n) < p
    if not fake.any():
        return scan
    valid0 = np.asarray(scan.valid)
    top = np.where(valid0, np.asarray(scan.ranges), max_range)
    r = min_range + rng.random(n) * np.maximum(top - min_range, 0.0)
    ranges = np.where(fake, r, np.asarray(scan.ranges))
    valid = valid0 | fake
    # points_world in ray order: a phantom's point on its ray, every other hit's as the sensor gave it
    pts = np.zeros((n, 2))
    pts[valid0] = np.asarray(scan.points_world)
    ray = scan.yaw + angles[fake]
    pts[fake, 0] = scan.origin[0] + r[fake] * np.cos(ray)
    pts[fake, 1] = scan.origin[1] + r[fake] * np.sin(ray)
    pts = pts[valid]
    for arr in (valid, ranges, pts):
        arr.setflags(write=False)
    return replace(scan, valid=valid, ranges=ranges, points_world=pts)
