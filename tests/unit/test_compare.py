"""Tests for rasterlab.diff.compare: metrics, heat maps, the pytest helper, PNG I/O."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from PIL import Image

from rasterlab.diff import compare
from rasterlab.diff.compare import (
    HEAT_COVERAGE,
    HEAT_EQUAL,
    HEAT_HIGH,
    HEAT_WITHIN,
    Metrics,
    compare_images,
    heatmap,
    side_by_side,
)
from rasterlab.diff.image_check import assert_images_close
from rasterlab.errors import RasterlabError
from rasterlab.io.images import load_rgb, save_png


def _img(h: int = 4, w: int = 4, value: int = 100) -> np.ndarray:
    return np.full((h, w, 3), value, np.uint8)


def _noise(h: int, w: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)


# --------------------------------------------------------------------------- metrics


def test_single_pixel_off_by_three() -> None:
    a = _img()
    b = a.copy()
    b[1, 2, 0] = 103
    m = compare_images(a, b)
    assert m.max_abs == 3
    assert m.bad_pixels == 1
    assert m.bad_fraction == pytest.approx(1 / 16)
    # 48 channel values, one differs by 3: mse = 9 / 48
    assert m.mean_abs == pytest.approx(3 / 48)
    assert m.rms == pytest.approx(math.sqrt(9 / 48))
    assert m.psnr == pytest.approx(10 * math.log10(255**2 * 48 / 9))
    assert m.psnr == pytest.approx(55.4008, abs=1e-4)
    assert (m.width, m.height, m.max_diff) == (4, 4, 2)
    assert m.coverage_mismatch is None and m.coverage_fraction is None
    assert m.flip_mean is None


def test_threshold_is_exclusive_and_uses_largest_channel() -> None:
    a = _img(2, 3)
    b = a.copy()
    b[0, 0] = (102, 102, 102)  # 2 in every channel: not bad at max_diff=2
    b[1, 1] = (101, 100, 97)  # largest channel difference 3: bad
    m = compare_images(a, b, max_diff=2)
    assert m.bad_pixels == 1
    assert m.bad_fraction == pytest.approx(1 / 6)
    assert compare_images(a, b, max_diff=3).bad_pixels == 0
    assert compare_images(a, b, max_diff=0).bad_pixels == 2
    assert m.max_abs == 3


def test_symmetric_and_no_uint8_wraparound() -> None:
    a = _img(1, 2, 0)
    b = _img(1, 2, 255)
    m1, m2 = compare_images(a, b), compare_images(b, a)
    assert m1 == m2
    assert m1.max_abs == 255
    assert m1.mean_abs == pytest.approx(255.0)
    assert m1.psnr == pytest.approx(0.0)


def test_identical() -> None:
    a = _noise(5, 7)
    m = compare_images(a, a.copy())
    assert m.psnr == math.inf
    assert m.identical
    assert m.bad_pixels == 0 and m.bad_fraction == 0.0
    assert m.max_abs == 0 and m.mean_abs == 0.0 and m.rms == 0.0


def test_coverage_from_background() -> None:
    bg = (10, 20, 30)
    a = np.empty((3, 4, 3), np.uint8)
    a[:] = bg
    b = a.copy()
    a[0, 0] = (200, 200, 200)  # drawn in a only
    b[1, 1] = (10, 20, 31)  # drawn in b only (one channel differs from bg)
    a[2, 3] = (50, 50, 50)  # drawn in both, different colors: no coverage mismatch
    b[2, 3] = (60, 50, 50)
    m = compare_images(a, b, background=bg)
    assert m.coverage_mismatch == 2
    assert m.coverage_fraction == pytest.approx(2 / 12)
    assert m.bad_pixels == 2  # (0,0) by 190 and (2,3) by 10; (1,1) is off by only 1


def test_coverage_masks_override_background() -> None:
    a = _img(2, 2, 0)
    b = a.copy()  # equal colors
    ca = np.array([[True, False], [False, False]])
    cb = np.array([[True, True], [False, True]])
    m = compare_images(a, b, coverage_a=ca, coverage_b=cb, background=(0, 0, 0))
    assert m.coverage_mismatch == 2
    assert m.coverage_fraction == pytest.approx(0.5)
    assert m.bad_pixels == 0


def test_one_mask_uses_background_for_the_other() -> None:
    a = _img(2, 2, 0)
    a[0, 0] = 9
    b = _img(2, 2, 0)
    cb = np.zeros((2, 2), bool)
    m = compare_images(a, b, coverage_b=cb, background=(0, 0, 0))
    assert m.coverage_mismatch == 1
    with pytest.raises(ValueError, match="coverage"):
        compare_images(a, b, coverage_b=cb)


def test_bad_inputs() -> None:
    with pytest.raises(ValueError, match="size"):
        compare_images(_img(4, 4), _img(4, 5))
    with pytest.raises(ValueError, match="uint8"):
        compare_images(_img().astype(np.float32), _img())
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        compare_images(np.zeros((4, 4, 4), np.uint8), np.zeros((4, 4, 4), np.uint8))
    with pytest.raises(ValueError, match="max_diff"):
        compare_images(_img(), _img(), max_diff=-1)
    with pytest.raises(ValueError, match="mask"):
        compare_images(_img(), _img(), coverage_a=np.zeros((4, 4)), coverage_b=np.zeros((4, 4)))


def test_within() -> None:
    a = _img(10, 10)
    b = a.copy()
    b[0, 0] = 0
    m = compare_images(a, b, background=(100, 100, 100))
    assert m.bad_fraction == pytest.approx(0.01) and m.coverage_mismatch == 1
    assert m.within(max_bad_fraction=0.01)
    assert not m.within(max_bad_fraction=0.009)
    assert m.within(max_bad_fraction=0.01, max_coverage_mismatch=1)
    assert not m.within(max_bad_fraction=0.01, max_coverage_mismatch=0)
    assert not m.within(max_bad_fraction=0.01, max_coverage_fraction=0.005)
    unknown = compare_images(a, b)
    assert not unknown.within(max_bad_fraction=1.0, max_coverage_mismatch=10)


def test_metrics_to_dict_is_strict_json_and_round_trips() -> None:
    a = _noise(3, 3)
    same = compare_images(a, a, background=(0, 0, 0))
    d = same.to_dict()
    assert d["psnr"] == "inf"
    text = json.dumps(d, allow_nan=False)
    back = Metrics.from_dict(json.loads(text))
    assert back == same
    other = compare_images(a, _noise(3, 3, seed=1))
    assert Metrics.from_dict(json.loads(json.dumps(other.to_dict()))) == other
    assert "psnr" in other.format() and "dB" in other.format()


def test_flip_is_optional(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys
    import types

    a, b = _noise(4, 4), _noise(4, 4, seed=2)
    # not installed (or hidden): None, no error
    monkeypatch.setitem(sys.modules, "flip_evaluator", None)
    assert compare_images(a, b, flip=True).flip_mean is None

    calls = []
    fake = types.ModuleType("flip_evaluator")

    def evaluate(ref, test, mode):
        calls.append((ref.dtype, test.dtype, mode, float(ref.max())))
        return np.zeros(ref.shape[:2], np.float32), 0.25, {}

    fake.evaluate = evaluate
    monkeypatch.setitem(sys.modules, "flip_evaluator", fake)
    assert compare_images(a, b).flip_mean is None  # only when asked
    assert not calls
    assert compare_images(a, b, flip=True).flip_mean == pytest.approx(0.25)
    assert calls[0][0] == np.float32 and calls[0][2] == "LDR" and calls[0][3] <= 1.0

    fake.evaluate = lambda *args: 0.5  # an API we do not know: left out
    assert compare_images(a, b, flip=True).flip_mean is None


# --------------------------------------------------------------------------- heat map


def test_heatmap_colors() -> None:
    a = _img(2, 4, 100)
    b = a.copy()
    b[0, 1, 1] = 102  # within tolerance
    b[0, 2, 2] = 103  # just above: near yellow
    b[0, 3, 0] = 150  # the worst: red
    h = heatmap(a, b, max_diff=2)
    assert h.shape == (2, 4, 3) and h.dtype == np.uint8
    assert tuple(h[0, 0]) == HEAT_EQUAL
    assert tuple(h[1, 3]) == HEAT_EQUAL
    assert tuple(h[0, 1]) == HEAT_WITHIN
    assert tuple(h[0, 3]) == HEAT_HIGH
    # t = (3 - 2) / (50 - 2) -> green = round(255 * 47 / 48)
    assert tuple(h[0, 2]) == (255, round(255 * 47 / 48), 0)


def test_heatmap_coverage_is_magenta() -> None:
    a = _img(2, 2, 0)
    b = a.copy()
    b[1, 0] = 1  # off by 1 and drawn only in b
    h = heatmap(a, b, background=(0, 0, 0))
    assert tuple(h[1, 0]) == HEAT_COVERAGE
    assert tuple(h[0, 0]) == HEAT_EQUAL
    h_no_bg = heatmap(a, b)
    assert tuple(h_no_bg[1, 0]) == HEAT_WITHIN


def test_heatmap_ramp_ignores_coverage_mismatches() -> None:
    a = _img(1, 3, 0)
    a[0, 1:] = 50
    b = a.copy()
    b[0, 0] = 200  # coverage mismatch, difference 200: magenta, not the ramp's top
    b[0, 1] = 60  # difference 10, the largest among drawn-in-both pixels: red
    h = heatmap(a, b, background=(0, 0, 0))
    assert tuple(h[0, 0]) == HEAT_COVERAGE
    assert tuple(h[0, 1]) == HEAT_HIGH
    assert tuple(h[0, 2]) == HEAT_EQUAL


def test_side_by_side_layout() -> None:
    a = _img(4, 5, 10)
    b = _img(3, 2, 20)
    s = side_by_side([a, b], gap=3, gap_color=(1, 2, 3))
    assert s.shape == (4, 5 + 3 + 2, 3)
    assert (s[:4, :5] == 10).all()
    assert (s[:3, 8:] == 20).all()
    assert tuple(s[0, 6]) == (1, 2, 3)  # the gap
    assert tuple(s[3, 9]) == (1, 2, 3)  # padding below the shorter image
    labelled = side_by_side([a, b, np.ones((4, 5), bool)], ["a", "b", "mask"])
    assert labelled.shape[0] > 4
    assert (labelled[-4:, -5:] == 255).all()
    with pytest.raises(ValueError):
        side_by_side([a, b], ["only one"])


# --------------------------------------------------------------------------- files


def test_load_rgb_converts_modes(tmp_path) -> None:
    gray = np.arange(12, dtype=np.uint8).reshape(3, 4) * 20
    Image.fromarray(gray, mode="L").save(tmp_path / "l.png")
    got = load_rgb(tmp_path / "l.png")
    assert got.shape == (3, 4, 3) and got.dtype == np.uint8
    assert (got == gray[:, :, None]).all()

    rgba = np.zeros((2, 3, 4), np.uint8)
    rgba[..., 0] = 200
    rgba[..., 3] = 0  # fully transparent: alpha is dropped, not composited
    Image.fromarray(rgba, mode="RGBA").save(tmp_path / "rgba.png")
    got = load_rgb(str(tmp_path / "rgba.png"))
    assert got.shape == (2, 3, 3)
    assert (got == (200, 0, 0)).all()

    p = Image.new("P", (2, 2))
    p.putpalette([0, 0, 0, 10, 20, 30] + [0] * 762)
    p.putpixel((1, 0), 1)
    p.save(tmp_path / "p.png")
    got = load_rgb(tmp_path / "p.png")
    assert tuple(got[0, 1]) == (10, 20, 30)
    assert tuple(got[0, 0]) == (0, 0, 0)


def test_load_rgb_errors(tmp_path) -> None:
    missing = tmp_path / "nope.png"
    with pytest.raises(RasterlabError) as info:
        load_rgb(missing)
    assert info.value.file == str(missing)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png at all")
    with pytest.raises(RasterlabError) as info:
        load_rgb(junk)
    assert info.value.file == str(junk)
    with pytest.raises(RasterlabError):
        load_rgb(tmp_path)  # a directory


def test_save_png_round_trip(tmp_path) -> None:
    img = _noise(5, 6)
    out = save_png(tmp_path / "x.png", img)
    assert out == tmp_path / "x.png"
    assert (load_rgb(out) == img).all()
    assert os.listdir(tmp_path) == ["x.png"]
    mode = os.stat(out).st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask  # the usual permissions, not mkstemp's 0600


def _only_png(tmp_path) -> list[str]:
    return sorted(os.listdir(tmp_path))


def test_save_png_wrong_dtype_leaves_previous_file(tmp_path) -> None:
    target = tmp_path / "x.png"
    first = _noise(3, 3)
    save_png(target, first)
    with pytest.raises(ValueError):
        save_png(target, first.astype(np.float64))
    assert _only_png(tmp_path) == ["x.png"]
    assert (load_rgb(target) == first).all()


def test_save_png_failure_mid_write_cleans_up(tmp_path, monkeypatch) -> None:
    target = tmp_path / "x.png"
    first = _noise(3, 3)
    save_png(target, first)

    def broken_save(self, fp, *args, **kwargs):
        fp.write(b"\x89PNG half a file")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(Image.Image, "save", broken_save)
    with pytest.raises(RuntimeError, match="disk on fire"):
        save_png(target, _noise(3, 3, seed=5))
    monkeypatch.undo()
    assert _only_png(tmp_path) == ["x.png"]
    assert (load_rgb(target) == first).all()


def test_save_png_unwritable_is_user_error(tmp_path) -> None:
    target = tmp_path / "missing-dir" / "x.png"
    with pytest.raises(RasterlabError) as info:
        save_png(target, _img())
    assert info.value.file == str(target)
    a_file = tmp_path / "f"
    a_file.write_text("x")
    with pytest.raises(RasterlabError):
        save_png(a_file / "x.png", _img())
    (tmp_path / "d.png").mkdir()
    with pytest.raises(RasterlabError):
        save_png(tmp_path / "d.png", _img())  # the path is a directory
    assert sorted(os.listdir(tmp_path)) == ["d.png", "f"]


# --------------------------------------------------------------------------- pytest helper


def test_assert_images_close_passes_within_tolerance(tmp_path) -> None:
    a = _img(10, 10)
    b = a.copy()
    b[0, 0] = 104  # 1 bad pixel of 100 = 0.01
    b[5, 5] = 102  # within max_diff
    m = assert_images_close(a, b, max_bad_fraction=0.01, out_dir=tmp_path)
    assert isinstance(m, Metrics) and m.bad_pixels == 1
    assert os.listdir(tmp_path) == []


def test_assert_images_close_fails_and_saves(tmp_path) -> None:
    a = _noise(8, 9)
    b = a.copy()
    b[2:4, 2:4] = 255 - b[2:4, 2:4]
    with pytest.raises(AssertionError) as info:
        assert_images_close(a, b, out_dir=tmp_path, name="case one")
    msg = str(info.value)
    assert "4 of 72 pixels" in msg
    assert str(tmp_path) in msg
    names = ["case-one-actual.png", "case-one-expected.png", "case-one-heatmap.png"]
    names.append("case-one-side.png")
    assert sorted(os.listdir(tmp_path)) == sorted(names)
    for n in names:
        assert n in msg
    assert (load_rgb(tmp_path / "case-one-actual.png") == a).all()
    assert (load_rgb(tmp_path / "case-one-expected.png") == b).all()
    heat = load_rgb(tmp_path / "case-one-heatmap.png")
    assert (heat == heatmap(a, b)).all()
    side = load_rgb(tmp_path / "case-one-side.png")
    assert side.shape[1] == 3 * 9 + 2 * 4


def test_assert_images_close_default_name_and_dir(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("RASTERLAB_FAILURE_DIR", str(tmp_path / "fails"))
    a = _img(2, 2, 0)
    with pytest.raises(AssertionError):
        assert_images_close(a, _img(2, 2, 50))
    files = os.listdir(tmp_path / "fails")
    assert "test_assert_images_close_default_name_and_dir-actual.png" in files

    monkeypatch.setenv("PYTEST_CURRENT_TEST", "tests/x.py::TestK::test_y[a/b-1] (call)")
    with pytest.raises(AssertionError):
        assert_images_close(a, _img(2, 2, 50))
    assert "test_y-a-b-1-side.png" in os.listdir(tmp_path / "fails")

    monkeypatch.delenv("PYTEST_CURRENT_TEST")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("RASTERLAB_FAILURE_DIR")
    with pytest.raises(AssertionError, match="image-failures"):
        assert_images_close(a, _img(2, 2, 50))
    assert "image-heatmap.png" in os.listdir(tmp_path / "image-failures")


def test_assert_images_close_paths_and_coverage(tmp_path) -> None:
    a = _img(4, 4, 0)
    b = a.copy()
    b[0, 0] = 1  # within max_diff, but drawn only in b
    save_png(tmp_path / "a.png", a)
    save_png(tmp_path / "b.png", b)
    m = assert_images_close(tmp_path / "a.png", str(tmp_path / "b.png"), out_dir=tmp_path)
    assert m.bad_pixels == 0
    with pytest.raises(AssertionError, match="coverage mismatch 1"):
        assert_images_close(
            tmp_path / "a.png",
            tmp_path / "b.png",
            background=(0, 0, 0),
            max_coverage_mismatch=0,
            out_dir=tmp_path / "out",
            name="cov",
        )
    heat = load_rgb(tmp_path / "out" / "cov-heatmap.png")
    assert tuple(heat[0, 0]) == HEAT_COVERAGE
    with pytest.raises(ValueError):
        assert_images_close(a, b, max_coverage_mismatch=0, out_dir=tmp_path)
    with pytest.raises(RasterlabError):
        assert_images_close(tmp_path / "none.png", b, out_dir=tmp_path)


def test_assert_images_close_size_mismatch(tmp_path) -> None:
    with pytest.raises(AssertionError, match="size"):
        assert_images_close(_img(2, 2), _img(2, 3), out_dir=tmp_path, name="s")
    assert sorted(os.listdir(tmp_path)) == ["s-actual.png", "s-expected.png", "s-side.png"]


def test_assert_images_close_unsaveable_still_asserts(tmp_path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(AssertionError, match="could not save"):
        assert_images_close(_img(2, 2, 0), _img(2, 2, 9), out_dir=blocker / "sub")


def test_module_exports() -> None:
    for name in compare.__all__:
        assert hasattr(compare, name)
