"""The distance explain and grade rank pictures by, compiled (rasterlab.check.explain).

:func:`image_distance` gives, for two (H, W, 3) uint8 pictures, the number of bad pixels
(largest channel difference above ``max_diff``), the sum of all absolute channel
differences and the coverage mismatch against a background color: the definitions of
:func:`rasterlab.check.compare.compare_images`, the same numbers as
:func:`cpu_raster.course.image_distance`. It walks the flat bytes without branches, which
the compiler vectorises: about 2 ms for 1000 x 1000 pixels on one core (eight times
faster than the per-pixel loop with early exits), so explain can compare a student's
picture with all of a catalogue's in a fraction of a second.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _flat_distance(a, b, bg0, bg1, bg2, max_diff):
    """a, b (3 N,) uint8 RGB bytes -> (bad, abs_sum, coverage_mismatch)."""
    n = a.shape[0] // 3
    bad = 0
    total = 0
    cov = 0
    for i in range(n):
        a0, a1, a2 = np.int32(a[3 * i]), np.int32(a[3 * i + 1]), np.int32(a[3 * i + 2])
        b0, b1, b2 = np.int32(b[3 * i]), np.int32(b[3 * i + 1]), np.int32(b[3 * i + 2])
        d0, d1, d2 = abs(a0 - b0), abs(a1 - b1), abs(a2 - b2)
        total += d0 + d1 + d2
        bad += max(d0, max(d1, d2)) > max_diff
        ina = (a0 != bg0) | (a1 != bg1) | (a2 != bg2)
        inb = (b0 != bg0) | (b1 != bg1) | (b2 != bg2)
        cov += ina != inb
    return bad, total, cov


def image_distance(a: np.ndarray, b: np.ndarray, background, max_diff: int
                   ) -> tuple[int, int, int]:
    """(bad pixels, sum of absolute channel differences, coverage mismatch) of two
    (H, W, 3) uint8 images of one shape; ``background`` (3,) of 0..255."""
    if a.shape != b.shape:
        raise ValueError(f"image_distance: shapes {a.shape} and {b.shape} differ")
    bg = [int(c) for c in np.asarray(background).reshape(3)]
    bad, total, cov = _flat_distance(np.ascontiguousarray(a).reshape(-1),
                                     np.ascontiguousarray(b).reshape(-1),
                                     bg[0], bg[1], bg[2], int(max_diff))
    return int(bad), int(total), int(cov)
