"""Under an OpenCV camera (Camera.from_opencv), a trimesh box and an array mesh land on the
pixels that OpenCV's pinhole model gives, on both backends, with Frame.depth = camera Z.

The expectation is computed here by hand from K and [R | t]: u = (fx X + s Y) / Z + cx,
v = fy Y / Z + cy for camera points (X, Y, Z) = R x + t, and pixel (column i, row j) is
covered when OpenCV's point (u, v) = (i, j) is inside the projected outline (pixels whose
center is within EDGE pixels of the outline may go either way); its depth is the Z where
the ray through (i, j) meets the surface."""

from __future__ import annotations

import numpy as np
import pytest

from cpu_raster import CpuBackend
from gpu_ref import GpuBackend
from rasterlab import Camera, Light, Mesh, Scene, SceneObject

W, H = 160, 120
EDGE = 0.02  # pixels: centers this close to the outline are not judged
DEPTH_RTOL = 1e-4  # float32 depth buffers: 1.3e-5 seen at Z = 3 with near 0.01, far 100
SUBPIXEL = 256  # the vertex snap, per pixel (docs/conventions.md)


def rotation(axis, deg: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    th = np.radians(deg)
    return np.eye(3) + np.sin(th) * x + (1 - np.cos(th)) * x @ x


R = rotation((0.3, 1.0, 0.2), 35.0)
T = np.array([0.2, -0.1, 3.5])


def project(k: np.ndarray, p: np.ndarray) -> np.ndarray:
    """OpenCV's pinhole: world points (N, 3) -> (N, 3) rows (u, v, Z)."""
    c = p @ R.T + T
    x, y, z = c.T
    return np.c_[(k[0, 0] * x + k[0, 1] * y) / z + k[0, 2], k[1, 1] * y / z + k[1, 2], z]


def cross2(a, b) -> float:
    """The z of the cross product of two 2D vectors."""
    return float(a[0] * b[1] - a[1] * b[0])


def hull(points: np.ndarray) -> np.ndarray:
    """The convex hull (monotone chain) of (N, 2) points, counter-clockwise in (u, v)."""
    pts = sorted(map(tuple, points))

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and cross2(np.subtract(out[-1], out[-2]),
                                           np.subtract(p, out[-2])) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(pts[::-1]))


def outline_masks(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(inside, outside) (H, W) bool for pixel centers (u, v) = (i, j) and a convex
    polygon (n, 2) counter-clockwise in (u, v), EDGE pixels left out between them."""
    v, u = np.mgrid[0:H, 0:W].astype(float)
    dist = np.full((H, W), np.inf)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        e = b - a
        d = (e[0] * (v - a[1]) - e[1] * (u - a[0])) / np.hypot(*e)  # > 0 inside
        dist = np.minimum(dist, d)
    return dist > EDGE, dist < -EDGE


def rays(k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The eye (3,) and the world direction (H, W, 3) of the ray through each pixel
    center, scaled so that its camera Z grows by 1 per unit (so t is the depth Z)."""
    v, u = np.mgrid[0:H, 0:W].astype(float)
    cam = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(k).T
    return -R.T @ T, cam @ R  # Rᵀ d for each pixel


def frames(scene: Scene, renderer):
    return {"cpu": CpuBackend().render(scene), "gpu": GpuBackend(renderer).render(scene)}


def check(frames_, inside, outside, depth):
    for name, f in frames_.items():
        cov = f.depth > 0
        assert cov[inside].all(), f"{name}: {int((~cov[inside]).sum())} pixels missing"
        assert not cov[outside].any(), f"{name}: {int(cov[outside].sum())} pixels too many"
        # vertices are snapped to 1/256 pixel: a steep face's depth moves by its gradient
        # times that much in u and in v
        du, dv = np.gradient(depth, axis=1), np.gradient(depth, axis=0)
        tol = DEPTH_RTOL * depth + (np.abs(du) + np.abs(dv)) / SUBPIXEL
        err = np.abs(f.depth.astype(np.float64) - depth)
        worst = np.argmax(np.where(inside, err - tol, -np.inf))
        assert (err <= tol)[inside].all(), (
            f"{name}: depth {f.depth.flat[worst]} at pixel {np.unravel_index(worst, err.shape)}"
            f", expected Z = {depth.flat[worst]} ± {tol.flat[worst]:.3g}")


UNLIT = (Light(intensity=0.0, ambient=1.0),)


def test_trimesh_box_lands_on_opencv_pixels(renderer):
    trimesh = pytest.importorskip("trimesh")
    k = np.array([[150.0, 0.0, 79.0], [0.0, 140.0, 61.0], [0.0, 0.0, 1.0]])
    half = np.array([0.6, 0.4, 0.5])
    box = trimesh.creation.box(extents=2 * half)
    cam = Camera.from_opencv(k, np.c_[R, T], W, H)
    scene = Scene(objects=[SceneObject(mesh=Mesh.from_trimesh(box), shading="flat")],
                  camera=cam, lights=UNLIT)
    inside, outside = outline_masks(hull(project(k, box.vertices)[:, :2]))
    eye, d = rays(k)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-half - eye) / d, (half - eye) / d
    depth = np.minimum(t1, t2).max(axis=-1)  # the slab method: where the ray enters
    assert inside.sum() > 2000 and outside.sum() > 8000  # the box fills part of the view
    check(frames(scene, renderer), inside, outside, depth)


def test_array_quad_under_a_skewed_k_lands_on_opencv_pixels(renderer):
    k = np.array([[130.0, 9.0, 80.0], [0.0, 150.0, 58.0], [0.0, 0.0, 1.0]])
    # a tilted parallelogram in world space (planar), front-facing: counter-clockwise on
    # screen, which is clockwise in (u, v) (v runs down)
    a, b, c = np.array([[-0.9, -0.6, 0.3], [-0.7, 0.7, -0.2], [0.8, 0.5, 0.4]])
    quad = np.array([a, b, c, a + c - b])
    poly = project(k, quad)[:, :2]
    if cross2(poly[1] - poly[0], poly[2] - poly[0]) > 0:
        quad = quad[::-1]
    mesh = Mesh.from_arrays(quad, [[0, 1, 2], [0, 2, 3]])
    scene = Scene(objects=[SceneObject(mesh=mesh, shading="flat")],
                  camera=Camera.from_opencv(k, np.c_[R, T], W, H), lights=UNLIT)
    inside, outside = outline_masks(hull(project(k, quad)[:, :2]))
    eye, d = rays(k)
    n = np.cross(quad[1] - quad[0], quad[2] - quad[0])
    assert abs(n @ (quad[3] - quad[0])) < 1e-12  # planar
    depth = ((quad[0] - eye) @ n) / (d @ n)  # ray-plane: the Z of the hit
    assert inside.sum() > 2000
    check(frames(scene, renderer), inside, outside, depth)


def test_in_memory_texture_on_both_backends(renderer):
    """Mesh.from_arrays(texture=...) reaches both backends with row 0 at the top: a quad
    filling the view (OpenCV camera looking down the world z axis), uv (0, 0) at the
    bottom left of the picture, a 2 x 1 texture red over blue."""
    tex = np.array([[[255, 0, 0]], [[0, 0, 255]]], np.uint8)
    # world (x, y, 0) is camera (x, y, 1): u = 4 x + 3.5, v = 4 y + 3.5; the corners at
    # the image's corners, bottom left, bottom right, top right, top left
    pos = [[-1, 1, 0], [1, 1, 0], [1, -1, 0], [-1, -1, 0]]
    mesh = Mesh.from_arrays(pos, [[0, 1, 2], [0, 2, 3]],  # counter-clockwise on screen
                            uvs=[[0, 0], [1, 0], [1, 1], [0, 1]], texture=tex)
    k = np.array([[4.0, 0.0, 3.5], [0.0, 4.0, 3.5], [0.0, 0.0, 1.0]])
    cam = Camera.from_opencv(k, np.c_[np.eye(3), (0.0, 0.0, 1.0)], 8, 8)
    scene = Scene(objects=[SceneObject(mesh=mesh, shading="flat")], camera=cam,
                  lights=UNLIT)
    for name, f in frames(scene, renderer).items():
        assert (f.color[:4] == (255, 0, 0)).all(), name  # v = 1 (the top): image row 0
        assert (f.color[4:] == (0, 0, 255)).all(), name


def box_entry(eye, d, center, half):
    """The slab method for the rays (eye, d (H, W, 3)) and an axis-aligned box: the Z where
    each ray enters it (inf where it misses) and the unit normal of the face it enters by."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (center - half - eye) / d, (center + half - eye) / d
    near, far = np.minimum(t1, t2), np.maximum(t1, t2)
    enter = near.max(axis=-1)
    hit = (enter <= far.min(axis=-1)) & (enter > 0)
    axis = near.argmax(axis=-1)
    normal = np.zeros(d.shape)
    sign = -np.sign(np.take_along_axis(d, axis[..., None], -1))[..., 0]
    np.put_along_axis(normal, axis[..., None], sign[..., None], -1)
    return np.where(hit, enter, np.inf), normal


def test_maps_of_a_trimesh_box_and_an_array_quad_under_opencv(renderer):
    """Frame.object_id and Frame.normal (docs/contract.md §11) by hand: a flat trimesh box
    (object 0) and a Phong array parallelogram in front of part of it (object 1), rays
    through OpenCV's pixel centers: the nearer hit names the object; the normal is the
    box face the ray enters by, or the parallelogram's (toward the camera); -1 and 0
    where neither is hit. Pixels within EDGE of an outline are not judged."""
    trimesh = pytest.importorskip("trimesh")
    k = np.array([[150.0, 0.0, 79.0], [0.0, 140.0, 61.0], [0.0, 0.0, 1.0]])
    half, center = np.array([0.5, 0.4, 0.45]), np.array([-0.25, 0.0, 0.0])
    box = trimesh.creation.box(extents=2 * half)
    eye, d = rays(k)
    # the parallelogram's corners in OpenCV camera space (u 79..123, v 56..93: over the
    # right part of the box), then in world space: x = Rᵀ (X - t)
    cam_quad = np.array([[0.0, -0.1, 2.6], [0.0, 0.6, 2.6], [0.8, 0.6, 2.7], [0.8, -0.1, 2.7]])
    quad = (cam_quad - T) @ R
    poly = project(k, quad)[:, :2]
    if cross2(poly[1] - poly[0], poly[2] - poly[0]) > 0:
        quad = quad[::-1]
    n = np.cross(quad[1] - quad[0], quad[2] - quad[0])
    n /= np.linalg.norm(n)
    assert n @ (eye - quad[0]) > 0  # front-facing: its normal points at the camera
    scene = Scene(objects=[
        SceneObject(mesh=Mesh.from_trimesh(box), shading="flat", translate=tuple(center)),
        SceneObject(mesh=Mesh.from_arrays(quad, [[0, 1, 2], [0, 2, 3]]), shading="phong")],
        camera=Camera.from_opencv(k, np.c_[R, T], W, H), lights=UNLIT)
    box_z, box_n = box_entry(eye, d, center, half)
    box_in, box_out = outline_masks(hull(project(k, box.vertices + center)[:, :2]))
    quad_in, quad_out = outline_masks(hull(poly))
    with np.errstate(divide="ignore", invalid="ignore"):
        quad_z = ((quad[0] - eye) @ n) / (d @ n)
    quad_z = np.where(quad_out, np.inf, quad_z)
    front = quad_in & ~box_out
    assert (quad_z[front] < box_z[front] - 0.1).all() and front.sum() > 300  # it occludes
    expect_id = np.where(quad_in, 1, np.where(box_in & quad_out, 0, -2))  # -2: not judged
    expect_id[box_out & quad_out] = -1
    expect_n = np.where((expect_id == 1)[..., None], n, box_n)
    judged = expect_id != -2
    assert (expect_id == 0).sum() > 1000 and (expect_id == 1).sum() > 1000
    for name, f in frames(scene, renderer).items():
        assert f.object_id.dtype == np.int32 and f.normal.dtype == np.float32, name
        wrong = judged & (f.object_id != expect_id)
        assert not wrong.any(), f"{name}: object_id wrong on {int(wrong.sum())} pixels"
        drawn = expect_id >= 0
        err = np.abs(f.normal.astype(np.float64) - expect_n).max(axis=-1)
        assert err[drawn].max() < 1e-5, f"{name}: normal off by {err[drawn].max():.3g}"
        assert not f.normal[expect_id == -1].any(), name
