"""The paper's mapping steps (section 5, steps 1-2): range scans -> occupancy image -> planning grid.

Step 1 in the paper scans the room with the QBot's Kinect; step 2 turns the picture into a grid map "through
image processing technology". Here the robot's range ring provides the hit points (world frame); they are
drawn into a fine occupancy image, the image is cleaned and thickened with OpenCV (morphological closing
bridges the gaps between neighbouring beams, an optional dilation inflates), and it is resampled to the
planning resolution (a cell is occupied when any obstacle pixel falls in it).

What a scan cannot see (the far side of a carton) stays free: the visible faces are enough for a planner,
which cannot pass through them anyway.
"""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa.errors import ParameterError
from iaco_dwa.grid import GridMap

__all__ = ["grid_from_points"]


def grid_from_points(
    points: np.ndarray,
    like: GridMap,
    *,
    image_resolution: float = 0.02,
    close_radius: float = 0.06,
    inflate_radius: float = 0.0,
    name: str = "scanned",
) -> GridMap:
    """Build a planning grid placed like ``like`` from obstacle points.

    Args:
        points: ``(N, 2)`` world hit points [m] (from one or more scans).
        like: The grid whose resolution, origin and shape the result takes (its occupancy is ignored).
        image_resolution: Pixel size [m] of the intermediate occupancy image.
        close_radius: Radius [m] of the morphological closing that joins neighbouring hits.
        inflate_radius: Extra dilation [m] of the image (0: leave inflation to the planner).
        name: Name of the resulting grid.

    Returns:
        A :class:`GridMap` with ``like``'s placement.
    """
    if not (math.isfinite(image_resolution) and 0 < image_resolution <= like.resolution):
        raise ParameterError(
            f"image_resolution must be in (0, {like.resolution:g}] m (the grid's), got {image_resolution!r}"
        )
    for label, v in (("close_radius", close_radius), ("inflate_radius", inflate_radius)):
        if not (math.isfinite(v) and v >= 0):
            raise ParameterError(f"{label} must be >= 0 m, got {v!r}")
    import cv2  # here: only a scenario with ``mapping`` needs OpenCV (~0.05 s to import)

    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.isfinite(pts).all(axis=1)]
    k = max(1, round(like.resolution / image_resolution))  # pixels per cell side
    px = like.resolution / k
    h, w = like.height * k, like.width * k
    img: np.ndarray = np.zeros((h, w), dtype=np.uint8)
    if pts.size:
        col = np.floor((pts[:, 0] - like.origin[0]) / px).astype(np.int64)
        row = h - 1 - np.floor((pts[:, 1] - like.origin[1]) / px).astype(np.int64)
        ok = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        img[row[ok], col[ok]] = 255
    r_close = round(close_radius / px)
    if r_close > 0:
        kern = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r_close + 1, 2 * r_close + 1))
        img = cv2.morphologyEx(img, cv2.MORPH_CLOSE, kern)
    r_infl = round(inflate_radius / px)
    if r_infl > 0:
        kern = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r_infl + 1, 2 * r_infl + 1))
        img = cv2.dilate(img, kern)
    # resample: a cell is occupied if any pixel in it is (max-pool over k x k blocks)
    occ = img.reshape(like.height, k, like.width, k).max(axis=(1, 3)) > 127
    return like.with_occupancy(occ, name=name)
