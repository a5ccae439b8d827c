"""Near / far / guard-band clipping (docs/contract.md §4: cut, not distorted)."""

from __future__ import annotations

import numpy as np
import pytest

from rasterlab.scene import Camera, RenderSettings, SceneObject
from tests.helpers import (
    make_scene,
    px,
    render_frame,
    save_on_failure,
    texture_file,
    triangles_mesh,
    unlit,
)

W = H = 64
F = 32.0
NEAR, FAR = 2.0, 100.0
COLOR = (200, 100, 50)


def _camera() -> Camera:
    return Camera(
        eye=(0.0, 0.0, 0.0),
        target=(0.0, 0.0, -1.0),
        fov=None,
        fx=F,
        fy=F,
        cx=W / 2,
        cy=H / 2,
        near=NEAR,
        far=FAR,
    )


def _floor_region(tri_xz: np.ndarray, xp: np.ndarray, yp: np.ndarray, height: float):
    """For continuous pixel positions (xp, yp): does the camera ray hit the floor
    y = -height inside the triangle (corners (x, z)) between near and far? Also the view
    distance."""
    dx = (xp - W / 2) / F
    dy = -(yp - H / 2) / F
    a, b, c = tri_xz

    def side(p, q):
        return (q[0] - p[0]) * (hz - p[1]) - (q[1] - p[1]) * (hx - p[0])

    with np.errstate(divide="ignore", invalid="ignore"):  # rays above the horizon: inf, nan
        t = np.where(dy < 0, -height / dy, np.inf)
        hx, hz = t * dx, -t
        s = np.stack([side(a, b), side(b, c), side(c, a)])
        inside = np.all(s >= 0, axis=0) | np.all(s <= 0, axis=0)
    return inside & (dy < 0) & (t >= NEAR) & (t <= FAR), t


def _expected(tri_xz, height):
    """(inside at pixel centers, edge pixels: the region test differs somewhere on the pixel
    (center and corners), distance at centers)."""
    j, i = np.mgrid[0:H, 0:W].astype(np.float64)
    center, t = _floor_region(tri_xz, i + 0.5, j + 0.5, height)
    edge = np.zeros_like(center)
    for ox in (0.0, 1.0):
        for oy in (0.0, 1.0):
            edge |= _floor_region(tri_xz, i + ox, j + oy, height)[0] != center
    return center, edge, t


def _floor_triangle(tmp_path, tri_xz, height=1.0):
    """A floor triangle y = -height with a u-gradient texture: u = 0 at the first corner's z,
    1 at the last's (u is affine in z over the triangle)."""
    corners = np.array([[(x, -height, z) for x, z in tri_xz]])
    z = np.asarray(tri_xz)[:, 1]
    u = (z - z[0]) / (z[2] - z[0])
    uvs = np.stack([u, np.full(3, 0.5)], -1)[None]
    grad = np.zeros((1, 256, 3), np.uint8)
    grad[0, :, 0] = np.arange(256)
    grad[0, :, 1] = 100
    grad[0, :, 2] = 50
    obj = SceneObject(
        mesh=triangles_mesh(corners, uvs), texture=texture_file(tmp_path, grad), shading="flat"
    )
    scene = make_scene(
        [obj],
        W,
        H,
        camera=_camera(),
        light=unlit(),
        render=RenderSettings(cull="none", wrap="clamp"),
    )
    return render_frame(scene), (z[0], z[2])


CASES = {
    # crosses the near plane, two corners behind the camera
    "near-two-behind": ([(-3.0, 2.0), (3.0, 2.0), (0.0, -10.0)], 1.0),
    # one corner behind the camera
    "near-one-behind": ([(-3.0, -10.0), (3.0, -10.0), (0.5, 5.0)], 1.0),
    # a corner exactly in the camera's plane: w = 0 (the clipper must not divide by it)
    "w-zero": ([(-3.0, -10.0), (3.0, -10.0), (0.0, 0.0)], 1.0),
    # a corner a hair in front of the camera: w ~ 1e-7
    "w-tiny": ([(-3.0, -10.0), (3.0, -10.0), (0.0, -1e-7)], 1.0),
    # crosses the far plane (a low floor, so that far is well above the horizon)
    "far": ([(-150.0, -30.0), (150.0, -30.0), (0.0, -400.0)], 30.0),
}


@pytest.mark.parametrize("name", list(CASES))
def test_clipped_triangle_matches_the_analytic_region(tmp_path, name):
    tri, height = CASES[name]
    tri = np.asarray(tri)
    frame, (z0, z2) = _floor_triangle(tmp_path, tri, height)
    center, edge, t = _expected(tri, height)
    assert np.all(np.isfinite(frame.depth))
    cov = frame.coverage
    assert center.sum() > 200, "the case must show a sizeable visible region"
    wrong = (cov != center) & ~edge
    save_on_failure(
        not wrong.any(), f"clip-{name}", {"color": frame.color, "expected": center, "wrong": wrong}
    )
    assert not wrong.any(), (
        f"{wrong.sum()} pixels off the analytic region, e.g. {np.argwhere(wrong)[:5].tolist()}"
    )
    # only the pixels that lie on the region's boundary may go either way
    assert (cov != center).sum() <= 2 * (W + H)
    # colors are the object's, never garbage from a distorted interpolation
    assert np.all(frame.color[cov, 1:] == (100, 50))
    assert np.all(frame.color[~cov] == 0)
    # depth: the view distance, within the effect of snapping (d changes by d^2 / f per row)
    ok = cov & ~edge
    tol = 1e-5 * t + t * t / F * (1.5 / 512.0)
    err = np.abs(frame.depth - t)
    assert np.all(err[ok] <= tol[ok]), f"depth off by up to {np.max((err - tol)[ok])}"
    assert frame.depth[cov].min() >= NEAR * (1 - 1e-4)
    assert frame.depth[cov].max() <= FAR * (1 + 1e-4)
    # texture u is interpolated from the original corners, perspective-correctly
    u_true = (-t - z0) / (z2 - z0)
    u_obs = (frame.color[..., 0] + 0.5) / 256.0
    inner = ok & (u_true > 0.01) & (u_true < 0.99)
    assert inner.sum() > 100
    assert np.abs(u_obs - u_true)[inner].max() <= 1e-2


@pytest.mark.parametrize(
    "tri_xz",
    [
        [(-3.0, 2.0), (3.0, 2.0), (0.0, 8.0)],  # behind the camera
        [(-3.0, 0.0), (3.0, 0.0), (0.0, 8.0)],  # behind, two corners at w = 0
        [(-80.0, -150.0), (80.0, -150.0), (0.0, -400.0)],  # beyond far
        [(-0.5, -1.0), (0.5, -1.0), (0.0, -1.5)],  # nearer than near
    ],
)
def test_outside_near_or_far_draws_nothing(tmp_path, tri_xz):
    frame, _ = _floor_triangle(tmp_path, np.asarray(tri_xz))
    assert not frame.coverage.any()
    assert np.all(frame.depth == 0.0) and np.all(frame.color == 0)


def test_behind_camera_would_project_onto_the_screen_but_draws_nothing():
    # a triangle behind the camera whose corners, divided by their negative w, would land
    # inside the viewport: a renderer that divides before clipping draws it mirrored
    corners = np.array([[(-1.0, -1.0, 3.0), (1.0, -1.0, 3.0), (0.0, 1.0, 3.0)]])
    scene = make_scene(
        [triangles_mesh(corners)],
        W,
        H,
        camera=_camera(),
        light=unlit(),
        render=RenderSettings(cull="none"),
    )
    assert not render_frame(scene).coverage.any()


# --------------------------------------------------------------------------- guard band

HW = 64


def test_huge_triangle_covers_the_whole_screen_exactly():
    # corners ~1e5 px outside the viewport: far past the guard band, so cut
    tri = px([(-1e5, -1e5), (3e5, -1e5), (-1e5, 3e5)], HW).reshape(1, 3, 3)
    tri = tri[:, [0, 2, 1]]
    for cull in ("none", "back"):
        frame = render_frame(
            make_scene(
                [triangles_mesh(tri)],
                HW,
                HW,
                light=unlit(),
                color=COLOR,
                render=RenderSettings(cull=cull),
            )
        )
        assert frame.coverage.all(), cull
        assert np.all(frame.color == COLOR)
        np.testing.assert_allclose(frame.depth, 1.0, rtol=1e-6)


@pytest.mark.parametrize("reach", [10.0, 1000.0])
def test_huge_triangle_edge_crosses_the_screen_where_it_should(reach):
    # one edge is the line through (10.3, 0) and (40.7, 64) (pixel coordinates), the
    # corners far away along it (reach 1000: cut by the guard band; 10: not)
    p, q = np.array([10.3, 0.0]), np.array([40.7, 64.0])
    a, b = p + (q - p) * -reach, p + (q - p) * reach
    c = np.array([2e3 * reach, 32.0])
    tri = px([a, b, c], HW).reshape(1, 3, 3)  # counter-clockwise as seen
    frame = render_frame(
        make_scene(
            [triangles_mesh(tri)],
            HW,
            HW,
            light=unlit(),
            color=COLOR,
            render=RenderSettings(cull="back"),
        )
    )
    j, i = np.mgrid[0:HW, 0:HW]
    d = q - p
    side = (d[0] * (j + 0.5 - p[1]) - d[1] * (i + 0.5 - p[0])) / np.hypot(*d)
    expected = side < 0  # right of the line p -> q (rows down)
    clear = np.abs(side) > 0.02
    assert 0.2 < expected.mean() < 0.8
    np.testing.assert_array_equal(frame.coverage[clear], expected[clear])
    assert np.all(frame.color[frame.coverage] == COLOR)
