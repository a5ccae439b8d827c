"""VARIANTS.npz's digest (docs/explain.md, "rasterlab variants"): a sha256 over the
catalogue, the format and the sha256 of every file the scene reads, so a file changed
since is a one-line error naming it, even when the change keeps the file's size (a
texel, a digit); folders are not in it (a moved class folder keeps its variants).

Every edit here keeps the file's size (uncompressed BMP images of the same dimensions,
one digit replaced by another), which a digest over sizes or names would miss.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rasterlab import load_scene
from rasterlab.errors import RasterlabError
from rasterlab.grading.variants import from_images, load_variants, save_variants

OBJ = """mtllib model.mtl
v -0.5 -0.5 0.0
v 0.5 -0.5 0.0
v 0.5 0.5 0.0
v -0.5 0.5 0.0
vt 0.0 0.0
vt 1.0 0.0
vt 1.0 1.0
vt 0.0 1.0
usemtl m
f 1/1 2/2 3/3
f 1/1 3/3 4/4
"""
MTL = """newmtl m
Kd 0.5 0.5 0.5
map_Kd kd.bmp
"""
OPENGL = """[image]
width = 16
height = 12
[[object]]
mesh = "model.obj"
texture = "tex.bmp"
normal_map = "nm.bmp"
color = [200, 200, 200]
[[object]]
mesh = "model.obj"
translate = [0.25, 0.0, 0.0]
"""
COURSE = """[image]
width = 16
height = 12
[camera]
fx = 10.0
fy = 10.0
cx = 8.0
cy = 6.0
[render]
conventions = "course"
[[object]]
mesh = "model.obj"
texture = "tex.bmp"
translate = [0.0, 0.0, 2.0]
"""


def _image(seed: int) -> Image.Image:
    rng = np.random.default_rng(seed)
    return Image.fromarray(rng.integers(0, 256, size=(8, 8, 3), dtype=np.uint8))


def _write(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "model.obj").write_text(OBJ, encoding="utf-8")
    (folder / "model.mtl").write_text(MTL, encoding="utf-8")
    (folder / "opengl.toml").write_text(OPENGL, encoding="utf-8")
    (folder / "course.toml").write_text(COURSE, encoding="utf-8")
    for name, seed in (("tex.bmp", 1), ("nm.bmp", 2), ("kd.bmp", 3)):
        _image(seed).save(folder / name)


def _variants(folder: Path, scene_name: str) -> Path:
    """VARIANTS.npz for the scene as it is now (one blank picture: the digest is what is
    checked here, not the pictures)."""
    scene = load_scene(folder / scene_name)
    blank = np.zeros((scene.image.height, scene.image.width, 3), np.uint8)
    return save_variants(from_images(scene, iter([(0, blank)])), folder / "v.npz")


def _replace(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert text.count(old) == 1 and len(old) == len(new)
    path.write_text(text.replace(old, new), encoding="utf-8")


#: (scene, file, what the message names, a same-size edit of that file)
EDITS = [
    ("opengl.toml", "opengl.toml", "scene",
     lambda f: _replace(f / "opengl.toml", "[200, 200, 200]", "[200, 201, 200]")),
    ("opengl.toml", "model.obj", "mesh",
     lambda f: _replace(f / "model.obj", "v 0.5 0.5 0.0", "v 0.5 0.6 0.0")),
    ("opengl.toml", "model.mtl", "material library",
     lambda f: _replace(f / "model.mtl", "Kd 0.5 0.5 0.5", "Kd 0.5 0.4 0.5")),
    ("opengl.toml", "kd.bmp", "map_Kd", lambda f: _image(13).save(f / "kd.bmp")),
    ("opengl.toml", "tex.bmp", "texture", lambda f: _image(11).save(f / "tex.bmp")),
    ("opengl.toml", "nm.bmp", "normal map", lambda f: _image(12).save(f / "nm.bmp")),
    ("course.toml", "tex.bmp", "texture", lambda f: _image(11).save(f / "tex.bmp")),
    ("course.toml", "model.obj", "mesh",
     lambda f: _replace(f / "model.obj", "vt 1.0 1.0", "vt 1.0 0.9")),
]


@pytest.mark.parametrize("scene_name", ["opengl.toml", "course.toml"])
def test_unchanged_files_and_a_moved_folder_keep_the_variants(tmp_path, scene_name):
    _write(tmp_path / "a")
    npz = _variants(tmp_path / "a", scene_name)
    assert load_variants(npz, load_scene(tmp_path / "a" / scene_name)).width == 16
    shutil.copytree(tmp_path / "a", tmp_path / "b")  # the same files in another folder
    load_variants(tmp_path / "b" / "v.npz", load_scene(tmp_path / "b" / scene_name))


@pytest.mark.parametrize(("scene_name", "name", "role", "edit"), EDITS,
                         ids=[f"{s.split('.')[0]}-{n}" for s, n, _, _ in EDITS])
def test_a_same_size_change_of_a_file_makes_the_variants_stale(tmp_path, scene_name, name,
                                                                role, edit):
    _write(tmp_path)
    npz = _variants(tmp_path, scene_name)
    before = (tmp_path / name).read_bytes()
    edit(tmp_path)
    after = (tmp_path / name).read_bytes()
    assert len(after) == len(before) and after != before  # same size, other contents
    with pytest.raises(RasterlabError) as info:
        load_variants(npz, load_scene(tmp_path / scene_name))
    message = str(info.value)
    assert len(message.splitlines()) == 1
    assert name in message and role in message, message
    assert "v.npz" in message
