"""load_scene / apply_overrides, and the CLI's parse_size / parse_vec3 (docs/contract.md §2, §3)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from rasterlab.commands.args import parse_size, parse_vec3
from rasterlab.errors import RasterlabError
from rasterlab.scene import (
    Camera,
    Image,
    Light,
    RenderSettings,
    Scene,
    SceneObject,
    apply_overrides,
    default_camera,
    load_scene,
)

CUBE_OBJ = """\
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 3
v 1 -1 3
v 1 1 3
v -1 1 3
f 1 2 3
f 1 3 4
f 5 6 7
f 5 7 8
"""


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """A scene folder with a mesh, a texture and a normal map in sub-folders."""
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "thing.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "textures").mkdir()
    (tmp_path / "textures" / "thing.png").write_bytes(b"not really a png")
    (tmp_path / "textures" / "thing_nm.png").write_bytes(b"not really a png")
    return tmp_path


def write_scene(folder: Path, text: str, name: str = "scene.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


MINIMAL = '[[object]]\nmesh = "models/thing.obj"\n'


def load_text(folder: Path, text: str) -> Scene:
    return load_scene(write_scene(folder, text))


def error_of(folder: Path, text: str) -> RasterlabError:
    with pytest.raises(RasterlabError) as info:
        load_text(folder, text)
    return info.value


FULL = """\
[image]
width = 320
height = 200
background = [10, 20, 30]

[camera]
eye = [1, 2, 5]
target = [0.0, 0.5, 0.0]
up = [0.0, 1.0, 0.0]
fov = 60
near = 0.5
far = 50.0

[light]
direction = [0.0, -1.0, -1.0]
ambient = 0.25

[render]
interpolation = "affine"
filter = "bilinear"
wrap = "clamp"
cull = "none"

[[object]]
mesh = "models/thing.obj"
shading = "gouraud"
normals = "average"
texture = "textures/thing.png"
normal_map = "textures/thing_nm.png"
color = [200, 100, 50]
translate = [1, 2, 3]
quaternion = [2.0, 0.0, 0.0, 0.0]
scale = 2

[[object]]
mesh = "models/thing.obj"
texture = "none"
rotate = [0, 30, 0]
scale = [1, 2, 3]
"""


# ------------------------------------------------------------------------------------------
# Good files
# ------------------------------------------------------------------------------------------


def test_full_scene_round_trips(folder: Path) -> None:
    path = write_scene(folder, FULL)
    scene = load_scene(path)
    assert scene.source == path.resolve()
    assert scene.image == Image(width=320, height=200, background=(10, 20, 30))
    assert scene.camera == Camera(
        eye=(1.0, 2.0, 5.0),
        target=(0.0, 0.5, 0.0),
        up=(0.0, 1.0, 0.0),
        fov=60.0,
        near=0.5,
        far=50.0,
    )
    assert scene.lights == (Light(direction=(0.0, -1.0, -1.0), ambient=0.25),)
    assert scene.render == RenderSettings("affine", "bilinear", "clamp", "none")
    assert len(scene.objects) == 2
    a, b = scene.objects
    assert a.mesh == (folder / "models" / "thing.obj").resolve()
    assert a.mesh.is_absolute()
    assert a.texture == (folder / "textures" / "thing.png").resolve()
    assert a.normal_map == (folder / "textures" / "thing_nm.png").resolve()
    assert a.use_mtl_texture is True
    assert (a.shading, a.normals, a.color) == ("gouraud", "average", (200, 100, 50))
    assert a.translate == (1.0, 2.0, 3.0)
    assert a.quaternion == (1.0, 0.0, 0.0, 0.0)  # normalised
    assert a.scale == (2.0, 2.0, 2.0)  # number -> 3-tuple
    assert b.texture is None and b.use_mtl_texture is False
    assert b.rotate == (0.0, 30.0, 0.0) and b.quaternion is None
    assert b.scale == (1.0, 2.0, 3.0)
    assert b.shading == "phong" and b.normals == "auto" and b.normal_map is None


def test_values_are_python_numbers(folder: Path) -> None:
    scene = load_text(folder, FULL)
    for value in (*scene.camera.eye, scene.camera.fov, scene.camera.near, scene.ambient):
        assert type(value) is float
    for value in (*scene.image.background, *scene.objects[0].color, scene.image.width):
        assert type(value) is int
    assert all(type(x) is float for x in scene.objects[0].quaternion or ())


def test_quaternion_normalised_in_general(folder: Path) -> None:
    scene = load_text(folder, MINIMAL + "quaternion = [1, 1, 1, 1]\n")
    assert scene.objects[0].quaternion == pytest.approx((0.5, 0.5, 0.5, 0.5))


def test_intrinsics_camera_has_no_fov(folder: Path) -> None:
    text = "[camera]\nfx = 5000\nfy = 4000.5\ncx = 400\ncy = 300.25\n" + MINIMAL
    cam = load_text(folder, text).camera
    assert cam.fov is None
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (5000.0, 4000.5, 400.0, 300.25)


def test_defaults_when_tables_missing(folder: Path) -> None:
    scene = load_text(folder, MINIMAL)
    assert scene.image == Image(800, 600, (0, 0, 0))
    assert scene.camera == Camera()
    assert scene.camera.fov == 45.0 and scene.camera.eye == (0.0, 0.0, 3.0)
    assert scene.lights == (Light(),) and scene.ambient == 0.0
    assert scene.render == RenderSettings("perspective", "nearest", "repeat", "back")
    (obj,) = scene.objects
    assert obj == SceneObject(mesh=(folder / "models" / "thing.obj").resolve())
    assert obj.texture is None and obj.use_mtl_texture is True


def test_partial_tables_keep_other_defaults(folder: Path) -> None:
    scene = load_text(folder, "[image]\nwidth = 64\n[camera]\nnear = 1\n" + MINIMAL)
    assert (scene.image.width, scene.image.height) == (64, 600)
    assert scene.camera.near == 1.0 and scene.camera.far == 100.0


def test_normal_map_none_means_none(folder: Path) -> None:
    scene = load_text(folder, MINIMAL + 'normal_map = "none"\n')
    assert scene.objects[0].normal_map is None


def test_absolute_and_parent_relative_paths(folder: Path) -> None:
    sub = folder / "scenes"
    sub.mkdir()
    mesh = (folder / "models" / "thing.obj").resolve()
    text = f'[[object]]\nmesh = "../models/thing.obj"\n[[object]]\nmesh = "{mesh.as_posix()}"\n'
    scene = load_scene(write_scene(sub, text))
    assert [o.mesh for o in scene.objects] == [mesh, mesh]


# ------------------------------------------------------------------------------------------
# Errors in the file: each names the key
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "parts", "line"),
    [
        ("[camera]\nfvo = 30\n" + MINIMAL, ["[camera]", "unknown key 'fvo'", "fov"], 2),
        ("[imag]\nwidth = 3\n" + MINIMAL, ["'imag'", "image"], 1),
        (MINIMAL + "colour = [1, 2, 3]\n", ["[[object]] #1", "unknown key 'colour'"], 3),
        ("[render]\nfilters = 'nearest'\n" + MINIMAL, ["[render]", "'filters'"], 2),
        ("[light]\n\n  dir = [0, 0, 1]\n" + MINIMAL, ["[light]", "'dir'"], 3),
        (MINIMAL + "\n[[object]]\nmesh = 'models/thing.obj'\n'tint' = 1\n",
         ["[[object]] #2", "'tint'"], 6),
        ("top = 1\n" + MINIMAL, ["'top'"], 1),
    ],
)
def test_unknown_keys(folder: Path, text: str, parts: list[str], line: int) -> None:
    """An unknown key is reported at FILE:LINE, the line where it is written."""
    err = error_of(folder, text)
    for part in parts:
        assert part in str(err)
    assert err.file == str((folder / "scene.toml").resolve())
    assert err.line == line
    assert str(err).startswith(f"{err.file}:{line}: ")


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("[image]\nwidth = 0\n" + MINIMAL, 2),  # a bad value: its key's line
        (MINIMAL + "\n[[object]]\nshading = 'flat'\n", 4),  # a table's fault: its header
        ("[camera]\n# fov = 10\nfov = 200\n" + MINIMAL, 3),
    ],
)
def test_value_errors_name_their_line(folder: Path, text: str, line: int) -> None:
    assert error_of(folder, text).line == line


def test_key_line_finds_keys_tables_and_array_tables() -> None:
    from rasterlab.scene import key_line

    text = ('top = 1\n[camera]\n"fov" = 30\n[[object]]\nmesh = "a"\n'
            "[[object]]  # two\n  mesh = 'b'\n")
    assert key_line(text, None, None, "top") == 1
    assert key_line(text, None, None, "object") == 4
    assert key_line(text, "camera", None, "fov") == 3
    assert key_line(text, "camera", None, None) == 2
    assert key_line(text, "object", 2, "mesh") == 7
    assert key_line(text, "object", 2, None) == 6
    assert key_line(text, "object", 3, None) is None
    assert key_line(text, "camera", None, "near") is None


@pytest.mark.parametrize(
    ("text", "parts"),
    [
        ('[image]\nwidth = "abc"\n', ["[image] width must be an integer, got 'abc'"]),
        ("[image]\nwidth = 10.0\n", ["[image] width must be an integer, got 10.0"]),
        ("[image]\nheight = true\n", ["[image] height must be an integer, got true"]),
        ("[image]\nbackground = [0, 0]\n", ["[image] background", "3 integers"]),
        ("[image]\nbackground = [0, 0.5, 0]\n", ["[image] background"]),
        ("[image]\nbackground = [true, 0, 0]\n", ["[image] background"]),
        ("[camera]\nfov = true\n", ["[camera] fov must be a number, got true"]),
        ("[camera]\nfov = 'wide'\n", ["[camera] fov must be a number"]),
        ("[camera]\neye = [0, 0]\n", ["[camera] eye must be a list of 3 numbers"]),
        ("[camera]\nup = [0, 'y', 0]\n", ["[camera] up"]),
        ("[camera]\nnear = nan\n", ["[camera] near", "finite"]),
        ("[light]\ndirection = 'down'\n", ["[light] direction"]),
        ("[light]\nambient = false\n", ["[light] ambient must be a number"]),
        ("[render]\nfilter = 'linear'\n", ["[render] filter", "'nearest', 'bilinear'"]),
        ("[render]\ncull = 1\n", ["[render] cull"]),
        ("image = 3\n", ["[image] must be a table"]),
    ],
)
def test_wrong_types(folder: Path, text: str, parts: list[str]) -> None:
    err = error_of(folder, text + MINIMAL)
    for part in parts:
        assert part in str(err)


@pytest.mark.parametrize(
    ("extra", "parts"),
    [
        ("shading = 'smooth'\n", ["[[object]] #1 shading", "'flat', 'gouraud', 'phong'"]),
        ("normals = 'vn'\n", ["[[object]] #1 normals"]),
        ("color = [256, 0, 0]\n", ["[[object]] #1 color", "0..255"]),
        ("color = [-1, 0, 0]\n", ["[[object]] #1 color"]),
        ("translate = 1\n", ["[[object]] #1 translate"]),
        ("rotate = [0, 0]\n", ["[[object]] #1 rotate"]),
        ("quaternion = [1, 0, 0]\n", ["[[object]] #1 quaternion", "4 numbers"]),
        ("quaternion = [0, 0, 0, 0]\n", ["[[object]] #1 quaternion", "non-zero"]),
        ("scale = 0\n", ["[[object]] #1 scale must be non-zero"]),
        ("scale = [1, 0, 1]\n", ["[[object]] #1 scale must be non-zero"]),
        ("scale = 'big'\n", ["[[object]] #1 scale"]),
        ("scale = true\n", ["[[object]] #1 scale"]),
        ("rotate = [0, 1, 0]\nquaternion = [1, 0, 0, 0]\n", ["rotate or quaternion"]),
        ("texture = 5\n", ["[[object]] #1 texture"]),
    ],
)
def test_bad_object_values(folder: Path, extra: str, parts: list[str]) -> None:
    err = error_of(folder, MINIMAL + extra)
    for part in parts:
        assert part in str(err)


@pytest.mark.parametrize(
    ("text", "parts"),
    [
        ("[image]\nwidth = 0\n", ["[image] width must be at least 1, got 0"]),
        ("[image]\nheight = -5\n", ["[image] height must be at least 1"]),
        ("[image]\nwidth = 100000\nheight = 100000\n", ["image size 100000x100000 is too large"]),
        ("[image]\nwidth = 16385\nheight = 1\n", ["16385x1 is too large"]),
        ("[image]\nwidth = 16384\nheight = 8192\n", ["16384x8192 is too large"]),
        ("[camera]\nfov = 0\n", ["[camera] fov", "between 0 and 180"]),
        ("[camera]\nfov = 180\n", ["[camera] fov"]),
        ("[camera]\nnear = 0\n", ["[camera] near must be greater than 0"]),
        ("[camera]\nnear = 5\nfar = 5\n", ["[camera] far (5) must be greater than near (5)"]),
        ("[camera]\nfx = 0\nfy = 1\ncx = 0\ncy = 0\n", ["[camera] fx must be greater than 0"]),
        ("[camera]\nfx = 1\nfy = -1\ncx = 0\ncy = 0\n", ["[camera] fy must be greater than 0"]),
        ("[camera]\nfx = 1\nfy = 1\n", ["fx, fy, cx, cy must be given together", "cx, cy"]),
        ("[camera]\nfov = 30\nfx = 1\nfy = 1\ncx = 0\ncy = 0\n", ["either fov or fx"]),
        ("[light]\nambient = 1.5\n", ["[light] ambient must be 0..1"]),
        ("[light]\nambient = -0.1\n", ["[light] ambient"]),
    ],
)
def test_out_of_range(folder: Path, text: str, parts: list[str]) -> None:
    err = error_of(folder, text + MINIMAL)
    for part in parts:
        assert part in str(err)


def test_largest_allowed_image(folder: Path) -> None:
    scene = load_text(folder, "[image]\nwidth = 8192\nheight = 8192\n" + MINIMAL)
    assert (scene.image.width, scene.image.height) == (8192, 8192)


def test_eye_equals_target(folder: Path) -> None:
    err = error_of(folder, "[camera]\neye = [1, 2, 3]\ntarget = [1, 2, 3]\n" + MINIMAL)
    assert "[camera] eye and target must differ" in str(err)


@pytest.mark.parametrize("up", ["[0, 0, 2]", "[0, 0, -1]", "[0, 0, 0]"])
def test_up_parallel_to_view(folder: Path, up: str) -> None:
    err = error_of(folder, f"[camera]\neye = [0, 0, 3]\nup = {up}\n" + MINIMAL)
    assert "[camera] up" in str(err)


def test_up_slightly_off_axis_is_fine(folder: Path) -> None:
    scene = load_text(folder, "[camera]\nup = [0, 0.01, 1]\n" + MINIMAL)
    assert scene.camera.up == (0.0, 0.01, 1.0)


def test_zero_light_direction(folder: Path) -> None:
    err = error_of(folder, "[light]\ndirection = [0, 0, 0]\n" + MINIMAL)
    assert "[light] direction must not be the zero vector" in str(err)


@pytest.mark.parametrize("text", ["", "[image]\nwidth = 10\n", "object = []\n"])
def test_no_objects(folder: Path, text: str) -> None:
    assert "at least one [[object]]" in str(error_of(folder, text))


def test_object_as_single_table(folder: Path) -> None:
    err = error_of(folder, '[object]\nmesh = "models/thing.obj"\n')
    assert "[[object]]" in str(err)


def test_mesh_required(folder: Path) -> None:
    err = error_of(folder, MINIMAL + '[[object]]\nshading = "flat"\n')
    assert "[[object]] #2" in str(err) and "'mesh'" in str(err)


@pytest.mark.parametrize("key", ["mesh", "texture", "normal_map"])
def test_missing_file(folder: Path, key: str) -> None:
    if key == "mesh":
        text = '[[object]]\nmesh = "models/nope.obj"\n'
    else:
        text = MINIMAL + f'{key} = "textures/nope.png"\n'
    msg = str(error_of(folder, text))
    assert f"[[object]] #1 {key}: no such file" in msg
    assert "nope" in msg and str(folder.resolve()) in msg


@pytest.mark.parametrize("key", ["mesh", "texture", "normal_map"])
def test_directory_as_file(folder: Path, key: str) -> None:
    text = '[[object]]\nmesh = "models"\n' if key == "mesh" else MINIMAL + f'{key} = "textures"\n'
    msg = str(error_of(folder, text))
    assert f"[[object]] #1 {key}: is a directory" in msg


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("[image]\nwidth = 800\nheight = = 600\n", 3),
        ("[camera]\nfov = 45\n\n[camera]\nnear = 1\n", 4),
        ('[[object]]\nmesh = "unterminated\n', 2),
        ("[image]\nwidth = \n", 2),
    ],
)
def test_toml_syntax_error_has_line(folder: Path, text: str, line: int) -> None:
    err = error_of(folder, text)
    assert err.line == line
    assert err.file == str((folder / "scene.toml").resolve())
    assert "TOML syntax error" in err.reason
    assert f"scene.toml:{line}: TOML syntax error" in str(err)
    assert "(at line" not in err.reason


def test_not_utf8(folder: Path) -> None:
    path = folder / "scene.toml"
    path.write_bytes(b"[image]\nwidth = 3\n# caf\xe9\n")
    with pytest.raises(RasterlabError) as info:
        load_scene(path)
    assert info.value.line == 3 and "UTF-8" in info.value.reason


# ------------------------------------------------------------------------------------------
# Input kinds
# ------------------------------------------------------------------------------------------


def test_missing_input_file(tmp_path: Path) -> None:
    with pytest.raises(RasterlabError) as info:
        load_scene(tmp_path / "nothing.toml")
    assert "no such file" in str(info.value) and "nothing.toml" in str(info.value)


def test_directory_as_input(tmp_path: Path) -> None:
    with pytest.raises(RasterlabError, match="is a directory"):
        load_scene(tmp_path)


def test_unknown_suffix(tmp_path: Path) -> None:
    path = tmp_path / "scene.yaml"
    path.write_text("image: {}\n")
    with pytest.raises(RasterlabError, match=r"unknown input type '\.yaml'"):
        load_scene(path)


def test_uppercase_suffix_and_str_path(folder: Path) -> None:
    path = write_scene(folder, MINIMAL, name="SCENE.TOML")
    assert load_scene(str(path)).objects[0].mesh.name == "thing.obj"


def test_demo_scene_loads_or_reports_missing_assets() -> None:
    from rasterlab.paths import demo_scene_path

    try:
        demo = demo_scene_path()
    except FileNotFoundError:
        demo = None
    if demo is None or not demo.is_file():
        with pytest.raises(RasterlabError, match="demo assets are missing"):
            load_scene(None)
    else:
        scene = load_scene(None)
        assert scene.source == demo.resolve() and len(scene.objects) >= 1
        assert all(o.mesh.is_file() for o in scene.objects)


# ------------------------------------------------------------------------------------------
# Bare OBJ
# ------------------------------------------------------------------------------------------


def _contains_sphere(cam: Camera, center: tuple[float, ...], r: float, w: int, h: int) -> None:
    d = math.dist(cam.eye, center)
    assert cam.fov is not None
    half_v = math.radians(cam.fov) / 2
    half_h = math.atan(math.tan(half_v) * w / h)
    assert r / d < math.sin(half_v)
    assert r / d < math.sin(half_h)
    assert 0 < cam.near < d - r and cam.far > d + r


def test_default_camera_frames_sphere() -> None:
    positions = [[-1.0, -1.0, -1.0], [1.0, 1.0, 3.0], [0.0, 0.0, 0.0]]
    cam = default_camera(positions, 800, 600)
    c = (0.0, 0.0, 1.0)
    r = math.dist((1.0, 1.0, 3.0), c)
    assert cam.target == c and cam.up == (0.0, 1.0, 0.0) and cam.fov == 45.0
    assert cam.eye[:2] == (0.0, 0.0)
    d = r / math.sin(math.radians(22.5)) * 1.1
    assert cam.eye[2] == pytest.approx(1.0 + d)
    assert cam.near == pytest.approx(d - 1.2 * r) and cam.far == pytest.approx(d + 1.2 * r)
    _contains_sphere(cam, c, r, 800, 600)


def test_default_camera_tall_image_uses_horizontal_fov() -> None:
    cam = default_camera([[-1.0, 0, 0], [1.0, 0, 0]], 200, 800)
    _contains_sphere(cam, (0.0, 0.0, 0.0), 1.0, 200, 800)
    wide = default_camera([[-1.0, 0, 0], [1.0, 0, 0]], 800, 200)
    assert cam.eye[2] > wide.eye[2] * 3  # much further back for a tall, narrow image


def test_default_camera_single_point() -> None:
    cam = default_camera([[1.0, 2.0, 3.0]])
    assert cam.target == (1.0, 2.0, 3.0) and cam.eye[2] > 3.0 and cam.near > 0


def test_bare_obj_default_scene(tmp_path: Path) -> None:
    path = tmp_path / "cube.obj"
    path.write_text(CUBE_OBJ)
    scene = load_scene(path)
    assert scene.source == path.resolve()
    assert scene.image == Image()
    assert scene.lights == (Light(direction=None, ambient=0.0),)
    assert scene.render == RenderSettings()
    (obj,) = scene.objects
    assert obj.mesh == path.resolve()
    assert obj.shading == "phong" and obj.normals == "auto"
    assert obj.texture is None and obj.use_mtl_texture is True
    cam = scene.camera
    c = (0.0, 0.0, 1.0)  # bounding-box center of x, y in [-1, 1], z in [-1, 3]
    r = math.sqrt(1 + 1 + 4)
    assert cam.target == pytest.approx(c)
    assert cam.eye[0] == pytest.approx(0.0) and cam.eye[1] == pytest.approx(0.0)
    assert cam.eye[2] > c[2] + r  # on +z, outside the sphere
    _contains_sphere(cam, c, r, 800, 600)
    assert all(type(x) is float for x in (*cam.eye, *cam.target, cam.near, cam.far))


def test_bare_obj_resize_reframes(tmp_path: Path) -> None:
    path = tmp_path / "cube.obj"
    path.write_text(CUBE_OBJ)
    scene = apply_overrides(load_scene(path), size=(300, 1000))
    _contains_sphere(scene.camera, (0.0, 0.0, 1.0), math.sqrt(6), 300, 1000)


# ------------------------------------------------------------------------------------------
# Overrides
# ------------------------------------------------------------------------------------------


def test_overrides_replace_every_object(folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    scene = load_text(folder, FULL)
    monkeypatch.chdir(folder / "textures")
    out = apply_overrides(
        scene,
        shading="flat",
        texture="thing_nm.png",
        normal_map="none",
        size=(64, 32),
        interpolation="perspective",
        filter="nearest",
        light=(1.0, 0.0, 0.0),
        wrap="repeat",
        cull="back",
    )
    tex = (folder / "textures" / "thing_nm.png").resolve()
    for o in out.objects:
        assert o.shading == "flat" and o.texture == tex and o.use_mtl_texture
        assert o.normal_map is None
    assert out.objects[0].color == (200, 100, 50)  # untouched fields kept
    assert out.objects[1].scale == (1.0, 2.0, 3.0)
    assert (out.image.width, out.image.height, out.image.background) == (64, 32, (10, 20, 30))
    assert out.render == RenderSettings("perspective", "nearest", "repeat", "back")
    assert out.lights == (Light(direction=(1.0, 0.0, 0.0), ambient=0.25),)
    assert out.camera == scene.camera  # a scene file's camera is not re-framed
    assert scene.objects[0].shading == "gouraud"  # the input is unchanged


def test_texture_none_override(folder: Path) -> None:
    out = apply_overrides(load_text(folder, FULL), texture="none")
    assert all(o.texture is None and o.use_mtl_texture is False for o in out.objects)


def test_normal_map_override_path(folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(folder)
    out = apply_overrides(load_text(folder, FULL), normal_map="textures/thing.png")
    want = (folder / "textures" / "thing.png").resolve()
    assert all(o.normal_map == want for o in out.objects)


def test_no_overrides_is_identity(folder: Path) -> None:
    scene = load_text(folder, FULL)
    assert apply_overrides(scene) == scene


@pytest.mark.parametrize(
    ("kwargs", "parts"),
    [
        ({"texture": "x.png"}, ["--texture: no such file:", "x.png"]),
        ({"normal_map": "nm.png"}, ["--normal-map: no such file:", "nm.png"]),
        ({"texture": "."}, ["--texture: is a directory"]),
        ({"shading": "smooth"}, ["--shading must be one of"]),
        ({"interpolation": "linear"}, ["--interpolation"]),
        ({"filter": "trilinear"}, ["--filter"]),
        ({"wrap": "mirror"}, ["--wrap"]),
        ({"cull": "front"}, ["--cull"]),
        ({"size": (0, 10)}, ["--size", "at least 1x1"]),
        ({"size": (20000, 10)}, ["--size", "too large"]),
        ({"light": (0.0, 0.0, 0.0)}, ["--light must not be the zero vector"]),
        ({"light": (0.0, math.inf, 0.0)}, ["--light", "finite"]),
    ],
)
def test_bad_overrides(
    folder: Path, monkeypatch: pytest.MonkeyPatch, kwargs: dict, parts: list[str]
) -> None:
    scene = load_text(folder, MINIMAL)
    monkeypatch.chdir(folder)
    with pytest.raises(RasterlabError) as info:
        apply_overrides(scene, **kwargs)
    for part in parts:
        assert part in str(info.value)


# ------------------------------------------------------------------------------------------
# Flag parsing
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "size"),
    [("512", (512, 512)), ("800x600", (800, 600)), ("640X480", (640, 480)), (" 7 x 3 ", (7, 3))],
)
def test_parse_size_good(text: str, size: tuple[int, int]) -> None:
    assert parse_size(text) == size


@pytest.mark.parametrize("text", ["", "x", "800x", "x600", "8.5", "-3", "800x600x2", "abc"])
def test_parse_size_bad(text: str) -> None:
    with pytest.raises(RasterlabError, match="--size"):
        parse_size(text)


@pytest.mark.parametrize("text", ["0", "0x10", "100000x100000"])
def test_parse_size_out_of_range(text: str) -> None:
    with pytest.raises(RasterlabError, match="--size"):
        parse_size(text)


def test_parse_vec3_good() -> None:
    assert parse_vec3("0,0,-1", "--light") == (0.0, 0.0, -1.0)
    assert parse_vec3(" 1.5, -2e1 ,3 ", "--light") == (1.5, -20.0, 3.0)
    assert all(type(v) is float for v in parse_vec3("1,2,3", "--light"))


@pytest.mark.parametrize("text", ["", "1,2", "1,2,3,4", "a,b,c", "1,,3", "nan,0,0", "1,inf,0"])
def test_parse_vec3_bad(text: str) -> None:
    with pytest.raises(RasterlabError, match="--light"):
        parse_vec3(text, "--light")


def test_bare_obj_bad_file_is_user_error(tmp_path: Path) -> None:
    path = tmp_path / "bad.obj"
    path.write_text("v 1 2 x\nf 1 2 3\n")
    with pytest.raises(RasterlabError) as info:
        load_scene(path)
    assert info.value.file is not None and "bad.obj" in info.value.file
