"""explain on the files students really have (docs/contract.md §9 "Trust",
docs/explain.md): JPEGs of the correct render and of mistakes at several qualities,
pictures the catalogue cannot render (hints), names that cannot show in a scene, the
JSON's file / description / fix, an HTML page that carries the catalogue itself.

Hold-out style: every student picture is made here, from the renders, with Pillow."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rasterlab import load_scene
from rasterlab.cli import main
from rasterlab.course.catalogue import BIT, DESCRIPTION, FIX, MISTAKES, mistake_names
from rasterlab.course.standins import write_standin
from rasterlab.grading.explain import explain
from rasterlab.grading.student import load_student
from rasterlab.grading.variants import render_variants

QUALITIES = (75, 85, 90, 98)

LAB4 = """
[image]
width = 160
height = 150
background = [30, 50, 80]
[camera]
fx = 220.0
fy = 220.0
cx = 80.0
cy = 75.0
near = 0.01
[light]
direction = [0.2, -0.3, 1.0]
[render]
conventions = "course"
[[object]]
mesh = "model_1.obj"
texture = "bunny-atlas.jpg"
shading = "gouraud"
rotate = [20.0, 150.0, 10.0]
translate = [0.015, -0.05, 0.2]
"""

LAB2 = """
[image]
width = 120
height = 120
[camera]
projection = "scale"
fx = 1000.0
fy = 1000.0
cx = 60.0
cy = 10.0
[render]
conventions = "course"
cull = "back"
[[object]]
mesh = "model_1.obj"
shading = "flat"
color = [255, 255, 255]
"""


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    folder = tmp_path_factory.mktemp("trust")
    write_standin(folder)
    out = {}
    for name, text in (("lab4", LAB4), ("lab2", LAB2)):
        path = folder / f"{name}.toml"
        path.write_text(text, encoding="utf-8")
        scene = load_scene(path)
        out[name] = (path, scene, render_variants(scene))
    out["folder"] = folder
    return out


def jpeg(image: np.ndarray, path: Path, quality: int) -> Path:
    Image.fromarray(np.ascontiguousarray(image)).save(path, quality=quality)
    return path


def _saved_like(image: np.ndarray, quality: int) -> np.ndarray:
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, "JPEG", quality=quality)
    return np.asarray(Image.open(io.BytesIO(buf.getvalue())).convert("RGB"))


@pytest.mark.parametrize("quality", QUALITIES)
def test_a_jpeg_of_the_correct_render_is_correct(course, tmp_path, quality):
    _, scene, vs = course["lab4"]
    student = load_student(jpeg(np.asarray(vs.correct), tmp_path / "c.jpg", quality))
    assert student.lossy is not None and abs(student.lossy.quality - quality) <= 1
    ex = explain(student, scene, variants=vs)
    assert ex.verdict == "correct", ex.best.mistakes
    assert ex.best.bits == 0 and ex.best.bad_fraction == 0.0  # Pillow's own round trip
    record = ex.to_dict()
    assert record["lossy"]["format"] == "JPEG" and "lossy" in record["note"]


@pytest.mark.parametrize("quality", QUALITIES)
def test_a_jpeg_of_each_mistake_is_named(course, tmp_path, quality):
    """Every single mistake that changes the picture, saved as a JPEG, is named (among
    the variants of its very picture) or "unknown" (too lossy to tell it from another
    picture), never another mistake; "correct" only with a note naming it as what the
    file cannot show (its picture differs by less than one quantisation step)."""
    _, scene, vs = course["lab4"]
    named = 0
    for m in MISTAKES:
        image = np.asarray(vs.image(BIT[m]))
        if np.array_equal(image, vs.correct):
            continue
        ex = explain(load_student(jpeg(image, tmp_path / "m.jpg", quality)), scene,
                     variants=vs)
        first = {ex.best.bits} | {e.bits for e in ex.ranking if e.picture == 0}
        if ex.verdict == "correct":  # the contract: the correct render wins within the
            # noise; it says which name the file cannot show
            assert m in ex.hidden and m in ex.note, (m, ex.hidden)
            continue
        assert ex.verdict in ("mistake", "unknown"), (m, ex.verdict, ex.best.mistakes)
        if ex.verdict == "unknown":
            assert ex.reason == "too-lossy" and BIT[m] in {ex.best.bits, ex.rival.bits} | {
                e.bits for e in ex.ranking if e.picture in (0, ex.rival.picture)}, m
            continue
        assert BIT[m] in first, (m, [mistake_names(b) for b in first])
        named += 1
    assert named >= 12, named  # the rest: too lossy to tell, on 160 x 150 pixels


@pytest.mark.parametrize("quality", (75, 90))
def test_another_encoders_rounding_is_noise(course, tmp_path, quality):
    """±1 on every channel before the JPEG (as a re-save, or an encoder that rounds
    otherwise, does): the correct render is still correct, a mistake still named, or
    "too lossy to tell" it from a picture that differs by less than that noise; never
    another picture."""
    _, scene, vs = course["lab4"]
    rng = np.random.default_rng(quality)
    for bits in (0, BIT["texture-not-flipped"], BIT["no-final-flip"] | BIT["no-clamp"]):
        image = np.asarray(vs.image(bits)).astype(np.int16)
        image += rng.integers(-1, 2, image.shape, dtype=np.int16)
        noisy = np.clip(image, 0, 255).astype(np.uint8)
        ex = explain(load_student(jpeg(noisy, tmp_path / "n.jpg", quality)), scene,
                     variants=vs)
        first = {e.bits for e in ex.ranking if e.picture == 0}
        if ex.verdict == "unknown":  # a 160 x 150 picture: the noise may hide a mistake
            assert ex.reason == "too-lossy", (bits, ex.reason)
            first |= {e.bits for e in ex.ranking if e.picture == ex.rival.picture}
        else:
            assert ex.verdict == ("correct" if bits == 0 else "mistake"), (bits, ex.verdict)
        assert bits in first, [mistake_names(b) for b in first]


@pytest.mark.parametrize("quality", (75, 90))
def test_a_jpeg_of_a_pair_is_named(course, tmp_path, quality):
    _, scene, vs = course["lab4"]
    bits = BIT["no-final-flip"] | BIT["light-sign"]
    ex = explain(load_student(jpeg(np.asarray(vs.image(bits)), tmp_path / "p.jpg", quality)),
                 scene, variants=vs)
    first = {ex.best.bits} | {e.bits for e in ex.ranking if e.picture == 0}
    assert ex.verdict == "mistake" and bits in first


def _transforms(correct: np.ndarray, background) -> dict[str, np.ndarray]:
    bg = np.asarray(background, np.uint8)
    shifted = np.empty_like(correct)
    shifted[:] = bg
    shifted[3:, 3:] = correct[:-3, :-3]
    left = np.empty_like(correct)
    left[:] = bg
    left[:, :-2] = correct[:, 2:]
    return {"red and blue are swapped": correct[..., ::-1],
            "grayscale": np.asarray(Image.fromarray(correct).convert("L").convert("RGB")),
            "mirrored left to right": correct[:, ::-1],
            "shifted by 3 px right and 3 px down": shifted,
            "shifted by 2 px left": left}


@pytest.mark.parametrize("quality", (None, 75, 90))
def test_pictures_outside_the_catalogue_are_unknown_with_a_hint(course, tmp_path, quality):
    _, scene, vs = course["lab4"]
    for words, image in _transforms(np.asarray(vs.correct), vs.background).items():
        path = tmp_path / ("s.png" if quality is None else "s.jpg")
        Image.fromarray(np.ascontiguousarray(image)).save(
            path, **({} if quality is None else {"quality": quality}))
        ex = explain(load_student(path), scene, variants=vs)
        assert ex.verdict == "unknown", (words, ex.best.mistakes)
        assert ex.hint is not None and words in ex.hint, (words, ex.hint)
        assert ex.to_dict()["hint"] == ex.hint


def test_the_scale_hint_is_checked_against_a_render_at_that_scale(course, tmp_path):
    """Drawn with fx, fy 1.1 times the scene's (a student's ax, ay), the picture gets the
    scale hint; the correct picture merely resized (which no renderer draws) gets none:
    a hint is given only when the picture it names matches."""
    path, scene, vs = course["lab4"]
    text = path.read_text(encoding="utf-8").replace("fx = 220.0", "fx = 242.0").replace(
        "fy = 220.0", "fy = 242.0")
    bigger = path.with_name("lab4-bigger.toml")
    bigger.write_text(text, encoding="utf-8")
    assert main(["render", str(bigger), "-o", str(tmp_path / "big.png")]) == 0
    ex = explain(load_student(tmp_path / "big.png"), scene, variants=vs)
    assert ex.verdict == "unknown" and ex.hint and "1.1 times" in ex.hint, ex.hint
    correct = np.asarray(vs.correct)
    resized = np.asarray(Image.fromarray(correct).resize((176, 165), Image.NEAREST))
    ex = explain(np.ascontiguousarray(resized[8:158, 8:168]), scene, variants=vs)
    assert ex.verdict == "unknown" and (ex.hint is None or "size" not in ex.hint), ex.hint


def test_no_hint_for_a_picture_that_is_none_of_them(course):
    _, scene, vs = course["lab4"]
    rng = np.random.default_rng(5)
    noise = rng.integers(0, 256, np.asarray(vs.correct).shape, dtype=np.uint8)
    ex = explain(noise, scene, variants=vs)
    assert ex.verdict == "unknown" and ex.hint is None


def test_names_that_cannot_show_are_apart(course):
    """Lab 2 (flat, untextured, closed model, no rotation): the texture, Gouraud and
    rotation mistakes cannot change its picture. They are "indistinguishable", and the
    verdict's same picture never names them."""
    _, scene, vs = course["lab2"]
    ex = explain(np.asarray(vs.correct), scene, variants=vs)
    assert ex.verdict == "correct"
    cannot = set(ex.indistinguishable)
    assert {"texture-not-flipped", "uv-swapped", "flat-instead-of-gouraud",
            "vertex-index-for-uv", "rotation-transposed"} <= cannot
    for m in cannot:
        assert np.array_equal(vs.image(BIT[m]), vs.correct), m
    for m in set(MISTAKES) - cannot:
        assert not np.array_equal(vs.image(BIT[m]), vs.correct), m
    for e in ex.same_picture:
        assert not set(e.mistakes) & cannot, e.mistakes
    ex = explain(np.asarray(vs.image(BIT["no-final-flip"])), scene, variants=vs)
    assert ex.verdict == "mistake" and ex.best.mistakes == ("no-final-flip",)
    assert all(not set(e.mistakes) & cannot for e in ex.same_picture)


def test_cli_json_names_the_file_and_says_how_to_mend(course, tmp_path, capsys):
    path, scene, vs = course["lab4"]
    student = jpeg(np.asarray(vs.image(BIT["light-sign"] | BIT["no-final-flip"])),
                   tmp_path / "pair.jpg", 85)
    from rasterlab.grading.variants import save_variants

    npz = save_variants(vs, tmp_path / "v.npz")
    code = main(["explain", str(student), str(path), "--json", "--variants", str(npz),
                 "--out", str(tmp_path / "page")])
    out = capsys.readouterr().out
    assert code == 1
    record = json.loads(out)
    assert record["file"] == str(student)
    assert record["verdict"] == "mistake"
    assert record["best"] == ["no-final-flip", "light-sign"]
    assert [d["name"] for d in record["details"]] == record["best"]
    for d in record["details"]:
        assert d["description"] == DESCRIPTION[d["name"]] and d["fix"] == FIX[d["name"]]
    assert "indistinguishable" in record and record["lossy"]["quality"] == 85
    page = (tmp_path / "page" / "explain.html").read_text(encoding="utf-8")
    assert "docs/explain.md" not in page
    for m in MISTAKES:  # the page carries the whole catalogue itself
        assert m in page
    assert "np.flipud" in page  # a fix, HTML-escaped text


def test_grades_pruned_ranking_gives_the_full_verdict(course, tmp_path):
    """grade's explain(full=False) compares only the pictures that can be the closest:
    the same verdict, best variant and picture group as the full ranking, for every
    single mistake, as PNG pixels with ±1 noise and as a JPEG."""
    _, scene, vs = course["lab4"]
    rng = np.random.default_rng(11)
    for m in ("correct",) + MISTAKES:
        bits = 0 if m == "correct" else BIT[m]
        image = np.asarray(vs.image(bits)).astype(np.int16)
        noisy = np.clip(image + rng.integers(-1, 2, image.shape, dtype=np.int16), 0,
                        255).astype(np.uint8)
        for student in (noisy, load_student(jpeg(noisy, tmp_path / "p.jpg", 85))):
            a = explain(student, scene, variants=vs)
            b = explain(student, scene, variants=vs, full=False)
            assert (a.verdict, a.best.bits, a.hint) == (b.verdict, b.best.bits, b.hint), m
            assert ({e.bits for e in a.ranking if e.picture == 0}
                    == {e.bits for e in b.ranking if e.picture == 0}), m
            assert len(b.ranking) <= len(a.ranking)


def test_a_patch_says_where_it_is_and_the_page_shows_it(course, tmp_path, capsys):
    """A 4 x 4 patch at half brightness on the drawn model (16 pixels, far under 0.5% of
    the image): "unknown", the region's size and center in the verdict line and the JSON,
    and the HTML page shows that region of both pictures."""
    path, scene, vs = course["lab4"]
    correct = np.asarray(vs.correct)
    drawn = (correct != np.asarray(vs.background, np.uint8)).any(axis=2)
    ys, xs = np.nonzero(drawn)
    y, x = int(np.median(ys)), int(np.median(xs))
    student = correct.copy()
    student[y - 2:y + 2, x - 2:x + 2] //= 2
    assert (np.abs(student.astype(int) - correct).max(axis=2) > 2).sum() >= 12
    file = tmp_path / "patch.png"
    Image.fromarray(student).save(file)
    from rasterlab.grading.variants import save_variants

    npz = save_variants(vs, tmp_path / "v.npz")
    code = main(["explain", str(file), str(path), "--json", "--variants", str(npz),
                 "--out", str(tmp_path / "page")])
    record = json.loads(capsys.readouterr().out)
    assert code == 1 and record["verdict"] == "unknown" and record["reason"] == "no-match"
    region = record["region"]
    assert 12 <= region["pixels"] <= 16
    assert abs(region["x"] - x) <= 2 and abs(region["y"] - y) <= 2
    page = (tmp_path / "page" / "explain.html").read_text(encoding="utf-8")
    assert "region-student.png" in page and (tmp_path / "page" / "region-student.png").is_file()
    for tint in (95, 50):  # as a JPEG: never correct, at any quality
        jpeg(student, tmp_path / "patch.jpg", tint)
        ex = explain(load_student(tmp_path / "patch.jpg"), scene, variants=vs)
        assert ex.verdict == "unknown", (tint, ex.verdict, ex.best.mistakes)


def test_a_mistakes_own_tie_pixels_are_harmless(course):
    """A student with no final flip whose edge ties went the other way: the differing
    pixels lie on the edges of the upside-down picture (the correct render's tie pixels
    flipped, as the mistake flips everything), not on the correct render's own: still
    no-final-flip, not "unknown"."""
    from rasterlab.grading.verdict import TiePixels

    _, scene, vs = course["lab4"]
    flipped_ties = TiePixels(scene).mask(0)[::-1]
    own = TiePixels(scene).mask(0)
    picture = np.asarray(vs.image(BIT["no-final-flip"]))
    student = picture.copy()
    ys, xs = np.nonzero(flipped_ties & ~own)
    pick = [(y, x) for y, x in zip(ys, xs, strict=True) if y % 3 == 0 and x % 3 == 0][:40]
    assert len(pick) >= 10
    for y, x in pick:
        student[y, x] = 255 - student[y, x]
    ex = explain(student, scene, variants=vs)
    assert ex.verdict == "mistake" and ex.best.mistakes == ("no-final-flip",), ex.fit


@pytest.mark.parametrize("quality", (75, 90))
def test_another_encoders_jpeg_with_its_own_chroma_is_correct(course, tmp_path, quality):
    """A JPEG of the correct render from another encoder (tests/corpus's numpy one: float
    DCT, its own chroma averaging, 4:2:0 and 4:4:4): its chroma noise is measured in
    units of the chroma table's steps, as the file quantised it, and the picture is
    correct."""
    from tests.corpus.encoders import numpy_jpeg

    _, scene, vs = course["lab4"]
    for sampling in ("4:2:0", "4:4:4"):
        path = tmp_path / f"n{quality}.jpg"
        path.write_bytes(numpy_jpeg(np.asarray(vs.correct), quality, sampling))
        ex = explain(load_student(path), scene, variants=vs)
        assert ex.verdict == "correct", (sampling, ex.verdict, ex.reason, ex.fit)


def test_below_quality_75_correct_work_is_too_lossy_to_be_called_correct(course, tmp_path):
    """A JPEG of the correct render at quality 70: "unknown: too lossy to be called
    correct" (a defect of a few pixels can drown in its noise); at 75: correct."""
    _, scene, vs = course["lab4"]
    for quality, verdict in ((70, "unknown"), (74, "unknown"), (75, "correct")):
        path = jpeg(np.asarray(vs.correct), tmp_path / f"q{quality}.jpg", quality)
        ex = explain(load_student(path), scene, variants=vs)
        assert ex.verdict == verdict, (quality, ex.verdict, ex.reason)
        if verdict == "unknown":
            assert ex.reason == "low-quality" and "too lossy" in ex.feedback()


@pytest.mark.parametrize("quality", (80, 90))
def test_a_lossy_webp_of_the_correct_render_is_correct(course, tmp_path, quality):
    """A lossy WebP records no quality: the one whose copy of the correct render is
    nearest the file is found (Pillow's own file: exactly its quality), and the picture is
    correct; a lossless WebP is judged as lossless."""
    _, scene, vs = course["lab4"]
    path = tmp_path / "c.webp"
    Image.fromarray(np.asarray(vs.correct)).save(path, quality=quality)
    ex = explain(load_student(path), scene, variants=vs)
    assert ex.verdict == "correct" and ex.lossy.format == "WebP", (ex.verdict, ex.reason)
    assert ex.lossy.quality == quality
    Image.fromarray(np.asarray(vs.correct)).save(path, lossless=True)
    ex = explain(load_student(path), scene, variants=vs)
    assert ex.verdict == "correct" and ex.lossy is None
