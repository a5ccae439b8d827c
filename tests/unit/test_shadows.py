"""Shadow maps on the CPU (docs/contract.md §8, rasterlab.shadow): the matrices, the maps,
the lookup, the bias, and the scene keys and flag that turn them on."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cpu_raster import shading
from cpu_raster.render import render
from cpu_raster.shadow import shadow_maps
from rasterlab import shapes
from rasterlab.errors import RasterlabError
from rasterlab.prepare import prepare_scene
from rasterlab.scene import (
    Camera,
    Image,
    Light,
    RenderSettings,
    Scene,
    SceneObject,
    apply_overrides,
    load_scene,
)
from rasterlab.shadow import (
    FAR,
    NEAR,
    SHADOW_BIAS_CONSTANT,
    SHADOW_BIAS_SLOPE,
    SHADOW_MAX_SLOPE,
    scene_sphere,
    shadow_matrices,
    shadow_view_proj,
    texel_depth,
)
from tests.helpers import quad_over_floor_scene

DOWN = (0.0, -1.0, 0.0)


def _sphere_over_floor(shading="phong", size=512, light=DOWN, shadows=True, w=160, h=120,
                       floor_shading="flat", at=(0.0, 0.0, 0.0)) -> Scene:
    objs = (SceneObject(mesh=shapes.uv_sphere(32, 64), shading=shading, translate=at),
            SceneObject(mesh=shapes.grid_plane(4, 4, (6.0, 6.0)), shading=floor_shading,
                        color=(220, 200, 170), rotate=(-90.0, 0.0, 0.0),
                        translate=(0.0, -1.5, 0.0)))
    cam = Camera(eye=(0.0, 3.0, 4.2), target=(0.0, -0.7, 0.0), fov=45.0, near=1.0, far=12.0)
    return Scene(Image(w, h, (0, 0, 0)), cam,
                 (Light(direction=light, ambient=0.25, shadows=shadows),),
                 RenderSettings(shadow_map_size=size), objs)


def test_matrices_fit_the_scene():
    """Every corner lands inside the light's clip box with room to spare, and depth grows
    along the direction of travel (the nearest caster has the smallest depth)."""
    rng = np.random.default_rng(1)
    world = rng.uniform(-3.0, 5.0, (200, 3, 3)) * [1.0, 0.2, 2.0]
    d = np.array([0.3, -0.8, 0.5])
    d /= np.linalg.norm(d)
    m = shadow_matrices(world, d[None])[0].astype(np.float64)
    q = np.c_[world.reshape(-1, 3), np.ones(600)] @ m.T
    assert np.allclose(q[:, 3], 1.0)
    assert np.abs(q[:, :3]).max() < 0.99
    # depth (window) = (distance from the light's eye - near) / (far - near)
    center, radius = scene_sphere(world)
    eye = center - 2.0 * radius * d
    dist = (world.reshape(-1, 3) - eye) @ d
    np.testing.assert_allclose(q[:, 2] * 0.5 + 0.5, (dist - NEAR * radius)
                               / ((FAR - NEAR) * radius), atol=1e-6)


@pytest.mark.parametrize("d", [(0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0),
                               (0.577, 0.577, -0.577)])
def test_light_view_never_degenerate(d):
    """Fitted to radius 2 around the origin: x and y scaled by 1 / r and orthogonal to the
    direction of travel, clip z growing along it by 2 / ((FAR - NEAR) r) = 1 / 3 per unit
    (so |det| = 1/2 * 1/2 * 1/3), and the center at the clip origin."""
    m = shadow_view_proj(np.array(d), np.zeros(3), 2.0)
    u = np.array(d) / np.linalg.norm(d)
    assert np.isfinite(m).all()
    # float64 products of unit vectors: a few ulps
    assert abs(np.linalg.det(m[:3, :3])) == pytest.approx(1.0 / 12.0, rel=1e-12)
    np.testing.assert_allclose(m[2, :3], u / 3.0, atol=1e-15)
    np.testing.assert_allclose(m[:2, :3] @ u, [0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(m[:2, :3], axis=1), [0.5, 0.5], rtol=1e-15)
    np.testing.assert_allclose(m[:, 3], [0.0, 0.0, 0.0, 1.0], atol=1e-15)


def test_map_holds_the_nearest_depth_at_the_lookup_texel():
    """The CPU's map (rows from the bottom) and shadow_coords agree: points of the lit
    cap of a sphere standing off the map's center read their own depth back (to the
    slope of their texel), floor points read the floor's, and the floor under the sphere
    reads the sphere's (smaller) depth. A map read upside down or mirrored would put the
    sphere's depths where the floor is."""
    at = np.array([1.2, 0.0, 0.7])
    prep = prepare_scene(_sphere_over_floor(size=256, at=tuple(at)))
    maps = shadow_maps(prep)
    assert maps.shape == (1, 256, 256) and maps.dtype == np.float32
    m = tuple(float(x) for x in prep.shadow_view_proj[0].ravel())
    rng = np.random.default_rng(3)
    cap = rng.normal(size=(200, 3))
    cap /= np.linalg.norm(cap, axis=1, keepdims=True)
    cap = cap[cap[:, 1] > 0.5]  # the cap facing the light (tan < 1.8)
    td = texel_depth(256)
    for p in at + cap * 0.999:  # just inside the tessellated surface
        x, y, d = shading.shadow_coords(m, tuple(p), 256.0)
        stored = maps[0, int(y), int(x)]
        assert abs(stored - d) < 3.0 * td, (p, stored, d)
    for p in ((-2.5, -1.5, -2.5), (-2.5, -1.5, 2.0), (2.8, -1.5, -2.8)):
        x, y, d = shading.shadow_coords(m, p, 256.0)
        assert abs(maps[0, int(y), int(x)] - d) < 2.0 * td, p
    x, y, d = shading.shadow_coords(m, tuple(at + [0.0, -1.5, 0.0]), 256.0)
    assert maps[0, int(y), int(x)] < d - 0.1
    # the map's corners are beyond the scene's box: nothing drawn there
    assert maps[0, 0, 0] == 1.0 and maps[0, -1, -1] == 1.0


def test_no_shadows_no_maps():
    prep = prepare_scene(_sphere_over_floor(shadows=False))
    assert prep.shadow_view_proj.shape == (0, 4, 4)
    assert shadow_maps(prep).shape[0] == 0


@pytest.mark.parametrize("shading_mode", ["flat", "gouraud", "phong"])
def test_shadow_under_the_sphere(shading_mode):
    """Under a light from straight above, the floor under the sphere is dark (ambient
    only) and the floor away from it keeps its lit color; the lit cap of the sphere is
    what it is without shadows (no self-shadowing acne)."""
    scene = _sphere_over_floor(shading_mode, floor_shading=shading_mode)
    lit = render(dataclasses.replace(scene, lights=(Light(direction=DOWN, ambient=0.25),)))
    shadowed = render(scene)
    floor = np.round(np.array([220, 200, 170]) * 0.25)
    # the floor point straight below the sphere: the image's column 80, the lowest
    # sphere-free row is found from the coverage of the floor-only rows
    col = shadowed.color[:, 80].astype(int)
    below = np.flatnonzero(np.abs(col - floor).max(axis=1) <= 1)
    assert below.size >= 5, "no shadow under the sphere"
    assert (np.abs(lit.color[below, 80].astype(int) - floor).max(axis=1) > 50).all()
    # the sphere's upper half (rows above its center) is unchanged
    top = slice(0, 40)
    assert np.array_equal(lit.color[top], shadowed.color[top])
    # far from the sphere the floor is lit in both
    assert np.array_equal(lit.color[-3:, :10], shadowed.color[-3:, :10])


def test_headlight_shadows_hide_behind_their_casters():
    """A light from the eye casts every shadow behind what casts it: the picture is the
    one without shadows, except where the bias cap allows self-shadowing (grazing
    faces, whose diffuse term is below 0.1)."""
    scene = _sphere_over_floor(light=None)
    scene = dataclasses.replace(scene, lights=(Light(None, 0.25, shadows=True),))
    a = render(scene).color.astype(int)
    b = render(dataclasses.replace(scene, lights=(Light(None, 0.25),))).color.astype(int)
    diff = np.abs(a - b).max(axis=-1)
    assert (diff > 0).mean() < 0.005 and diff.max() <= 26


def test_bias_formula():
    td = texel_depth(1024)
    n = (0.0, 1.0, 0.0)
    assert shading.shadow_bias(n, (0.0, -1.0, 0.0), td) == pytest.approx(
        td * SHADOW_BIAS_CONSTANT)
    s = np.sqrt(0.5)
    assert shading.shadow_bias(n, (s, -s, 0.0), td) == pytest.approx(
        td * (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE))
    assert shading.shadow_bias(n, (1.0, 0.0, 0.0), td) == pytest.approx(
        td * (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE * SHADOW_MAX_SLOPE))
    assert texel_depth(1024) == pytest.approx(2.0 / (1024 * (FAR - NEAR)))
    assert shading.shadow_visible(0.5, 0.01, 0.45) == 0.0
    assert shading.shadow_visible(0.5, 0.01, 0.495) == 1.0


def test_shadow_factor_outside_the_map_is_lit():
    maps = np.zeros((1, 4, 4), np.float32)  # everything in the map is nearer
    m = tuple(float(x) for x in np.eye(4).ravel())
    assert shading.shadow_factor(maps, 0, m, (0.0, 0.0, 0.5), 4.0, 0.0) == 0.0
    for p in ((1.5, 0.0, 0.5), (0.0, -1.01, 0.5), (-3.0, 3.0, 0.5)):
        assert shading.shadow_factor(maps, 0, m, p, 4.0, 0.0) == 1.0


def test_gouraud_highlight_of_a_shadowing_light_is_shadowed():
    """Gouraud's corner highlight of a shadowing light is multiplied by the pixel's
    shadow factor: a shiny floor in the sphere's shadow has no highlight."""
    scene = _sphere_over_floor("gouraud", floor_shading="gouraud")
    objs = tuple(dataclasses.replace(o, specular=(1.0, 1.0, 1.0), shininess=1.0)
                 for o in scene.objects)
    shiny = dataclasses.replace(scene, objects=objs)
    a = render(shiny).color.astype(int)
    matte = render(scene).color.astype(int)
    col = a[:, 80]
    floor = np.round(np.array([220, 200, 170]) * 0.25)
    assert (np.abs(col - floor).max(axis=1) <= 1).sum() >= 5  # the shadow: ambient only
    assert (a >= matte).all() and (a > matte).any()


def test_scene_keys_and_flag(tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    p = tmp_path / "s.toml"
    p.write_text("[[light]]\ndirection = [0, -1, 0]\nshadows = true\n[render]\n"
                 "shadow_map_size = 64\n[[object]]\nmesh = \"m.obj\"\n")
    s = load_scene(p)
    assert s.lights[0].shadows and s.render.shadow_map_size == 64
    prep = prepare_scene(s)
    assert prep.shadow_view_proj.shape == (1, 4, 4)
    # --shadows: every directional light; the default headlight becomes one
    p.write_text("[[object]]\nmesh = \"m.obj\"\n")
    s = apply_overrides(load_scene(p), shadows=True)
    assert len(s.lights) == 1 and s.lights[0].shadows and s.lights[0].direction is None
    s = apply_overrides(load_scene(p), shadows=True, light=(0.0, -1.0, 0.0))
    assert s.lights[0].direction == (0.0, -1.0, 0.0) and s.lights[0].shadows
    p.write_text("[[light]]\ntype = \"point\"\nposition = [0, 0, 2]\n[[object]]\n"
                 "mesh = \"m.obj\"\n")
    with pytest.raises(RasterlabError, match="no directional light"):
        apply_overrides(load_scene(p), shadows=True)
    p.write_text("".join("[[light]]\n" for _ in range(5)) + "[[object]]\nmesh = \"m.obj\"\n")
    with pytest.raises(RasterlabError, match="at most 4"):
        apply_overrides(load_scene(p), shadows=True)


def test_both_faces_cast():
    prep = prepare_scene(quad_over_floor_scene())
    maps = shadow_maps(prep)
    m = tuple(float(x) for x in prep.shadow_view_proj[0].ravel())
    x, y, d = shading.shadow_coords(m, (0.4, -1.5, -0.3), 256.0)
    # by hand (§8): the box is x, z -3..3 and y -1.5..0, so c_y = -0.75 and
    # r = |(6, 1.5, 6)| / 2; the eye is 2 r above c, the depth range 0.5 r .. 3.5 r: the
    # quad (y = 0) is at window depth (1.5 r - 0.75) / (3 r), the floor at
    # (1.5 r + 0.75) / (3 r); float32 matrices and map: 1e-6
    r = np.sqrt(6.0**2 + 1.5**2 + 6.0**2) / 2.0
    assert d == pytest.approx(0.5 + 0.25 / r, abs=1e-6)
    assert maps[0, int(y), int(x)] == pytest.approx(0.5 - 0.25 / r, abs=1e-6)  # the quad's


def test_fit_is_the_box_of_the_corners_not_their_mean():
    """§8's fit on a skewed scene: 99 small triangles at the origin and one big one. The
    box is x 0..4, y 0..2, z -6..0, so c = (2, 1, -3) and r = |(4, 2, 6)| / 2 = sqrt(14);
    the corners' mean (about (0.017, 0.008, -0.02)) is nowhere near it. The same in
    float32 (the extremes are exact there)."""
    small = [[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.01, 0.0]]
    big = [[4.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, -6.0]]
    world = np.array([small] * 99 + [big])
    for w in (world, world.astype(np.float32)):
        center, radius = scene_sphere(w)
        assert center.tolist() == [2.0, 1.0, -3.0]
        # sqrt(16 + 4 + 36) / 2: the same real number, float64 rounding apart
        assert radius == pytest.approx(np.sqrt(14.0), rel=1e-15)
    # the light's clip space: the box's center at the middle of the map and of its depth
    # range (the eye is 2 r before it, the range 0.5 r .. 3.5 r)
    d = np.array([0.0, -1.0, 0.0])
    m = shadow_matrices(world, d[None])[0].astype(np.float64)
    q = m @ [2.0, 1.0, -3.0, 1.0]
    np.testing.assert_allclose(q, [0.0, 0.0, 0.0, 1.0], atol=1e-6)  # float32 matrix
    q = m @ [4.0, 2.0, 0.0, 1.0]  # 1 above c: 2 r - 1 from the eye, (1.5 r - 1) / (3 r)
    assert q[2] * 0.5 + 0.5 == pytest.approx(0.5 - 1.0 / (3.0 * np.sqrt(14.0)), abs=1e-6)


def test_fit_radius_is_the_half_diagonal_of_the_box():
    """An octahedron of half-width 1 around (10, 0, 0), its +x tip repeated 50 times: the
    box is 2 wide in each axis, c = (10, 0, 0) and r = sqrt(3) (the box's half diagonal),
    not 1 (the farthest corner from c) and not centered on the mean (10.9, 0, 0)."""
    tips = [[11.0, 0.0, 0.0], [9.0, 0.0, 0.0], [10.0, 1.0, 0.0], [10.0, -1.0, 0.0],
            [10.0, 0.0, 1.0], [10.0, 0.0, -1.0]]
    world = np.array(tips + [[11.0, 0.0, 0.0]] * 48).reshape(-1, 3, 3)
    center, radius = scene_sphere(world)
    assert center.tolist() == [10.0, 0.0, 0.0]
    assert radius == pytest.approx(np.sqrt(3.0), rel=1e-15)
    # no corners: radius 1 around the origin; one point: the 1e-6 floor
    center, radius = scene_sphere(np.zeros((0, 3, 3)))
    assert center.tolist() == [0.0, 0.0, 0.0] and radius == 1.0
    center, radius = scene_sphere(np.full((1, 3, 3), 5.0))
    assert center.tolist() == [5.0, 5.0, 5.0] and radius == 1e-6


def _box_on_floor(shading: str, size: int = 128) -> Scene:
    """A unit box standing on a floor (its bottom face at the floor: a contact shadow),
    both in ``shading``, under a light from above and the side (about 45 degrees), seen
    from the side its shadow falls on; a 128² map, so that a texel depth is wide."""
    objs = (SceneObject(mesh=shapes.box(1.0), shading=shading, color=(120, 160, 220),
                        translate=(0.0, -1.0, 0.0)),
            SceneObject(mesh=shapes.grid_plane(8, 8, (6.0, 6.0)), shading=shading,
                        color=(220, 200, 170), rotate=(-90.0, 0.0, 0.0),
                        translate=(0.0, -1.5, 0.0)))
    cam = Camera(eye=(2.2, 1.2, 3.2), target=(0.6, -1.5, 0.0), fov=45.0, near=0.5, far=12.0)
    light = Light(direction=(1.0, -1.0, -0.3), ambient=0.25, shadows=True)
    return Scene(Image(160, 120, (0, 0, 0)), cam, (light,),
                 RenderSettings(shadow_map_size=size), objs)


def test_the_bias_is_the_face_normals_in_every_shading_mode():
    """§8: the bias is slope-scaled by the receiving triangle's FACE normal whatever the
    shading mode. On a flat floor under a directional light the three modes light the
    floor alike, so the contact shadow at the box's foot (where the bias decides which
    texels shadow) must be the same strip in all three: a receiver biased by another
    normal (say none: the capped slope, 11 texel depths) leaves a lit strip there."""
    frames = {m: render(_box_on_floor(m)) for m in ("flat", "gouraud", "phong")}
    ids = frames["flat"].object_id
    floor = ids == 1
    for m in ("gouraud", "phong"):
        assert np.array_equal(frames[m].object_id, ids)
    # the floor's lit and shadowed pixels: lit ones are far above the ambient level
    ambient = np.round(np.array([220, 200, 170]) * 0.25)
    shade = {m: np.abs(f.color.astype(int) - ambient).max(axis=-1) <= 2
             for m, f in frames.items()}
    assert (shade["flat"] & floor).sum() >= 200, "no shadow of the box on the floor"
    for m in ("gouraud", "phong"):
        differ = (shade[m] != shade["flat"]) & floor
        assert differ.sum() <= 3, f"{m}: {differ.sum()} floor pixels shadowed unlike flat's"


@pytest.mark.parametrize("shading_mode", ["flat", "gouraud", "phong"])
def test_shadows_leave_the_lit_side_of_a_shiny_object_alone(shading_mode):
    """Turning a light's shadows on changes only pixels in its shadow: the sphere's lit
    cap, with a highlight of the shadowing light and a point light beside it (lit at the
    pixel, flat: at the face's center, with or without shadows), is the same picture."""
    scene = _sphere_over_floor(shading_mode, floor_shading=shading_mode)
    objs = tuple(dataclasses.replace(o, specular=(0.6, 0.6, 0.6), shininess=16.0)
                 for o in scene.objects)
    point = Light(type="point", position=(1.5, 1.0, 1.5), color=(200, 200, 255), ambient=0.0)
    key = Light(direction=DOWN, ambient=0.25, shadows=True)
    shadowed = render(dataclasses.replace(scene, objects=objs, lights=(key, point)))
    lit = render(dataclasses.replace(scene, objects=objs,
                                     lights=(dataclasses.replace(key, shadows=False), point)))
    top = slice(0, 40)  # the sphere's upper half: no shadow of the down light falls there
    assert (lit.object_id[top] == 0).sum() > 500
    assert np.array_equal(lit.color[top], shadowed.color[top])
