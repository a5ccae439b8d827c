"""examples/course/: one scene per lab, run on the generated stand-ins of the course's
model_1.obj and bunny-atlas.jpg (copied with the scenes into a temporary folder), and the
one-line error when the model is not there."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from cpu_raster import render
from rasterlab import load_scene
from rasterlab.check.course_standins import write_standin
from rasterlab.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "course"
SCENES = ("lab1-points", "lab1-wireframe", "lab2-flat", "lab3-rotated",
          "lab4-gouraud-texture")


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("course")
    for name in SCENES:
        shutil.copy(EXAMPLES / f"{name}.toml", out)
    write_standin(out)
    return out


def test_the_scenes_are_there_and_the_course_files_are_not():
    assert sorted(p.stem for p in EXAMPLES.glob("*.toml")) == sorted(SCENES)
    assert not (EXAMPLES / "model_1.obj").exists() or "model_1.obj" in (
        EXAMPLES / ".gitignore").read_text()
    readme = (EXAMPLES / "README.md").read_text()
    for name in SCENES:
        assert f"{name}.toml" in readme


@pytest.mark.parametrize("name", SCENES)
def test_scene_renders_the_standin(folder, name):
    scene = load_scene(folder / f"{name}.toml")
    assert scene.render.conventions == "course"
    frame = render(scene)
    assert frame.color.shape == (1000, 1000, 3)
    drawn = np.count_nonzero(np.any(frame.color != 0, axis=2))
    least = {"lab1-points": 1000, "lab1-wireframe": 20000}.get(name, 150000)
    assert drawn > least, drawn
    # the whole model is inside the picture: nothing drawn on the border rows/columns
    border = np.concatenate([frame.color[0], frame.color[-1], frame.color[:, 0],
                             frame.color[:, -1]])
    assert not border.any()


def test_lab4_is_textured_and_shaded(folder):
    frame = render(load_scene(folder / "lab4-gouraud-texture.toml"))
    colors = np.unique(frame.color[frame.coverage].reshape(-1, 3), axis=0)
    assert len(colors) > 2000  # a texture times a smooth intensity


def test_missing_model_is_one_line_saying_where(tmp_path, capsys):
    shutil.copy(EXAMPLES / "lab2-flat.toml", tmp_path)
    code = main(["render", str(tmp_path / "lab2-flat.toml"), "-o", str(tmp_path / "x.png")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("rasterlab: error:")
    assert str(tmp_path / "model_1.obj") in err[0] and "mesh" in err[0]
