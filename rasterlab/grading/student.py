"""A student's picture as explain and grade read it: the pixels, and what the file's
format does to them.

Any format and mode Pillow reads is accepted (:func:`rasterlab.diff.compare.load_rgb`'s
conversion to RGB). A JPEG is lossy: :class:`Lossy` keeps its quantisation tables and
chroma subsampling, so that every variant can be passed through the very same
quantisation (:func:`Lossy.apply`) before it is compared with the student's file
(docs/explain.md, "Lossy files"). Its quality is estimated from the luminance table
(libjpeg's scaling of the standard table), for the messages only.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from rasterlab.errors import RasterlabError

#: libjpeg's standard luminance table (Annex K), natural order.
_STD_LUMA = np.array([
    16, 11, 10, 16, 24, 40, 51, 61, 12, 12, 14, 19, 26, 58, 60, 55,
    14, 13, 16, 24, 40, 57, 69, 56, 14, 17, 22, 29, 51, 87, 80, 62,
    18, 22, 37, 56, 68, 109, 103, 77, 24, 35, 55, 64, 81, 104, 113, 92,
    49, 64, 78, 87, 103, 121, 120, 101, 72, 92, 95, 98, 112, 100, 103, 99], np.float64)
#: and the chrominance one.
_STD_CHROMA = np.array([
    17, 18, 24, 47, 99, 99, 99, 99, 18, 21, 26, 66, 99, 99, 99, 99,
    24, 26, 56, 99, 99, 99, 99, 99, 47, 66, 99, 99, 99, 99, 99, 99] + [99] * 32, np.float64)
#: qualities tried for a lossy WebP, which does not record its own
WEBP_QUALITIES = (50, 60, 70, 75, 80, 85, 90, 95, 100)


def scaled_table(table: np.ndarray, quality: int) -> tuple[int, ...]:
    """libjpeg's scaling of a standard table (64,) to ``quality`` 1..100."""
    scale = 5000.0 / quality if quality < 50 else 200.0 - 2.0 * quality
    return tuple(int(x) for x in np.clip(np.floor((table * scale + 50.0) / 100.0), 1, 255))


@dataclass(frozen=True)
class Lossy:
    """A lossy file's quantisation: ``qtables`` (Pillow's ``Image.quantization``),
    ``subsampling`` (0 4:4:4, 1 4:2:2, 2 4:2:0; -1 unknown: Pillow's default),
    ``quality`` (estimated, 1..100)."""

    format: str
    qtables: tuple[tuple[int, ...], ...]
    subsampling: int
    quality: int

    def apply(self, image: np.ndarray) -> np.ndarray:
        """``image`` (H, W, 3) uint8 saved as this file was saved and read back (a WebP:
        at its estimated quality)."""
        buf = io.BytesIO()
        if self.format == "WebP":
            Image.fromarray(np.ascontiguousarray(image)).save(buf, "WEBP",
                                                              quality=self.quality)
            buf.seek(0)
            with Image.open(buf) as im:
                return np.asarray(im.convert("RGB"), np.uint8)
        kwargs = {"qtables": [list(t) for t in self.qtables]}
        if self.subsampling >= 0:
            kwargs["subsampling"] = self.subsampling
        Image.fromarray(np.ascontiguousarray(image)).save(buf, "JPEG", **kwargs)
        buf.seek(0)
        with Image.open(buf) as im:
            im.load()
            if im.mode != "RGB":
                im = im.convert("RGB")
            return np.asarray(im, np.uint8)

    def tables(self) -> tuple[np.ndarray, np.ndarray]:
        """The (luma, chroma) quantisation steps, each (8, 8) float32 (one table: both;
        the chroma table is the second, Cb's)."""
        chroma = self.qtables[1] if len(self.qtables) > 1 else self.qtables[0]
        return (np.asarray(self.qtables[0], np.float32).reshape(8, 8),
                np.asarray(chroma, np.float32).reshape(8, 8))

    def chroma_subsampling(self) -> int:
        """0 4:4:4, 1 4:2:2, 2 4:2:0 (an unknown layout: Pillow's default, 4:2:0)."""
        return self.subsampling if self.subsampling >= 0 else 2

    def to_dict(self) -> dict:
        return {"format": self.format, "quality": self.quality,
                "subsampling": ("4:4:4", "4:2:2", "4:2:0")[self.subsampling]
                if 0 <= self.subsampling <= 2 else None}

    def note(self) -> str:
        return (f"the file is a lossy {self.format} (quality about {self.quality}): every "
                "variant was saved the same way before the comparison")


@dataclass(frozen=True)
class Student:
    """A student's picture: (H, W, 3) uint8 pixels, row 0 at the top; ``lossy`` None for
    a lossless file."""

    path: str
    pixels: np.ndarray
    lossy: Lossy | None


def estimate_quality(luma: np.ndarray) -> int:
    """The libjpeg quality whose scaled standard table is closest to ``luma`` (64,)."""
    best, best_err = 50, np.inf
    for q in range(1, 101):
        err = float(np.abs(np.asarray(scaled_table(_STD_LUMA, q)) - luma).sum())
        if err < best_err:
            best, best_err = q, err
    return best


def webp_lossy(quality: int) -> Lossy:
    """A lossy WebP of ``quality``: saved again by Pillow at that quality; its noise is
    judged on the scale of a JPEG of the same quality (libjpeg's tables, 4:2:0, as
    WebP's chroma)."""
    return Lossy("WebP", (scaled_table(_STD_LUMA, quality), scaled_table(_STD_CHROMA,
                                                                          quality)),
                 2, quality)


def _is_lossy_webp(path) -> bool:
    with open(path, "rb") as f:
        head = f.read(4096)
    return head[:4] == b"RIFF" and head[8:12] == b"WEBP" and b"VP8 " in head


def resolve_lossy(lossy: Lossy | None, pixels: np.ndarray, correct: np.ndarray
                  ) -> Lossy | None:
    """A lossy WebP's quality (-1 when read) estimated as the one of WEBP_QUALITIES
    whose copy of the correct render is nearest the file (mean difference); others as
    they are."""
    if lossy is None or lossy.format != "WebP" or lossy.quality > 0:
        return lossy
    drawn = (correct != correct[:1, :1]).any(axis=2)  # the corner: the background
    rows, cols = np.nonzero(drawn.any(axis=1))[0], np.nonzero(drawn.any(axis=0))[0]
    box = (slice(int(rows[0]) // 16 * 16, int(rows[-1]) + 17),
           slice(int(cols[0]) // 16 * 16, int(cols[-1]) + 17)) if len(rows) else (
        slice(None), slice(None))
    part, mine = np.ascontiguousarray(correct[box]), pixels[box].astype(np.int16)
    # WebP adapts its quantiser to the whole picture: the crop ranks the qualities
    # cheaply, the whole picture decides among the three nearest
    ranked = sorted(WEBP_QUALITIES, key=lambda q: float(np.abs(
        webp_lossy(q).apply(part).astype(np.int16) - mine).mean()))
    whole = pixels.astype(np.int16)
    best = min(ranked[:3], key=lambda q: float(np.abs(
        webp_lossy(q).apply(correct).astype(np.int16) - whole).mean()))
    return webp_lossy(best)


def lossy_of(img: Image.Image, path) -> Lossy | None:
    """How ``img`` (read from the file ``path``) was compressed: a JPEG's tables,
    subsampling and quality, a lossy WebP; None for a lossless file. A WebP whose file
    cannot be read again is judged as lossless (the strict rules)."""
    if img.format == "WEBP":
        try:
            return Lossy("WebP", (), 2, -1) if _is_lossy_webp(path) else None
        except OSError:
            return None
    if img.format != "JPEG" or not getattr(img, "quantization", None):
        return None
    from PIL import JpegImagePlugin

    tables = tuple(tuple(int(x) for x in img.quantization[k])
                   for k in sorted(img.quantization))
    try:
        sampling = int(JpegImagePlugin.get_sampling(img))
    except Exception:  # noqa: BLE001 (an odd layout: Pillow's default is used)
        sampling = -1
    return Lossy("JPEG", tables, sampling, estimate_quality(np.asarray(tables[0], float)))


def load_student(path: str | os.PathLike) -> Student:
    """Read a student's file (any format Pillow reads); RasterlabError naming it when it
    cannot be read."""
    from rasterlab.io.images import load_rgb

    pixels = load_rgb(path)
    lossy = None
    try:
        with Image.open(path) as img:
            lossy = lossy_of(img, path)
    except (OSError, ValueError, SyntaxError) as e:  # load_rgb read it: not expected
        raise RasterlabError(f"cannot read image: {e}", file=path) from None
    return Student(str(path), pixels, lossy)


def student_from_array(pixels: np.ndarray, path: str | Path = "<array>",
                       lossy: Lossy | None = None) -> Student:
    return Student(str(path), np.ascontiguousarray(pixels, np.uint8), lossy)
