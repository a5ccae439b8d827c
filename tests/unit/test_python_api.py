"""explain and grade from Python, and what a notebook shows (docs/contract.md §14,
docs/library.md): ``rasterlab.explain``, ``rasterlab.grade``, ``Frame._repr_png_``, the
explanation's card, grade's table; and ``Mesh.from_trimesh(tm, smooth=)`` as pyrender's.
"""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rasterlab
from rasterlab import Camera, Light, Mesh, RasterlabError, Scene, SceneObject, load_scene, shapes
from rasterlab.grading.variants import render_variants
from tests.unit.test_explain import standin_scene

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A small course scene (150x110, Gouraud, textured), its correct picture, one with
    the mistake no-final-flip, and the catalogue rendered once."""
    import cpu_raster

    folder = tmp_path_factory.mktemp("lab")
    path = standin_scene(folder)
    scene = load_scene(path)
    correct = cpu_raster.render(scene).color
    return path, scene, correct, np.ascontiguousarray(correct[::-1]), render_variants(scene)


def test_import_rasterlab_loads_neither_numba_nor_the_grader():
    code = ("import sys, rasterlab\nassert callable(rasterlab.explain) is not None\n"
            "print(sorted(m for m in ('numba', 'moderngl', 'rasterlab.grading.api') "
            "if m in sys.modules))")
    before = subprocess.run([sys.executable, "-c", "import sys, rasterlab\nprint(sorted("
                             "m for m in ('numba', 'rasterlab.grading.api') if m in "
                             "sys.modules))"], capture_output=True, text=True, check=True,
                            cwd=REPO, timeout=120)
    assert before.stdout.strip() == "[]"
    after = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           check=True, cwd=REPO, timeout=120)
    assert "rasterlab.grading.api" in after.stdout  # loaded on first use
    assert "explain" in dir(rasterlab) and "grade" in rasterlab.__all__


def test_a_frame_shows_its_color_image():
    import cpu_raster

    frame = cpu_raster.render(Scene(objects=[SceneObject(mesh=shapes.uv_sphere(8, 16))],
                                    image=rasterlab.Image(32, 24)))
    png = frame._repr_png_()
    np.testing.assert_array_equal(np.asarray(Image.open(io.BytesIO(png))), frame.color)
    text = repr(frame)
    assert text.startswith("Frame(32x24") and len(text) < 120 and "array" not in text


@pytest.mark.parametrize("kind", ["path", "array", "pil"])
def test_explain_takes_a_path_an_array_or_a_pil_image(lab, kind, tmp_path):
    path, scene, correct, flipped, vs = lab
    if kind == "path":
        student = tmp_path / "flipped.png"
        Image.fromarray(flipped).save(student)
    elif kind == "array":
        student = flipped
    else:
        student = Image.fromarray(flipped)
    ex = rasterlab.explain(student, path if kind == "path" else scene, variants=vs)
    assert ex.verdict == "mistake" and ex.named == ("no-final-flip",)
    assert rasterlab.explain(correct, scene, variants=vs).verdict == "correct"


def test_explain_renders_the_variants_when_none_are_given(lab):
    path, _, correct, _, vs = lab
    ex = rasterlab.explain(correct, str(path))
    assert ex.verdict == "correct"
    assert len(ex.ranking) == len(vs.bits)


def test_a_pil_jpeg_is_judged_as_the_lossy_file_it_is(lab, tmp_path):
    path, scene, correct, _, vs = lab
    Image.fromarray(correct).save(tmp_path / "c.jpg", quality=92)
    with Image.open(tmp_path / "c.jpg") as im:
        ex = rasterlab.explain(im, scene, variants=vs)
    assert ex.lossy is not None and ex.lossy.format == "JPEG"
    assert ex.verdict == "correct"


@pytest.mark.parametrize(("student", "scene", "message"), [
    (np.zeros((4, 4)), None, "expected an .H, W, 3. uint8 array"),
    (np.zeros((110, 150, 3), np.float32), None, "uint8"),
    (np.zeros((10, 10, 3), np.uint8), None, "the student's image is 10x10"),
    (42, None, "a file path, a PIL image"),
    ("no-such.png", None, "no such image file"),
    (None, "scene.obj", "explain needs a scene file"),
    (None, 3.5, "scene must be a Scene or the path"),
])
def test_explain_refuses_bad_input_as_the_cli_does(lab, student, scene, message):
    path, _, correct, _, vs = lab
    with pytest.raises(RasterlabError, match=message):
        rasterlab.explain(correct if student is None else student,
                          path if scene is None else scene, variants=vs)


def test_an_explanation_shows_its_verdict_card(lab):
    _, scene, correct, flipped, vs = lab
    ex = rasterlab.explain(flipped, scene, variants=vs)
    text = repr(ex)
    assert text.startswith("Explanation(mistake no-final-flip") and len(text) < 120
    card = ex._repr_html_()
    images = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', card)
    assert len(images) == 4  # the student's, the correct render, the heat map, the mistake's
    assert "img = np.flipud(img)" in card  # what to mend: the fix of the catalogue
    # the numbers behind the pixel that differs most, traced in the correct render
    (x, y), t = ex.traced()
    diff = np.abs(flipped.astype(int) - correct.astype(int)).max(axis=2)
    assert diff[y, x] == diff.max()
    assert tuple(t.color) == tuple(correct[y, x])
    assert "rasterlab-trace" in card and f"({x}, {y})" in card
    assert rasterlab.explain(correct, scene, variants=vs).traced() is None
    assert "src=\"http" not in card and "src=\"file" not in card


def test_an_unknown_picture_says_so_on_its_card(lab):
    _, scene, correct, _, vs = lab
    odd = correct.copy()
    odd[40:60, 60:90] = (255, 0, 255)
    ex = rasterlab.explain(odd, scene, variants=vs)
    assert ex.verdict == "unknown"
    card = ex._repr_html_()
    assert ">unknown</b>" in card and "No catalogued mistake" in card
    import base64

    images = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', card)
    shown = np.asarray(Image.open(io.BytesIO(base64.b64decode(images[0]))))
    # cut to the drawn region: all of it, and no more than a margin (8 px, the cut aligned
    # to 16 px) of the background around it
    ys, xs = np.nonzero(np.any(correct != scene.image.background, axis=2))
    tall, wide = ys.max() - ys.min() + 1, xs.max() - xs.min() + 1
    assert tall <= shown.shape[0] <= tall + 2 * 8 + 2 * 16
    assert wide <= shown.shape[1] <= wide + 2 * 8 + 2 * 16
    assert shown.shape[:2] != correct.shape[:2] or (tall, wide) == correct.shape[:2]


def test_grade_returns_the_rows_and_a_notebook_shows_the_table(lab, tmp_path):
    path, scene, correct, flipped, vs = lab
    folder = tmp_path / "class"
    folder.mkdir()
    Image.fromarray(correct).save(folder / "alice.png")
    Image.fromarray(flipped).save(folder / "bob.png")
    (folder / "carol.png").write_bytes(b"not a picture")
    rows = rasterlab.grade(folder, path, variants=vs)
    assert [(r.name, r.verdict) for r in rows] == [
        ("alice.png", "correct"), ("bob.png", "mistake"), ("carol.png", "error")]
    assert rows[1].mistakes == ["no-final-flip"]
    assert repr(rows) == "GradeRows(3 submissions: 1 correct, 1 mistake, 1 error)"
    table = rows._repr_html_()
    assert table.index("alice.png") < table.index("bob.png") < table.index("carol.png")
    assert "<h2>mistake (1)</h2>" in table
    json.dumps([r.to_dict() for r in rows])  # the rows are plain data


def test_grade_writes_the_gallery_when_asked(lab, tmp_path):
    path, scene, correct, _, vs = lab
    folder = tmp_path / "class"
    folder.mkdir()
    Image.fromarray(correct).save(folder / "alice.png")
    rows = rasterlab.grade(folder, scene, variants=vs, out=tmp_path / "gallery")
    assert rows[0].page and (tmp_path / "gallery" / rows[0].page).is_file()
    assert (tmp_path / "gallery" / "index.html").is_file()


def test_grade_refuses_bad_input(lab, tmp_path):
    path, scene, _, _, vs = lab
    with pytest.raises(RasterlabError, match="jobs must be an integer >= 1"):
        rasterlab.grade(tmp_path, scene, variants=vs, jobs=0)
    with pytest.raises(RasterlabError):
        rasterlab.grade(tmp_path / "nothing", scene, variants=vs)


# --------------------------------------------------------------------------- trimesh


@pytest.fixture
def trimesh():
    return pytest.importorskip("trimesh")


def _front_view(mesh: Mesh, shading: str) -> rasterlab.Frame:
    import cpu_raster

    scene = Scene(image=rasterlab.Image(64, 64), camera=Camera(eye=(0.0, 0.0, 4.0), fov=30.0),
                  lights=(Light(direction=(0.0, 0.0, -1.0)),),
                  objects=(SceneObject(mesh=mesh, shading=shading),))
    return cpu_raster.render(scene)


@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_a_flat_trimesh_box_has_the_face_normal_everywhere_on_a_side(trimesh, shading):
    box = trimesh.creation.box((1.0, 1.0, 1.0))  # 8 shared corners
    flat = _front_view(Mesh.from_trimesh(box, smooth=False), shading)
    drawn = flat.coverage
    assert drawn.sum() > 200
    # the +z side fills the view's middle: every pixel of it is lit with (0, 0, 1)
    assert np.abs(flat.normal[drawn] - (0.0, 0.0, 1.0)).max() < 1e-6
    smooth = _front_view(Mesh.from_trimesh(box), shading)  # trimesh's averaged corners
    tilt = np.abs(smooth.normal[drawn][:, :2]).max()
    assert tilt > 0.2  # the blob a smooth box is: the corners' normals lean out


def test_the_normals_of_the_file_are_used(trimesh, tmp_path):
    """A quad whose OBJ gives every corner the normal (0.6, 0, 0.8), not the geometric
    (0, 0, 1): trimesh keeps the file's normals and so does rasterlab."""
    obj = tmp_path / "quad.obj"
    obj.write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvn 0.6 0 0.8\n"
                   "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n", encoding="utf-8")
    tm = trimesh.load(obj, process=False)  # (force="mesh" would drop them: trimesh's way)
    np.testing.assert_allclose(tm.vertex_normals, [[0.6, 0.0, 0.8]] * 4)
    frame = _front_view(Mesh.from_trimesh(tm), "phong")
    np.testing.assert_allclose(frame.normal[32, 32], [0.6, 0.0, 0.8], atol=1e-5)
