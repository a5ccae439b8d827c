"""Held to computations that share no code with the pipeline.

Both backends draw from the same prepared arrays, so a bug in ``rasterlab/prepare.py`` or
in a formula both follow cannot show as a CPU/GPU difference. Each test here computes what
the picture (or the prepared array) must be directly, in float64 numpy:

- affine (``noperspective``) interpolation of triangles that the clipper cuts (near plane,
  guard band) against the screen-space formula over the ORIGINAL triangle;
- ``Frame.depth`` in perspective and affine mode against ray-plane distances;
- the normals of a non-uniformly scaled, rotated sphere against the gradient of the
  ellipsoid it becomes;
- normal-mapped quads with mirrored and rotated UV layouts (tangent handedness) against
  the normal computed from the UV layout by hand, on a generated mesh (no ../shared).

The scene builders are shared with tests/gpu/test_exact_gpu.py, which holds the GPU
backend to the same references.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cpu_raster.render import draw
from rasterlab.io.obj import Mesh
from rasterlab.prepare import prepare_scene
from rasterlab.scene import Camera, Light, RenderSettings, Scene, SceneObject
from rasterlab.shapes import indexed_mesh, uv_sphere
from tests.helpers import make_scene, quad_mesh, save_on_failure, texture_file, unlit, visibility

# ------------------------------------------------------------------ a floor, clipped or not

FW = FH = 128
FF = 64.0  # focal length in pixels
FAR_Z = -9.0

FAR_HALF = 3.0  # half width of the far edge

# name -> (near edge z, half width of the near edge): the floor y = -1, a trapezoid from
# z = near edge to z = FAR_Z. Its sides are not parallel to the view axis: where the two
# ends of a cut edge have the same clip-space x and y, Mesa's clipper (draw_pipe_clip.c
# interp) and the CPU take the clip-space fraction for noperspective attributes too,
# which is not the screen-space formula; here the ends differ in x, as on most edges.
FLOORS = {
    "unclipped": (-1.0, 4.0),
    "near-plane": (-0.2, 4.0),  # the near edge lies in front of the near plane (0.5)
    "guard-band": (-1.0, 400.0),  # its near corners project 25,600 px off the screen
}


def floor_corners(kind: str) -> np.ndarray:
    z0, x = FLOORS[kind]
    return np.array([(-x, -1.0, z0), (-FAR_HALF, -1.0, FAR_Z), (FAR_HALF, -1.0, FAR_Z),
                     (x, -1.0, z0)])


def floor_scene(tmp_path, kind: str, interpolation: str) -> Scene:
    """The floor with a 256-texel gradient along u (u = 0 at the near edge, 1 at the far
    one), red = the texel's index, unlit, nearest, clamp; camera at the origin looking
    down -z, an intrinsics camera (fx = fy = FF, center of the image)."""
    grad = np.zeros((1, 256, 3), np.uint8)
    grad[0, :, 0] = np.arange(256)
    mesh = quad_mesh(*floor_corners(kind))
    obj = SceneObject(mesh=mesh, texture=texture_file(tmp_path, grad), shading="flat")
    cam = Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), fov=None, fx=FF, fy=FF,
                 cx=FW / 2, cy=FH / 2, near=0.5, far=50.0)
    return make_scene([obj], FW, FH, camera=cam, light=unlit(),
                      render=RenderSettings(interpolation=interpolation, wrap="clamp",
                                            cull="none"))


def pixel_centers() -> tuple[np.ndarray, np.ndarray]:
    """(H, W) x and y of the pixel centers, in pixels from the top-left corner."""
    j, i = np.mgrid[0:FH, 0:FW]
    return i + 0.5, j + 0.5


def floor_view_distance() -> tuple[np.ndarray, np.ndarray]:
    """Ray-plane intersection with y = -1 per pixel center: (view distance t, hit mask)."""
    x, y = pixel_centers()
    dy = -(y - FH / 2) / FF
    with np.errstate(divide="ignore"):
        t = np.where(dy < 0, -1.0 / dy, np.inf)
    return t, dy < 0


def floor_affine_u(kind: str) -> np.ndarray:
    """The ``noperspective`` u of each pixel center: screen-space linear interpolation of
    the corner u's over each ORIGINAL triangle of the quad (its corners all have w > 0, so
    they have screen positions even where the clipper cut the triangle). NaN outside."""
    corners = floor_corners(kind)
    cu = np.array([0.0, 1.0, 1.0, 0.0])  # quad_mesh: u runs from p00 to p10
    sc = np.c_[FW / 2 + FF * corners[:, 0] / -corners[:, 2],
               FH / 2 - FF * corners[:, 1] / -corners[:, 2]]
    x, y = pixel_centers()
    p = np.stack([x, y], -1)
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


def floor_perspective_u(kind: str) -> np.ndarray:
    """The perspective-correct u: where the pixel's ray meets the floor, (z0 - z) / (z0 -
    FAR_Z) along the depth."""
    z0, _ = FLOORS[kind]
    t, hit = floor_view_distance()
    return np.where(hit, (z0 + t) / (z0 - FAR_Z), np.nan)


def red_u(color: np.ndarray) -> np.ndarray:
    """Nearest sampling of the gradient: red = floor(u · 256), so u is red's texel center."""
    return (color[..., 0].astype(np.float64) + 0.5) / 256.0


def interior(u: np.ndarray, coverage: np.ndarray) -> np.ndarray:
    """Pixels where u is defined and away from the ends of the gradient (clamped there)."""
    return coverage & np.isfinite(u) & (u > 0.01) & (u < 0.99)


# u to within one texel (1/256) plus a little for float32 interpolation; a pixel whose u
# lies within that of a texel edge may read either texel
U_TOLERANCE = 1.5 / 256.0


@pytest.mark.parametrize("kind", ["near-plane", "guard-band"])
def test_clipped_floor_is_really_cut(tmp_path, kind):
    """The scenes below do exercise the clipper (so they test its attribute weights)."""
    _, _, n_cut = visibility(prepare_scene(floor_scene(tmp_path, kind, "affine")))
    assert n_cut > 0


@pytest.mark.parametrize("kind", list(FLOORS))
def test_affine_interpolation_of_clipped_triangles_is_screen_linear(tmp_path, kind):
    """GLSL ``noperspective``: linear in screen space over the triangle that was
    submitted, also where the clipper cut it (each new vertex's weights are taken along
    the cut edge in screen space, not in clip space)."""
    expected = floor_affine_u(kind)
    frame = draw(prepare_scene(floor_scene(tmp_path, kind, "affine")))
    got = red_u(frame.color)
    valid = interior(expected, frame.coverage)
    assert valid.sum() > 2000
    err = np.abs(got - expected)
    ok = bool(err[valid].max() <= U_TOLERANCE)
    save_on_failure(ok, f"affine-clipped-{kind}", {"cpu": frame.color,
                                                   "error": np.where(valid, err, 0.0)})
    assert ok, f"{kind}: affine u off by up to {err[valid].max():.4f} on {valid.sum()} px"
    # the affine and the perspective u really differ here, so the tolerance means something
    persp = floor_perspective_u(kind)
    assert (np.abs(persp - expected)[valid] > 0.05).mean() > 0.3


@pytest.mark.parametrize("kind", list(FLOORS))
def test_perspective_interpolation_of_clipped_triangles(tmp_path, kind):
    expected = floor_perspective_u(kind)
    frame = draw(prepare_scene(floor_scene(tmp_path, kind, "perspective")))
    valid = interior(expected, frame.coverage)
    assert valid.sum() > 2000
    err = np.abs(red_u(frame.color) - expected)
    assert err[valid].max() <= U_TOLERANCE, f"perspective u off by {err[valid].max():.4f}"


def depth_tolerance(t: np.ndarray) -> np.ndarray:
    """How far Frame.depth may be from the exact view distance t (view-space units):
    1e-5 relative for float32, plus the snapping of vertices to 1/256 px, which moves the
    depth plane by up to its gradient (d^2 / f per pixel here) times the snap."""
    return 1e-5 * t + t * t / FF * (1.5 / 512.0)


@pytest.mark.parametrize("interpolation", ["perspective", "affine"])
@pytest.mark.parametrize("kind", list(FLOORS))
def test_depth_is_the_distance_to_the_plane(tmp_path, kind, interpolation):
    """Frame.depth is the distance along the view axis in both modes (affine mode takes it
    from the window depth, perspective mode from the interpolated 1 / w), also on clipped
    triangles; 0 where nothing was drawn."""
    t, hit = floor_view_distance()
    frame = draw(prepare_scene(floor_scene(tmp_path, kind, interpolation)))
    z0, half = FLOORS[kind]
    x, _ = pixel_centers()
    inside = hit & (t >= max(0.5, -z0) * 1.001) & (t <= -FAR_Z * 0.999)
    frac = (t + z0) / (z0 - FAR_Z)  # 0 at the near edge, 1 at the far one
    inside &= np.abs((x - FW / 2) / FF * t) < (half + (FAR_HALF - half) * frac) * 0.999
    valid = inside & frame.coverage
    assert valid.sum() > 2000
    assert not (frame.coverage & ~hit).any()
    err = np.abs(frame.depth.astype(np.float64) - t)
    tol = depth_tolerance(t)
    assert np.all(err[valid] <= tol[valid]), (
        f"{kind} {interpolation}: depth off by up to {err[valid].max():.5f} "
        f"(excess {np.max((err - tol)[valid]):.2e})")
    assert np.all(frame.depth[~frame.coverage] == 0.0)


# ------------------------------------------------------------ a non-uniformly scaled sphere

def _rotation(rx: float, ry: float, rz: float) -> np.ndarray:
    """Rz · Ry · Rx for angles in degrees (the scene's Euler convention), written out."""
    a, b, c = (math.radians(v) for v in (rx, ry, rz))
    x = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    y = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    z = np.array([[math.cos(c), -math.sin(c), 0], [math.sin(c), math.cos(c), 0], [0, 0, 1]])
    return z @ y @ x


SCALE = (2.0, 0.5, 1.25)
ROTATE = (20.0, 35.0, -15.0)
TRANSLATE = (0.3, -0.2, -0.5)


def ellipsoid_prepared(normals: str = "file"):
    obj = SceneObject(mesh=uv_sphere(24, 48), shading="phong", scale=SCALE, rotate=ROTATE,
                      translate=TRANSLATE, normals=normals)
    return prepare_scene(make_scene([obj], 64, 64, camera=Camera(eye=(0.0, 0.0, 6.0))))


def ellipsoid_normals(world: np.ndarray) -> np.ndarray:
    """Unit outward normals of the ellipsoid |S^-1 R^T (p - t)| = 1 at points p (..., 3):
    its gradient, R S^-2 R^T (p - t)."""
    r = _rotation(*ROTATE)
    local = (np.asarray(world, np.float64) - np.array(TRANSLATE)) @ r  # R^T (p - t)
    grad = (local / np.square(SCALE)) @ r.T
    return grad / np.linalg.norm(grad, axis=-1, keepdims=True)


def test_non_uniformly_scaled_normals_are_the_ellipsoid_gradient():
    """``vn`` of a unit sphere are exact; after a non-uniform scale and a rotation the
    normal of each corner must be the ellipsoid's gradient at the corner's world position
    (the inverse transpose of the model matrix; the model matrix itself tilts them by up
    to ~37 degrees here)."""
    prep = ellipsoid_prepared("file")
    expected = ellipsoid_normals(prep.world)
    got = prep.normals.astype(np.float64)
    cos = np.einsum("fki,fki->fk", got, expected)
    assert cos.min() >= 1.0 - 1e-6, f"normals off by up to {math.degrees(math.acos(cos.min()))}°"
    # the wrong transform really is wrong here (so the bound means something)
    r = _rotation(*ROTATE)
    naive = (ellipsoid_normals_model(prep) * np.array(SCALE)) @ r.T
    naive /= np.linalg.norm(naive, axis=-1, keepdims=True)
    assert np.einsum("fki,fki->fk", naive, expected).min() < 0.9


def ellipsoid_normals_model(prep) -> np.ndarray:
    """The model-space (unit sphere) normal of each prepared corner: its local position."""
    r = _rotation(*ROTATE)
    local = (prep.world.astype(np.float64) - np.array(TRANSLATE)) @ r
    n = local / np.array(SCALE)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def test_averaged_normals_of_a_scaled_sphere_follow_the_ellipsoid():
    """Averaged normals (model space, then transformed) are close to the exact gradient
    too: within 5 degrees on a 24 x 48 sphere away from its poles (whose many copies of
    one position each see one triangle; the seam's copies see half of theirs: 3.9
    degrees), where the model-matrix mistake is off by up to ~37."""
    prep = ellipsoid_prepared("average")
    cos = np.einsum("fki,fki->fk", prep.normals.astype(np.float64),
                    ellipsoid_normals(prep.world))
    away = np.abs(ellipsoid_normals_model(prep)[..., 1]) < 0.95
    assert away.mean() > 0.8
    assert cos[away].min() >= math.cos(math.radians(5.0))


def test_flat_normals_of_a_scaled_sphere_are_its_world_faces():
    prep = ellipsoid_prepared("file")
    w = prep.world.astype(np.float64)
    fn = np.cross(w[:, 1] - w[:, 0], w[:, 2] - w[:, 0])
    length = np.linalg.norm(fn, axis=-1)
    ok = length > 1e-6
    fn = fn[ok] / length[ok, None]
    cos = np.einsum("fi,fi->f", prep.face_normals[ok].astype(np.float64), fn)
    assert cos.min() >= 1.0 - 1e-6
    # outward: along the ellipsoid's normal at the triangle's centroid
    assert (np.einsum("fi,fi->f", fn, ellipsoid_normals(w[ok].mean(axis=1))) > 0.9).all()


def test_phong_ellipsoid_matches_the_ray_traced_lambert():
    """The lit picture of the scaled sphere against the exact ellipsoid: each pixel's ray
    hits it at a point whose gradient gives I = -(n · l). Faceting (a 24 x 48 mesh) and
    the silhouette allow a few LSB (measured: 98.9% within 1, at most 4 on 2,284 pixels);
    the model-matrix mistake is off by up to ~175."""
    size = 96
    obj = SceneObject(mesh=uv_sphere(48, 96), shading="phong", scale=SCALE, rotate=ROTATE,
                      translate=TRANSLATE)
    cam = Camera(eye=(0.0, 0.0, 6.0), fov=30.0)
    light = Light(direction=(-0.5, -0.4, -0.75))
    scene = make_scene([obj], size, size, camera=cam, light=light)
    frame = draw(prepare_scene(scene))
    # rays through the pixel centers (camera at +z looking down -z, fov 30 vertical)
    f = (size / 2) / math.tan(math.radians(15.0))
    j, i = np.mgrid[0:size, 0:size]
    d = np.stack([(i + 0.5 - size / 2) / f, -(j + 0.5 - size / 2) / f, -np.ones(i.shape)], -1)
    eye = np.array([0.0, 0.0, 6.0])
    r = _rotation(*ROTATE)
    s = np.array(SCALE)
    o_l = ((eye - TRANSLATE) @ r) / s  # ray in the unit sphere's space
    d_l = (d @ r) / s
    a = np.einsum("...i,...i", d_l, d_l)
    b = 2 * np.einsum("...i,i", d_l, o_l)
    c = o_l @ o_l - 1.0
    disc = b * b - 4 * a * c
    hit = disc > 0
    tt = (-b - np.sqrt(np.where(hit, disc, 0.0))) / (2 * a)
    p = eye + tt[..., None] * d
    n = ellipsoid_normals(p)
    lt = np.array(light.direction) / np.linalg.norm(light.direction)
    inten = np.clip(-(n @ lt), 0.0, 1.0)
    expected = np.round(inten * 255.0).astype(np.int64)
    # the silhouette (grazing rays) is where the mesh and the ellipsoid part; skip it
    grazing = np.abs(np.einsum("...i,...i", n, d / np.linalg.norm(d, axis=-1, keepdims=True)))
    valid = hit & frame.coverage & (grazing > 0.3)
    assert valid.sum() > 1500
    diff = np.abs(frame.color[..., 0].astype(np.int64) - expected)
    ok = bool((diff[valid] <= 1).mean() >= 0.98 and diff[valid].max() <= 6)
    save_on_failure(ok, "phong-ellipsoid", {"cpu": frame.color,
                                            "expected": np.repeat(expected[..., None], 3, 2)
                                            .astype(np.uint8)})
    assert ok, f"{(diff[valid] > 1).mean():.2%} of pixels off by > 1, max {diff[valid].max()}"


# ------------------------------------------------------ normal maps on mirrored UV layouts

NM_SIZE = 32
NM_TEXEL = (200, 160, 200)  # m = texel · 2 / 255 - 1: tilted toward +u and +v
NM_LIGHT = (0.5, 0.3, -0.8)

# uv of the quad's corners p00, p10, p11, p01 (counter-clockwise from the bottom left)
UV_LAYOUTS = {
    "plain": [(0, 0), (1, 0), (1, 1), (0, 1)],
    "mirror-u": [(1, 0), (0, 0), (0, 1), (1, 1)],
    "mirror-v": [(0, 1), (1, 1), (1, 0), (0, 0)],
    "rotated": [(1, 0), (1, 1), (0, 1), (0, 0)],  # u grows down the screen, v to the right
}


def nm_quad(layout: str, x0: float, x1: float) -> Mesh:
    """A quad facing the camera (z = 0) from x0 to x1 (pixels) over rows 4..28, with the
    given UV layout, vn = +z."""
    y0, y1 = NM_SIZE - 28.0, NM_SIZE - 4.0  # world y of rows 28 and 4 (exact camera)
    pos = [(x0, y0, 0.0), (x1, y0, 0.0), (x1, y1, 0.0), (x0, y1, 0.0)]
    f = [[0, 1, 2], [0, 2, 3]]
    return indexed_mesh(pos, UV_LAYOUTS[layout], [(0.0, 0.0, 1.0)], f, f, [[0, 0, 0], [0, 0, 0]])


def nm_expected_normal(layout: str) -> np.ndarray:
    """The normal the map asks for, from the UV layout by hand: the map's +x is the
    world direction in which u grows, +y the one in which v grows (OpenGL convention),
    +z the surface normal +z. On the quad, u and v grow along its sides."""
    uv = np.array(UV_LAYOUTS[layout], np.float64)
    side_x = np.array([1.0, 0.0, 0.0])  # p00 -> p10
    side_y = np.array([0.0, 1.0, 0.0])  # p00 -> p01
    du = np.array([uv[1, 0] - uv[0, 0], uv[3, 0] - uv[0, 0]])  # u along side_x, side_y
    dv = np.array([uv[1, 1] - uv[0, 1], uv[3, 1] - uv[0, 1]])
    # d(position)/du and /dv: invert the 2x2 map (side_x, side_y) -> (du, dv)
    jac = np.linalg.inv(np.array([[du[0], du[1]], [dv[0], dv[1]]]))
    t = jac[0, 0] * side_x + jac[1, 0] * side_y
    b = jac[0, 1] * side_x + jac[1, 1] * side_y
    m = np.array(NM_TEXEL, np.float64) / 255.0 * 2.0 - 1.0
    n = m[0] * t / np.linalg.norm(t) + m[1] * b / np.linalg.norm(b) + m[2] * np.array(
        [0.0, 0.0, 1.0])
    return n / np.linalg.norm(n)


def nm_expected_red(layout: str) -> int:
    lt = np.array(NM_LIGHT) / np.linalg.norm(NM_LIGHT)
    return int(round(np.clip(-(nm_expected_normal(layout) @ lt), 0.0, 1.0) * 255.0))


def nm_scene(tmp_path, layouts: list[str]) -> Scene:
    """The quads of ``layouts`` side by side, 24 / len px wide each, as ONE object (like a
    model whose halves have mirrored UVs), lit per pixel through a constant normal map,
    white, no ambient."""
    nmap = texture_file(tmp_path, np.full((2, 2, 3), NM_TEXEL, np.uint8), "nm.png")
    width = 24.0 / len(layouts)
    quads = [nm_quad(name, 4.0 + k * width, 4.0 + (k + 1) * width)
             for k, name in enumerate(layouts)]
    pos = np.concatenate([q.positions for q in quads])
    uv = np.concatenate([q.uvs for q in quads])
    f = np.concatenate([q.face_pos + 4 * k for k, q in enumerate(quads)])
    mesh = indexed_mesh(pos, uv, [(0.0, 0.0, 1.0)], f, f, np.zeros_like(f))
    obj = SceneObject(mesh=mesh, shading="phong", normal_map=nmap)
    return make_scene([obj], NM_SIZE, NM_SIZE, light=Light(direction=NM_LIGHT),
                      render=RenderSettings(cull="none"))


NM_CASES = [["plain"], ["mirror-u"], ["mirror-v"], ["rotated"], ["plain", "mirror-u"],
            ["mirror-v", "plain", "rotated"]]


def nm_expected_image(layouts: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) expected red and a mask of the pixels well inside one quad (1 px margin)."""
    red = np.zeros((NM_SIZE, NM_SIZE), np.int64)
    mask = np.zeros((NM_SIZE, NM_SIZE), bool)
    width = 24 // len(layouts)
    for k, name in enumerate(layouts):
        c0 = 4 + k * width
        red[5:27, c0 + 1:c0 + width - 1] = nm_expected_red(name)
        mask[5:27, c0 + 1:c0 + width - 1] = True
    return red, mask


def test_uv_layouts_give_different_normals():
    """Each layout lights the quad differently, so a handedness or tangent mistake shows."""
    reds = [nm_expected_red(name) for name in UV_LAYOUTS]
    assert min(abs(a - b) for k, a in enumerate(reds) for b in reds[k + 1:]) > 20, reds


@pytest.mark.parametrize("layouts", NM_CASES, ids=["+".join(c) for c in NM_CASES])
def test_normal_map_handedness_on_mirrored_uvs(tmp_path, layouts):
    """Tangent-space normal maps on quads with mirrored and rotated UVs (a mirrored half
    gets handedness -1): the lit color is the one of the normal computed by hand from the
    UV layout, to 1 LSB (float32 interpolation)."""
    prep = prepare_scene(nm_scene(tmp_path, layouts))
    frame = draw(prep)
    red, mask = nm_expected_image(layouts)
    diff = np.abs(frame.color[..., 0].astype(np.int64) - red)
    ok = bool(diff[mask].max() <= 1)
    save_on_failure(ok, "normal-map-" + "+".join(layouts),
                    {"cpu": frame.color, "expected": np.repeat(red[..., None], 3, 2)
                     .astype(np.uint8)})
    assert ok, f"{layouts}: red off by up to {diff[mask].max()} (expected {red[mask][:1]})"
    # the prepared handedness itself: -1 exactly where the layout is mirrored
    mirrored = {"plain": 1.0, "mirror-u": -1.0, "mirror-v": -1.0, "rotated": 1.0}
    expected_w = np.repeat([mirrored[name] for name in layouts], 2)
    np.testing.assert_array_equal(prep.tangents[:, :, 3], np.repeat(expected_w[:, None], 3, 1))


# ------------------------------------------------------------- snapping to the 1/256 grid

def test_vertices_snap_to_the_nearest_sub_pixel():
    """Window positions are ROUNDED to 1/256 px (docs/contract.md §4), not truncated. Two
    rectangles under the exact camera (world x = pixel x): A's right edge at 2.5 + 0.7/256
    snaps to 641/256 (past the center of column 2, 640/256: covered; truncated it would be
    640, on the center of a right edge: not covered); B's left edge at 5.5 + 0.7/256 snaps
    to 1409/256 (past the center of column 5: not covered; truncated: on a left edge,
    covered). The expected columns come from the rounded edges and the tie rule alone."""
    size = 8
    off = 0.7 / 256.0
    rects = [(0.25, 2.5 + off), (5.5 + off, 7.75)]
    quads = [quad_mesh((x0, 1.0, 0.0), (x1, 1.0, 0.0), (x1, 7.0, 0.0), (x0, 7.0, 0.0))
             for x0, x1 in rects]
    frame = draw(prepare_scene(make_scene(quads, size, size, light=unlit())))
    expected = np.zeros((size, size), bool)
    for x0, x1 in rects:
        left, right = round(x0 * 256), round(x1 * 256)
        centers = np.arange(size) * 256 + 128
        # a center on a left edge is covered, on a right edge not (rows 1..7: y 7..1)
        expected[1:7, (centers >= left) & (centers < right)] = True
    assert expected[1:7, 2].all() and not expected[1:7, 5].any()
    np.testing.assert_array_equal(frame.coverage, expected)
