"""rasterlab.transform: matrices against hand values and the conventions of docs/contract.md §4."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rasterlab.scene import Camera, Light, SceneObject
from rasterlab.shapes import uv_sphere
from rasterlab.transform import (
    linearize_depth,
    look_at,
    model_matrix,
    normal_matrix,
    perspective,
    perspective_from_intrinsics,
    projection,
    quaternion_rotation,
    rotation_x,
    rotation_y,
    rotation_z,
    view_direction,
)
from tests.helpers import make_scene, render_frame


def _apply(m: np.ndarray, p) -> np.ndarray:
    """Transform a 3D point by a (4, 4) matrix (with the divide by w)."""
    h = m @ np.r_[np.asarray(p, np.float64), 1.0]
    return h[:3] / h[3]


def test_perspective_fov90_hand_values():
    m = perspective(90.0, 1.0, 1.0, 3.0)
    expected = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -2, -3], [0, 0, -1, 0]], float)
    np.testing.assert_allclose(m, expected, atol=1e-15)
    # the near plane maps to ndc z = -1, the far plane to +1
    assert _apply(m, (0, 0, -1.0))[2] == pytest.approx(-1.0, abs=1e-15)
    assert _apply(m, (0, 0, -3.0))[2] == pytest.approx(1.0, abs=1e-15)


def test_perspective_aspect_scales_x_only():
    m = perspective(60.0, 2.0, 0.5, 10.0)
    f = 1.0 / math.tan(math.radians(30.0))
    assert m[0, 0] == pytest.approx(f / 2.0, rel=1e-15)
    assert m[1, 1] == pytest.approx(f, rel=1e-15)


def test_look_at_down_z_is_a_translation():
    m = look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    expected = np.eye(4)
    expected[2, 3] = -5.0
    np.testing.assert_allclose(m, expected, atol=1e-15)


def test_look_at_general_maps_eye_and_target():
    eye, target, up = (1.0, 2.0, 3.0), (-2.0, 0.5, -1.0), (0.0, 1.0, 0.0)
    m = look_at(eye, target, up)
    np.testing.assert_allclose(_apply(m, eye), 0.0, atol=1e-12)
    dist = np.linalg.norm(np.subtract(target, eye))
    np.testing.assert_allclose(_apply(m, target), (0.0, 0.0, -dist), atol=1e-12)
    # rotation part is orthonormal with det +1 (right-handed)
    r = m[:3, :3]
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)
    # world up stays in the upper half of the camera's y
    assert (r @ np.array(up))[1] > 0.0


def test_intrinsics_matrix_entries():
    m = perspective_from_intrinsics(100.0, 120.0, 30.0, 40.0, 80, 60, 1.0, 3.0)
    expected = np.array(
        [[2.5, 0, 0.25, 0], [0, 4.0, 1.0 / 3.0, 0], [0, 0, -2, -3], [0, 0, -1, 0]], float
    )
    np.testing.assert_allclose(m, expected, atol=1e-15)


def test_intrinsics_project_to_documented_pixels():
    fx, fy, cx, cy, w, h = 100.0, 120.0, 30.0, 40.0, 80, 60
    m = perspective_from_intrinsics(fx, fy, cx, cy, w, h, 0.5, 50.0)
    rng = np.random.default_rng(1)
    for _ in range(20):
        p = rng.uniform((-2, -2, -20), (2, 2, -1))
        ndc = _apply(m, p)
        col = (ndc[0] + 1.0) * w / 2.0
        row = (1.0 - ndc[1]) * h / 2.0
        assert col == pytest.approx(cx + fx * p[0] / -p[2], abs=1e-9)
        assert row == pytest.approx(cy - fy * p[1] / -p[2], abs=1e-9)


@pytest.mark.parametrize(
    "rot, p, q",
    [
        (rotation_x, (0, 1, 0), (0, 0, 1)),
        (rotation_y, (0, 0, 1), (1, 0, 0)),
        (rotation_z, (1, 0, 0), (0, 1, 0)),
    ],
)
def test_rotation_90_counter_clockwise(rot, p, q):
    np.testing.assert_allclose(_apply(rot(90.0), p), q, atol=1e-15)
    np.testing.assert_allclose(_apply(rot(-90.0), q), p, atol=1e-15)


def test_model_matrix_order_t_rz_ry_rx_s():
    obj = SceneObject(
        mesh=uv_sphere(2, 3),
        translate=(1.0, 2.0, 3.0),
        rotate=(90.0, 90.0, 90.0),
        scale=(2.0, 3.0, 4.0),
    )
    m = model_matrix(obj)
    # (0,1,0) -S-> (0,3,0) -Rx-> (0,0,3) -Ry-> (3,0,0) -Rz-> (0,3,0) -T-> (1,5,3)
    np.testing.assert_allclose(_apply(m, (0, 1, 0)), (1.0, 5.0, 3.0), atol=1e-12)
    # (0,0,1) -S-> (0,0,4) -Rx-> (0,-4,0) -Ry-> (0,-4,0) -Rz-> (4,0,0) -T-> (5,2,3)
    np.testing.assert_allclose(_apply(m, (0, 0, 1)), (5.0, 2.0, 3.0), atol=1e-12)
    # and generally, for generic angles
    obj2 = SceneObject(
        mesh=uv_sphere(2, 3),
        translate=(0.5, -1.0, 2.0),
        rotate=(10.0, 20.0, 30.0),
        scale=(1.5, 0.5, 2.0),
    )
    t = np.eye(4)
    t[:3, 3] = obj2.translate
    expected = t @ rotation_z(30) @ rotation_y(20) @ rotation_x(10) @ np.diag([1.5, 0.5, 2, 1])
    np.testing.assert_allclose(model_matrix(obj2), expected, atol=1e-14)


def test_quaternion_90_about_y_equals_ry90():
    s = math.sqrt(0.5)
    np.testing.assert_allclose(quaternion_rotation((s, 0.0, s, 0.0)), rotation_y(90.0), atol=1e-15)
    # not normalised on input: same rotation
    np.testing.assert_allclose(
        quaternion_rotation((2.0, 0.0, 2.0, 0.0)), rotation_y(90.0), atol=1e-15
    )
    obj = SceneObject(
        mesh=uv_sphere(2, 3),
        quaternion=(s, 0.0, s, 0.0),
        rotate=(45.0, 0.0, 0.0),
        translate=(1.0, 0.0, 0.0),
    )
    np.testing.assert_allclose(_apply(model_matrix(obj), (0, 0, 1)), (2.0, 0.0, 0.0), atol=1e-12)


def test_normal_matrix_keeps_normals_perpendicular_under_nonuniform_scale():
    obj = SceneObject(mesh=uv_sphere(2, 3), rotate=(20.0, -35.0, 50.0), scale=(1.0, 4.0, 0.25))
    m = model_matrix(obj)
    nm = normal_matrix(m)
    rng = np.random.default_rng(7)
    n = rng.normal(size=(50, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    # a tangent perpendicular to each normal
    t = np.cross(n, rng.normal(size=(50, 3)))
    tw = t @ m[:3, :3].T
    nw = n @ nm.T
    cos = np.einsum("ij,ij->i", tw, nw) / (np.linalg.norm(tw, axis=1) * np.linalg.norm(nw, axis=1))
    np.testing.assert_allclose(cos, 0.0, atol=1e-12)
    # the naive transform of normals would not be perpendicular (the test means something)
    naive = n @ m[:3, :3].T
    cos_naive = np.einsum("ij,ij->i", tw, naive) / (
        np.linalg.norm(tw, axis=1) * np.linalg.norm(naive, axis=1)
    )
    assert np.max(np.abs(cos_naive)) > 0.1


def _same_pinhole(w: int, h: int, fov: float, eye, target):
    f = (h / 2.0) / math.tan(math.radians(fov) / 2.0)
    cam_fov = Camera(eye=eye, target=target, fov=fov, near=0.5, far=20.0)
    cam_int = Camera(
        eye=eye, target=target, fov=None, fx=f, fy=f, cx=w / 2.0, cy=h / 2.0, near=0.5, far=20.0
    )
    return cam_fov, cam_int


def test_intrinsics_and_fov_cameras_agree():
    w, h = 96, 64
    cam_fov, cam_int = _same_pinhole(w, h, 50.0, (0.4, 0.3, 3.0), (0.0, 0.0, 0.0))
    np.testing.assert_allclose(
        projection(cam_int, w, h), projection(cam_fov, w, h), rtol=0, atol=1e-12
    )
    frames = [
        render_frame(
            make_scene(
                [uv_sphere(24, 48)],
                w,
                h,
                camera=cam,
                light=Light(direction=(-1.0, -0.5, -1.0), ambient=0.1),
            )
        )
        for cam in (cam_fov, cam_int)
    ]
    assert frames[0].coverage.sum() > 1000
    np.testing.assert_array_equal(frames[0].color, frames[1].color)
    np.testing.assert_array_equal(frames[0].depth, frames[1].depth)


def test_view_direction_is_unit_eye_to_target():
    cam = Camera(eye=(1.0, 2.0, 3.0), target=(1.0, 2.0, -1.0))
    np.testing.assert_allclose(view_direction(cam), (0.0, 0.0, -1.0), atol=1e-15)


@pytest.mark.parametrize("near, far, rtol", [(1.0, 10.0, 2e-6), (0.1, 100.0, 2e-4)])
def test_linearize_depth_inverts_projection(near, far, rtol):
    proj = perspective(60.0, 1.5, near, far)
    d = np.geomspace(near, far, 64).reshape(8, 8)
    clip = np.einsum(
        "ij,...j->...i",
        proj,
        np.stack([np.zeros_like(d), np.zeros_like(d), -d, np.ones_like(d)], -1),
    )
    window = ((clip[..., 2] / clip[..., 3]) * 0.5 + 0.5).astype(np.float32)
    drawn = np.ones(d.shape, bool)
    drawn[0, 0] = False
    out = linearize_depth(window, proj, drawn)
    assert out.dtype == np.float32 and out.shape == d.shape
    assert out[0, 0] == 0.0
    np.testing.assert_allclose(out[drawn], d[drawn], rtol=rtol)
    # the intrinsics projection maps depth the same way
    proj_i = perspective_from_intrinsics(100, 100, 50, 40, 100, 80, near, far)
    np.testing.assert_allclose(linearize_depth(window, proj_i, drawn)[drawn], d[drawn], rtol=rtol)
