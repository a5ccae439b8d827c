"""The conformance suite's checks of the maps (rasterlab.conformance.runner: ids_check and
normals_check, docs/conformance.md) on hand-made Frames: each passes the agreeing pair and
fails each kind of disagreement, with the count in its line."""

from __future__ import annotations

import numpy as np

from rasterlab.conformance.runner import ids_check, normals_check
from rasterlab.frame import Frame


def frame(ids, normals=None, coverage=None) -> Frame:
    ids = np.asarray(ids, np.int32)
    cov = ids >= 0 if coverage is None else np.asarray(coverage, bool)
    if normals is None:
        normals = np.where(cov[..., None], np.float32([0, 0, 1]), np.float32(0))
    h, w = ids.shape
    return Frame(np.zeros((h, w, 3), np.uint8), np.where(cov, 1.0, 0.0).astype(np.float32),
                 cov, ids, np.asarray(normals, np.float32))


def test_ids_check_passes_agreeing_ids():
    line = ids_check(frame([[0, 1], [-1, 2]]), frame([[0, 1], [-1, 2]]))
    assert line == "PASS ids: object_id differs on 0 of the 3 pixels both drew (allowed 0)"


def test_ids_check_fails_one_differing_pixel():
    line = ids_check(frame([[0, 1]]), frame([[0, 0]]))
    assert line.startswith("FAIL ids: object_id differs on 1 of the 2 pixels both drew")


def test_ids_check_fails_a_frame_whose_minus_one_is_not_its_background():
    """The gpu's object_id is 0 on a pixel its coverage says nothing was drawn on (a
    cleared id target read as is): not a difference of the two (cpu drew nothing there),
    but wrong."""
    cpu = frame([[0, -1]])
    gpu = frame([[0, 0]], coverage=[[True, False]])
    line = ids_check(cpu, gpu)
    assert line.startswith("FAIL ids: object_id differs on 0 of the 1 pixels")
    assert line.endswith("-1 not exactly where nothing was drawn on gpu")


def test_normals_check_counts_the_pixels_over_the_threshold():
    n = np.zeros((2, 2, 3), np.float32)
    n[..., 2] = 1.0
    tilted = n.copy()
    tilted[0, 0] = (0.0, np.sin(0.02), np.cos(0.02))  # 0.02 off
    tilted[0, 1] = (0.0, np.sin(0.005), np.cos(0.005))  # within 0.01
    cpu, gpu = frame([[0, 0], [0, 0]], n), frame([[0, 0], [0, 0]], tilted)
    assert normals_check(cpu, gpu, 0.01, 0.25).startswith(
        "PASS normals: |cpu - gpu| > 0.01 on 25.0000% of the 4 pixels both drew")
    assert normals_check(cpu, gpu, 0.01, 0.2).startswith("FAIL normals:")
    assert normals_check(cpu, gpu, 0.03, 0.0).startswith("PASS")


def test_normals_check_counts_a_nan_as_over_the_threshold():
    n = np.zeros((2, 2, 3), np.float32)
    n[..., 2] = 1.0
    bad = n.copy()
    bad[1, 1] = np.nan
    line = normals_check(frame([[0, 0], [0, 0]], n), frame([[0, 0], [0, 0]], bad), 0.01, 0.0)
    assert "on 25.0000% of the 4 pixels" in line and line.startswith("FAIL")


def test_normals_check_fails_a_normal_that_is_not_unit_on_either_side():
    n = np.zeros((2, 2, 3), np.float32)
    n[..., 2] = 1.0
    long = n.copy()
    long[0, 0, 2] = 1.005  # 0.005 from the cpu's: within 0.01, but not unit
    line = normals_check(frame([[0, 0], [0, 0]], n), frame([[0, 0], [0, 0]], long), 0.01, 0.001)
    assert line.startswith("FAIL") and line.endswith("not unit where drawn or not 0 elsewhere "
                                                     "on gpu")
    line = normals_check(frame([[0, 0], [0, 0]], long), frame([[0, 0], [0, 0]], n), 0.01, 0.001)
    assert line.endswith("on cpu")


def test_normals_check_fails_a_normal_where_nothing_was_drawn():
    n = np.zeros((1, 2, 3), np.float32)
    n[0, 0, 2] = 1.0
    stray = n.copy()
    stray[0, 1] = (0.0, 0.0, 1.0)  # its coverage says nothing was drawn there
    line = normals_check(frame([[0, -1]], n), frame([[0, -1]], stray), 0.01, 0.001)
    assert line.startswith("FAIL") and line.endswith("on gpu")


def test_normals_check_compares_only_pixels_of_the_same_object():
    """A pixel where the ids differ is the ids check's; its normals are not compared."""
    a = np.float32([[[0, 0, 1], [1, 0, 0]]])
    b = np.float32([[[0, 0, 1], [0, 1, 0]]])
    line = normals_check(frame([[0, 1]], a), frame([[0, 2]], b), 0.01, 0.0)
    assert line.startswith("PASS normals: |cpu - gpu| > 0.01 on 0.0000% of the 1 pixels")
