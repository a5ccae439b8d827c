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
from rasterlab.cli import main
from rasterlab.course.standins import write_standin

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
def test_scene_renders_the_standin_whole_and_central(folder, name):
    """The stand-in has the course model's box, so this is where the course's bunny
    lands: nothing on the border rows and columns (whole), the middle of the drawn box
    within 8% of the image's middle, and at least 45% of the image's width and height
    covered by it (not a speck)."""
    scene = load_scene(folder / f"{name}.toml")
    assert scene.render.conventions == "course"
    frame = render(scene)
    assert frame.color.shape == (1000, 1000, 3)
    drawn = np.any(frame.color != 0, axis=2)
    least = {"lab1-points": 10000, "lab1-wireframe": 100000}.get(name, 200000)
    assert np.count_nonzero(drawn) > least, np.count_nonzero(drawn)
    border = np.concatenate([drawn[0], drawn[-1], drawn[:, 0], drawn[:, -1]])
    assert not border.any()
    rows, cols = np.nonzero(drawn.any(axis=1))[0], np.nonzero(drawn.any(axis=0))[0]
    middle = np.array([(rows[0] + rows[-1]) / 2, (cols[0] + cols[-1]) / 2])
    assert np.all(np.abs(middle - 499.5) <= 80), middle
    assert rows[-1] - rows[0] >= 450 and cols[-1] - cols[0] >= 450, (rows[[0, -1]],
                                                                      cols[[0, -1]])


def test_standin_has_the_course_models_facts(folder):
    """Counts of v, vt, vn, f; each corner's three indices differ somewhere; the box."""
    from rasterlab.course.standins import COURSE_MODEL

    text = (folder / "model_1.obj").read_text()
    lines = [ln.split() for ln in text.splitlines() if ln and not ln.startswith("#")]
    for kw in ("v", "vt", "vn", "f"):
        assert sum(1 for ln in lines if ln[0] == kw) == COURSE_MODEL[kw], kw
    corners = np.array([[int(i) for i in c.split("/")] for ln in lines if ln[0] == "f"
                        for c in ln[1:]])
    assert corners.shape[1] == 3
    assert np.mean(corners[:, 0] != corners[:, 1]) > 0.9
    assert np.mean(corners[:, 0] != corners[:, 2]) > 0.9
    v = np.array([[float(x) for x in ln[1:]] for ln in lines if ln[0] == "v"])
    assert np.allclose(v.min(0), COURSE_MODEL["min"], atol=1e-6)
    assert np.allclose(v.max(0), COURSE_MODEL["max"], atol=1e-6)
    assert f"mtllib {COURSE_MODEL['mtllib']}" in text  # a library the course does not give


@pytest.mark.parametrize("name", ["lab2-flat", "lab4-gouraud-texture"])
def test_render_reads_no_mtl_and_prints_no_warning(folder, name, capsys):
    """The model's mtllib names a missing file and its usemtl an unknown material: under
    conventions = "course" neither is read, and nothing about them is printed."""
    out = folder / f"{name}.png"
    assert main(["render", str(folder / f"{name}.toml"), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "warning" not in err and "mtl" not in err.lower(), err
    assert out.is_file()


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
