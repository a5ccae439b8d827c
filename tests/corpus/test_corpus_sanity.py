"""The acceptance corpus checked by itself (never against explain's verdicts):

- every defect changes at least MIN_CHANGED pixels, exactly as many as the manifest says;
- the correct and harmless renders differ from ``rasterlab render`` of the same scene only
  by ties along edges and ±1 (tests/corpus/agreement.py says the rule);
- every file decodes (Pillow) to the scene's size; lossless files are the PNG's pixels;
- the encoders: decodable, the right size, lossless ones exact, lossy ones close; the
  numpy JPEG carries the tables and the subsampling it says, and is an honest encoder.

By default a part of the corpus is built (lab 2, where ties are most frequent, and the
african_head scene or, without ../shared/models, the Phong one: about 30 renders).
RASTERLAB_CORPUS_DIR=DIR uses a corpus already written by
``python -m tests.corpus.make_corpus DIR``; RASTERLAB_CORPUS_FULL=1 builds all of it.
"""

from __future__ import annotations

import io
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image, JpegImagePlugin

from tests.corpus import encoders
from tests.corpus.agreement import compare_scene, is_ties_and_pm1
from tests.corpus.make_corpus import HARMLESS, MIN_CHANGED
from tests.corpus.student_lab import read_scene

KEYS = {"file", "scene", "truth", "names", "format", "quality", "changed_pixels", "lossy"}


def _pixels(path: str | Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.array(im.convert("RGB"))


def _by_variant(corpus: list[dict[str, Any]]) -> dict[tuple[str, str], list[dict[str, Any]]]:
    out: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in corpus:
        out[(r["scene"], r["variant"])].append(r)
    return out


def test_manifest_rows(corpus: list[dict[str, Any]]) -> None:
    assert corpus
    for r in corpus:
        assert KEYS <= set(r), r
        assert r["truth"] in ("correct", "catalogue", "outside")
        assert (r["names"] == []) == (r["truth"] == "correct"), r
        fmt = encoders.FORMATS[r["format"]]
        assert r["lossy"] == fmt.lossy and r["quality"] == fmt.quality
        assert Path(r["file"]).is_file() and Path(r["scene"]).is_file()
    assert len({r["file"] for r in corpus}) == len(corpus)
    # every variant has its PNG, the reference of its pixels
    for (_, variant), rows in _by_variant(corpus).items():
        assert "png" in {r["format"] for r in rows}, variant


def test_files_decode_to_the_scene_size(corpus: list[dict[str, Any]]) -> None:
    sizes: dict[str, tuple[int, int]] = {}
    for r in corpus:
        if r["scene"] not in sizes:
            sc = read_scene(r["scene"])
            sizes[r["scene"]] = (sc.height, sc.width)
        assert _pixels(r["file"]).shape == sizes[r["scene"]] + (3,), r["file"]


def test_lossless_files_are_exact(corpus: list[dict[str, Any]]) -> None:
    for (_, _), rows in _by_variant(corpus).items():
        png = _pixels(next(r["file"] for r in rows if r["format"] == "png"))
        for r in rows:
            if not r["lossy"]:
                assert np.array_equal(_pixels(r["file"]), png), r["file"]


def test_defects_change_their_stated_pixels(corpus: list[dict[str, Any]]) -> None:
    groups = _by_variant(corpus)
    for (scene, variant), rows in groups.items():
        correct = _pixels(next(r["file"] for r in groups[(scene, "correct")]
                               if r["format"] == "png"))
        png = _pixels(next(r["file"] for r in rows if r["format"] == "png"))
        d = np.abs(png.astype(np.int16) - correct.astype(np.int16)).max(axis=2)
        for r in rows:
            assert r["changed_pixels"] == int((d > 0).sum()), (scene, variant)
            assert r.get("changed_pixels_above_2", int((d > 2).sum())) == int((d > 2).sum())
            if r["truth"] != "correct":
                assert r["changed_pixels"] >= MIN_CHANGED, (scene, variant)


def test_correct_and_harmless_match_rasterlab_render(corpus: list[dict[str, Any]],
                                                     tmp_path: Path) -> None:
    pytest.importorskip("rasterlab")
    scenes = sorted({r["scene"] for r in corpus})
    variants = {"correct": {}} | {v.name: v.options for v in HARMLESS}
    for scene in scenes:
        table = compare_scene(Path(scene), variants, work=tmp_path)
        for name, s in table.items():
            assert is_ties_and_pm1(s), (Path(scene).stem, name, s)
        # the correct solution and the exact choices are rasterlab's picture
        assert table["correct"]["ties"] == 0 and table["correct"]["max_diff"] <= 1, table
        assert table["round-color"]["max_diff"] <= 1


def _photo(h: int = 200, w: int = 264) -> np.ndarray:
    """A photo-like picture: smooth shading, noise and a hard-edged patch."""
    rng = np.random.default_rng(7)
    yy, xx = np.mgrid[0:h, 0:w]
    img = np.stack([128 + 100 * np.sin(xx / 31.0) * np.cos(yy / 19.0), 255.0 * xx / w,
                    200.0 * (yy / h) ** 2], axis=2)
    img += rng.normal(0, 5, img.shape)
    img[60:120, 90:170] = [230, 40, 30]
    return np.clip(img, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("name", sorted(encoders.FORMATS))
def test_each_format_decodes(name: str, tmp_path: Path) -> None:
    img = _photo(101, 157)  # sizes that are no multiple of a block or an MCU
    if name == "png-palette":
        img = (img // 64) * 64  # 64 colors: exact in a palette
        assert encoders.palette_ok(img)
    path = encoders.encode(img, name, tmp_path / "x")
    assert path.suffix == "." + encoders.FORMATS[name].ext
    back = encoders.decode(path)
    assert back.shape == img.shape and back.dtype == np.uint8
    if encoders.FORMATS[name].lossy:
        assert encoders.psnr(img, back) > 28, name
    else:
        assert np.array_equal(back, img), name


def test_palette_refuses_too_many_colors(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        encoders.encode(_photo(), "png-palette", tmp_path / "x")


@pytest.mark.parametrize("quality", [50, 75, 85, 90, 98])
@pytest.mark.parametrize("subsampling", ["4:2:0", "4:4:4"])
def test_numpy_jpeg(quality: int, subsampling: str) -> None:
    img = _photo()
    data = encoders.numpy_jpeg(img, quality, subsampling)
    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "JPEG" and im.size == (img.shape[1], img.shape[0])
        assert JpegImagePlugin.get_sampling(im) == (2 if subsampling == "4:2:0" else 0)
        tables = im.quantization
        ours = encoders.scaled_table(encoders.STD_LUMA_Q, quality).reshape(64)
        # Pillow gives the table in natural (row-major) order; the file holds it zigzag
        assert list(tables[0]) == ours.tolist()
        back = np.array(im.convert("RGB"))
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, "JPEG", quality=quality,
                              subsampling=2 if subsampling == "4:2:0" else 0)
    pillow = np.array(Image.open(buf).convert("RGB"))
    ours_psnr, pillow_psnr = encoders.psnr(img, back), encoders.psnr(img, pillow)
    assert ours_psnr > 30, ours_psnr
    assert abs(ours_psnr - pillow_psnr) < 1.0, (ours_psnr, pillow_psnr)
    # another encoder: not libjpeg's bytes, and not its pixels either
    assert data != buf.getvalue() and not np.array_equal(back, pillow)


def test_numpy_jpeg_q90_round_trip() -> None:
    img = _photo()
    back = np.array(Image.open(io.BytesIO(encoders.numpy_jpeg(img, 90))).convert("RGB"))
    assert encoders.psnr(img, back) > 30


def test_custom_tables_are_not_the_standard_ones_scaled(tmp_path: Path) -> None:
    img = _photo()
    standard = [encoders.scaled_table(encoders.STD_LUMA_Q, q).reshape(64).tolist()
                for q in range(1, 101)]
    for name in ("jpeg-custom-ramp", "jpeg-custom-flat"):
        with Image.open(encoders.encode(img, name, tmp_path / name)) as im:
            luma = list(im.quantization[0])
        assert luma not in standard, name
