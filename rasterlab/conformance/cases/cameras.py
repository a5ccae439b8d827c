"""The conformance cases of the OpenCV camera (docs/cameras.md, docs/contract.md §11):
vertices placed on OpenCV pixel centers (integer u, v) through K and [R | t] of a rotated,
translated camera, with exact reference images, and a textured box built from arrays.
Part of :func:`rasterlab.conformance.cases.all_cases`."""

from __future__ import annotations

import numpy as np

from rasterlab.conformance.cases.base import DEFAULT, EXACT_COVERAGE, Case, Reference
from rasterlab.mesh import Mesh
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject

W, H = 64, 48
#: rotated 20 degrees about y, then 10 about x; the world origin 2.5 in front
_A, _B = np.radians(20.0), np.radians(10.0)
ROTATION = (np.array([[1, 0, 0], [0, np.cos(_B), -np.sin(_B)], [0, np.sin(_B), np.cos(_B)]])
            @ np.array([[np.cos(_A), 0, np.sin(_A)], [0, 1, 0],
                        [-np.sin(_A), 0, np.cos(_A)]]))
TRANSLATION = np.array([0.1, -0.2, 2.5])
K_PLAIN = np.array([[52.0, 0.0, 31.0], [0.0, 57.0, 23.0], [0.0, 0.0, 1.0]])
K_SKEW = np.array([[52.0, 6.5, 30.0], [0.0, 57.0, 24.0], [0.0, 0.0, 1.0]])
#: (u0, v0, u1, v1, Z at the four corners): axis-aligned pixel rectangles, some tilted
RECTS = ((3, 2, 14, 11, (2.0, 2.0, 2.0, 2.0)), (20, 4, 33, 19, (1.5, 3.0, 3.0, 1.5)),
         (40, 1, 60, 9, (4.0, 4.0, 2.5, 2.5)), (5, 25, 25, 44, (2.2, 2.6, 3.0, 2.6)),
         (31, 27, 62, 46, (6.0, 3.0, 3.0, 6.0)))
COLORS = ((230, 60, 50), (60, 200, 80), (70, 90, 230), (220, 200, 40), (200, 70, 210))
UNLIT = (Light(intensity=0.0, ambient=1.0),)  # color = base exactly (docs/conventions.md)


def world_to_camera() -> np.ndarray:
    """The cases' [R | t], (4, 4) float64."""
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = ROTATION, TRANSLATION
    return m


def backproject(k: np.ndarray, uv: np.ndarray, z: np.ndarray) -> np.ndarray:
    """World points (N, 3) float64 that OpenCV's pinhole (K, the cases' [R | t]) projects
    to pixel positions ``uv`` (N, 2) at camera depths ``z`` (N,):
    X_cam = Z K⁻¹ (u, v, 1), X_world = Rᵀ (X_cam - t)."""
    uv = np.asarray(uv, np.float64)
    rays = np.linalg.solve(k, np.c_[uv, np.ones(len(uv))].T).T
    cam = rays * np.asarray(z, np.float64)[:, None]
    return (cam - TRANSLATION) @ ROTATION  # Rᵀ x for each row x


def rect_mesh(k: np.ndarray, rect: tuple, margin: float) -> Mesh:
    """The pixel rectangle ``rect`` = (u0, v0, u1, v1, Zs) grown by ``margin`` pixels on
    every side, as two triangles counter-clockwise on screen (front faces)."""
    u0, v0, u1, v1, zs = rect
    uv = np.array([[u0 - margin, v0 - margin], [u0 - margin, v1 + margin],
                   [u1 + margin, v1 + margin], [u1 + margin, v0 - margin]])
    return Mesh.from_arrays(backproject(k, uv, np.asarray(zs)), [[0, 1, 2], [0, 2, 3]])


def expected_image(rects, margin: float) -> np.ndarray:
    """The exact image (H, W, 3) uint8 of ``rects`` in COLORS on black: with margin 0
    (corners on pixel centers) the tie rule covers columns u0 .. u1 - 1 (left edges in)
    and rows v0 + 1 .. v1 (the bottom edge in, seen with row 0 at the top); with a
    margin of a fraction of a pixel, columns u0 .. u1 and rows v0 .. v1."""
    img = np.zeros((H, W, 3), np.uint8)
    for (u0, v0, u1, v1, _), color in zip(rects, COLORS, strict=False):
        if margin == 0.0:
            img[v0 + 1:v1 + 1, u0:u1] = color
        else:
            img[v0:v1 + 1, u0:u1 + 1] = color
    return img


def rect_scene(k: np.ndarray, margin: float) -> Scene:
    """The RECTS under the OpenCV camera (k, the cases' [R | t]), flat and unlit."""
    cam = Camera.from_opencv(k, world_to_camera(), W, H, near=0.5, far=10.0)
    objs = tuple(SceneObject(mesh=rect_mesh(k, r, margin), shading="flat", color=c)
                 for r, c in zip(RECTS, COLORS, strict=True))
    return Scene(objects=objs, camera=cam, lights=UNLIT)


def box_mesh(size: float = 1.0, texels: int = 16) -> Mesh:
    """An axis-aligned cube of edge ``size`` centred at the origin from arrays: 24
    vertices (4 per face, each face its own uv square), 12 triangles counter-clockwise
    from outside, and a texels x texels checker texture in memory (a blue corner texel
    at the top-left, so orientation errors show)."""
    h = size / 2.0
    pos, uv, faces = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            a, b = (axis + 1) % 3, (axis + 2) % 3
            if sign < 0:
                a, b = b, a
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis], p[a], p[b] = sign * h, du * h, dv * h
                pos.append(p)
                uv.append(((du + 1) / 2, (dv + 1) / 2))
            n = len(pos) - 4
            faces += [[n, n + 1, n + 2], [n, n + 2, n + 3]]
    ij = np.indices((texels, texels)).sum(axis=0) % 2
    tex = np.where(ij[..., None] == 0, [235, 235, 235], [210, 80, 40]).astype(np.uint8)
    tex[0, 0] = (30, 60, 230)
    return Mesh.from_arrays(np.array(pos), faces, uvs=np.array(uv), texture=tex)


def opencv_cases() -> list[Case]:
    """The OpenCV-camera cases."""
    exact = "every pixel; flat, unlit colors and exact coverage leave nothing to round"
    out = []
    for name, k, margin, what in (
            ("opencv-pixel-centers", K_PLAIN, 0.0, "corners exactly on OpenCV pixel "
             "centers (integer u, v): the tie rule decides their edges"),
            ("opencv-quarter-pixel-skew", K_SKEW, 0.25, "corners a quarter pixel outside "
             "integer (u, v), under a K with skew 6.5: no ties")):
        out.append(Case(
            name, f"five pixel rectangles (some tilted in depth) through a rotated OpenCV "
            f"camera, {what}", rect_scene(k, margin), EXACT_COVERAGE,
            reference=Reference(expected_image(RECTS, margin), np.ones((H, W), bool), 0,
                                1.0, exact)))
    m = world_to_camera()
    m[:3, 3] = (0.0, 0.0, 3.0)  # the box's center 3 in front of the rotated camera
    cam = Camera.from_opencv([[300.0, 0.0, 159.5], [0.0, 300.0, 119.5], [0.0, 0.0, 1.0]],
                             m, 320, 240)
    obj = SceneObject(mesh=box_mesh(), shading="gouraud", rotate=(15.0, 35.0, 0.0))
    out.append(Case("opencv-textured-box", "a cube from Mesh.from_arrays with its checker "
                    "texture in memory, Gouraud, under an OpenCV camera",
                    Scene(Image(320, 240, (20, 24, 32)), cam, (Light(ambient=0.15),),
                          RenderSettings(), (obj,)), DEFAULT))
    return out
