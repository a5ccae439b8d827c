"""Shading and texturing on the CPU backend against analytic images (docs/contract.md §4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cpu_raster.render import draw
from rasterlab.prepare import prepare_scene
from rasterlab.scene import Camera, Light, RenderSettings, SceneObject
from rasterlab.shapes import uv_sphere
from tests.helpers import (
    assert_close,
    make_scene,
    quad_mesh,
    render_frame,
    save_on_failure,
    texture_file,
    triangles_mesh,
    unlit,
    visibility,
)


def _gl_round(x: np.ndarray) -> np.ndarray:
    """GL's float -> 8 bit: round(c * 255), halves up."""
    return np.floor(np.asarray(x, np.float64) * 255.0 + 0.5).clip(0, 255).astype(np.uint8)


def _screen_quad(w: int, h: int, uv11=(1.0, 1.0), lo=(0.0, 0.0), hi=None) -> object:
    """A front-facing quad in z = 0 for the exact camera: world (lo) .. (hi) (default the
    whole viewport), uv (0, 0) at the bottom-left corner lo, ``uv11`` at the top-right."""
    hi = (float(w), float(h)) if hi is None else hi
    return quad_mesh(
        (lo[0], lo[1], 0.0),
        (hi[0], lo[1], 0.0),
        (hi[0], hi[1], 0.0),
        (lo[0], hi[1], 0.0),
        uv11=uv11,
    )


def _pixel_uv(w: int, h: int, scale=(1.0, 1.0)):
    """u, v (H, W) at pixel centers of the exact-camera screen quad with uv 0..scale."""
    j, i = np.mgrid[0:h, 0:w]
    return (i + 0.5) / w * scale[0], (h - (j + 0.5)) / h * scale[1]


# ----------------------------------------------------------------------- Lambert sphere

SW = SH = 256
F_SPHERE = 320.0
EYE_Z = 3.0
LIGHT_SPHERE = np.array([2.0, -1.0, -1.0]) / math.sqrt(6.0)


def _sphere_camera() -> Camera:
    return Camera(
        eye=(0.0, 0.0, EYE_Z),
        target=(0.0, 0.0, 0.0),
        fov=None,
        fx=F_SPHERE,
        fy=F_SPHERE,
        cx=SW / 2,
        cy=SH / 2,
        near=0.5,
        far=10.0,
    )


def _exact_lambert():
    """(expected (H, W, 3) uint8, interior (H, W) bool): ray-sphere intersection at every
    pixel center, I = clamp(-(n . l), 0, 1), color round(255 I)."""
    j, i = np.mgrid[0:SH, 0:SW]
    dx = (i + 0.5 - SW / 2) / F_SPHERE
    dy = -(j + 0.5 - SH / 2) / F_SPHERE
    dd = dx * dx + dy * dy + 1.0
    # |e + t d|^2 = 1 with e = (0, 0, EYE_Z), d = (dx, dy, -1)
    disc = EYE_Z * EYE_Z - dd * (EYE_Z * EYE_Z - 1.0)
    hit = disc >= 0
    t = (EYE_Z - np.sqrt(np.where(hit, disc, 0.0))) / dd
    n = np.stack([t * dx, t * dy, EYE_Z - t], -1)
    inten = np.clip(-(n @ LIGHT_SPHERE), 0.0, 1.0)
    expected = np.where(hit[..., None], _gl_round(inten)[..., None], 0).astype(np.uint8)
    expected = np.repeat(expected[..., :1], 3, axis=2)
    # the silhouette of a sphere on the optical axis is a circle of radius f / sqrt(d^2 - 1)
    rho = np.hypot(i + 0.5 - SW / 2, j + 0.5 - SH / 2)
    interior = rho <= F_SPHERE / math.sqrt(EYE_Z * EYE_Z - 1.0) - 2.0
    return expected, interior


@pytest.fixture(scope="module")
def fine_sphere():
    return uv_sphere(256, 512)


@pytest.mark.parametrize(
    "shading, max_diff, min_fraction", [("phong", 1, 0.995), ("gouraud", 2, 0.99)]
)
def test_sphere_matches_exact_lambert(fine_sphere, shading, max_diff, min_fraction):
    scene = make_scene(
        [fine_sphere],
        SW,
        SH,
        camera=_sphere_camera(),
        light=Light(direction=tuple(LIGHT_SPHERE), ambient=0.0),
        shading=shading,
    )
    frame = render_frame(scene)
    expected, interior = _exact_lambert()
    assert interior.sum() > 30000
    diff = np.abs(frame.color.astype(int) - expected.astype(int)).max(-1)
    good = (diff <= max_diff) & interior
    fraction = good.sum() / interior.sum()
    # and a sanity check of the test itself: both lit and unlit parts are in the interior
    assert (expected[interior, 0] > 200).sum() > 500
    assert (expected[interior, 0] == 0).sum() > 1000
    masked = np.where(interior[..., None], frame.color, 0).astype(np.uint8)
    exp_masked = np.where(interior[..., None], expected, 0).astype(np.uint8)
    assert_close(
        masked,
        exp_masked,
        max_diff=max_diff,
        max_bad_fraction=1.0 - min_fraction,
        name=f"lambert-{shading}",
    )
    assert fraction >= min_fraction, f"{shading}: {fraction:.5f} of interior pixels within"
    # silhouette: coverage matches the analytic disk except along its edge
    _, hit_interior = _exact_lambert()
    assert np.all(frame.coverage[hit_interior])


def test_flat_is_constant_per_triangle():
    mesh = uv_sphere(8, 16)
    light = np.array([-0.3, -0.5, -1.0])
    light /= np.linalg.norm(light)
    scene = make_scene(
        [mesh],
        128,
        128,
        camera=Camera(eye=(0.0, 0.0, 3.0), fov=45.0),
        light=Light(direction=tuple(light)),
        shading="flat",
    )
    prep = prepare_scene(scene)
    frame = draw(prep)
    owner, _, _ = visibility(prep)
    drawn = owner >= 0
    np.testing.assert_array_equal(drawn, frame.coverage)
    orig = owner[drawn]
    colors = frame.color[drawn]
    big = 0
    for t in np.unique(orig):
        c = colors[orig == t]
        assert np.all(c == c[0]), f"triangle {t} is not flat: {np.unique(c, axis=0)}"
        inten = np.clip(-(prep.face_normals[t].astype(np.float64) @ light), 0, 1)
        assert abs(int(c[0, 0]) - int(_gl_round(inten))) <= 1
        big += len(c) >= 20
    assert big >= 20


# ----------------------------------------------------------------------- textures

QUADRANTS = np.array(
    [[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]], np.uint8
)  # as a person sees it


def _textured(
    tmp_path,
    tex,
    w=64,
    h=64,
    uv11=(1.0, 1.0),
    render=None,
    lo=(0.0, 0.0),
    hi=None,
    color=(255, 255, 255),
):
    path = texture_file(tmp_path, tex)
    obj = SceneObject(
        mesh=_screen_quad(w, h, uv11, lo, hi), texture=path, color=color, shading="flat"
    )
    return render_frame(make_scene([obj], w, h, light=unlit(), render=render))


def test_texture_quadrants_land_in_the_right_corners(tmp_path):
    frame = _textured(tmp_path, QUADRANTS)
    assert frame.coverage.all()
    expected = np.repeat(np.repeat(QUADRANTS, 32, axis=0), 32, axis=1)
    assert_close(frame.color, expected, max_diff=0)
    assert tuple(frame.color[0, 0]) == (255, 0, 0)  # top-left red
    assert tuple(frame.color[0, -1]) == (0, 255, 0)  # top-right green
    assert tuple(frame.color[-1, 0]) == (0, 0, 255)  # bottom-left blue
    assert tuple(frame.color[-1, -1]) == (255, 255, 255)  # bottom-right white


def _distinct_texture(w: int, h: int) -> np.ndarray:
    """(h, w, 3) texels all different, as seen (row 0 at the top)."""
    k = np.arange(w * h).reshape(h, w)
    return np.stack([k * 37 % 256, k * 11 % 256 + 3, 255 - k], -1).astype(np.uint8)


def _nearest_expected(tex_png, u, v, wrap):
    th, tw = tex_png.shape[:2]
    col = np.floor(u * tw).astype(int)
    row = np.floor(v * th).astype(int)  # from the bottom
    if wrap == "repeat":
        col, row = col % tw, row % th
    else:
        col, row = col.clip(0, tw - 1), row.clip(0, th - 1)
    return tex_png[::-1][row, col]


@pytest.mark.parametrize("wrap", ["repeat", "clamp"])
@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_nearest_sampling_and_wrap(tmp_path, wrap, scale):
    tex = _distinct_texture(4, 4)
    w = h = 64
    frame = _textured(tmp_path, tex, uv11=(scale, scale), render=RenderSettings(wrap=wrap))
    u, v = _pixel_uv(w, h, (scale, scale))
    expected = _nearest_expected(tex, u, v, wrap)
    assert_close(frame.color, expected, max_diff=0, name=f"nearest-{wrap}-{scale}")
    if scale == 2.0 and wrap == "clamp":
        # beyond u = 1 the last column repeats: the right half is constant along rows
        assert np.all(frame.color[:, 40] == frame.color[:, 63])
        assert np.any(frame.color[:, 0] != frame.color[:, 40])
    if scale == 2.0 and wrap == "repeat":
        np.testing.assert_array_equal(frame.color[:, :32], frame.color[:, 32:])
        np.testing.assert_array_equal(frame.color[:32], frame.color[32:])


def _bilinear_expected(tex_png, u, v):
    """OpenGL LINEAR with CLAMP_TO_EDGE, float, 0..255."""
    t = tex_png[::-1].astype(np.float64)
    th, tw = t.shape[:2]
    x, y = u * tw - 0.5, v * th - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    a, b = (x - x0)[..., None], (y - y0)[..., None]
    c0, c1 = x0.astype(int).clip(0, tw - 1), (x0.astype(int) + 1).clip(0, tw - 1)
    r0, r1 = y0.astype(int).clip(0, th - 1), (y0.astype(int) + 1).clip(0, th - 1)
    return (t[r0, c0] * (1 - a) + t[r0, c1] * a) * (1 - b) + (
        t[r1, c0] * (1 - a) + t[r1, c1] * a
    ) * b


def test_bilinear_halfway_between_texels_is_the_average(tmp_path):
    a, b = (200, 0, 100), (0, 100, 50)  # top row as seen
    c, d = (40, 60, 80), (100, 200, 2)  # bottom row
    tex = np.array([[a, b], [c, d]], np.uint8)
    w = h = 64
    # quad from world -0.5 to 64.5 with u = (x + 0.5) / 64: pixel i has u = (i + 1) / 64, so
    # column 31 is exactly halfway between the texel columns (u * 2 - 0.5 = 0.5); likewise
    # v = (64 - j) / 64: row 48 sits on the bottom texel row's centers, row 16 on the top's
    frame = _textured(
        tmp_path,
        tex,
        uv11=(65 / 64, 65 / 64),
        lo=(-0.5, -0.5),
        hi=(64.5, 64.5),
        render=RenderSettings(filter="bilinear", wrap="clamp"),
    )
    assert frame.coverage.all()
    assert tuple(frame.color[48, 31]) == (70, 130, 41)  # (c + d) / 2
    assert tuple(frame.color[16, 31]) == (100, 50, 75)  # (a + b) / 2
    assert tuple(frame.color[32, 31]) == (85, 90, 58)  # all four
    assert tuple(frame.color[48, 15]) == c and tuple(frame.color[16, 47]) == b
    j, i = np.mgrid[0:h, 0:w]
    expected = _bilinear_expected(tex, (i + 1.0) / 64, (64.0 - j) / 64)
    assert_close(frame.color, _gl_round(expected / 255.0), max_diff=1)


def test_color_multiplies_the_texture(tmp_path):
    tex = np.full((2, 2, 3), (200, 100, 50), np.uint8)
    frame = _textured(tmp_path, tex, color=(128, 255, 64))
    expected = _gl_round(np.array([200 * 128, 100 * 255, 50 * 64]) / 255.0 / 255.0)
    assert tuple(expected) == (100, 100, 13)
    assert np.all(frame.color == expected)


# ------------------------------------------------------- perspective vs affine on a floor

FW = FH = 128
FF = 64.0


def _floor_scene(tmp_path, interpolation: str):
    # the plane y = -1 from z = -1 to z = -9, x in [-4, 4]; u along depth, v along x
    grad = np.zeros((1, 256, 3), np.uint8)
    grad[0, :, 0] = np.arange(256)
    mesh = quad_mesh((-4.0, -1.0, -1.0), (-4.0, -1.0, -9.0), (4.0, -1.0, -9.0), (4.0, -1.0, -1.0))
    obj = SceneObject(mesh=mesh, texture=texture_file(tmp_path, grad), shading="flat")
    cam = Camera(
        eye=(0.0, 0.0, 0.0),
        target=(0.0, 0.0, -1.0),
        fov=None,
        fx=FF,
        fy=FF,
        cx=FW / 2,
        cy=FH / 2,
        near=0.5,
        far=50.0,
    )
    return make_scene(
        [obj],
        FW,
        FH,
        camera=cam,
        light=unlit(),
        render=RenderSettings(interpolation=interpolation, wrap="clamp", cull="none"),
    )


def _floor_analytic():
    """Ray-plane intersection per pixel: (u, view distance, valid mask)."""
    j, i = np.mgrid[0:FH, 0:FW]
    dx = (i + 0.5 - FW / 2) / FF
    dy = -(j + 0.5 - FH / 2) / FF
    with np.errstate(divide="ignore"):
        t = np.where(dy < 0, -1.0 / dy, np.inf)  # hit y = -1 at (t dx, -1, -t)
    x = t * dx
    u = (t - 1.0) / 8.0
    valid = (dy < 0) & (np.abs(x) < 3.9) & (u > 0.01) & (u < 0.99)
    return u, t, valid


def _floor_affine_u():
    """Screen-space linear interpolation of the corner u's in each of the two triangles."""
    corners = np.array(
        [(-4.0, -1.0, -1.0), (-4.0, -1.0, -9.0), (4.0, -1.0, -9.0), (4.0, -1.0, -1.0)]
    )
    cu = np.array([0.0, 1.0, 1.0, 0.0])
    sc = np.c_[
        FW / 2 + FF * corners[:, 0] / -corners[:, 2], FH / 2 - FF * corners[:, 1] / -corners[:, 2]
    ]
    j, i = np.mgrid[0:FH, 0:FW]
    p = np.stack([i + 0.5, j + 0.5], -1)
    out = np.full((FH, FW), np.nan)
    for tri in ([0, 1, 2], [0, 2, 3]):
        a, b, c = sc[tri]
        m = np.array([[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]])
        lb = np.einsum("ij,...j->...i", np.linalg.inv(m), p - a)
        l0 = 1.0 - lb[..., 0] - lb[..., 1]
        inside = (l0 >= 0) & (lb[..., 0] >= 0) & (lb[..., 1] >= 0)
        val = l0 * cu[tri[0]] + lb[..., 0] * cu[tri[1]] + lb[..., 1] * cu[tri[2]]
        out = np.where(inside, val, out)
    return out


def test_perspective_and_affine_interpolation_follow_their_formulas(tmp_path):
    u_true, _, valid = _floor_analytic()
    u_aff = _floor_affine_u()
    persp = render_frame(_floor_scene(tmp_path, "perspective"))
    affine = render_frame(_floor_scene(tmp_path, "affine"))
    valid &= persp.coverage & affine.coverage & np.isfinite(u_aff)
    assert valid.sum() > 2000
    # nearest sampling of the gradient: red = floor(u * 256), so u is red's texel center
    u_p = (persp.color[..., 0] + 0.5) / 256.0
    u_a = (affine.color[..., 0] + 0.5) / 256.0
    err_p = np.abs(u_p - u_true)[valid]
    err_a = np.abs(u_a - u_aff)[valid]
    save_on_failure(
        err_p.max() <= 1e-2 and err_a.max() <= 1e-2,
        "floor-interpolation",
        {"perspective": persp.color, "affine": affine.color},
    )
    assert err_p.max() <= 1e-2, f"perspective u off by up to {err_p.max():.4f}"
    assert err_a.max() <= 1e-2, f"affine u off by up to {err_a.max():.4f}"
    # the two formulas really differ here (so the tolerance above means something)
    assert np.abs(u_true - u_aff)[valid].max() > 0.3
    assert (np.abs(u_p - u_a)[valid] > 0.05).mean() > 0.5


def test_depth_is_the_analytic_view_distance(tmp_path):
    _, t, valid = _floor_analytic()
    frame = render_frame(_floor_scene(tmp_path, "perspective"))
    valid &= frame.coverage
    assert valid.sum() > 2000
    # vertices are snapped to 1/256 px, which shifts the depth plane by up to the depth
    # gradient times the snap distance: here d changes by d^2 / f per row
    tol = 1e-5 * t + t * t / FF * (1.5 / 512.0)
    err = np.abs(frame.depth.astype(np.float64) - t)
    assert np.all(err[valid] <= tol[valid]), f"max excess {np.max((err - tol)[valid])}"
    # and it is not loose: near the camera the tolerance is a few 1e-5 relative
    near = valid & (t < 1.5)
    assert near.sum() > 500 and np.all(err[near] <= 1e-4 * t[near])
    assert np.all(frame.depth[~frame.coverage] == 0.0)
    assert frame.depth.dtype == np.float32


def test_exact_camera_depth_is_one():
    frame = render_frame(make_scene([_screen_quad(32, 32)], 32, 32, light=unlit()))
    assert frame.coverage.all()
    np.testing.assert_allclose(frame.depth, 1.0, rtol=1e-6)


# ----------------------------------------------------------------------- lighting terms


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("ambient", [0.0, 0.25, 0.5, 1.0])
def test_ambient_adds_and_clamps(shading, ambient):
    # light at 60 degrees to the quad's normal (0, 0, 1): I = -(n . l) = 0.5
    light = Light(direction=(math.sqrt(0.75), 0.0, -0.5), ambient=ambient)
    color = (200, 100, 40)
    scene = make_scene([_screen_quad(16, 16)], 16, 16, light=light, color=color, shading=shading)
    frame = render_frame(scene)
    expected = _gl_round(np.asarray(color) / 255.0 * (0.5 + ambient))
    assert np.all(frame.color == expected), (
        np.unique(frame.color.reshape(-1, 3), axis=0),
        expected,
    )
    # lit from behind: I = -1, clamped to 0, only the ambient term is left
    back = make_scene(
        [_screen_quad(16, 16)],
        16,
        16,
        color=color,
        shading=shading,
        light=Light(direction=(0.0, 0.0, 1.0), ambient=ambient),
    )
    expected = _gl_round(np.asarray(color) / 255.0 * ambient)
    assert np.all(render_frame(back).color == expected)


def test_background_where_nothing_is_drawn():
    tri = triangles_mesh(np.array([[(4.0, 4.0, 0.0), (20.0, 4.0, 0.0), (4.0, 20.0, 0.0)]]))
    frame = render_frame(
        make_scene([tri], 32, 32, light=unlit(), background=(10, 20, 30), color=(250, 240, 230))
    )
    cov = frame.coverage
    assert 50 < cov.sum() < 32 * 32 - 50
    assert np.all(frame.color[~cov] == (10, 20, 30))
    assert np.all(frame.color[cov] == (250, 240, 230))
    assert np.all(frame.depth[~cov] == 0.0) and np.all(frame.depth[cov] > 0.0)


def _square(z: float, half: float, color) -> SceneObject:
    return SceneObject(
        mesh=quad_mesh((-half, -half, z), (half, -half, z), (half, half, z), (-half, half, z)),
        color=color,
        shading="flat",
    )


@pytest.mark.parametrize("order", [0, 1])
def test_objects_share_one_z_buffer(order):
    far_red = _square(0.0, 1.0, (255, 0, 0))
    near_green = _square(0.5, 0.4, (0, 255, 0))
    objs = [far_red, near_green] if order == 0 else [near_green, far_red]
    cam = Camera(eye=(0.0, 0.0, 3.0), fov=60.0, near=0.5, far=10.0)
    frame = render_frame(make_scene(objs, 64, 64, camera=cam, light=unlit()))
    assert tuple(frame.color[32, 32]) == (0, 255, 0)
    assert tuple(frame.color[32, 14]) == (255, 0, 0)
    assert frame.depth[32, 32] == pytest.approx(2.5, rel=1e-5)
    assert frame.depth[32, 14] == pytest.approx(3.0, rel=1e-5)
    n_green = np.all(frame.color == (0, 255, 0), axis=-1).sum()
    # the green square: 0.8 wide at distance 2.5, f = 32 / tan(30 deg)
    side = 0.8 / 2.5 * 32 / math.tan(math.radians(30))
    assert abs(n_green - side * side) < 4 * side


def test_equal_depth_keeps_the_first_drawn():
    # depth test LESS: of two coplanar copies the one submitted first stays
    objs = [_square(0.0, 1.0, (255, 0, 0)), _square(0.0, 1.0, (0, 0, 255))]
    cam = Camera(eye=(0.0, 0.0, 3.0), fov=60.0, near=0.5, far=10.0)
    frame = render_frame(make_scene(objs, 32, 32, camera=cam, light=unlit()))
    assert frame.coverage.sum() > 100
    assert np.all(frame.color[frame.coverage] == (255, 0, 0))


@pytest.mark.parametrize("cull, drawn", [("back", False), ("none", True)])
def test_cull_back_vs_none_on_a_back_face(cull, drawn):
    # clockwise as the camera sees it: a back face
    tri = triangles_mesh(np.array([[(4.0, 4.0, 0.0), (4.0, 20.0, 0.0), (20.0, 4.0, 0.0)]]))
    front = triangles_mesh(np.array([[(4.0, 4.0, 0.0), (20.0, 4.0, 0.0), (4.0, 20.0, 0.0)]]))
    settings = RenderSettings(cull=cull)
    back_frame = render_frame(make_scene([tri], 32, 32, light=unlit(), render=settings))
    front_frame = render_frame(make_scene([front], 32, 32, light=unlit(), render=settings))
    assert front_frame.coverage.sum() > 50
    assert back_frame.coverage.any() == drawn
    if drawn:
        np.testing.assert_array_equal(back_frame.coverage, front_frame.coverage)
