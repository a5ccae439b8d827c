"""The OpenCV camera (docs/cameras.md, docs/contract.md §11): intrinsics K and the
world-to-camera matrix [R | t], turned into the project's look-at camera with pixel
intrinsics, so that both backends draw it through the usual view and projection matrices
(rasterlab/transform.py) and need no change.

OpenCV's camera frame: x right, y down, z forward; a camera point (X, Y, Z) projects to
u = (fx X + s Y) / Z + cx, v = fy Y / Z + cy, and integer (u, v) is the CENTER of pixel
(column u, row v from the top). rasterlab's (OpenGL's) camera frame is x right, y up,
z backward, and pixel (i, j) has its center at (i + 1/2, j + 1/2): so

    eye = -Rᵀ t,  target = eye + Rᵀ (0, 0, 1),  up = -Rᵀ (0, 1, 0),
    fx, fy, skew = K[0, 0], K[1, 1], K[0, 1],  cx = K[0, 2] + 1/2,  cy = K[1, 2] + 1/2,

and back. Skew is supported (a sheared pixel grid; the projection matrix's [0, 1]).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rasterlab.errors import RasterlabError
from rasterlab.limits import MAX_PIXELS, MAX_SIDE

#: How far R Rᵀ of world_to_camera may be from the identity (a calibration's rounding).
ROTATION_TOLERANCE = 1e-6

#: OpenCV's camera axes in rasterlab's (OpenGL's): y and z flip.
CV_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def _matrix(value: Any, name: str, shapes: tuple[tuple[int, int], ...]) -> np.ndarray:
    """``value`` as a float64 matrix of one of ``shapes``, all finite, or a RasterlabError
    naming ``name``."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as e:
        raise RasterlabError(f"{name}: not a matrix ({e})") from None
    if a.shape not in shapes:
        want = " or ".join(f"({r}, {c})" for r, c in shapes)
        raise RasterlabError(f"{name} must have shape {want}, got {a.shape}")
    if a.dtype.kind not in "iuf":
        raise RasterlabError(f"{name} must hold real numbers, got dtype {a.dtype}")
    a = a.astype(np.float64)
    if not np.all(np.isfinite(a)):
        raise RasterlabError(f"{name} must hold finite numbers, got {a.tolist()}")
    return a


def check_intrinsics(K: Any, name: str = "K") -> np.ndarray:
    """K (3, 3) checked: [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0 -> float64.
    A degenerate K (fx or fy not positive, a bottom row other than [0, 0, 1], K[1, 0]
    not 0) is a RasterlabError naming ``name``."""
    k = _matrix(K, name, ((3, 3),))
    if k[1, 0] != 0.0 or tuple(k[2]) != (0.0, 0.0, 1.0):
        raise RasterlabError(f"{name} must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]], got "
                             f"{k.tolist()}")
    if not (k[0, 0] > 0.0 and k[1, 1] > 0.0):
        raise RasterlabError(f"{name} is degenerate: fx = K[0, 0] and fy = K[1, 1] must be "
                             f"greater than 0, got {k[0, 0]:g} and {k[1, 1]:g}")
    return k


def check_world_to_camera(world_to_camera: Any, name: str = "world_to_camera") -> np.ndarray:
    """[R | t] checked: (4, 4) with the bottom row [0, 0, 0, 1], or (3, 4); R a rotation
    (R Rᵀ = I within ROTATION_TOLERANCE, det R = +1; no scale, no mirror) -> (4, 4)
    float64."""
    m = _matrix(world_to_camera, name, ((4, 4), (3, 4)))
    if m.shape == (4, 4) and tuple(m[3]) != (0.0, 0.0, 0.0, 1.0):
        raise RasterlabError(f"{name}: the bottom row must be [0, 0, 0, 1], got "
                             f"{m[3].tolist()}")
    r = m[:3, :3]
    off = float(np.abs(r @ r.T - np.eye(3)).max())
    det = float(np.linalg.det(r))
    if not off <= ROTATION_TOLERANCE or det < 0.0:
        raise RasterlabError(f"{name}: its 3x3 part R must be a rotation (R Rᵀ = I, det R = "
                             f"+1; no scale or mirror), got R Rᵀ off by {off:.3g} and det "
                             f"{det:.6g}")
    out = np.eye(4)
    out[:3] = m[:3]
    return out


def _check_image(width: Any, height: Any) -> tuple[int, int]:
    for name, v in (("width", width), ("height", height)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool):
            raise RasterlabError(f"{name} must be an integer, got {v!r}")
    w, h = int(width), int(height)
    if not (1 <= w <= MAX_SIDE and 1 <= h <= MAX_SIDE and w * h <= MAX_PIXELS):
        raise RasterlabError(f"width x height is {w}x{h}: 1 to {MAX_SIDE} pixels per side "
                             f"and at most {MAX_PIXELS} in all")
    return w, h


def _check_planes(near: Any, far: Any) -> tuple[float, float]:
    for name, v in (("near", near), ("far", far)):
        if not isinstance(v, (int, float, np.integer, np.floating)) or isinstance(v, bool) \
                or not math.isfinite(float(v)):
            raise RasterlabError(f"{name} must be a finite number, got {v!r}")
    n, f = float(near), float(far)
    if not n > 0.0:
        raise RasterlabError(f"near must be greater than 0, got {n:g}")
    if not f > n:
        raise RasterlabError(f"far ({f:g}) must be greater than near ({n:g})")
    return n, f


def opencv_camera_fields(K: Any, world_to_camera: Any, width: Any, height: Any,
                         near: Any = 0.01, far: Any = 100.0) -> dict[str, Any]:
    """The :class:`~rasterlab.scene.Camera` fields of an OpenCV camera (the formulas of
    this module's docstring): K (3, 3), world_to_camera (4, 4) or (3, 4), the image size
    in pixels, near and far along the view axis (camera Z). Every argument is checked; a
    bad one is a RasterlabError naming it."""
    k = check_intrinsics(K)
    m = check_world_to_camera(world_to_camera)
    w, h = _check_image(width, height)
    n, f = _check_planes(near, far)
    r, t = m[:3, :3], m[:3, 3]
    eye = -r.T @ t
    forward = r[2]  # Rᵀ (0, 0, 1): the camera's z axis in world space
    up = -r[1]  # Rᵀ (0, -1, 0): OpenCV's y points down
    return {  # + 0.0: no negative zeros in the camera's fields
        "eye": tuple(float(x) + 0.0 for x in eye),
        "target": tuple(float(x) + 0.0 for x in eye + forward),
        "up": tuple(float(x) + 0.0 for x in up),
        "fov": None,
        "fx": float(k[0, 0]), "fy": float(k[1, 1]),
        "cx": float(k[0, 2]) + 0.5, "cy": float(k[1, 2]) + 0.5,
        "skew": float(k[0, 1]),
        "near": n, "far": f,
        "size": (w, h),
    }


def opencv_view(view: np.ndarray) -> np.ndarray:
    """rasterlab's view matrix (world -> OpenGL camera, (4, 4)) as OpenCV's
    world_to_camera [R | t] (4, 4): the y and z rows negated."""
    return CV_TO_GL @ np.asarray(view, np.float64)


def to_opencv(camera: Any, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """The OpenCV (K, world_to_camera) of a rasterlab camera with pixel intrinsics or a
    vertical fov (a :class:`~rasterlab.scene.Camera`), for an image of width x height:
    K (3, 3) and world_to_camera (4, 4), float64."""
    from rasterlab.transform import look_at

    if camera.fov is not None:
        fy = height / 2.0 / math.tan(math.radians(camera.fov) / 2.0)
        fx, cx, cy, skew = fy, width / 2.0, height / 2.0, 0.0
    else:
        fx, fy, cx, cy = camera.fx, camera.fy, camera.cx, camera.cy
        skew = camera.skew
    k = np.array([[fx, skew, cx - 0.5], [0.0, fy, cy - 0.5], [0.0, 0.0, 1.0]])
    return k, opencv_view(look_at(camera.eye, camera.target, camera.up))
