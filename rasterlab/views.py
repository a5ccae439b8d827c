"""Many views of one scene (docs/contract.md §11): the camera-dependent part of a
:class:`~rasterlab.prepare.Prepared`, and the orbit of a turntable.

A scene is prepared once (meshes read, corners de-indexed, normals and tangents made, the
shadow maps' fit); :func:`view_prepared` then swaps in another camera: the view and
projection matrices, the eye, the image size and the light rows (a headlight, a
directional light without a direction, travels along each view's own axis; a shadowing
headlight gets its shadow matrix again). Every geometry array is shared, so a backend
that keeps its uploads by array (gpu_ref) uploads the geometry once.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from rasterlab.errors import RasterlabError
from rasterlab.prepare import Prepared, light_rows, shadow_view_proj
from rasterlab.scene import Camera, Scene
from rasterlab.transform import look_at, projection, view_direction


def view_size(scene: Scene, camera: Camera) -> tuple[int, int]:
    """(width, height) of ``camera``'s view: its ``size`` (an OpenCV camera's), else the
    scene's image size."""
    if camera.size is not None:
        return int(camera.size[0]), int(camera.size[1])
    return int(scene.image.width), int(scene.image.height)


def view_prepared(prep: Prepared, scene: Scene, camera: Camera) -> Prepared:
    """``prep`` (prepared from ``scene``) seen through ``camera`` (checked by
    :func:`check_cameras`): the same arrays but for the matrices, the eye, the image size
    and the light rows, exactly those :func:`~rasterlab.prepare.prepare_scene` would make
    for the scene with this camera. The shadow matrices are kept unless a shadowing
    light's direction changed (a headlight)."""
    w, h = view_size(scene, camera)
    view = look_at(camera.eye, camera.target, camera.up)
    proj = projection(camera, w, h)
    lights = light_rows(scene.lights, view_direction(camera))
    shadow = prep.shadow_view_proj
    if shadow is not None and len(shadow) and not np.array_equal(lights, prep.lights):
        shadow = shadow_view_proj(prep.world, lights)
    return dataclasses.replace(
        prep, width=w, height=h, view=view, proj=proj,
        view_proj=(proj @ view).astype(np.float32), lights=lights,
        eye=np.asarray(camera.eye, np.float64), shadow_view_proj=shadow)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """v (3,) rotated by ``angle`` radians about the unit ``axis`` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * float(axis @ v) * (1.0 - c)


def turntable(camera: Camera, frames: int,
              center: Sequence[float] | None = None) -> tuple[Camera, ...]:
    """``frames`` cameras orbiting ``center`` (default: ``camera``'s target) about the
    camera's up axis through it, one full turn in equal steps, the first being ``camera``
    itself: eye and target turn together, so each view looks at the orbited point as the
    first one does; the up vector, the lens and the size stay. Seen from above (up toward
    the viewer) the camera moves counter-clockwise (a positive angle about up). An OpenCV
    camera's target is one unit in front of it: give it the point to orbit."""
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1:
        raise RasterlabError(f"turntable: the number of frames must be an integer >= 1, "
                             f"got {frames!r}")
    pivot = np.asarray(camera.target if center is None else center, np.float64)
    if pivot.shape != (3,) or not np.all(np.isfinite(pivot)):
        raise RasterlabError(f"turntable: center must be three finite numbers, got {center!r}")
    up = np.asarray(camera.up, np.float64)
    axis = up / np.linalg.norm(up)
    eye = np.asarray(camera.eye, np.float64) - pivot
    target = np.asarray(camera.target, np.float64) - pivot
    out = []
    for k in range(int(frames)):
        angle = 2.0 * math.pi * k / frames
        e = pivot + _rotate(eye, axis, angle)
        t = pivot + _rotate(target, axis, angle)
        out.append(camera if k == 0 else dataclasses.replace(
            camera, eye=tuple(float(x) + 0.0 for x in e),
            target=tuple(float(x) + 0.0 for x in t)))
    return tuple(out)
