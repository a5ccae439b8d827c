"""The grader's verdict on files the earlier tests did not hold it to (issue 28): JPEGs
saved twice, files too lossy to tell two pictures apart, hints for JPEGs with fine colour
detail, and a mirrored picture whose edge ties went the other way.

Each test asserts a property that docs/contract.md §9 and docs/explain.md ("The
verdict", "Hints") ask of any correct grader, not the present code's numbers:

- a JPEG saved twice (q90, then q85: the file's tables are the second save's) of the
  correct render is correct, and of a catalogue mistake or pair names it: "A lossy file
  (JPEG from any encoder, also saved twice ...)";
- no mistake is named that did not make the file; "too lossy to tell A from B" names the
  file's own picture among A and B, and is never a guess;
- a hint is given when the candidate, saved like the file, explains it; the mirrored
  candidate is judged with the tie pixels mirrored too.

Every student picture is made here, from the renders, with Pillow (or numpy)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rasterlab import load_scene
from rasterlab.course.catalogue import BIT, mistake_names
from rasterlab.course.standins import write_standin
from rasterlab.grading.explain import explain
from rasterlab.grading.hints import hint, matcher
from rasterlab.grading.student import load_student
from rasterlab.grading.variants import render_variants
from rasterlab.grading.verdict import TiePixels
from tests.unit.test_trust import LAB4  # the lab-4 scene, whose catalogue renders in seconds

#: a channel difference above this is more than a JPEG's noise at quality 85 to 90 (the
#: lossy ranking's max_diff): pixels off by more are a visible difference
VISIBLE = 6


@pytest.fixture(scope="module")
def lab4(tmp_path_factory):
    folder = tmp_path_factory.mktemp("round2")
    write_standin(folder)
    path = folder / "lab4.toml"
    path.write_text(LAB4, encoding="utf-8")
    scene = load_scene(path)
    return scene, render_variants(scene)


def saved_twice(image: np.ndarray, path: Path, first: int, second: int,
                subsampling: int | None = None) -> Path:
    """``image`` saved as a JPEG of quality ``first``, read back and saved again at
    ``second`` (a student who opened the file in an editor and saved it again), with
    Pillow's default chroma subsampling (4:2:0) or ``subsampling``."""
    kw = {} if subsampling is None else {"subsampling": subsampling}
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, "JPEG", quality=first, **kw)
    with Image.open(io.BytesIO(buf.getvalue())) as im:
        once = np.asarray(im.convert("RGB"))
    Image.fromarray(once).save(path, "JPEG", quality=second, **kw)
    return path


def _bits(*names: str) -> int:
    return sum(BIT[n] for n in names)


def _has(outer: int, inner: int) -> bool:
    """Every mistake of ``inner`` is one of ``outer``'s."""
    return outer & inner == inner


# ---------------------------------------------------------------- JPEG saved twice


@pytest.mark.parametrize("subsampling", [2, 0], ids=["4:2:0", "4:4:4"])
def test_a_jpeg_saved_twice_of_the_correct_render_is_correct(lab4, tmp_path, subsampling):
    """docs/contract.md §9: correct work is correct in a lossy file "also saved twice". A
    second save moves each DCT coefficient by about one quantisation step, and a Cb or Cr
    coefficient by one step of the chrominance table the file was saved with (its steps
    are up to four times the luminance table's): measured in its own steps that is
    noise; measured in the luminance table's it looks like a real difference (kills
    I-grader-chroma-with-luma-table). 4:4:4 too: there chroma keeps every coefficient."""
    scene, vs = lab4
    path = saved_twice(np.asarray(vs.correct), tmp_path / "c.jpg", 90, 85, subsampling)
    student = load_student(path)
    assert student.lossy is not None and student.lossy.chroma_subsampling() == subsampling
    ex = explain(student, scene, variants=vs)
    assert ex.verdict == "correct", (ex.verdict, ex.reason, ex.best.mistakes, ex.fit)


@pytest.mark.parametrize("subsampling", [2, 0], ids=["4:2:0", "4:4:4"])
def test_a_jpeg_saved_twice_of_a_mistake_names_it(lab4, tmp_path, subsampling):
    """The same second save of a catalogue mistake's picture names that mistake (the
    noise of a second save is no reason to give up on a picture that differs from the
    correct one everywhere on the model)."""
    scene, vs = lab4
    for name in ("texture-not-flipped", "no-zbuffer", "pixel-centers"):
        image = np.asarray(vs.image(BIT[name]))
        visible = np.abs(image.astype(int) - vs.correct).max(axis=2) > VISIBLE
        assert visible.sum() >= 100, name  # the premise: a difference, not a tie
        ex = explain(load_student(saved_twice(image, tmp_path / "m.jpg", 90, 85,
                                              subsampling)), scene, variants=vs)
        assert ex.verdict == "mistake" and ex.best.mistakes == (name,), (
            name, ex.verdict, ex.reason, ex.best.mistakes)


#: pairs whose picture differs visibly from each of its single mistakes' pictures and
#: from each other pair that shares a mistake with it (checked in the test; on this scene
#: cull-inverted + zbuffer-reversed is 8 visible pixels from cull-inverted + no-zbuffer,
#: vertex-index-for-uv + one-based-indices 2 from vertex-index-for-uv: a JPEG may
#: rightly not tell those apart)
PAIRS_SAVED_TWICE = (("zbuffer-reversed", "rotation-transposed"),
                     ("uv-swapped", "light-sign"))


@pytest.mark.parametrize("pair", PAIRS_SAVED_TWICE, ids="+".join)
def test_a_jpeg_saved_twice_of_a_pair_names_the_pair(lab4, tmp_path, pair):
    """A second save pulls the file a little way from the picture it was made from
    toward any other (about a quarter of the way, measured on lab 4: judge.TOLD_APART),
    never near half way: the file stays nearer its own picture by far more than a fifth
    of their squared separation, so a pair whose picture differs visibly from its single
    mistakes' pictures is told apart from them and named, not reported as one of its
    mistakes with the other "too lossy to show", nor "too lossy to tell" (kills
    I-grader-told-apart-strict, which asks for nine tenths)."""
    scene, vs = lab4
    bits = _bits(*pair)
    image = np.asarray(vs.image(bits))
    k = vs.picture_index(bits)
    members = vs.members()
    for other in range(len(vs.pictures)):
        # the premise: every other picture that shares a mistake with the pair, or has
        # none of its own (the correct render), differs from it visibly: 20 pixels off
        # by more than a JPEG's noise are a region of several 8x8 blocks, not a rounding
        # flip of a coefficient or two
        if other == k or not any(b & bits or b == 0 for b in members[other]):
            continue
        off = np.abs(image.astype(int) - np.asarray(vs.pictures[other])).max(axis=2)
        assert (off > VISIBLE).sum() >= 20, (pair, [mistake_names(b)
                                                    for b in members[other]])
    ex = explain(load_student(saved_twice(image, tmp_path / "p.jpg", 90, 85)), scene,
                 variants=vs)
    named = {e.bits for e in ex.ranking if e.picture == 0}
    assert ex.verdict == "mistake" and bits in named, (
        pair, ex.verdict, ex.reason, ex.best.mistakes, ex.hidden)
    assert not set(pair) & set(ex.hidden), ex.hidden  # the file shows both


# ---------------------------------------------------------------- tie pixels in a JPEG


@pytest.mark.parametrize("name", ["correct", "no-final-flip"])
@pytest.mark.parametrize("quality", [85, 90, 95])
def test_cracks_on_tie_pixels_are_harmless_in_a_jpeg_too(lab4, tmp_path, name, quality):
    """A student whose edge ties went the other way (a `>` for the labs' `>=`): a crack
    of background on some tie pixels of the picture (every tie pixel on the 5-px grid:
    a few dozen, apart). As a PNG that is the variant (tie pixels may be anything: the
    lossless rule); docs/explain.md: a lossy file is compared with the variant saved the
    same way "its tie pixels taken from the file (a tie pixel may be anything)", so the
    JPEG of that PNG is the variant too, at any quality. Saved without the file's tie
    pixels, the variant's copy lacks the cracks, which a JPEG of quality 85 and up keeps
    as several quantisation steps in their blocks (kills
    I-grader-lossy-no-tie-substitution). For no-final-flip, the mistake's own tie
    pixels (the correct render's, flipped)."""
    scene, vs = lab4
    bits = 0 if name == "correct" else BIT[name]
    picture = np.asarray(vs.image(bits))
    bg = np.asarray(vs.background, np.uint8)
    ties = TiePixels(scene).mask(bits)
    ys, xs = np.nonzero(ties & (picture != bg).any(axis=2))
    pick = (ys % 5 == 0) & (xs % 5 == 0)
    assert pick.sum() >= 10  # the premise: more than the 4 other pixels a match allows
    student = picture.copy()
    student[ys[pick], xs[pick]] = bg
    ex = explain(student, scene, variants=vs)  # the PNG: the lossless rule
    assert ex.verdict == ("correct" if bits == 0 else "mistake") and ex.best.bits == bits
    path = tmp_path / "t.jpg"
    Image.fromarray(student).save(path, "JPEG", quality=quality)
    ex = explain(load_student(path), scene, variants=vs)
    assert ex.verdict == ("correct" if bits == 0 else "mistake"), (ex.verdict, ex.reason)
    assert ex.best.bits == bits, ex.best.mistakes


# ---------------------------------------------------------------- too lossy to tell


#: nearly black pictures, two by two alike: light-sign (every lit face clipped to black)
#: and unnormalized-normals (tiny normals: nearly black) with flat shading; no-zbuffer and
#: zbuffer-reversed under light-sign (a few faint pixels where a hidden face shows)
NEAR_TWINS = (("light-sign", "flat-instead-of-gouraud"),
              ("unnormalized-normals", "flat-instead-of-gouraud"),
              ("no-zbuffer", "light-sign"),
              ("zbuffer-reversed", "light-sign"))


SAVES = ((90, 85), (95, 75), (85, 90))  # a second save at a lower, and at a higher quality


def _twin_cases():
    for names in NEAR_TWINS:
        for saves in SAVES:
            marks = ()
            if names == NEAR_TWINS[1] and saves == (90, 85):
                # found by this test (issue 28): the grader names light-sign +
                # flat-instead-of-gouraud for this file, told apart from its own picture,
                # which differs from that one in 6 pixels (2 by more than 6 levels, at
                # most 10): a wrong name where "too lossy to tell" is the contract's
                # answer. Not strict: some mutants of the grader make it pass by chance
                # (tools/mutants.py must not count that as a kill); XPASS shows when the
                # rule is mended.
                marks = (pytest.mark.xfail(strict=False, reason="told apart from its own "
                                           "picture 6 pixels away: a wrong name"),)
            yield pytest.param(names, saves, marks=marks,
                               id=f"{'+'.join(names)}-q{saves[0]}-then-q{saves[1]}")


@pytest.mark.parametrize(("names", "saves"), list(_twin_cases()))
def test_no_wrong_name_when_too_lossy_to_tell(lab4, tmp_path, names, saves):
    """docs/explain.md: the pictures a lossy file cannot tell apart are tied; when none
    of them has mistakes that all the others also have, the verdict is "unknown: too
    lossy to tell A from B", never a guess. Pictures that differ in a few faint pixels
    (NEAR_TWINS), saved twice: whatever the verdict, it never names a mistake that did
    not make the file (the corpus's "no wrong name"), and "too lossy to tell A from B"
    has the file's own picture as A or B. Guessing the nearer of two tied pictures
    names the other one's mistake whenever the second save pulled the file nearer it
    (kills I-grader-too-lossy-guesses)."""
    scene, vs = lab4
    members = vs.members()
    k = vs.picture_index(_bits(*names))
    ex = explain(load_student(saved_twice(np.asarray(vs.pictures[k]), tmp_path / "t.jpg",
                                          *saves)), scene, variants=vs)
    if ex.verdict in ("mistake", "correct"):
        # the names it gives are ones the file's picture has (the rest: what the file
        # cannot show)
        assert any(_has(b, ex.best.bits) for b in members[k]), (
            ex.verdict, ex.best.mistakes, ex.hidden)
    else:
        assert ex.reason == "too-lossy", ex.reason
        assert k in (vs.picture_index(ex.best.bits), vs.picture_index(ex.rival.bits)), (
            ex.best.mistakes, ex.rival.mistakes)


# ---------------------------------------------------------------- hints


def _stripes(h: int = 120, w: int = 160) -> np.ndarray:
    """A black picture with a drawn region of 3-px red and blue stripes (the finest
    colour detail a 4:2:0 JPEG halves) beside a green patch (so that neither a mirror nor
    a red-blue swap gives back the same picture)."""
    img = np.zeros((h, w, 3), np.uint8)
    x = np.arange(80)
    red = ((x // 3) % 2 == 0)[None, :, None]
    img[40:80, 40:120] = np.where(red, np.array([230, 20, 20], np.uint8),
                                  np.array([20, 20, 230], np.uint8))
    img[50:60, 20:40] = (30, 200, 40)
    return img


BLACK = np.zeros(3, np.uint8)


@pytest.mark.parametrize(("change", "words"), [
    (lambda c: c[..., ::-1], "red and blue are swapped"),
    (lambda c: c[:, ::-1], "mirrored left to right")], ids=["bgr", "mirrored"])
@pytest.mark.parametrize("quality", [85, 90, 95])
def test_a_jpeg_of_the_hints_own_candidate_gets_the_hint(tmp_path, change, words, quality):
    """docs/explain.md "Hints": each candidate is judged by the verdict's own rule, and
    the lossy rule compares the file with the picture saved the same way. The student's
    file here IS the candidate saved by Pillow (4:2:0, its default): saved like the file,
    the candidate gives back the file's own bytes, so the hint must be given. Compared
    unsaved, the stripes' chroma, which the 4:2:0 file averaged over 2x2 pixels and its
    decoder smoothed, is off by several quantisation steps: no hint (kills
    I-grader-hint-lossy-not-saved)."""
    correct = _stripes()
    student_image = np.ascontiguousarray(change(correct))
    path = tmp_path / "h.jpg"
    Image.fromarray(student_image).save(path, "JPEG", quality=quality)
    student = load_student(path)
    assert student.lossy is not None and student.lossy.chroma_subsampling() == 2
    text = hint(student.pixels, correct, BLACK,
                matcher(student.pixels, student.lossy, BLACK, None), True)
    assert text is not None and words in text, (quality, text)


@pytest.mark.parametrize(("turn", "words"), [
    (lambda a: a[:, ::-1], "mirrored left to right"),
    (lambda a: a[::-1, ::-1], "turned by 180 degrees")], ids=["mirrored", "turned"])
def test_a_turned_picture_with_its_ties_the_other_way_gets_the_hint(lab4, turn, words):
    """A student whose edge ties went the other way (a `>` for the labs' `>=`: a crack
    of background on some edge pixels) and whose picture is mirrored (or turned): the
    differing pixels lie on the edges of the mirrored picture, the correct render's tie
    pixels mirrored. docs/explain.md "Hints": a candidate is judged "with the tie pixels
    moved the same way", so the hint is given; with the tie pixels left where they were,
    those cracks are unexplained pixels, far more than the rule allows (kills
    I-grader-hint-mirror-ties-unmoved)."""
    scene, vs = lab4
    correct = np.asarray(vs.correct)
    bg = np.asarray(vs.background, np.uint8)
    own = TiePixels(scene).mask(0)
    drawn = (correct != bg).any(axis=2)
    # tie pixels of the correct render that the turn does not carry onto a tie pixel:
    # a crack there is on an edge of the student's (unturned) picture only
    ys, xs = np.nonzero(own & ~turn(own) & drawn)
    pick = [(y, x) for y, x in zip(ys, xs, strict=True) if y % 3 == 0 and x % 3 == 0][:40]
    assert len(pick) >= 10  # the premise: well over the rule's max(4, 0.01%) allowance
    student = correct.copy()
    for y, x in pick:
        student[y, x] = bg
    student = np.ascontiguousarray(turn(student))
    ex = explain(student, scene, variants=vs)
    assert ex.verdict == "unknown" and ex.reason == "no-match", (ex.verdict, ex.reason)
    assert ex.hint is not None and words in ex.hint, ex.hint
