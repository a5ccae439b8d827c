"""What a picture shows that the catalogue cannot render (docs/explain.md, "Hints").

When no variant matches a student's picture, :func:`hint` tries the changes a student's
program (or the way the file was saved) makes to the whole correct picture: red and blue
swapped (OpenCV writes BGR), grayscale, mirrored left to right, shifted by a few pixels,
drawn at another scale. Each is tested by making that picture from the correct render and
judging it against the student's file by the verdict's own rule (:func:`matcher`:
:mod:`rasterlab.grading.judge`'s lossless rule with the correct render's tie pixels moved
the same way, or its lossy rule on the picture saved like the file); the first that
matches gives one sentence, else None. A hint is never given unchecked. Whole-array
numpy; no loop over pixels.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from rasterlab.grading import judge
from rasterlab.grading.student import Lossy

#: matches(candidate picture, move): does the candidate explain the student's file?
#: ``move`` maps the correct render's tie pixels (H, W) bool as the candidate was made
Matcher = Callable[[np.ndarray, Callable[[np.ndarray], np.ndarray]], bool]

MAX_SHIFT = 12  # px: a shift is looked for up to this far in each direction
MIN_SCALE_CHANGE = 0.03  # a bounding box this much larger or smaller is "another scale"


def matcher(student: np.ndarray, lossy: Lossy | None, background,
            edges: np.ndarray | None) -> Matcher:
    """The verdict's rule as a Matcher for ``student`` (H, W, 3) uint8: lossless, the
    candidate with the correct render's tie pixels ``edges`` moved like it; lossy, the
    candidate saved like the file."""
    if lossy is None:
        def lossless(image: np.ndarray, move) -> bool:
            moved = None if edges is None else move(edges)
            return judge.lossless_fit(student, image, background, moved)[0].explains
        return lossless
    tables, sub = lossy.tables(), lossy.chroma_subsampling()
    mine = judge.coefficients(student, tables, sub)
    spread: list[float] = []

    def mean_abs(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())

    def lossy_match(image: np.ndarray, move) -> bool:
        saved = lossy.apply(image)
        if not spread:  # the file's own loss, from the first candidate saved
            spread.append(mean_abs(saved, image))
        # a copy the file was made from is as near it as the format's own loss (cheap:
        # the rule below saves and transforms the whole picture)
        if mean_abs(saved, student) > 2.0 * spread[0] + 1.0:
            return False
        blocks = judge.drawn_block_count(judge.drawn_mask(student, image, background))
        theirs = judge.coefficients(saved, tables, sub)
        return judge.lossy_fit(mine, theirs, blocks).explains
    return lossy_match


def _same(m: np.ndarray) -> np.ndarray:
    return m


def _drawn(image: np.ndarray, background: np.ndarray, tol: int) -> np.ndarray:
    return np.abs(image.astype(np.int16) - background.astype(np.int16)).max(axis=2) > tol


def _box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    if not len(rows):
        return None
    return int(rows[0]), int(rows[-1]), int(cols[0]), int(cols[-1])


def _shifted(image: np.ndarray, dy: int, dx: int, background: np.ndarray) -> np.ndarray:
    """``image`` moved dy rows down and dx columns right, background where it left."""
    out = np.empty_like(image)
    out[:] = background
    h, w = image.shape[:2]
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    out[yd, xd] = image[ys, xs]
    return out


def _phase_shift(student: np.ndarray, correct: np.ndarray, bg: np.ndarray
                 ) -> tuple[int, int]:
    """The (rows down, columns right) that move ``correct`` onto ``student``: the peak of
    the phase correlation of their distances from the background (noise-robust)."""
    def plane(image: np.ndarray) -> np.ndarray:
        return np.abs(image.astype(np.float32) - bg.astype(np.float32)).sum(axis=2)

    a, b = np.fft.rfft2(plane(student)), np.fft.rfft2(plane(correct))
    cross = a * np.conj(b)
    cross /= np.abs(cross) + 1e-9
    r = np.fft.irfft2(cross, s=student.shape[:2])
    py, px = np.unravel_index(int(np.argmax(r)), r.shape)
    h, w = r.shape
    return (int(py) if py <= h // 2 else int(py) - h, int(px) if px <= w // 2 else int(px) - w)


def _gray(image: np.ndarray) -> np.ndarray:
    """Pillow's convert("L") (ITU-R 601 luma, 0.299 R + 0.587 G + 0.114 B), repeated into
    three channels: Pillow's own fixed-point arithmetic, so the same bytes as
    ``Image.fromarray(image).convert("L")`` for every color."""
    im = image.astype(np.int32)
    y = (im[..., 0] * 19595 + im[..., 1] * 38470 + im[..., 2] * 7471 + 0x8000) >> 16
    return np.repeat(y.astype(np.uint8)[..., None], 3, axis=2)


def hint(student: np.ndarray, correct: np.ndarray, background, matches: Matcher,
         lossy: bool,
         rescaled: Callable[[float], Iterable[tuple[float, np.ndarray, np.ndarray]]]
         | None = None) -> str | None:
    """One sentence for what ``student`` (H, W, 3) uint8 shows of ``correct``, or None.
    ``matches``: the verdict's rule (:func:`matcher`); ``rescaled(s)``: the correct
    render drawn at scales near ``s``, (factor, picture, its tie pixels) each (none
    where it cannot be drawn), for the scale hint, which is given only when one of
    those renders matches."""
    bg = np.asarray(background, np.uint8)
    if not np.array_equal(correct[..., 0], correct[..., 2]) and matches(
            np.ascontiguousarray(correct[..., ::-1]), _same):
        return ("red and blue are swapped: the picture was written as BGR (OpenCV's "
                "cv2.imwrite takes BGR; save with Pillow, or cv2.cvtColor(img, "
                "cv2.COLOR_RGB2BGR) first)")
    if not np.array_equal(correct[..., 0], correct[..., 1]) and matches(_gray(correct), _same):
        return ("the picture is grayscale but the correct one has color: keep the three "
                "channels (no convert('L'), no cv2.IMREAD_GRAYSCALE)")
    if not np.array_equal(correct, correct[:, ::-1]) and matches(
            np.ascontiguousarray(correct[:, ::-1]), lambda m: m[:, ::-1]):
        return ("the picture is mirrored left to right: u = ax·x/z + u0 grows to the right "
                "(is x negated, or are the columns reversed?)")
    if not np.array_equal(correct, correct[::-1, ::-1]) and matches(
            np.ascontiguousarray(correct[::-1, ::-1]), lambda m: m[::-1, ::-1]):
        return ("the picture is turned by 180 degrees (flipped both ways): check the "
                "signs of x and y and the final np.flipud")
    tol = judge.MAX_DIFF if not lossy else 24
    drawn_s, drawn_c = _drawn(student, bg, tol), _drawn(correct, bg, tol)
    mine, theirs = _box(drawn_s), _box(drawn_c)
    if mine is None or theirs is None:
        return None
    dy, dx = _phase_shift(student, correct, bg)
    if 0 < max(abs(dy), abs(dx)) <= MAX_SHIFT:
        for ddy in (dy, dy - 1, dy + 1):
            for ddx in (dx, dx - 1, dx + 1):
                if (ddy, ddx) != (0, 0) and matches(
                        _shifted(correct, ddy, ddx, bg),
                        lambda m, a=ddy, b=ddx: _shifted(m[..., None], a, b,
                                                         np.zeros(1, bool))[..., 0]):
                    where = [f"{abs(ddx)} px {'right' if ddx > 0 else 'left'}"] if ddx else []
                    where += [f"{abs(ddy)} px {'down' if ddy > 0 else 'up'}"] if ddy else []
                    return (f"the picture is the correct one shifted by {' and '.join(where)}:"
                            " check u0, v0 (cx, cy) and that u, v are truncated with int(), "
                            "not rounded")
    sy = (mine[1] - mine[0] + 1) / (theirs[1] - theirs[0] + 1)
    sx = (mine[3] - mine[2] + 1) / (theirs[3] - theirs[2] + 1)
    if (rescaled is not None and max(abs(sx - 1.0), abs(sy - 1.0)) > MIN_SCALE_CHANGE
            and abs(sx - sy) < 0.05
            and _same_shape(student, correct, bg, mine, theirs, tol, judge.MAX_DIFF)):
        for factor, drawn, edges in rescaled((sx + sy) / 2):
            if matches(drawn, lambda m, e=edges: e):
                return (f"the picture shows the correct model at {factor:.3g} times the "
                        "expected size: check ax, ay (fx, fy), the translation t and the "
                        "model's scale")
    return None


def _same_shape(student, correct, bg, mine, theirs, tol, max_diff) -> bool:
    """The student's drawn region, scaled onto the correct one's box (nearest pixel),
    covers the same pixels: intersection over union >= 0.9."""
    a = _drawn(student, bg, tol)[mine[0]:mine[1] + 1, mine[2]:mine[3] + 1]
    b = _drawn(correct, bg, tol)[theirs[0]:theirs[1] + 1, theirs[2]:theirs[3] + 1]
    rows = np.minimum((np.arange(b.shape[0]) * a.shape[0] / b.shape[0]).astype(int),
                      a.shape[0] - 1)
    cols = np.minimum((np.arange(b.shape[1]) * a.shape[1] / b.shape[1]).astype(int),
                      a.shape[1] - 1)
    scaled = a[rows][:, cols]
    union = np.count_nonzero(scaled | b)
    return union > 0 and np.count_nonzero(scaled & b) / union >= 0.9
