"""The default camera of a bare OBJ: it frames the model's bounding sphere from +z."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rasterlab.scene.model import Camera, Vec3

DEFAULT_FOV = 45.0  # vertical, degrees
FRAME_MARGIN = 1.1  # distance factor beyond the tight fit of the bounding sphere
DEPTH_MARGIN = 1.2  # near / far planes at d -/+ DEPTH_MARGIN * r
NEAR_MIN_FRACTION = 0.01  # near is at least this fraction of d


def _frame(center: Vec3, radius: float, width: int, height: int) -> Camera:
    half_v = math.radians(DEFAULT_FOV) / 2.0
    half_h = math.atan(math.tan(half_v) * width / height)
    half = min(half_v, half_h)
    d = radius / math.sin(half) * FRAME_MARGIN
    near = max(d - DEPTH_MARGIN * radius, NEAR_MIN_FRACTION * d)
    far = d + DEPTH_MARGIN * radius
    cx, cy, cz = center
    return Camera(
        eye=(cx, cy, cz + d),
        target=(cx, cy, cz),
        up=(0.0, 1.0, 0.0),
        fov=DEFAULT_FOV,
        near=near,
        far=far,
    )


def default_camera(positions: Any, width: int = 800, height: int = 600) -> Camera:
    """The camera of a bare-OBJ scene: it frames the bounding sphere of ``positions`` from +z.

    positions: (P, 3) array-like of float, P >= 1; width, height: the image size in pixels.

    - center c = the bounding-box center (midpoint of the per-axis min and max),
      radius r = the largest distance of a position from c (1.0 if every position is c);
    - fov = 45 degrees vertical; the half-angle used for the fit is the smaller of the
      vertical one (22.5 degrees) and the horizontal one, atan(tan(22.5 deg) * width / height);
    - target = c, eye = c + (0, 0, d) with d = 1.1 * r / sin(half-angle), up = (0, 1, 0);
    - near = max(d - 1.2 r, 0.01 d), far = d + 1.2 r (the sphere lies between them).
    """
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    if len(pos) == 0:
        raise ValueError("default_camera needs at least one position")
    c = (pos.min(axis=0) + pos.max(axis=0)) / 2.0
    r = float(np.sqrt(((pos - c) ** 2).sum(axis=1)).max())
    if not (r > 0.0 and math.isfinite(r)):
        r = 1.0
    center = (float(c[0]), float(c[1]), float(c[2]))
    return _frame(center, r, width, height)
