"""Matrices, made once in numpy and shared by both backends (docs/contract.md §4).

All matrices are (4, 4) float64 acting on column vectors: ``p' = M @ p``.
World and camera are right-handed, the camera looks down -z with y up (OpenGL).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np


class Lens(Protocol):
    """What a projection is made from (a :class:`rasterlab.scene.Camera` is one): the eye
    and target (world), and the vertical ``fov`` in degrees or, with ``fov`` None, the
    intrinsics fx, fy, cx, cy and skew in pixels; near and far."""

    eye: Sequence[float]
    target: Sequence[float]
    fov: float | None
    fx: float | None
    fy: float | None
    cx: float | None
    cy: float | None
    skew: float
    near: float
    far: float


class Placement(Protocol):
    """What a model matrix is made from (a :class:`rasterlab.scene.SceneObject` is one):
    translate, rotate (degrees about x, y, z), scale (per axis) and an optional
    quaternion [w, x, y, z] that replaces rotate."""

    translate: Sequence[float]
    rotate: Sequence[float]
    scale: Sequence[float]
    quaternion: Sequence[float] | None


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if n == 0.0 or not math.isfinite(n):
        raise ValueError(f"cannot normalise {v!r}")
    return v / n


def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float]) -> np.ndarray:
    """The view matrix (gluLookAt): world -> camera, camera at the origin looking down -z.

    Raises ValueError when eye == target or up is parallel to the viewing direction
    (the scene loader turns both into user errors first).
    """
    e = np.asarray(eye, dtype=np.float64)
    f = _unit(np.asarray(target, dtype=np.float64) - e)
    s = _unit(np.cross(f, np.asarray(up, dtype=np.float64)))
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ e
    return m


def perspective(fov_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """The OpenGL perspective matrix (gluPerspective); ``fov_deg`` is the vertical fov."""
    f = 1.0 / math.tan(math.radians(fov_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def perspective_from_intrinsics(
    fx: float, fy: float, cx: float, cy: float, width: int, height: int, near: float,
    far: float, skew: float = 0.0,
) -> np.ndarray:
    """The projection of a pinhole with intrinsics in pixels (the lectures' ax, ay, u0, v0).

    A camera-space point (x, y, z), z < 0, lands at column ``cx + (fx * x - skew * y) / -z``
    and row ``cy - fy * y / -z`` counted from the top-left corner (y is up in camera space,
    rows go down; ``skew`` is OpenCV's K[0, 1], whose y points down). Depth is mapped
    exactly as by :func:`perspective`. (docs/cameras.md derives it.)
    """
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 * fx / width
    m[0, 1] = -2.0 * skew / width
    m[0, 2] = 1.0 - 2.0 * cx / width
    m[1, 1] = 2.0 * fy / height
    m[1, 2] = 2.0 * cy / height - 1.0
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def projection(camera: Lens, width: int, height: int) -> np.ndarray:
    """The projection matrix of a scene camera (fov or intrinsics)."""
    if camera.fov is not None:
        return perspective(camera.fov, width / height, camera.near, camera.far)
    return perspective_from_intrinsics(
        camera.fx, camera.fy, camera.cx, camera.cy, width, height, camera.near, camera.far,
        camera.skew,
    )


def translation(t: Sequence[float]) -> np.ndarray:
    """T: translate by (tx, ty, tz)."""
    m = np.eye(4)
    m[:3, 3] = t
    return m


def scaling(s: Sequence[float]) -> np.ndarray:
    """S: scale by (sx, sy, sz)."""
    return np.diag([s[0], s[1], s[2], 1.0])


def rotation_x(deg: float) -> np.ndarray:
    """Rx: counter-clockwise by ``deg`` about +x, seen from +x looking at the origin."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def rotation_y(deg: float) -> np.ndarray:
    """Ry: counter-clockwise by ``deg`` about +y."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def rotation_z(deg: float) -> np.ndarray:
    """Rz: counter-clockwise by ``deg`` about +z."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=np.float64)


def quaternion_rotation(q: Sequence[float]) -> np.ndarray:
    """The rotation of a quaternion [w, x, y, z] (normalised here)."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), 0],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), 0],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), 0],
            [0, 0, 0, 1],
        ]
    )


def model_matrix(obj: Placement) -> np.ndarray:
    """M = T · Rz · Ry · Rx · S, or T · R(quaternion) · S when a quaternion is given."""
    if obj.quaternion is not None:
        r = quaternion_rotation(obj.quaternion)
    else:
        rx, ry, rz = obj.rotate
        r = rotation_z(rz) @ rotation_y(ry) @ rotation_x(rx)
    return translation(obj.translate) @ r @ scaling(obj.scale)


def normal_matrix(model: np.ndarray) -> np.ndarray:
    """(3, 3) inverse-transpose of the model matrix's linear part: transforms normals."""
    return np.linalg.inv(model[:3, :3]).T


def view_direction(camera: Lens) -> np.ndarray:
    """(3,) unit vector from eye to target: the headlight's direction."""
    return _unit(np.asarray(camera.target, dtype=np.float64) - np.asarray(camera.eye))


def linearize_depth(window_z: np.ndarray, proj: np.ndarray, drawn: np.ndarray) -> np.ndarray:
    """Window depth in [0, 1] -> distance along the view axis (-z_eye), 0 where not drawn.

    window_z: (H, W) float32; proj: the (4, 4) projection; drawn: (H, W) bool.
    Returns (H, W) float32.
    """
    a, b = float(proj[2, 2]), float(proj[2, 3])
    z = np.asarray(window_z, np.float32).astype(np.float64)
    drawn = np.asarray(drawn, bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        distance = b / (2.0 * z - 1.0 + a)
    return np.where(drawn, distance, 0.0).astype(np.float32)
