"""explain's grayscale hint (docs/explain.md, "Hints"): the correct render in gray is
Pillow's ``convert("L")`` (ITU-R 601 luma: 0.299 R + 0.587 G + 0.114 B), and it is
"matched by the verdict's own rule" like every hint: at most the verdict's bound of the
pixels may differ by more than its max_diff. Another gray (the weights of red and blue
exchanged, a plain mean of the channels) is not the correct picture in gray, even where
its mean difference is small because most of the picture is background.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rasterlab.grading.hints import hint, matcher
from rasterlab.grading.student import load_student

MAX_DIFF, BOUND = 2, 0.005  # a channel off by more than 2 is bad; 0.5%: far beyond the rule


def _hint(student, correct, lossy=None):
    """hint() with the verdict's own rule (no tie pixels: these pictures have no mesh)."""
    return hint(student, correct, BLACK, matcher(student, lossy, BLACK, None),
                lossy is not None)
BLACK = np.zeros(3, np.uint8)


def pillow_gray(image: np.ndarray) -> np.ndarray:
    """The picture as Pillow's convert("L") makes it, back in RGB."""
    return np.asarray(Image.fromarray(image).convert("L").convert("RGB"))


def swapped_gray(image: np.ndarray) -> np.ndarray:
    """A gray with the luma weights of red and blue exchanged (0.114 R + 0.299 B)."""
    return pillow_gray(np.ascontiguousarray(image[..., ::-1]))


def colorful(h: int = 120, w: int = 160) -> np.ndarray:
    """A black picture with a drawn region (about 12% of it) of saturated reds, blues and
    greens and a ramp between them: the two grays differ there by up to ~50 levels, but
    by under 12 on average over the whole picture."""
    img = np.zeros((h, w, 3), np.uint8)
    y, x = np.mgrid[0:36, 0:64]
    region = np.stack([200 - 2 * x, 40 + y, 20 + 2 * x], axis=-1)  # red on the left, blue right
    img[40:76, 48:112] = np.clip(region, 0, 255).astype(np.uint8)
    img[50:60, 20:40] = (30, 200, 40)  # a green patch
    return img


def test_the_picture_is_colorful_enough_to_tell_the_grays_apart():
    # the premise of the tests below: the two grays are far apart on the drawn pixels but
    # close on average (the loophole of a mean-difference rule)
    c = colorful()
    d = np.abs(pillow_gray(c).astype(int) - swapped_gray(c)).max(axis=2)
    assert np.mean(d > MAX_DIFF) > 10 * BOUND
    assert d.mean() < 12


def test_pillow_gray_of_the_correct_render_gets_the_grayscale_hint():
    c = colorful()
    text = _hint(pillow_gray(c), c)
    assert text is not None and "grayscale" in text, text


def test_a_picture_off_pillow_gray_by_one_still_gets_the_hint():
    # another program's luma rounding (e.g. OpenCV's fixed point) moves some levels by 1:
    # within the verdict's max_diff
    c = colorful()
    g = pillow_gray(c).astype(np.int16)
    rng = np.random.default_rng(5)
    g += rng.integers(-1, 2, size=g.shape[:2], dtype=np.int16)[..., None]
    g = np.clip(g, 0, 255).astype(np.uint8)
    text = _hint(g, c)
    assert text is not None and "grayscale" in text, text


@pytest.mark.parametrize("make", [swapped_gray,
                                  lambda c: np.repeat(c.mean(axis=2, keepdims=True)
                                                      .astype(np.uint8), 3, axis=2)],
                         ids=["red-blue-weights-swapped", "channel-mean"])
def test_another_gray_is_not_the_correct_render_in_gray(make):
    c = colorful()
    student = make(c)
    bad = np.abs(student.astype(int) - pillow_gray(c)).max(axis=2) > MAX_DIFF
    assert bad.mean() > BOUND  # it is not Pillow's gray by the verdict's rule ...
    text = _hint(student, c)
    assert text is None or "grayscale" not in text, text  # ... so no grayscale hint


def test_a_gray_correct_render_gives_no_grayscale_hint():
    # the correct render has no color: a gray student's picture is not "grayscale instead"
    c = pillow_gray(colorful())
    shifted = np.roll(c, 40, axis=1)  # not the correct picture (else no hint is asked)
    text = _hint(shifted, c)
    assert text is None or "grayscale" not in text, text


def test_every_color_of_the_hints_gray_is_pillows():
    # the hint's gray picture, made from the correct render, is the very picture Pillow's
    # convert("L") gives: all 2^24 colors, as one 4096 x 4096 picture
    from rasterlab.grading.hints import _gray

    r = np.arange(256, dtype=np.uint8)
    every = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(4096, 4096, 3)
    ours = _gray(every)
    assert ours.shape == every.shape and ours.dtype == np.uint8
    assert np.array_equal(ours[..., 0], np.asarray(Image.fromarray(every).convert("L")))
    assert np.array_equal(ours[..., 0], ours[..., 2])


@pytest.mark.parametrize("mode", ["RGB", "L"])
def test_a_jpeg_of_the_gray_picture_gets_the_hint(tmp_path: Path, mode: str):
    # a lossy file: the gray candidate is saved like the student's file, then matched by
    # the lossy verdict's rule (max_diff 6, at most 1% bad); saved as an RGB JPEG and as a
    # one-channel ("L") JPEG
    c = colorful()
    path = tmp_path / f"gray-{mode}.jpg"
    Image.fromarray(pillow_gray(c)).convert(mode).save(path, quality=90)
    student = load_student(path)
    assert student.lossy is not None
    text = _hint(student.pixels, c, student.lossy)
    assert text is not None and "grayscale" in text, text


def test_a_jpeg_of_another_gray_gets_no_grayscale_hint(tmp_path: Path):
    c = colorful()
    buf = io.BytesIO()
    Image.fromarray(swapped_gray(c)).save(buf, "JPEG", quality=90)
    path = tmp_path / "swapped.jpg"
    path.write_bytes(buf.getvalue())
    student = load_student(path)
    text = _hint(student.pixels, c, student.lossy)
    assert text is None or "grayscale" not in text, text
