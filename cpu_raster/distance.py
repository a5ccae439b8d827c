"""The distance explain and grade rank pictures by, compiled (rasterlab.grading.explain).

:func:`image_distance` gives, for two (H, W, 3) uint8 pictures, the number of bad pixels
(largest channel difference above ``max_diff``), the sum of all absolute channel
differences and the coverage mismatch against a background color: the definitions of
:func:`rasterlab.diff.compare.compare_images`, the same numbers as
:func:`cpu_raster.course.image_distance`. It walks the bytes of each row without branches, which
the compiler vectorises: about 2 ms for 1000 x 1000 pixels on one core (eight times
faster than the per-pixel loop with early exits), so explain can compare a student's
picture with all of a catalogue's in a fraction of a second. :func:`rows_distance` does
the same over every n-th row (a lower bound, for grade's pruning) and
:func:`agreement_counts` grade's ``agreement``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rasterlab.kernel_cache import ship


@njit(cache=True)
def _rows_distance(a, b, bg0, bg1, bg2, max_diff, step):
    """a, b (H, 3 W) uint8, only the rows 0, step, 2 step, ... -> (bad, abs_sum, cov)."""
    bad = 0
    total = 0
    cov = 0
    n = a.shape[1] // 3
    for y in range(0, a.shape[0], step):
        r = a[y]
        t = b[y]
        for i in range(n):
            a0, a1, a2 = np.int32(r[3 * i]), np.int32(r[3 * i + 1]), np.int32(r[3 * i + 2])
            b0, b1, b2 = np.int32(t[3 * i]), np.int32(t[3 * i + 1]), np.int32(t[3 * i + 2])
            d0, d1, d2 = abs(a0 - b0), abs(a1 - b1), abs(a2 - b2)
            total += d0 + d1 + d2
            bad += max(d0, max(d1, d2)) > max_diff
            ina = (a0 != bg0) | (a1 != bg1) | (a2 != bg2)
            inb = (b0 != bg0) | (b1 != bg1) | (b2 != bg2)
            cov += ina != inb
    return bad, total, cov


def rows_distance(a: np.ndarray, b: np.ndarray, background, max_diff: int, step: int
                  ) -> tuple[int, int, int]:
    """:func:`image_distance` over every ``step``-th row only (0, step, ...): a lower
    bound of each count, ``step`` times cheaper."""
    if a.shape != b.shape:
        raise ValueError(f"rows_distance: shapes {a.shape} and {b.shape} differ")
    bg = [int(c) for c in np.asarray(background).reshape(3)]
    h = a.shape[0]
    bad, total, cov = _rows_distance(np.ascontiguousarray(a).reshape(h, -1),
                                     np.ascontiguousarray(b).reshape(h, -1),
                                     bg[0], bg[1], bg[2], int(max_diff), int(step))
    return int(bad), int(total), int(cov)


def image_distance(a: np.ndarray, b: np.ndarray, background, max_diff: int
                   ) -> tuple[int, int, int]:
    """(bad pixels, sum of absolute channel differences, coverage mismatch) of two
    (H, W, 3) uint8 images of one shape; ``background`` (3,) of 0..255."""
    if a.shape != b.shape:
        raise ValueError(f"image_distance: shapes {a.shape} and {b.shape} differ")
    return rows_distance(a, b, background, max_diff, 1)  # every row


@njit(cache=True)
def _flat_agreement(s, c, bg0, bg1, bg2, max_diff):
    """s, c (3 N,) uint8 -> (pixels drawn in either, of them within max_diff of c):
    drawn = some channel off the background by more than max_diff."""
    n = s.shape[0] // 3
    drawn = 0
    close = 0
    for i in range(n):
        s0, s1, s2 = np.int32(s[3 * i]), np.int32(s[3 * i + 1]), np.int32(s[3 * i + 2])
        c0, c1, c2 = np.int32(c[3 * i]), np.int32(c[3 * i + 1]), np.int32(c[3 * i + 2])
        ds = max(abs(s0 - bg0), max(abs(s1 - bg1), abs(s2 - bg2)))
        dc = max(abs(c0 - bg0), max(abs(c1 - bg1), abs(c2 - bg2)))
        d = max(abs(s0 - c0), max(abs(s1 - c1), abs(s2 - c2)))
        either = (ds > max_diff) | (dc > max_diff)
        drawn += either
        close += either & (d <= max_diff)
    return drawn, close


def agreement_counts(student: np.ndarray, correct: np.ndarray, background, max_diff: int
                     ) -> tuple[int, int]:
    """(pixels drawn in either image, of them within ``max_diff`` of ``correct``) of two
    (H, W, 3) uint8 images (rasterlab grade's ``agreement``)."""
    if student.shape != correct.shape:
        raise ValueError(f"agreement_counts: shapes {student.shape} and {correct.shape} differ")
    bg = [int(v) for v in np.asarray(background).reshape(3)]
    drawn, close = _flat_agreement(np.ascontiguousarray(student).reshape(-1),
                                   np.ascontiguousarray(correct).reshape(-1),
                                   bg[0], bg[1], bg[2], int(max_diff))
    return int(drawn), int(close)


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
