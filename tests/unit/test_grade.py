"""``rasterlab grade`` and ``rasterlab variants`` (docs/contract.md §10), and explain's
``--variants`` and ``--gradescope``: a class of 11 submissions with bad files, made here.
"""

from __future__ import annotations

import csv
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rasterlab import load_scene
from rasterlab.cli import main
from rasterlab.course.catalogue import BIT
from rasterlab.course.standins import write_standin
from rasterlab.errors import RasterlabError
from rasterlab.grading.grade import GradeTable, grade_table, score
from rasterlab.grading.variants import load_variants, render_variants, save_variants

SCENE = """
[image]
width = 96
height = 90
background = [10, 20, 30]
[camera]
fx = 130.0
fy = 130.0
cx = 48.0
cy = 45.0
near = 0.01
[light]
direction = [0.2, -0.3, 1.0]
[render]
conventions = "course"
[[object]]
mesh = "model_1.obj"
texture = "bunny-atlas.jpg"
shading = "gouraud"
rotate = [0.0, 150.0, 0.0]
translate = [0.004, -0.05, 0.2]
[grade]
points = 20
deduct = { light-sign = 5, no-final-flip = 12 }
"""


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    folder = tmp_path_factory.mktemp("grade")
    write_standin(folder)
    path = folder / "lab4.toml"
    path.write_text(SCENE, encoding="utf-8")
    scene = load_scene(path)
    vs = render_variants(scene)
    npz = save_variants(vs, folder / "lab4-variants.npz")
    return path, scene, vs, npz


def _save(path: Path, image: np.ndarray, **kw) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.ascontiguousarray(image)).save(path, **kw)


def make_class(folder: Path, vs) -> dict[str, tuple[str, list[str], float]]:
    """11 submissions (files and LMS sub-folders, good and bad) and what each should get:
    name -> (verdict, mistakes, score) under SCENE's [grade]."""
    c = np.asarray(vs.correct)
    _save(folder / "a-correct.png", c)
    _save(folder / "b-correct.jpg", c, quality=85)
    _save(folder / "c-light.png", vs.image(BIT["light-sign"]))
    _save(folder / "d-flip.jpg", vs.image(BIT["no-final-flip"]), quality=90)
    _save(folder / "e-pair.png", vs.image(BIT["no-final-flip"] | BIT["light-sign"]))
    _save(folder / "f-swapped.png", c[..., ::-1])
    (folder / "g-broken.png").write_bytes(b"\x89PNG\r\n\x1a\n not an image")
    _save(folder / "h-small.png", c[:40, :50])
    _save(folder / "i-alice" / "render.png", vs.image(BIT["texture-not-flipped"]))
    _save(folder / "j-bob" / "one.png", c)
    _save(folder / "j-bob" / "two.png", c)
    (folder / "k-carol").mkdir()
    (folder / "k-carol" / "notes.txt").write_text("no picture")
    (folder / "README.txt").write_text("not a submission")
    return {"a-correct.png": ("correct", [], 20.0), "b-correct.jpg": ("correct", [], 20.0),
            "c-light.png": ("mistake", ["light-sign"], 15.0),
            "d-flip.jpg": ("mistake", ["no-final-flip"], 8.0),
            "e-pair.png": ("mistake", ["no-final-flip", "light-sign"], 3.0),
            "f-swapped.png": ("unknown", [], 0.0), "g-broken.png": ("error", [], 0.0),
            "h-small.png": ("error", [], 0.0),
            "i-alice": ("mistake", ["texture-not-flipped"], 10.0),
            "j-bob": ("error", [], 0.0), "k-carol": ("error", [], 0.0)}


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_grade_a_class_with_bad_files(lab, tmp_path, capsys, jobs):
    path, scene, vs, npz = lab
    want = make_class(tmp_path / "class", vs)
    code = main(["grade", str(tmp_path / "class"), str(path), "--variants", str(npz),
                 "--json", "--csv", str(tmp_path / "rows.csv"), "--out",
                 str(tmp_path / "gallery"), "--jobs", jobs])
    out, err = capsys.readouterr()
    assert code == 0, err
    rows = json.loads(out)
    assert [r["name"] for r in rows] == sorted(want)  # name order, README skipped
    for r in rows:
        verdict, mistakes, points = want[r["name"]]
        assert (r["verdict"], r["mistakes"], r["score"]) == (verdict, mistakes, points), r
        assert r["max_score"] == 20.0
        if verdict == "error":
            assert r["message"] and "\n" not in r["message"]
        if verdict == "unknown":
            assert "red and blue" in r["hint"]
        if verdict == "correct":
            assert r["agreement"] == pytest.approx(1.0, abs=1e-9)
        if verdict == "mistake":
            assert r["description"] and r["fix"]
    assert "small" in next(r for r in rows if r["name"] == "h-small.png")["message"] or \
        "96x90" in next(r for r in rows if r["name"] == "h-small.png")["message"]
    assert "11/11" in err  # the progress bar
    with open(tmp_path / "rows.csv", newline="", encoding="utf-8") as f:
        table = list(csv.DictReader(f))
    assert [t["name"] for t in table] == sorted(want)
    assert table[2]["mistakes"] == "light-sign" and table[2]["score"] == "15"
    index = (tmp_path / "gallery" / "index.html").read_text(encoding="utf-8")
    for verdict in ("correct", "mistake", "unknown", "error"):
        assert f"<h2>{verdict} (" in index
    pages = {p.name for p in (tmp_path / "gallery" / "submissions").iterdir()}
    graded = [(k, n) for k, n in enumerate(sorted(want)) if want[n][0] != "error"]
    assert pages == {f"{k + 1:04d}-{n}" for k, n in graded}
    alice = tmp_path / "gallery" / "submissions" / "0009-i-alice"
    assert (alice / "explain.html").is_file() and (alice / "thumb-heat.png").is_file()


def test_grade_without_variants_and_table_output(lab, tmp_path, capsys):
    path, scene, vs, _ = lab
    folder = tmp_path / "two"
    _save(folder / "x.png", np.asarray(vs.correct))
    _save(folder / "y.png", np.asarray(vs.image(BIT["light-sign"])))
    assert main(["grade", str(folder), str(path), "--jobs", "1"]) == 0
    out, err = capsys.readouterr()
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["name", "verdict", "score"]
    assert lines[1].split()[:3] == ["x.png", "correct", "20/20"]
    assert lines[2].split()[:4] == ["y.png", "mistake", "15/20", "0.0%"] or \
        lines[2].split()[:3] == ["y.png", "mistake", "15/20"]
    assert "154/154" in err


def test_variants_file_round_trip_and_stale(lab, tmp_path, capsys):
    path, scene, vs, npz = lab
    again = load_variants(npz, scene)
    assert len(again.pictures) == len(vs.pictures) and again.bits.tolist() == vs.bits.tolist()
    for b in (0, BIT["light-sign"], BIT["uv-swapped"] | BIT["no-clamp"]):
        assert np.array_equal(again.image(b), vs.image(b))
    assert main(["variants", str(path), "-o", str(tmp_path / "v.npz")]) == 0
    capsys.readouterr()
    # another scene: the same files, another size
    other = tmp_path / "other.toml"
    other.write_text(SCENE.replace("width = 96", "width = 97").replace(
        '"model_1.obj"', f'"{(path.parent / "model_1.obj").as_posix()}"').replace(
        '"bunny-atlas.jpg"', f'"{(path.parent / "bunny-atlas.jpg").as_posix()}"'),
        encoding="utf-8")
    student = tmp_path / "s.png"
    _save(student, np.zeros((90, 97, 3), np.uint8))
    code = main(["explain", str(student), str(other), "--variants", str(tmp_path / "v.npz")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "scene" in err[0] and "v.npz" in err[0], err
    # a changed texture
    copy = tmp_path / "copy"
    copy.mkdir()
    write_standin(copy)
    (copy / "lab4.toml").write_text(SCENE, encoding="utf-8")
    assert main(["variants", str(copy / "lab4.toml"), "-o", str(copy / "v.npz")]) == 0
    capsys.readouterr()
    tex = np.asarray(Image.open(copy / "bunny-atlas.jpg"))
    Image.fromarray(255 - tex).save(copy / "bunny-atlas.jpg")
    _save(student, np.zeros((90, 96, 3), np.uint8))
    code = main(["grade", str(tmp_path / "nothing-here"), str(copy / "lab4.toml"),
                 "--variants", str(copy / "v.npz")])
    assert code == 2
    code = main(["explain", str(student), str(copy / "lab4.toml"), "--variants",
                 str(copy / "v.npz")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "bunny-atlas.jpg" in err[-1] and "texture" in err[-1], err
    code = main(["explain", str(student), str(path), "--variants", str(student)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "variants" in err[0]


def test_gradescope_results(lab, tmp_path, capsys):
    path, scene, vs, npz = lab
    student = tmp_path / "s.jpg"
    _save(student, np.asarray(vs.image(BIT["light-sign"])), quality=90)
    results = tmp_path / "results.json"
    code = main(["explain", str(student), str(path), "--variants", str(npz),
                 "--gradescope", str(results)])
    capsys.readouterr()
    assert code == 1
    data = json.loads(results.read_text(encoding="utf-8"))
    assert data["score"] == 15.0 and isinstance(data["output"], str)
    assert "light-sign" in data["output"]
    assert len(data["tests"]) == 1
    test = data["tests"][0]
    assert set(test) >= {"name", "score", "max_score", "output"}
    assert (test["score"], test["max_score"]) == (15.0, 20.0)
    assert isinstance(test["name"], str) and test["name"]
    # Gradescope's schema: numbers are numbers, strings are strings
    assert all(isinstance(t["score"], float) and isinstance(t["output"], str)
               for t in data["tests"])
    # a picture of another size: exit 2, and still a result the student can read
    _save(student, np.zeros((10, 10, 3), np.uint8), quality=90)
    assert main(["explain", str(student), str(path), "--gradescope", str(results)]) == 2
    capsys.readouterr()
    data = json.loads(results.read_text(encoding="utf-8"))
    assert data["score"] == 0.0 and data["tests"][0]["max_score"] == 20.0
    assert "10x10" in data["tests"][0]["output"]


def test_grade_table_rules(tmp_path):
    assert score("correct", [], GradeTable()) == 10.0
    assert score("mistake", ["light-sign"], GradeTable()) == 5.0
    assert score("mistake", ["light-sign", "no-clamp", "uv-swapped"], GradeTable()) == 0.0
    assert score("unknown", [], GradeTable(7.0)) == 0.0
    write_standin(tmp_path)
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENE.replace("light-sign = 5", "light-sine = 5"), encoding="utf-8")
    with pytest.raises(RasterlabError, match="light-sine"):
        grade_table(load_scene(bad))
    bad.write_text(SCENE.replace("points = 20", "points = -1"), encoding="utf-8")
    with pytest.raises(RasterlabError, match="points"):
        grade_table(load_scene(bad))


def test_render_ignores_grade_table(lab, tmp_path, capsys):
    path = lab[0]
    assert main(["render", str(path), "-o", str(tmp_path / "r.png")]) == 0
    assert "warning" not in capsys.readouterr().err
    assert os.path.getsize(tmp_path / "r.png") > 0


def test_gallery_names_never_collide_and_links_are_rows(lab, tmp_path, capsys):
    """Names that one folder name would merge ("a b.png", "a_b.png"; "Żółć.png",
    "ółć.png") get pages of their own, each with its own picture, shown as given; a
    dangling link is an error row; --out changes no verdict; the thumbnails show the
    drawn region, not the whole image."""
    path, scene, vs, npz = lab
    folder = tmp_path / "class"
    c = np.asarray(vs.correct)
    flipped = np.asarray(vs.image(BIT["no-final-flip"]))
    _save(folder / "a b.png", c)
    _save(folder / "a_b.png", flipped)
    _save(folder / "Żółć.png", flipped)
    _save(folder / "ółć.png", c)
    os.symlink(folder / "gone.png", folder / "link.png")
    assert main(["grade", str(folder), str(path), "--variants", str(npz), "--json",
                 "--jobs", "1"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert main(["grade", str(folder), str(path), "--variants", str(npz), "--json",
                 "--jobs", "1", "--out", str(tmp_path / "g")]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["name"], r["verdict"], r["score"]) for r in rows] == [
        (r["name"], r["verdict"], r["score"]) for r in plain]
    by = {r["name"]: r for r in rows}
    assert set(by) == {"a b.png", "a_b.png", "Żółć.png", "ółć.png", "link.png"}
    assert by["link.png"]["verdict"] == "error" and "dangling" in by["link.png"]["message"]
    assert by["a b.png"]["verdict"] == by["ółć.png"]["verdict"] == "correct"
    assert by["a_b.png"]["mistakes"] == by["Żółć.png"]["mistakes"] == ["no-final-flip"]
    folders = sorted((tmp_path / "g" / "submissions").iterdir())
    assert len(folders) == 4
    thumbs = [np.asarray(Image.open(f / "thumb.png").convert("RGB")) for f in folders]
    assert len({t.tobytes() for t in thumbs}) == 2  # two pictures, each on its own page
    index = (tmp_path / "g" / "index.html").read_text(encoding="utf-8")
    for name in ("a b.png", "a_b.png", "Żółć.png", "ółć.png", "link.png"):
        assert f">{name}<" in index
    # each row's thumbnail is its own submission's picture
    for f in folders:
        page = (f / "explain.html").read_text(encoding="utf-8")
        name = page.split("<code>", 1)[1].split("</code>", 1)[0]
        mine = np.asarray(Image.open(folder / name).convert("RGB"))
        drawn = (mine != np.asarray(vs.background, np.uint8)).any(axis=2)
        rows_, cols_ = np.nonzero(drawn.any(axis=1))[0], np.nonzero(drawn.any(axis=0))[0]
        crop = mine[max(0, rows_[0] - 24):rows_[-1] + 25, max(0, cols_[0] - 24):cols_[-1] + 25]
        thumb = np.asarray(Image.open(f / "thumb.png").convert("RGB"))
        assert thumb.shape[0] <= crop.shape[0] + 32 and thumb.shape[1] <= crop.shape[1] + 32


def test_thumbnails_show_the_drawn_region(lab, tmp_path, capsys):
    """The model drawn small in a large image (fx half the class scene's, 400 x
    300 pixels): the gallery's thumbnail and heat map are cut to what the pictures draw
    (with a margin), so they are smaller than the whole image's thumbnail would be, and
    the thumbnail is the drawn region's pixels."""
    path, *_ = lab
    text = path.read_text(encoding="utf-8")
    for key, value in (("width", "400"), ("height", "300"), ("fx", "65.0"),
                       ("fy", "65.0"), ("cx", "200.0"), ("cy", "150.0")):
        text = re.sub(rf"(?m)^{key} = .*$", f"{key} = {value}", text)
    small = path.with_name("small.toml")
    small.write_text(text, encoding="utf-8")
    scene = load_scene(small)
    from rasterlab.grading.variants import render_variants as render_all

    correct = np.asarray(render_all(scene).correct)
    folder = tmp_path / "class"
    _save(folder / "a.png", correct)
    assert main(["grade", str(folder), str(small), "--jobs", "1", "--out",
                 str(tmp_path / "g")]) == 0
    capsys.readouterr()
    page = tmp_path / "g" / "submissions" / "0001-a.png"
    thumb = np.asarray(Image.open(page / "thumb.png").convert("RGB"))
    heat = np.asarray(Image.open(page / "thumb-heat.png").convert("RGB"))
    drawn = (correct != np.asarray(scene.image.background, np.uint8)).any(axis=2)
    rows, cols = np.nonzero(drawn.any(axis=1))[0], np.nonzero(drawn.any(axis=0))[0]
    box_h, box_w = rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1
    assert box_w < 100 and box_h < 100  # the model is small in its 400 x 300 picture
    for image in (thumb, heat):
        assert image.shape[1] <= box_w + 48 and image.shape[0] <= box_h + 48, image.shape
    # what the thumbnail shows is the model, not mostly background
    assert (thumb != np.asarray(scene.image.background, np.uint8)).any(axis=2).mean() > 0.1
