"""The numbers ``rasterlab explain`` ranks by (docs/explain.md, rasterlab/grading/explain.py),
on crafted images where each choice changes the answer: a pixel is bad when its largest
channel difference exceeds MAX_DIFF = 2 (as rasterlab.diff.compare.compare_images, which
the expected numbers are also checked against); variants rank by bad fraction first, then
mean absolute difference; a match allows bad pixels on the triangles' edges and a
handful (UNEXPLAINED_MIN) elsewhere, never a 2x2 block of them.

The variants' pictures come from a stand-in renderer (explain's ``renderer`` argument), so
these tests hold whatever the course kernels draw."""

from __future__ import annotations

import numpy as np
import pytest

from rasterlab import load_scene
from rasterlab.course.catalogue import BIT
from rasterlab.diff.compare import compare_images
from rasterlab.grading.explain import explain

W, H = 20, 20  # 400 pixels: one bad pixel is 0.25%
BACKGROUND = (0, 0, 0)


@pytest.fixture
def scene(tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 3 2\n")  # drawn: n_z < 0
    path = tmp_path / "s.toml"
    path.write_text(f"[image]\nwidth = {W}\nheight = {H}\nbackground = {list(BACKGROUND)}\n"
                    "[camera]\nfx = 10.0\nfy = 10.0\ncx = 5.0\ncy = 5.0\n"
                    '[render]\nconventions = "course"\n[[object]]\nmesh = "m.obj"\n',
                    encoding="utf-8")
    return load_scene(path)


class Pictures:
    """A renderer for explain: the given picture per bit set, ``far`` for the rest."""

    def __init__(self, pictures: dict[int, np.ndarray], far: np.ndarray) -> None:
        self.pictures, self.far = pictures, far

    def each(self, bit_sets):
        for b in bit_sets:
            yield b, self.pictures.get(b, self.far)


def base_image() -> np.ndarray:
    """Channels 10..239, never the background: every pixel is drawn."""
    rng = np.random.default_rng(7)
    return rng.integers(10, 240, (H, W, 3), dtype=np.uint8)


def entry(ex, bits: int):
    (e,) = [e for e in ex.ranking if e.bits == bits]
    return e


def test_distance_counts_differences_above_the_threshold_only(scene):
    """30 pixels off by exactly 2 (not bad), 7 by 3 and 5 by 25 (bad), 4 turned into the
    background (bad, and a coverage mismatch each): 16 bad of 400."""
    base = base_image()
    student = base.copy()
    flat = student.reshape(-1, 3)  # a view: pixel k is row k // W, column k % W
    flat[0:30, 1] += 2
    flat[40:47, 0] += 3
    flat[50:55, 2] = 250
    flat[50:55, 2] -= 25
    base.reshape(-1, 3)[50:55, 2] = 250
    flat[60:64] = BACKGROUND
    diff = np.abs(student.astype(int) - base.astype(int))
    total = int(diff.sum())
    assert total == 30 * 2 + 7 * 3 + 5 * 25 + int(base.reshape(-1, 3)[60:64].astype(int).sum())

    ex = explain(student, scene, renderer=Pictures({0: base}, 255 - base))
    e = entry(ex, 0)
    assert e.bad_fraction == 16 / 400
    assert e.mean_abs == total / (3 * 400)
    assert e.coverage_mismatch == 4
    m = compare_images(base, student, max_diff=2, background=BACKGROUND)
    assert m.bad_pixels == 16 and m.bad_fraction == e.bad_fraction
    assert m.coverage_mismatch == e.coverage_mismatch
    # compare's mean is numpy's sum of the same integers: equal to the last bits or so
    assert m.mean_abs == pytest.approx(e.mean_abs, rel=1e-12)
    # 16 bad pixels are 4%: over the match bound, so no verdict names a variant
    assert ex.verdict == "unknown" and ex.best.bits == 0


def test_ranking_takes_the_bad_fraction_before_the_mean(scene):
    """Variant A: 2 pixels off by 200 in every channel (bad 0.5%, mean 1.0); variant B:
    10 pixels off by 3 in one channel (bad 2.5%, mean 0.025). A ranks first though its mean
    is 40 times B's, and at exactly the match bound it is named."""
    student = base_image()
    student.reshape(-1, 3)[[3, 77]] = 20
    a = student.copy()
    a.reshape(-1, 3)[[3, 77]] = 220
    b = student.copy()
    b.reshape(-1, 3)[100:110, 0] += 3
    bits_a, bits_b = BIT["no-clamp"], BIT["light-sign"] | BIT["uv-swapped"]
    ex = explain(student, scene, renderer=Pictures({bits_a: a, bits_b: b}, 255 - student))
    ea, eb = entry(ex, bits_a), entry(ex, bits_b)
    assert (ea.bad_fraction, eb.bad_fraction) == (2 / 400, 10 / 400)
    assert eb.mean_abs == 30 / 1200
    assert ea.mean_abs == 1200 / 1200
    for e, m in ((ea, compare_images(a, student)), (eb, compare_images(b, student))):
        assert e.bad_fraction == m.bad_fraction
    assert [e.bits for e in ex.ranking[:2]] == [bits_a, bits_b]
    assert ex.best.bits == bits_a and ex.verdict == "mistake"


def test_ranking_takes_the_mean_where_the_bad_fractions_tie(scene):
    """Both off on 1 pixel (0.25%): the one with the smaller mean ranks first, whatever
    its number of mistakes (a pair before a single mistake)."""
    student = base_image()
    near, far = student.copy(), student.copy()
    near.reshape(-1, 3)[5, 0] += 3
    far.reshape(-1, 3)[9, 0] += 30
    pair, single = BIT["transposed"] | BIT["no-zbuffer"], BIT["no-final-flip"]
    ex = explain(student, scene, renderer=Pictures({pair: near, single: far}, 255 - student))
    assert [e.bits for e in ex.ranking[:2]] == [pair, single]
    assert entry(ex, pair).mean_abs == 3 / 1200 and entry(ex, single).mean_abs == 30 / 1200


@pytest.mark.parametrize("bad,verdict", [(0, "correct"), (1, "correct"), (4, "correct"),
                                         (5, "unknown"), (20, "unknown")])
def test_a_match_allows_a_handful_of_pixels_off_the_edges(scene, bad, verdict):
    """The correct render's picture with ``bad`` pixels of its top row (no triangle edge
    there) off by 3: a match up to UNEXPLAINED_MIN = 4 such pixels (the drawn region is
    400 pixels, so its 1e-4 is less), none from 5."""
    correct = base_image()
    student = correct.copy()
    student[0, :bad, 2] += 3
    ex = explain(student, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.best.bits == 0 and ex.best.bad_fraction == bad / 400
    assert ex.verdict == verdict


def test_a_region_is_never_harmless(scene):
    """Four pixels off by 3 in a 2x2 block (a hole, a patch: wider than an edge line) are
    no match, though four in a row are."""
    correct = base_image()
    student = correct.copy()
    student[0:2, 0:2, 1] += 3
    ex = explain(student, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.verdict == "unknown" and ex.region is not None and ex.region.pixels == 4
    assert (ex.region.x, ex.region.y) in ((0, 0), (1, 1), (0, 1), (1, 0))


def test_tie_pixels_on_the_edges_are_harmless(scene):
    """The triangle's bottom edge v = 5 (u 5..15) is image row H - 1 - 5: every pixel
    on it may differ by any amount (a ``>`` for the labs' ``>=`` decides them otherwise),
    the pixels beside it may not."""
    correct = base_image()
    on = correct.copy()
    on[H - 1 - 5, 5:16] = 0
    ex = explain(on, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.verdict == "correct", ex.fit
    beside = correct.copy()
    beside[H - 1 - 7, 6:12] = 0  # inside, two rows above the edge
    ex = explain(beside, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.verdict == "unknown"


def test_same_picture_lists_the_other_variants_of_the_best_picture(scene):
    """A single mistake and a pair both draw the student's picture exactly (every other
    variant draws another one): the single is ``best`` (fewer mistakes), ``same_picture``
    is the pair alone (not the best itself, and none of the other picture's variants)."""
    student = base_image()
    single, pair = BIT["no-final-flip"], BIT["transposed"] | BIT["no-zbuffer"]
    # the pair's two mistakes each draw a picture of their own (else they could not change
    # this scene's picture: explain reports such names apart, never as the same picture)
    ex = explain(student, scene, renderer=Pictures({
        single: student.copy(), pair: student.copy(),
        BIT["transposed"]: np.roll(student, 1, axis=0),
        BIT["no-zbuffer"]: np.roll(student, 1, axis=1)}, 255 - student))
    assert ex.best.bits == single and ex.best.bad_fraction == 0.0
    assert [e.bits for e in ex.same_picture] == [pair]
    assert ex.verdict == "mistake"


def test_only_the_edges_of_filled_triangles_are_ties(tmp_path):
    """A back face (culled, never filled) whose edge runs through the drawn triangle on
    column u = 7: the pixels on it are not ties of the picture (nothing there is decided
    by an edge test), so a line of differing pixels along it is no match, while the same
    line on the drawn triangle's own edge is."""
    from rasterlab.course.conventions import face_normals, prepare_course

    obj = tmp_path / "two.obj"
    # the drawn triangle of the fixture, and one through x = 0.2 (u = 10 x + 5 = 7)
    text = "v 0 0 1\nv 1 0 1\nv 0 1 1\nv 0.2 -0.5 1\nv 0.2 1.5 1\nv 1.2 0.5 1\nf 1 3 2\n"
    obj.write_text(text + "f 4 5 6\n")
    path = tmp_path / "two.toml"
    path.write_text(f"[image]\nwidth = {W}\nheight = {H}\n[camera]\nfx = 10.0\n"
                    "fy = 10.0\ncx = 5.0\ncy = 5.0\n[render]\nconventions = \"course\"\n"
                    "[[object]]\nmesh = \"two.obj\"\n", encoding="utf-8")
    scene = load_scene(path)
    if face_normals(prepare_course(scene))[1, 2] < 0:  # make the second one a back face
        obj.write_text(text + "f 4 6 5\n")
        scene = load_scene(path)
    assert face_normals(prepare_course(scene))[1, 2] > 0 > face_normals(
        prepare_course(scene))[0, 2]
    correct = base_image()
    on_back_edge = correct.copy()
    on_back_edge[H - 1 - 12:H - 1 - 6, 7] = 0  # u = 7, v = 7..12: inside the drawn one
    ex = explain(on_back_edge, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.verdict == "unknown", ex.fit
    on_own_edge = correct.copy()
    on_own_edge[H - 1 - 12:H - 1 - 6, 5] = 0  # u = 5: the drawn triangle's left edge
    ex = explain(on_own_edge, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.verdict == "correct", ex.fit


def _one_triangle(folder, width: int, height: int):
    """The fixture's one drawn triangle in a scene of another size."""
    (folder / "m.obj").write_text("v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 3 2\n")
    path = folder / "s.toml"
    path.write_text(f"[image]\nwidth = {width}\nheight = {height}\n[camera]\nfx = 10.0\n"
                    "fy = 10.0\ncx = 5.0\ncy = 5.0\n[render]\nconventions = \"course\"\n"
                    "[[object]]\nmesh = \"m.obj\"\n", encoding="utf-8")
    return load_scene(path)


def test_the_allowance_off_the_edges_is_a_hundredth_of_a_percent(tmp_path):
    """200 x 200 drawn pixels: 0.01% of them is 4 (so UNEXPLAINED_MIN decides), and 20
    scattered pixels off by 3 (no two adjacent, far from the one triangle) are no match;
    a 1% allowance would call them correct."""
    scene = _one_triangle(tmp_path, 200, 200)
    rng = np.random.default_rng(8)
    correct = rng.integers(10, 240, (200, 200, 3), dtype=np.uint8)
    student = correct.copy()
    student[0:40:2, 100:140:2][np.eye(20, dtype=bool)] += 3  # 20 pixels on a diagonal
    assert (np.abs(student.astype(int) - correct).max(axis=2) > 2).sum() == 20
    ex = explain(student, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.verdict == "unknown", ex.fit
    assert ex.best.bits == 0


def test_two_levels_is_harmless_three_is_not(scene):
    """Every pixel of the picture off by exactly 2 in one channel (truncation for
    rounding, ±1 twice): correct; off by 3 on more than the allowance: no match."""
    correct = base_image()
    ex = explain(correct + 2, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.verdict == "correct", ex.fit
    student = correct.copy()
    student[0, :6, 0] += 3
    ex = explain(student, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.verdict == "unknown"


def test_the_drawn_region_is_what_either_picture_draws(tmp_path):
    """The correct render draws the left half of 200 x 400 pixels, the student's picture
    also the right half (one level off the background, within the ±2 allowed): the drawn
    region is both halves (80,000 pixels, an allowance of 8), not their overlap (40,000,
    an allowance of 4), so 6 scattered pixels off the edges are still a match."""
    scene = _one_triangle(tmp_path, 400, 200)
    rng = np.random.default_rng(9)
    correct = np.zeros((200, 400, 3), np.uint8)
    correct[:, :200] = rng.integers(10, 240, (200, 200, 3), dtype=np.uint8)
    student = correct.copy()
    student[:, 200:] = 1
    student[100:112:2, 100:112:2][np.eye(6, dtype=bool)] += 3
    ex = explain(student, scene, renderer=Pictures({0: correct}, 255 - correct))
    assert ex.fit.drawn == 80000 and ex.fit.allowed == 8
    assert ex.verdict == "correct", ex.fit
