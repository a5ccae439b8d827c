"""The depth comparison of the conformance runner (rasterlab.conformance.runner.depth_check):
it compares Frame.depth on the pixels both backends drew against the case's tolerance."""

from __future__ import annotations

import numpy as np

from rasterlab.conformance.cases import DEFAULT, EXACT_COVERAGE
from rasterlab.conformance.runner import depth_check
from rasterlab.frame import Frame


def _frame(depth: np.ndarray, coverage: np.ndarray) -> Frame:
    color = np.zeros(depth.shape + (3,), np.uint8)
    return Frame(color=color, depth=depth.astype(np.float32), coverage=coverage)


def _pair(offset: float, where=(1, 1)):
    depth = np.full((4, 4), 2.5, np.float32)
    cover = np.ones((4, 4), bool)
    other = depth.copy()
    other[where] += offset
    return _frame(depth, cover), _frame(other, cover)


def test_equal_depths_pass():
    a, b = _pair(0.0)
    line = depth_check(a, b, DEFAULT.max_depth_diff)
    assert line.startswith("PASS") and "16 pixels" in line


def test_a_difference_within_the_tolerance_passes_and_just_above_fails():
    tol = DEFAULT.max_depth_diff
    assert depth_check(*_pair(0.8 * tol), tol).startswith("PASS")
    assert depth_check(*_pair(1.5 * tol), tol).startswith("FAIL")
    assert depth_check(*_pair(-1.5 * tol), tol).startswith("FAIL")


def test_only_pixels_both_drew_count():
    a, b = _pair(10.0, where=(0, 0))
    b.coverage[0, 0] = False  # the far-off pixel is drawn by one backend only
    line = depth_check(a, b, DEFAULT.max_depth_diff)
    assert line.startswith("PASS") and "15 pixels" in line


def test_non_finite_depth_fails():
    a, b = _pair(0.0)
    b.depth[2, 2] = np.inf
    assert depth_check(a, b, DEFAULT.max_depth_diff).startswith("FAIL")


def test_every_tolerance_states_its_depth_limit_and_reason():
    for tol in (DEFAULT, EXACT_COVERAGE):
        d = tol.as_dict()
        assert d["max_depth_diff"] == tol.max_depth_diff > 0
        assert "view" in d["depth_reason"]
