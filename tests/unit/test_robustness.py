"""Bad input, faults and limits, end to end through the CLI: never a traceback, never a
wrong picture in silence.

Every bad scene, flag, texture or output path gives exactly one stderr line
``rasterlab: error: ...`` naming the file (and the key or flag) and exit 2, leaves no
output file, and shows its traceback with ``--debug``. Textures in every Pillow mode are
converted and render to the right color on both backends. The output PNG is written
atomically. Every loadable OBJ of the corpus (tests/data/obj) renders on both backends,
every broken one fails with one line; the CPU and GPU pictures of the corpus agree.

``cli.main`` runs in-process (capsys); a few runs are real subprocesses. GPU runs are
skipped where gpu_ref cannot make a context, unless RASTERLAB_REQUIRE_GPU=1 (then they
fail). OBJ parsing itself is covered by test_obj_corpus.py and not repeated here.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import PIL.Image
import pytest
from PIL import Image

from cpu_raster.render import draw
from rasterlab import cli
from rasterlab.errors import GpuUnavailableError, RasterlabError
from rasterlab.prepare import prepare_scene
from rasterlab.scene import apply_overrides, load_scene
from tests.helpers import one_error_line

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

REPO = Path(__file__).resolve().parents[2]
CORPUS = REPO / "tests" / "data" / "obj"
EXPECTED = tomllib.loads((CORPUS / "EXPECTED.toml").read_text(encoding="utf-8"))
EXPECTED.pop("support")
LOADS = sorted(n for n in EXPECTED if "faces" in EXPECTED[n])
FAILS = sorted(n for n in EXPECTED if "error" in EXPECTED[n])
# missing_texture.obj: its MTL's map_Kd names a file that does not exist; that is a warning
# and the object is drawn without the texture (an explicit texture that is missing is an
# error: see the scene and flag tests).
NO_TEXTURE = {"missing_texture.obj": "not_there.png"}
SIZE = ["--size", "48x36"]

QUAD_OBJ = """\
v -10 -10 0
v 10 -10 0
v 10 10 0
v -10 10 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 1/1 2/2 3/3 4/4
"""


def require_gpu() -> bool:
    return os.environ.get("RASTERLAB_REQUIRE_GPU", "") == "1"


def run(capsys, *argv) -> tuple[int, str, str]:
    rc = cli.main([os.fspath(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def gpu_or_skip(rc: int, err: str) -> None:
    """After a --backend gpu run: exit 3 (no GPU here) skips, or fails when required."""
    if rc == 3:
        one_error_line(err, "GPU backend unavailable")
        if require_gpu():
            pytest.fail(f"RASTERLAB_REQUIRE_GPU=1 but: {err.strip()}")
        pytest.skip(err.strip())


def read_rgb(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        im.load()
        assert im.mode == "RGB"
        return np.asarray(im)


def scene_text(image: str = "width = 16\nheight = 12", camera: str = "", light: str = "",
               render: str = "", obj: str = "", mesh: str = "quad.obj") -> str:
    """A small valid scene, with extra lines per table (the quad faces the camera)."""
    return (f"[image]\n{image}\n\n[camera]\neye = [0.0, 0.0, 3.0]\n{camera}\n\n"
            f"[light]\ndirection = [0.0, 0.0, -1.0]\nambient = 0.0\n{light}\n\n"
            f"[render]\n{render}\n\n[[object]]\nmesh = \"{mesh}\"\nshading = \"flat\"\n{obj}\n")


@pytest.fixture()
def folder(tmp_path: Path) -> Path:
    (tmp_path / "quad.obj").write_text(QUAD_OBJ, encoding="utf-8")
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir.png").mkdir()
    (tmp_path / "garbage.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "text.png").write_text("not an image\n", encoding="utf-8")
    Image.new("RGB", (64, 64), (5, 6, 7)).save(tmp_path / "tex64.png")
    raw = (tmp_path / "tex64.png").read_bytes()
    (tmp_path / "truncated.png").write_bytes(raw[: len(raw) // 2])
    return tmp_path


def write_scene(folder: Path, text: str, name: str = "s.toml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- scene errors

BAD_SCENES = [
    # (id, scene text, needles in the one error line besides the file name)
    ("unknown-table", scene_text() + "[lights]\n", ["unknown", "'lights'"]),
    ("unknown-image-key", scene_text(image="width = 16\nheight = 12\nwidht = 3"),
     ["[image]", "'widht'"]),
    ("unknown-camera-key", scene_text(camera="fovy = 40.0"), ["[camera]", "'fovy'"]),
    ("unknown-light-key", scene_text(light="colour = [1, 1, 1]"), ["[light]", "'colour'"]),
    ("unknown-render-key", scene_text(render="aa = 4"), ["[render]", "'aa'"]),
    ("unknown-object-key", scene_text(obj="material = \"x\""), ["[[object]]", "'material'"]),
    ("width-string", scene_text(image='width = "16"\nheight = 12'), ["[image] width"]),
    ("width-float", scene_text(image="width = 16.0\nheight = 12"), ["[image] width"]),
    ("width-bool", scene_text(image="width = true\nheight = 12"), ["[image] width"]),
    ("width-zero", scene_text(image="width = 0\nheight = 12"), ["[image] width"]),
    ("width-negative", scene_text(image="width = -16\nheight = 12"), ["[image] width"]),
    ("height-zero", scene_text(image="width = 16\nheight = 0"), ["[image] height"]),
    ("width-too-large", scene_text(image="width = 100000\nheight = 12"), ["too large"]),
    ("pixels-too-many", scene_text(image="width = 16384\nheight = 16384"), ["too large"]),
    ("background-range", scene_text(image="width = 16\nheight = 12\nbackground = [256, 0, 0]"),
     ["[image] background"]),
    ("background-float", scene_text(image="width = 16\nheight = 12\nbackground = [0.5, 0, 0]"),
     ["[image] background"]),
    ("eye-two-numbers", "[camera]\neye = [0.0, 3.0]\n[[object]]\nmesh = \"quad.obj\"\n",
     ["[camera] eye"]),
    ("eye-string", "[camera]\neye = \"front\"\n[[object]]\nmesh = \"quad.obj\"\n",
     ["[camera] eye"]),
    ("eye-is-target", scene_text(camera="target = [0.0, 0.0, 3.0]"), ["eye and target"]),
    ("up-parallel", scene_text(camera="up = [0.0, 0.0, -2.0]"), ["parallel"]),
    ("up-zero", scene_text(camera="up = [0.0, 0.0, 0.0]"), ["up"]),
    ("fov-zero", scene_text(camera="fov = 0.0"), ["[camera] fov"]),
    ("fov-180", scene_text(camera="fov = 180"), ["[camera] fov"]),
    ("fov-nan", scene_text(camera="fov = nan"), ["[camera] fov", "finite"]),
    ("near-zero", scene_text(camera="near = 0.0"), ["[camera] near"]),
    ("near-negative", scene_text(camera="near = -1.0"), ["[camera] near"]),
    ("far-before-near", scene_text(camera="near = 2.0\nfar = 1.0"), ["far"]),
    ("fx-alone", scene_text(camera="fx = 100.0"), ["fx, fy, cx, cy"]),
    ("fx-negative", scene_text(camera="fx = -1.0\nfy = 1.0\ncx = 0.0\ncy = 0.0\nfov = 30.0"),
     ["fov"]),
    ("light-zero", scene_text(light="").replace("[0.0, 0.0, -1.0]", "[0, 0, 0]"),
     ["[light] direction"]),
    ("ambient-range", scene_text().replace("ambient = 0.0", "ambient = 1.5"),
     ["[light] ambient"]),
    ("ambient-inf", scene_text().replace("ambient = 0.0", "ambient = inf"),
     ["[light] ambient"]),
    ("cull-front", scene_text(render='cull = "front"'), ["[render] cull"]),
    ("filter-int", scene_text(render="filter = 1"), ["[render] filter"]),
    ("shading-toon", scene_text().replace('"flat"', '"toon"'), ["shading"]),
    ("color-range", scene_text(obj="color = [0, 0, 300]"), ["color"]),
    ("scale-zero", scene_text(obj="scale = 0"), ["scale"]),
    ("scale-string", scene_text(obj='scale = "big"'), ["scale"]),
    ("quaternion-zero", scene_text(obj="quaternion = [0, 0, 0, 0]"), ["quaternion"]),
    ("rotate-and-quaternion", scene_text(obj="rotate = [0, 1, 0]\nquaternion = [1, 0, 0, 0]"),
     ["rotate or quaternion"]),
    ("object-single-table", "[object]\nmesh = \"quad.obj\"\n", ["[[object]]"]),
    ("no-objects", "[image]\nwidth = 16\nheight = 12\n", ["at least one [[object]]"]),
    ("mesh-missing-key", "[[object]]\nshading = \"flat\"\n", ["'mesh'"]),
    ("mesh-not-there", scene_text(mesh="nowhere.obj"), ["mesh", "no such file", "nowhere.obj"]),
    ("mesh-directory", scene_text(mesh="adir"), ["mesh", "directory"]),
    ("texture-not-there", scene_text(obj='texture = "nowhere.png"'),
     ["texture", "no such file"]),
    ("texture-directory", scene_text(obj='texture = "adir"'), ["texture", "directory"]),
    ("normal-map-not-there", scene_text(obj='normal_map = "nowhere.png"'),
     ["normal_map", "no such file"]),
    ("toml-syntax", "[image]\nwidth = 16\nheight = = 3\n", [":3: ", "TOML"]),
]


@pytest.mark.parametrize(("text", "needles"), [c[1:] for c in BAD_SCENES],
                         ids=[c[0] for c in BAD_SCENES])
def test_bad_scene_is_one_line_exit_2(folder, capsys, text, needles):
    scene = write_scene(folder, text)
    out_png = folder / "out.png"
    rc, out, err = run(capsys, "render", scene, "-o", out_png)
    assert rc == 2, err
    one_error_line(err, "s.toml", *needles)
    assert out == ""
    assert not out_png.exists()


def test_bad_scene_on_gpu_backend_is_the_same_error(folder, capsys):
    """Loading happens before the backend is chosen: the GPU backend gives the same line."""
    scene = write_scene(folder, scene_text(camera="target = [0.0, 0.0, 3.0]"))
    rc, _, err_cpu = run(capsys, "render", scene, "-o", folder / "o.png")
    rc_gpu, _, err_gpu = run(capsys, "render", scene, "-o", folder / "o.png", "--backend", "gpu")
    assert rc == rc_gpu == 2
    assert err_cpu == err_gpu
    one_error_line(err_gpu, "eye and target")


def test_scene_not_utf8_names_the_line(folder, capsys):
    scene = folder / "s.toml"
    scene.write_bytes(b"[image]\nwidth = 16\n# caf\xe9\n")
    rc, _, err = run(capsys, "render", scene, "-o", folder / "o.png")
    assert rc == 2
    one_error_line(err, "s.toml:3:", "UTF-8")


@pytest.mark.parametrize("which", ["missing", "directory", "unknown-suffix"])
def test_bad_input_path(folder, capsys, which):
    path = {"missing": folder / "nope.toml", "directory": folder / "adir",
            "unknown-suffix": folder / "quad.txt"}[which]
    if which == "unknown-suffix":
        path.write_text(QUAD_OBJ, encoding="utf-8")
    rc, out, err = run(capsys, "render", path, "-o", folder / "o.png")
    assert rc == 2
    one_error_line(err, path.name)
    assert not (folder / "o.png").exists()


def test_too_large_image_is_refused_before_anything_is_allocated(folder, capsys, monkeypatch):
    """[image] width = 100000 and --size 100000x10: refused while reading, before
    prepare_scene or any buffer."""
    import rasterlab.prepare as prepare_module

    def must_not_run(*args, **kwargs):
        raise AssertionError("prepare_scene ran for an image that is too large")

    monkeypatch.setattr(prepare_module, "prepare_scene", must_not_run)
    scene = write_scene(folder, scene_text(image="width = 100000\nheight = 100000"))
    rc, _, err = run(capsys, "render", scene, "-o", folder / "o.png")
    assert rc == 2
    one_error_line(err, "s.toml", "too large", "100000x100000")
    for size in ("100000x10", "8192x8193", "16385"):
        rc, _, err = run(capsys, "render", folder / "quad.obj", "--size", size,
                         "-o", folder / "o.png")
        assert rc == 2, size
        one_error_line(err, "--size", "too large")


# --------------------------------------------------------------------------- flag errors

BAD_FLAGS = [
    ("size-zero", ["--size", "0"], ["--size"]),
    ("size-zero-height", ["--size", "16x0"], ["--size"]),
    ("size-negative", ["--size", "-5"], ["--size"]),
    ("size-float", ["--size", "16.5x12"], ["--size"]),
    ("light-nan", ["--light", "nan,0,0"], ["--light"]),
    ("light-zero", ["--light", "0,0,0"], ["--light"]),
    ("light-words", ["--light", "up"], ["--light"]),
    ("texture-missing", ["--texture", "{d}/nowhere.png"], ["--texture", "no such file"]),
    ("texture-directory", ["--texture", "{d}/adir"], ["--texture", "directory"]),
    ("normal-map-missing", ["--normal-map", "{d}/nowhere.png"], ["--normal-map"]),
    ("normal-map-directory", ["--normal-map", "{d}/adir"], ["--normal-map", "directory"]),
    ("output-jpg", ["-o", "{d}/out.jpg"], ["out.jpg", ".png"]),
    ("output-missing-dir", ["-o", "{d}/no/such/out.png"], ["out.png", "no such directory"]),
    ("output-is-directory", ["-o", "{d}/adir.png"], ["adir.png", "directory"]),
    ("output-parent-is-file", ["-o", "{d}/quad.obj/out.png"], ["out.png"]),
    ("depth-suffix", ["--depth", "{d}/d.txt"], ["--depth"]),
    ("depth-missing-dir", ["--depth", "{d}/no/d.npy"], ["d.npy", "no such directory"]),
    ("depth-directory", ["--depth", "{d}/adir"], ["--depth"]),
    ("unknown-flag", ["--antialias"], ["--antialias"]),
    ("bad-choice", ["--filter", "cubic"], ["--filter"]),
]


@pytest.mark.parametrize(("flags", "needles"), [c[1:] for c in BAD_FLAGS],
                         ids=[c[0] for c in BAD_FLAGS])
def test_bad_flag_is_one_line_exit_2(folder, capsys, monkeypatch, flags, needles):
    monkeypatch.chdir(folder)
    flags = [f.replace("{d}", str(folder)) for f in flags]
    rc, out, err = run(capsys, "render", folder / "quad.obj", *flags)
    assert rc == 2, err
    one_error_line(err, *needles)
    assert out == ""
    assert not (folder / "render.png").exists()


def _is_root() -> bool:
    return hasattr(os, "geteuid") and os.geteuid() == 0


@pytest.mark.parametrize("how", ["parent-is-a-file", "chmod-555"])
def test_read_only_output_directory(folder, capsys, how):
    """An output nobody can write: under a regular file (which root cannot write through
    either, so this runs on CI, where tests run as root), or in a 0555 directory (which
    root writes into, so that variant runs only for other users)."""
    if how == "parent-is-a-file":
        blocker = folder / "a-file"
        blocker.write_bytes(b"not a directory")
        target = blocker / "o.png"
        rc, _, err = run(capsys, "render", folder / "quad.obj", "-o", target, "--size", "8")
        assert rc == 2
        one_error_line(err, "o.png", "no such directory")
        assert blocker.read_bytes() == b"not a directory"
        return
    if _is_root():
        pytest.skip("root writes into a 0555 directory; the parent-is-a-file case runs")
    ro = folder / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        rc, _, err = run(capsys, "render", folder / "quad.obj", "-o", ro / "o.png", "--size", "8")
    finally:
        ro.chmod(0o755)
    assert rc == 2
    one_error_line(err, "o.png", "not writable")
    assert not any(ro.iterdir())


def test_atomic_write_under_a_file_names_the_path(tmp_path):
    """write_atomic itself (not only the CLI's check beforehand) refuses a path it cannot
    create, as root too, and leaves nothing behind."""
    from rasterlab.atomic import write_atomic

    blocker = tmp_path / "a-file"
    blocker.write_bytes(b"x")
    with pytest.raises(RasterlabError) as info:
        write_atomic(blocker / "o.png", lambda f: f.write(b"data"), "PNG")
    assert str(blocker / "o.png") in str(info.value) and "cannot write PNG" in str(info.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


# --------------------------------------------------------------------------- textures

BAD_TEXTURES = ["garbage.png", "empty.png", "text.png", "truncated.png"]


@pytest.mark.parametrize("name", BAD_TEXTURES)
@pytest.mark.parametrize("how", ["scene", "flag", "normal-map"])
def test_unreadable_texture_is_one_line_naming_it(folder, capsys, monkeypatch, name, how):
    monkeypatch.chdir(folder)
    extra: list[str] = []
    if how == "scene":
        scene = write_scene(folder, scene_text(obj=f'texture = "{name}"'))
    else:
        scene = write_scene(folder, scene_text())
        extra = ["--texture" if how == "flag" else "--normal-map", name]
    rc, out, err = run(capsys, "render", scene, "-o", folder / "o.png", *extra)
    assert rc == 2
    what = "normal map" if how == "normal-map" else "texture"
    one_error_line(err, name, f"cannot read {what}")
    assert not (folder / "o.png").exists()


def test_decompression_bomb_is_one_line_naming_the_file(folder, capsys, monkeypatch):
    monkeypatch.setattr(PIL.Image, "MAX_IMAGE_PIXELS", 100)  # 64x64 = 4096 > 2 * 100
    scene = write_scene(folder, scene_text(obj='texture = "tex64.png"'))
    rc, _, err = run(capsys, "render", scene, "-o", folder / "o.png")
    assert rc == 2
    one_error_line(err, "tex64.png", "too large")
    assert not (folder / "o.png").exists()


def _mode_image(mode: str) -> tuple[Image.Image, str, tuple[int, int, int]]:
    """A 4x4 image of one color in ``mode``, its file suffix, and the RGB it must give."""
    if mode == "L":
        return Image.new("L", (4, 4), 128), "png", (128, 128, 128)
    if mode == "LA":
        return Image.new("LA", (4, 4), (128, 40)), "png", (128, 128, 128)
    if mode == "P":
        im = Image.new("P", (4, 4), 1)
        im.putpalette([0, 0, 0, 10, 200, 30] + [0] * 762)
        return im, "png", (10, 200, 30)
    if mode == "RGBA":  # alpha is ignored
        return Image.new("RGBA", (4, 4), (10, 20, 30, 0)), "png", (10, 20, 30)
    if mode == "I;16":  # 16-bit gray: 128 * 257 / 65535 * 255 = 128
        return Image.new("I;16", (4, 4), 128 * 257), "png", (128, 128, 128)
    if mode == "1":
        return Image.new("1", (4, 4), 1), "png", (255, 255, 255)
    if mode == "CMYK":  # PNG has no CMYK: TIFF. Pillow: R = 255 - C - K, ...
        return Image.new("CMYK", (4, 4), (0, 127, 255, 0)), "tiff", (255, 128, 0)
    if mode == "I":  # 32-bit integer gray with values <= 255: read as 8-bit
        return Image.new("I", (4, 4), 128), "tiff", (128, 128, 128)
    if mode == "F":
        return Image.new("F", (4, 4), 128.0), "tiff", (128, 128, 128)
    return Image.new("RGB", (4, 4), (1, 2, 3)), "png", (1, 2, 3)


MODES = ["L", "LA", "P", "RGBA", "I;16", "1", "CMYK", "I", "F", "RGB"]


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
@pytest.mark.parametrize("mode", MODES)
def test_texture_in_every_pillow_mode_renders_its_color(folder, capsys, mode, backend):
    """Flat shading, light straight against the normal (I = 1), ambient 0, color white:
    every pixel is the texel, exactly."""
    image, suffix, rgb = _mode_image(mode)
    tex = folder / f"tex_{mode.replace(';', '_')}.{suffix}"
    image.save(tex)
    with Image.open(tex) as check:
        assert check.mode == mode  # the file really is in that mode
    scene = write_scene(folder, scene_text(obj=f'texture = "{tex.name}"'))
    out_png = folder / "o.png"
    rc, _, err = run(capsys, "render", scene, "-o", out_png, "--backend", backend)
    if backend == "gpu":
        gpu_or_skip(rc, err)
    assert rc == 0, err
    pixels = read_rgb(out_png)
    assert pixels.shape == (12, 16, 3)
    colors = np.unique(pixels.reshape(-1, 3), axis=0).tolist()
    assert colors == [list(rgb)], (mode, backend, colors)


# --------------------------------------------------------------------------- --debug


@pytest.mark.parametrize("case", ["scene", "texture", "output"])
def test_debug_shows_the_traceback_and_keeps_exit_2(folder, capsys, case):
    argv: list = ["render"]
    if case == "scene":
        argv += [write_scene(folder, scene_text(camera="up = [0.0, 0.0, 1.0]")),
                 "-o", folder / "o.png"]
    elif case == "texture":
        argv += [folder / "quad.obj", "--texture", folder / "garbage.png",
                 "-o", folder / "o.png"]
    else:
        argv += [folder / "quad.obj", "-o", folder / "adir.png"]
    rc, _, err = run(capsys, *argv)
    assert rc == 2
    line = one_error_line(err)
    rc, _, err = run(capsys, "--debug", *argv)
    assert rc == 2
    assert "Traceback" in err and "RasterlabError" in err
    assert err.splitlines()[-1] == line


# --------------------------------------------------------------------------- atomic output


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_failed_render_never_touches_a_good_output(folder, capsys, monkeypatch):
    out_png = folder / "render.png"
    rc, _, err = run(capsys, "render", folder / "quad.obj", "--size", "16x12", "-o", out_png)
    assert rc == 0, err
    good = out_png.read_bytes()

    # fails at load time
    bad_scene = write_scene(folder, scene_text(camera="fov = 0.0"), "bad.toml")
    rc, _, err = run(capsys, "render", bad_scene, "-o", out_png)
    assert rc == 2
    one_error_line(err, "bad.toml")
    assert out_png.read_bytes() == good

    # fails at write time, after part of the PNG was written
    def broken_save(self, fp, *args, **kwargs):
        fp.write(b"\x89PNG\r\n\x1a\n half a picture")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(PIL.Image.Image, "save", broken_save)
    rc, out, err = run(capsys, "render", folder / "quad.obj", "--size", "8x8", "--shading",
                       "gouraud", "-o", out_png)
    assert rc == 2
    one_error_line(err, "render.png", "No space left on device")
    assert out == ""
    assert out_png.read_bytes() == good
    assert _leftovers(folder) == []

    # the depth file too
    depth = folder / "d.png"
    depth.write_bytes(b"old depth")
    rc, _, err = run(capsys, "render", folder / "quad.obj", "--size", "8x8", "-o",
                     folder / "new.png", "--depth", depth)
    assert rc == 2
    assert depth.read_bytes() == b"old depth"
    assert _leftovers(folder) == []


def test_failed_npy_depth_write_leaves_nothing(folder, capsys, monkeypatch):
    def broken_save(f, *args, **kwargs):
        f.write(b"\x93NUMPY partial")
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(np, "save", broken_save)
    depth = folder / "d.npy"
    rc, _, err = run(capsys, "render", folder / "quad.obj", "--size", "8x8", "-o",
                     folder / "o.png", "--depth", depth)
    assert rc == 2
    one_error_line(err, "d.npy", "Input/output error")
    assert not depth.exists()
    assert _leftovers(folder) == []


# --------------------------------------------------------------------------- corpus, CLI


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
@pytest.mark.parametrize("name", LOADS)
def test_loadable_corpus_obj_renders(tmp_path, capsys, name, backend):
    out_png = tmp_path / "o.png"
    rc, out, err = run(capsys, "render", CORPUS / name, "--backend", backend, *SIZE,
                       "-o", out_png)
    if backend == "gpu":
        gpu_or_skip(rc, err)
    assert "Traceback" not in err
    assert rc == 0, err
    if name in NO_TEXTURE:  # the warning names the missing image
        assert NO_TEXTURE[name] in err
    assert out.startswith(f"wrote {out_png} (48x36, {backend}, ")
    assert all(ln.startswith("rasterlab: warning: ") for ln in err.splitlines()), err
    assert len(err.splitlines()) == EXPECTED[name]["warnings"]
    assert read_rgb(out_png).shape == (36, 48, 3)


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
@pytest.mark.parametrize("name", FAILS)
def test_broken_corpus_obj_is_one_line_exit_2(tmp_path, capsys, name, backend):
    exp = EXPECTED[name]
    out_png = tmp_path / "o.png"
    rc, out, err = run(capsys, "render", CORPUS / name, "--backend", backend, *SIZE,
                       "-o", out_png)
    assert rc == 2, err
    where = exp.get("file", name) + (f":{exp['line']}:" if "line" in exp else ":")
    one_error_line(err, where, exp["error"])
    assert out == ""
    assert not out_png.exists()


@pytest.fixture(scope="module")
def gpu():
    from gpu_ref import GpuRenderer

    try:
        renderer = GpuRenderer()
    except GpuUnavailableError as e:
        if require_gpu():
            pytest.fail(f"RASTERLAB_REQUIRE_GPU=1 but the GPU backend is unavailable: {e}")
        pytest.skip(f"GPU backend unavailable: {e}")
    yield renderer
    renderer.release()


def test_corpus_cpu_and_gpu_coverage_agree(gpu):
    """Every loadable corpus file at 48x36 on both backends: coverage mismatch <= 0.5% of
    the pixels (degenerate or tiny triangles may legitimately differ by a pixel). The worst
    case is printed (pytest -s)."""
    results = []
    for name in LOADS:
        scene = apply_overrides(load_scene(CORPUS / name), size=(48, 36),
                                texture="none" if name in NO_TEXTURE else None)
        prep = prepare_scene(scene)
        cpu = draw(prep)
        with gpu.ctx:
            gpu_frame = gpu.draw(prep)
        bad = int(np.count_nonzero(cpu.coverage != gpu_frame.coverage))
        results.append((bad / cpu.coverage.size, bad, int(cpu.coverage.sum()), name))
    worst = max(results)
    print(f"\ncorpus CPU vs GPU ({gpu.renderer}): worst coverage mismatch {worst[1]} px "
          f"({worst[0]:.4%}) in {worst[3]} ({worst[2]} px covered); "
          f"files with any mismatch: {[r[3] for r in results if r[1]]}")
    assert worst[0] <= 0.005, results


# --------------------------------------------------------------------------- real processes


def _env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p))


def test_real_process_bad_scene_and_bad_texture(folder):
    cmd = [sys.executable, "-m", "rasterlab", "render"]
    scene = write_scene(folder, scene_text(camera="target = [0.0, 0.0, 3.0]"))
    bad = subprocess.run(cmd + [str(scene), "-o", "o.png"], cwd=folder, env=_env(),
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2
    assert bad.stdout == ""
    one_error_line(bad.stderr, "s.toml", "eye and target")
    tex = subprocess.run(cmd + ["quad.obj", "--texture", "garbage.png", "-o", "o.png"],
                         cwd=folder, env=_env(), capture_output=True, text=True, timeout=300)
    assert tex.returncode == 2
    one_error_line(tex.stderr, "garbage.png")
    assert not (folder / "o.png").exists()
    dbg = subprocess.run(cmd + ["quad.obj", "--debug", "-o", "adir.png"], cwd=folder,
                         env=_env(), capture_output=True, text=True, timeout=300)
    assert dbg.returncode == 2
    assert "Traceback" in dbg.stderr
    assert dbg.stderr.splitlines()[-1].startswith("rasterlab: error: ")


# The next two show a bug (reported): Python warnings raised while rendering reach stderr
# as raw ``path:line: UserWarning: ...`` plus a source line, not as the CLI's one-line
# ``rasterlab: warning: ...`` that OBJ warnings get. They fail until the render command
# routes ``warnings`` through its own format.

GPU_SMALL_MAX = textwrap.dedent("""\
    import sys
    import gpu_ref
    base = sys.modules["gpu_ref.render"].GpuRenderer
    class Small(base):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.max_texture_size = 16
    sys.modules["gpu_ref.backend"].GpuRenderer = Small  # what GpuBackend makes
    from rasterlab import cli
    sys.exit(cli.main(sys.argv[1:]))
    """)


def test_gpu_texture_beyond_max_size_is_downscaled_with_a_cli_warning(folder):
    write_scene(folder, scene_text(obj='texture = "tex64.png"'))
    proc = subprocess.run(
        [sys.executable, "-c", GPU_SMALL_MAX, "render", "s.toml",
         "--backend", "gpu", "-o", "o.png"],
        cwd=folder, env=_env(), capture_output=True, text=True, timeout=300)
    if proc.returncode == 3:
        gpu_or_skip(3, proc.stderr)
    assert proc.returncode == 0, proc.stderr
    assert np.unique(read_rgb(folder / "o.png").reshape(-1, 3), axis=0).tolist() == [[5, 6, 7]]
    assert "GL_MAX_TEXTURE_SIZE" in proc.stderr and "downscaled to 16x16" in proc.stderr
    # BUG: the line is "/.../gpu_ref/render.py:NNN: UserWarning: texture of 64x64 exceeds
    # GL_MAX_TEXTURE_SIZE 16; downscaled ..." followed by a source line.
    lines = proc.stderr.splitlines()
    assert all(ln.startswith("rasterlab: ") for ln in lines), proc.stderr


def test_texture_near_the_bomb_limit_warns_in_the_cli_format(folder):
    """Between MAX_IMAGE_PIXELS and twice it, Pillow only warns: the render goes on."""
    script = ("import sys, PIL.Image; PIL.Image.MAX_IMAGE_PIXELS = 3000; "
              "from rasterlab import cli; sys.exit(cli.main(sys.argv[1:]))")
    proc = subprocess.run(
        [sys.executable, "-c", script, "render", "quad.obj", "--texture", "tex64.png",
         "--size", "8", "-o", "o.png"],
        cwd=folder, env=_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "4096 pixels" in proc.stderr
    # BUG: a raw "/.../PIL/Image.py:NNNN: DecompressionBombWarning: ..." plus a source
    # line, not one "rasterlab: warning: ..." line naming the texture file.
    lines = [ln for ln in proc.stderr.splitlines() if "compiling render kernels" not in ln]
    assert all(ln.startswith("rasterlab: warning: ") for ln in lines), proc.stderr
    assert any("tex64.png" in ln for ln in lines), proc.stderr
