"""Lights and materials (docs/contract.md §3, §8): scene keys, MTL values, mirrors, and the
CPU image against the formula."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cpu_raster.render import render
from rasterlab import shapes
from rasterlab.errors import RasterlabError
from rasterlab.io.obj import load_obj
from rasterlab.prepare import LIGHT_DIRECTION, LIGHT_RADIANCE, prepare_scene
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
from tests.helpers import KA_QUAD_PIXEL, ka_quad_scene
from tests.light_reference import (
    LightScene,
    LightSpec,
    check_against_reference,
    reference,
)


def write(tmp_path, text: str, name: str = "scene.toml"):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    p = tmp_path / name
    p.write_text(text)
    return p


def test_light_tables(tmp_path):
    s = load_scene(write(tmp_path, """
[[light]]
direction = [0, -1, 0]
color = [255, 128, 0]
intensity = 0.5
ambient = 0.1
[[light]]
type = "point"
position = [1, 2, 3]
attenuation = [1, 0.5, 0.25]
ambient = 0.05
[[object]]
mesh = "m.obj"
specular = 0.25
shininess = 8
"""))
    assert len(s.lights) == 2
    assert s.lights[0] == Light(direction=(0.0, -1.0, 0.0), color=(255, 128, 0),
                                intensity=0.5, ambient=0.1)
    assert s.lights[1].type == "point" and s.lights[1].position == (1.0, 2.0, 3.0)
    assert s.ambient == pytest.approx(0.15)
    o = s.objects[0]
    assert o.specular == (0.25, 0.25, 0.25) and o.shininess == 8.0
    prep = prepare_scene(s)
    np.testing.assert_allclose(prep.lights[0, LIGHT_RADIANCE], [0.5, 128 / 255 * 0.5, 0.0])


def test_a_single_light_table_is_one_light(tmp_path):
    s = load_scene(write(tmp_path, "[light]\ndirection = [0, 0, -1]\nambient = 0.2\n"
                                   "[[object]]\nmesh = \"m.obj\"\n"))
    assert s.lights == (Light((0.0, 0.0, -1.0), 0.2),) and s.ambient == 0.2
    s = load_scene(write(tmp_path, "[light]\ntype = \"point\"\nposition = [0, 0, 2]\n"
                                   "[[object]]\nmesh = \"m.obj\"\n"))
    assert len(s.lights) == 1 and s.lights[0].type == "point"


@pytest.mark.parametrize("text, words", [
    ("[[light]]\ntype = \"spot\"\n", "type"),
    ("[[light]]\ntype = \"point\"\n", "needs a position"),
    ("[[light]]\ndirection = [0, 0, 0]\n", "zero"),
    ("[[light]]\ntype = \"point\"\nposition = [0, 0, 1]\nshadows = true\n", "shadows"),
    ("".join("[[light]]\nshadows = true\n" for _ in range(5)), "at most 4 lights cast"),
    ("[render]\nconventions = \"course\"\n[camera]\nfx = 100.0\nfy = 100.0\ncx = 50.0\n"
     "cy = 50.0\n[light]\ndirection = [0, 0, -1]\nshadows = true\n", "no meaning"),
    ("[[light]]\nposition = [0, 0, 1]\n", "point light"),
    ("[[light]]\nintensity = -1\n", "intensity"),
    ("[[light]]\ncolour = [1, 2, 3]\n", "did you mean 'color'"),
    ("[[light]]\nambient = 0.6\n[[light]]\nambient = 0.6\n", "add up"),
    ("".join("[[light]]\n" for _ in range(9)), "1 to 8"),
])
def test_light_errors_name_the_key(tmp_path, text, words):
    with pytest.raises(RasterlabError, match=words) as e:
        load_scene(write(tmp_path, text + "[[object]]\nmesh = \"m.obj\"\n"))
    assert e.value.file is not None


@pytest.mark.parametrize("key, value, words", [
    ("specular", "1.5", "0..1"), ("specular", "[1, 2]", "3 integers"),
    ("shininess", "-1", "0..10000"), ("specular_map", "\"nope.png\"", "no such file"),
])
def test_material_errors(tmp_path, key, value, words):
    with pytest.raises(RasterlabError, match=words):
        load_scene(write(tmp_path, f"[[object]]\nmesh = \"m.obj\"\n{key} = {value}\n"))


def test_render_keys(tmp_path):
    s = load_scene(write(tmp_path, "[render]\nspecular = \"phong\"\nshadow_map_size = 512\n"
                                   "[[object]]\nmesh = \"m.obj\"\n"))
    assert s.render.specular == "phong" and s.render.shadow_map_size == 512
    with pytest.raises(RasterlabError, match="specular"):
        load_scene(write(tmp_path, "[render]\nspecular = \"cook\"\n[[object]]\nmesh = \"m.obj\"\n"))


def test_mtl_ks_ns_ka_map_ks(tmp_path):
    from PIL import Image as PILImage

    PILImage.new("RGB", (2, 2), (128, 128, 128)).save(tmp_path / "s.png")
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 1 0 0\nKs 0.5 0.25 0\nNs 64\nKa 0.2 0.2 0.2\n"
                                    "map_Ks s.png\n")
    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\n"
                                    "f 1 2 3\n")
    m = load_obj(tmp_path / "m.obj").materials[0]
    assert m.ks == (0.5, 0.25, 0.0) and m.ns == 64.0 and m.ka == (0.2, 0.2, 0.2)
    assert m.map_ks == (tmp_path / "s.png").resolve()
    scene = Scene(Image(8, 8), Camera(), (Light(),), RenderSettings(),
                  (SceneObject(mesh=tmp_path / "m.obj"),))
    o = prepare_scene(scene).objects[0]
    np.testing.assert_allclose(o.specular, [0.5, 0.25, 0.0])
    assert o.shininess == 64.0 and o.specular_map is not None
    np.testing.assert_allclose(o.ambient_color, [0.2, 0.2, 0.2], rtol=1e-6)
    # the scene's keys win
    scene = dataclasses.replace(scene, objects=(SceneObject(
        mesh=tmp_path / "m.obj", specular=(0.1, 0.1, 0.1), shininess=4.0,
        use_mtl_specular_map=False),))
    o = prepare_scene(scene).objects[0]
    np.testing.assert_allclose(o.specular, [0.1] * 3)
    assert o.shininess == 4.0 and o.specular_map is None


def test_mtl_bad_ns_is_an_error_with_its_line(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl a\nNs lots\n")
    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(RasterlabError, match="Ns") as e:
        load_obj(tmp_path / "m.obj")
    assert e.value.line == 2


def _sphere_scene(**obj):
    return Scene(Image(96, 96, (0, 0, 0)), Camera(eye=(0.0, 0.0, 3.0), near=1.0, far=5.0),
                 (Light((0.0, 0.0, -1.0)),), RenderSettings(),
                 (SceneObject(mesh=shapes.uv_sphere(64, 128), shading="phong", **obj),))


def test_highlight_is_at_the_mirror_point_and_adds_light():
    grey = (100, 100, 100)  # so that the matte image does not saturate
    matte = render(_sphere_scene(color=grey)).color.astype(int)
    shiny = render(_sphere_scene(color=grey, specular=(0.8, 0.8, 0.8),
                                 shininess=64.0)).color.astype(int)
    assert np.all(shiny >= matte)
    d = (shiny - matte).sum(axis=2)
    jj, ii = np.mgrid[0:96, 0:96]
    j, i = (d * jj).sum() / d.sum(), (d * ii).sum() / d.sum()
    assert abs(j - 47.5) <= 1.0 and abs(i - 47.5) <= 1.0  # head-on light: the center
    assert d.max() > 300 and d[5, 5] == 0


def test_blinn_and_phong_differ_only_in_the_highlight():
    """Blinn and Phong pictures of one scene each match the independent reference
    (tests/light_reference.py, 1 LSB), and the references differ only in the highlights,
    by more than 20 LSB somewhere (the two models put different highlights there)."""
    scene = LightScene((LightSpec(False, (0.0, -0.6, -0.8), (255, 255, 255), 0.9),),
                       sphere_ks=(0.6, 0.6, 0.6), floor_ks=(0.0, 0.0, 0.0), shininess=16.0)
    refs = {}
    for model in ("blinn", "phong"):
        ls = dataclasses.replace(scene, model=model)
        f = render(ls.scene())
        refs[model] = reference(ls)
        check_against_reference(f.color, f.coverage, refs[model], f"lights-{model}")
    a, b = (refs[m].color.astype(int) for m in ("blinn", "phong"))
    d = np.abs(a - b).max(axis=2)
    assert d[refs["blinn"].obj == 1].max() == 0  # the floor: ks = 0, no highlight
    assert d.max() > 20


def test_point_light_falls_off_with_attenuation():
    near = Light(type="point", position=(0.0, 0.0, 2.0), attenuation=(1.0, 0.0, 1.0))
    far = dataclasses.replace(near, position=(0.0, 0.0, 4.0))
    a = render(dataclasses.replace(_sphere_scene(), lights=(near,))).color
    b = render(dataclasses.replace(_sphere_scene(), lights=(far,))).color
    # center pixel: -n.l = 1; distances 1 and 3: 1 / (1 + 1) and 1 / (1 + 9)
    assert abs(int(a[48, 48, 0]) - round(255 * 0.5)) <= 2
    assert abs(int(b[48, 48, 0]) - round(255 * 0.1)) <= 2


def test_two_lights_add_and_colors_multiply():
    red = Light(direction=(0.0, 0.0, -1.0), color=(255, 0, 0), intensity=0.5)
    blue = Light(direction=(0.0, 0.0, -1.0), color=(0, 0, 255), intensity=0.25)
    c = render(dataclasses.replace(_sphere_scene(), lights=(red, blue))).color[48, 48]
    assert abs(int(c[0]) - 128) <= 1 and c[1] == 0 and abs(int(c[2]) - 64) <= 1


def test_one_white_light_is_the_lectures_image_byte_for_byte():
    s = _sphere_scene()
    assert np.array_equal(
        render(s).color,
        render(dataclasses.replace(s, lights=(Light(direction=(0.0, 0.0, -1.0)),))).color)


@pytest.mark.parametrize("scale", [(-1.0, 1.0, 1.0), (1.0, -1.0, 1.0), (-1.0, -1.0, -1.0)])
def test_a_mirrored_object_is_the_mirrored_mesh(scale):
    base = shapes.uv_sphere(16, 32)
    pos = base.positions.copy()
    pos[:, 0] += 0.4 * pos[:, 1] ** 2  # asymmetric
    mesh = dataclasses.replace(base, positions=pos)
    order = [0, 2, 1]
    mirrored = dataclasses.replace(mesh, positions=pos * scale,
                                   face_pos=mesh.face_pos[:, order],
                                   face_uv=mesh.face_uv[:, order],
                                   face_nrm=mesh.face_nrm[:, order])
    s = _sphere_scene()
    obj = SceneObject(mesh=mesh, shading="phong", normals="average", scale=scale,
                      specular=(0.3, 0.3, 0.3))
    a = render(dataclasses.replace(s, objects=(obj,)))
    b = render(dataclasses.replace(s, objects=(dataclasses.replace(
        obj, mesh=mirrored, scale=(1.0, 1.0, 1.0)),)))
    assert a.coverage.sum() > 1000
    assert np.array_equal(a.color, b.color)  # not inside out: the same picture
    assert prepare_scene(dataclasses.replace(s, objects=(obj,))).objects[0].mirrored is (
        math.prod(scale) < 0)


def test_overrides_specular_and_light():
    s = apply_overrides(_sphere_scene(), specular=(0.5, 12.0))
    assert s.objects[0].specular == (0.5, 0.5, 0.5) and s.objects[0].shininess == 12.0
    two = dataclasses.replace(s, lights=(
        Light(type="point", position=(0.0, 0.0, 2.0)), Light(color=(9, 9, 9))))
    moved = apply_overrides(two, light=(1.0, 0.0, 0.0))
    assert moved.lights[0] == Light(direction=(1.0, 0.0, 0.0))
    assert moved.lights[1] == two.lights[1]
    with pytest.raises(RasterlabError, match="--specular"):
        apply_overrides(_sphere_scene(), specular=(2.0, None))


@pytest.mark.parametrize("shading", ["flat", "gouraud"])
def test_gouraud_and_flat_with_highlights_draw(shading):
    """Flat and Gouraud highlights: the CPU's picture matches the independent reference
    (tests/light_reference.py, 1 LSB) with ks = 0.8 and with ks = 0, and the reference's
    highlight adds more than 50 LSB somewhere on the sphere."""
    scene = LightScene((LightSpec(False, (0.0, -0.6, -0.8), (255, 255, 255), 0.8),),
                       sphere_shading=shading, floor_shading=shading, shininess=8.0)
    refs = []
    for ks in ((0.8, 0.8, 0.8), (0.0, 0.0, 0.0)):
        ls = dataclasses.replace(scene, sphere_ks=ks)
        f = render(ls.scene())
        refs.append(reference(ls))
        check_against_reference(f.color, f.coverage, refs[-1], f"lights-{shading}-{ks[0]}")
    added = refs[0].color.astype(int) - refs[1].color
    assert added.min() >= 0 and added[refs[0].obj == 0].max() > 50


@pytest.mark.parametrize("shading", ["gouraud", "phong", "flat"])
def test_a_colored_light_colors_its_highlight(shading):
    """Under one light of color (140, 84, 42), no ambient, a white object's every pixel,
    highlight included, is that color times one number: R : G : B = 140 : 84 : 42 (to the
    rounding of 8 bits). A highlight that forgot the light's color would be whiter."""
    scene = _sphere_scene(specular=(0.5, 0.5, 0.5), shininess=6.0)
    scene = dataclasses.replace(
        scene, objects=tuple(dataclasses.replace(o, shading=shading) for o in scene.objects),
        lights=(Light(direction=(-0.3, -0.2, -0.93), color=(140, 84, 42)),))
    c = render(scene).color.astype(float)
    lit = c[..., 0] > 40
    assert lit.sum() > 500 and c[..., 0].max() < 255  # not saturated
    np.testing.assert_allclose(c[lit, 1], c[lit, 0] * 0.6, atol=1.0)
    np.testing.assert_allclose(c[lit, 2], c[lit, 0] * 0.3, atol=1.0)


def test_a_scene_has_one_to_eight_lights_and_their_ambient_adds_up():
    s = Scene(lights=[Light(ambient=0.25), Light(type="point", ambient=0.5)])
    assert isinstance(s.lights, tuple) and s.ambient == 0.75
    assert Scene().lights == (Light(),) and Scene().ambient == 0.0
    with pytest.raises(RasterlabError, match="1 to 8 lights"):
        Scene(lights=())
    with pytest.raises(RasterlabError, match="1 to 8 lights"):
        Scene(lights=(Light(),) * 9)
    with pytest.raises(RasterlabError, match="tuple of Light"):
        Scene(lights=Light())


def test_mtl_values_unset_defaults_and_channel_order(tmp_path):
    """The MTL's part of an object's material (docs/contract.md §3 and §8, the prepared
    values both backends draw with), each number written down by hand:

    - material ``t`` (on 3 of 4 faces, so the object's): ``Kd 0.5 0.25 1`` with a map_Kd
      texture (the texture alone is the base: color 255 / 255 = 1, Kd not multiplied in),
      ``Ka 0 0 0`` (what exporters write for "no ambient color": counts as unset, Ka = 1),
      no Ks, no Ns (shininess 32), and a map_Ks (a specular map alone: ks = 1 per channel,
      the map being ks per texel) whose texel is another color than map_Kd's;
    - material ``u``: ``Kd 0.5 0.25 1`` and ``Ks 0.1 0.2 0.3``, ``Ka 0.3 0.2 0.1`` read in
      r g b order, ``Ns 20000`` clamped to 10000 (``Ns -3`` to 0) with a warning."""
    from PIL import Image as PILImage

    PILImage.new("RGB", (2, 2), (10, 20, 30)).save(tmp_path / "kd.png")
    PILImage.new("RGB", (2, 2), (200, 150, 100)).save(tmp_path / "ks.png")
    (tmp_path / "m.mtl").write_text(
        "newmtl t\nKd 0.5 0.25 1\nKa 0 0 0\nmap_Kd kd.png\nmap_Ks ks.png\n"
        "newmtl u\nKd 0.5 0.25 1\nKs 0.1 0.2 0.3\nKa 0.3 0.2 0.1\nNs 20000\n"
        "newmtl v\nNs -3\n")
    quad = "vt 0 0\nvt 1 0\nvt 0 1\n"
    (tmp_path / "t.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n" + quad
                                    + "usemtl t\nf 1/1 2/2 3/3\nf 1/1 2/2 3/3\nf 1/1 2/2 3/3\n"
                                    "usemtl u\nf 1/1 2/2 3/3\n")
    (tmp_path / "u.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                    "usemtl u\nf 1 2 3\n")
    mesh = load_obj(tmp_path / "u.obj")
    u = mesh.materials[0]
    assert (u.kd, u.ks, u.ka, u.ns) == ((0.5, 0.25, 1.0), (0.1, 0.2, 0.3), (0.3, 0.2, 0.1),
                                        10000.0)
    assert any("Ns 20000" in w and "clamped" in w for w in mesh.warnings)
    (tmp_path / "v.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                    "usemtl v\nf 1 2 3\n")
    assert [m.ns for m in load_obj(tmp_path / "v.obj").materials if m.name == "v"] == [0.0]
    scene = Scene(Image(8, 8), Camera(), (Light(),), RenderSettings(),
                  (SceneObject(mesh=tmp_path / "t.obj"), SceneObject(mesh=tmp_path / "u.obj"),
                   SceneObject(mesh=tmp_path / "u.obj", color=(255, 128, 0))))
    t_obj, u_obj, u_red = prepare_scene(scene).objects
    # t: float32 of exact decimals (1e-7 relative)
    np.testing.assert_allclose(t_obj.color, [1.0, 1.0, 1.0], rtol=1e-7)
    assert t_obj.texture is not None and t_obj.texture[0, 0].tolist() == [10, 20, 30]
    np.testing.assert_allclose(t_obj.ambient_color, [1.0, 1.0, 1.0], rtol=1e-7)
    assert t_obj.shininess == 32.0
    np.testing.assert_allclose(t_obj.specular, [1.0, 1.0, 1.0], rtol=1e-7)
    assert t_obj.specular_map is not None and t_obj.specular_map[0, 0].tolist() == [200, 150,
                                                                                    100]
    # u: untextured, so the color is color / 255 times Kd
    np.testing.assert_allclose(u_obj.color, [0.5, 0.25, 1.0], rtol=1e-7)
    np.testing.assert_allclose(u_red.color, [0.5, 0.25 * 128 / 255, 0.0], rtol=1e-6)
    np.testing.assert_allclose(u_obj.specular, [0.1, 0.2, 0.3], rtol=1e-6)
    np.testing.assert_allclose(u_obj.ambient_color, [0.3, 0.2, 0.1], rtol=1e-6)
    assert u_obj.shininess == 10000.0 and u_obj.specular_map is None


def test_the_mtl_ka_scales_the_ambient_term(tmp_path):
    """The CPU draws b · ambient · Ka (tests/helpers.ka_quad_scene: every pixel by hand)."""
    f = render(ka_quad_scene(tmp_path))
    assert f.coverage.all()
    assert (f.color.reshape(-1, 3) == KA_QUAD_PIXEL).all(), np.unique(f.color.reshape(-1, 3),
                                                                    axis=0)


def test_a_directional_light_without_direction_travels_along_the_view():
    """docs/contract.md §3: without a direction a directional light is the headlight, the
    camera's viewing direction (eye -> target): for the eye at (1, 2, 3) looking at the
    origin, l = -(1, 2, 3) / sqrt(14), both for ``[light]`` and for a ``[[light]]``. A
    sphere lit by it is lit where it faces the camera: the center pixel's normal points
    at the eye, -n·l = 1 there (to the sphere's tessellation: cos of a few degrees), so
    the pixel is nearly the object's color (ambient 0)."""
    cam = Camera(eye=(1.0, 2.0, 3.0), target=(0.0, 0.0, 0.0), fov=30.0, near=1.0, far=8.0)
    sphere = SceneObject(mesh=shapes.uv_sphere(24, 48), shading="phong", color=(200, 160, 120))
    want = -np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    for lights in ((Light(None, 0.0),), (Light(color=(255, 255, 255)),
                                          Light(direction=(0.0, -1.0, 0.0)))):
        scene = Scene(Image(33, 33, (0, 0, 0)), cam, lights, RenderSettings(), (sphere,))
        rows = prepare_scene(scene).lights
        np.testing.assert_allclose(rows[0, LIGHT_DIRECTION], want, rtol=0, atol=1e-12)
    one = dataclasses.replace(scene, lights=(Light(None, 0.0),))
    center = render(one).color[16, 16].astype(int)
    assert (center >= np.array([200, 160, 120]) * 0.98).all(), center
