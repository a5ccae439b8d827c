"""Ways students save their pictures: Pillow's lossless and lossy formats, and a second
baseline JPEG encoder written here in numpy (independent of libjpeg: float DCT, its own
chroma box filter, the standard Huffman tables of T.81 Annex K, JFIF markers).

``FORMATS`` maps a format name to ``(extension, lossy, quality, save)``; ``save(pixels,
path)`` writes the (H, W, 3) uint8 picture. ``encode(pixels, name, path)`` writes one;
``decode(path)`` reads any of them back as RGB.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

# ---------------------------------------------------------------------------- tables

# T.81 Annex K.1: the example quantisation tables (natural, row-major order)
STD_LUMA_Q = np.array([
    16, 11, 10, 16, 24, 40, 51, 61,
    12, 12, 14, 19, 26, 58, 60, 55,
    14, 13, 16, 24, 40, 57, 69, 56,
    14, 17, 22, 29, 51, 87, 80, 62,
    18, 22, 37, 56, 68, 109, 103, 77,
    24, 35, 55, 64, 81, 104, 113, 92,
    49, 64, 78, 87, 103, 121, 120, 101,
    72, 92, 95, 98, 112, 100, 103, 99,
], np.int64).reshape(8, 8)
STD_CHROMA_Q = np.full((8, 8), 99, np.int64)
STD_CHROMA_Q[:4, :4] = [[17, 18, 24, 47], [18, 21, 26, 66], [24, 26, 56, 99], [47, 66, 99, 99]]


def _zigzag() -> np.ndarray:
    """ZIGZAG[k] = the natural (row-major) index of the k-th coefficient in zigzag order."""
    order = sorted(((r, c) for r in range(8) for c in range(8)),
                   key=lambda p: (p[0] + p[1], p[0] if (p[0] + p[1]) % 2 else p[1]))
    return np.array([r * 8 + c for r, c in order], np.int64)


ZIGZAG = _zigzag()


def scaled_table(base: np.ndarray, quality: int) -> np.ndarray:
    """The base table at a quality, with the usual (IJG) scaling rule, clamped to 1..255."""
    quality = min(max(int(quality), 1), 100)
    scale = 5000 // quality if quality < 50 else 200 - 2 * quality
    return np.clip((base * scale + 50) // 100, 1, 255)


def _range(a: int, b: int) -> list[int]:
    return list(range(a, b + 1))


# T.81 Annex K.3: the standard Huffman tables (BITS: codes per length 1..16; HUFFVAL)
DC_LUMA_BITS = [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0]
DC_CHROMA_BITS = [0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0]
DC_VALS = list(range(12))
AC_LUMA_BITS = [0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7D]
AC_LUMA_VALS = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51,
    0x61, 0x07, 0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xA1, 0x08, 0x23, 0x42, 0xB1, 0xC1,
    0x15, 0x52, 0xD1, 0xF0, 0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0A, 0x16, 0x17, 0x18,
    0x19, 0x1A, 0x25, 0x26, 0x27, 0x28, 0x29, 0x2A,
] + _range(0x34, 0x3A) + _range(0x43, 0x4A) + _range(0x53, 0x5A) + _range(0x63, 0x6A) \
  + _range(0x73, 0x7A) + _range(0x83, 0x8A) + _range(0x92, 0x9A) + _range(0xA2, 0xAA) \
  + _range(0xB2, 0xBA) + _range(0xC2, 0xCA) + _range(0xD2, 0xDA) + _range(0xE1, 0xEA) \
  + _range(0xF1, 0xFA)
AC_CHROMA_BITS = [0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77]
AC_CHROMA_VALS = [
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07,
    0x61, 0x71, 0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xA1, 0xB1, 0xC1, 0x09,
    0x23, 0x33, 0x52, 0xF0, 0x15, 0x62, 0x72, 0xD1, 0x0A, 0x16, 0x24, 0x34, 0xE1, 0x25,
    0xF1, 0x17, 0x18, 0x19, 0x1A, 0x26, 0x27, 0x28, 0x29, 0x2A,
] + _range(0x35, 0x3A) + _range(0x43, 0x4A) + _range(0x53, 0x5A) + _range(0x63, 0x6A) \
  + _range(0x73, 0x7A) + _range(0x82, 0x8A) + _range(0x92, 0x9A) + _range(0xA2, 0xAA) \
  + _range(0xB2, 0xBA) + _range(0xC2, 0xCA) + _range(0xD2, 0xDA) + _range(0xE2, 0xEA) \
  + _range(0xF2, 0xFA)
assert len(AC_LUMA_VALS) == sum(AC_LUMA_BITS) == 162
assert len(AC_CHROMA_VALS) == sum(AC_CHROMA_BITS) == 162


@dataclass(frozen=True)
class Huffman:
    bits: list[int]
    vals: list[int]
    code: np.ndarray  # (256,) code of each symbol
    size: np.ndarray  # (256,) its length, 0 when absent

    @classmethod
    def make(cls, bits: list[int], vals: list[int]) -> Huffman:
        code_of = np.zeros(256, np.int64)
        size_of = np.zeros(256, np.int64)
        code, k = 0, 0
        for length, count in enumerate(bits, start=1):
            for _ in range(count):
                code_of[vals[k]] = code
                size_of[vals[k]] = length
                code += 1
                k += 1
            code <<= 1
        return cls(bits, vals, code_of, size_of)

    def segment(self, table_class: int, table_id: int) -> bytes:
        body = bytes([table_class << 4 | table_id]) + bytes(self.bits) + bytes(self.vals)
        return b"\xff\xc4" + (len(body) + 2).to_bytes(2, "big") + body


HUFF_DC = (Huffman.make(DC_LUMA_BITS, DC_VALS), Huffman.make(DC_CHROMA_BITS, DC_VALS))
HUFF_AC = (Huffman.make(AC_LUMA_BITS, AC_LUMA_VALS), Huffman.make(AC_CHROMA_BITS, AC_CHROMA_VALS))


# ---------------------------------------------------------------------------- the numpy JPEG


def _dct_matrix() -> np.ndarray:
    c = np.zeros((8, 8))
    for u in range(8):
        a = np.sqrt(1 / 8) if u == 0 else np.sqrt(2 / 8)
        for x in range(8):
            c[u, x] = a * np.cos((2 * x + 1) * u * np.pi / 16)
    return c


DCT = _dct_matrix()


def _blocks(plane: np.ndarray) -> np.ndarray:
    """(H, W) with H, W multiples of 8 -> (H/8, W/8, 8, 8)."""
    h, w = plane.shape
    return plane.reshape(h // 8, 8, w // 8, 8).transpose(0, 2, 1, 3)


def _bit_length(a: np.ndarray) -> np.ndarray:
    """Bits of |a| (the JPEG 'size' category), 0 for 0."""
    m = np.abs(a)
    out = np.zeros(a.shape, np.int64)
    nz = m > 0
    out[nz] = np.floor(np.log2(m[nz])).astype(np.int64) + 1
    return out


def _quantized(plane: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Float DCT of the level-shifted 8x8 blocks, divided by the table and rounded,
    as (blocks_y, blocks_x, 64) in zigzag order."""
    b = _blocks(plane - 128.0)
    coef = DCT @ b @ DCT.T  # the 2-D DCT-II of every block
    q = np.round(coef / table).astype(np.int64)
    return q.reshape(q.shape[0], q.shape[1], 64)[..., ZIGZAG]


def numpy_jpeg(pixels: np.ndarray, quality: int = 85, subsampling: str = "4:2:0",
               tables: tuple[np.ndarray, np.ndarray] | None = None) -> bytes:
    """A baseline JFIF JPEG of an (H, W, 3) uint8 picture, encoded here in numpy."""
    if subsampling not in ("4:2:0", "4:4:4"):
        raise ValueError(subsampling)
    h, w = pixels.shape[:2]
    if tables is None:
        tables = (scaled_table(STD_LUMA_Q, quality), scaled_table(STD_CHROMA_Q, quality))
    qy, qc = (np.asarray(t, np.int64).reshape(8, 8) for t in tables)
    mcu = 16 if subsampling == "4:2:0" else 8
    ph, pw = -(-h // mcu) * mcu, -(-w // mcu) * mcu
    rgb = np.pad(pixels.astype(np.float64), ((0, ph - h), (0, pw - w), (0, 0)), mode="edge")
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    y = 0.299 * r + 0.587 * g + 0.114 * b
    cb = -0.168736 * r - 0.331264 * g + 0.5 * b + 128.0
    cr = 0.5 * r - 0.418688 * g - 0.081312 * b + 128.0
    if subsampling == "4:2:0":  # a 2x2 box filter
        cb = cb.reshape(ph // 2, 2, pw // 2, 2).mean(axis=(1, 3))
        cr = cr.reshape(ph // 2, 2, pw // 2, 2).mean(axis=(1, 3))
    zy, zcb, zcr = _quantized(y, qy), _quantized(cb, qc), _quantized(cr, qc)
    my, mx = zcb.shape[:2]
    if subsampling == "4:2:0":
        zy = zy.reshape(my, 2, mx, 2, 64).transpose(0, 2, 1, 3, 4).reshape(my, mx, 4, 64)
    else:
        zy = zy.reshape(my, mx, 1, 64)
    ny = zy.shape[2]
    seq = np.concatenate([zy, zcb[:, :, None], zcr[:, :, None]], axis=2)  # MCU order
    seq = seq.reshape(-1, 64)
    comp = np.tile(np.array([0] * ny + [1, 2]), my * mx)
    table = (comp > 0).astype(np.int64)
    nb = len(seq)

    # DC: the difference with the previous block of the same component
    dc = seq[:, 0]
    diff = np.empty(nb, np.int64)
    for c in range(3):
        idx = np.nonzero(comp == c)[0]
        d = dc[idx]
        diff[idx] = np.diff(d, prepend=0)

    ev_block: list[np.ndarray] = []
    ev_pos: list[np.ndarray] = []
    ev_code: list[np.ndarray] = []
    ev_len: list[np.ndarray] = []

    def emit(block: np.ndarray, pos: np.ndarray, sym: np.ndarray, tab: np.ndarray,
             huff: tuple[Huffman, Huffman], extra: np.ndarray, extra_len: np.ndarray) -> None:
        code = np.where(tab == 0, huff[0].code[sym], huff[1].code[sym])
        size = np.where(tab == 0, huff[0].size[sym], huff[1].size[sym])
        if np.any(size == 0):
            raise ValueError("a symbol without a code")
        ev_block.append(block)
        ev_pos.append(pos)
        ev_code.append((code << extra_len) | extra)
        ev_len.append(size + extra_len)

    blocks = np.arange(nb)
    s = _bit_length(diff)
    extra = np.where(diff >= 0, diff, diff + (1 << s) - 1)
    emit(blocks, np.zeros(nb, np.int64), s, table, HUFF_DC, extra, s)

    ac = seq[:, 1:]
    bi, ki = np.nonzero(ac)  # row-major: sorted by block, then position
    k = ki + 1  # zigzag index 1..63
    prev = np.zeros(len(k), np.int64)
    if len(k):
        prev[1:] = np.where(bi[1:] == bi[:-1], k[:-1], 0)
    run = k - prev - 1
    val = ac[bi, ki]
    size = _bit_length(val)
    zrl = run // 16
    if np.any(zrl > 0):
        rep = np.repeat(np.arange(len(k)), zrl)
        sub = np.arange(len(rep)) - np.repeat(np.cumsum(zrl) - zrl, zrl)
        emit(bi[rep], 4 + k[rep] * 4 + sub, np.full(len(rep), 0xF0), table[bi[rep]], HUFF_AC,
             np.zeros(len(rep), np.int64), np.zeros(len(rep), np.int64))
    sym = ((run % 16) << 4) | size
    extra = np.where(val >= 0, val, val + (1 << size) - 1)
    emit(bi, 4 + k * 4 + 3, sym, table[bi], HUFF_AC, extra, size)
    last = np.zeros(nb, np.int64)
    if len(k):
        last[bi] = k  # the last write per block wins: the highest nonzero index
    eob = np.nonzero(last < 63)[0]
    emit(eob, np.full(len(eob), 511), np.zeros(len(eob), np.int64), table[eob], HUFF_AC,
         np.zeros(len(eob), np.int64), np.zeros(len(eob), np.int64))

    block_a = np.concatenate(ev_block)
    order = np.argsort(block_a * 512 + np.concatenate(ev_pos), kind="stable")
    codes = np.concatenate(ev_code)[order]
    lens = np.concatenate(ev_len)[order]
    total = int(lens.sum())
    starts = np.cumsum(lens) - lens
    e = np.repeat(np.arange(len(lens)), lens)
    p = np.arange(total) - starts[e]
    bits = ((codes[e] >> (lens[e] - 1 - p)) & 1).astype(np.uint8)
    pad = (-total) % 8
    bits = np.concatenate([bits, np.ones(pad, np.uint8)])
    data = np.packbits(bits)
    ff = np.nonzero(data == 0xFF)[0]
    data = np.insert(data, ff + 1, 0)

    out = bytearray(b"\xff\xd8")
    out += b"\xff\xe0\x00\x10JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00"
    for tid, t in enumerate((qy, qc)):
        out += b"\xff\xdb\x00\x43" + bytes([tid]) + bytes(t.reshape(64)[ZIGZAG].tolist())
    hv = 0x22 if subsampling == "4:2:0" else 0x11
    out += b"\xff\xc0\x00\x11\x08" + h.to_bytes(2, "big") + w.to_bytes(2, "big")
    out += bytes([3, 1, hv, 0, 2, 0x11, 1, 3, 0x11, 1])
    out += HUFF_DC[0].segment(0, 0) + HUFF_AC[0].segment(1, 0)
    out += HUFF_DC[1].segment(0, 1) + HUFF_AC[1].segment(1, 1)
    out += b"\xff\xda\x00\x0c\x03\x01\x00\x02\x11\x03\x11\x00\x3f\x00"
    out += data.tobytes()
    out += b"\xff\xd9"
    return bytes(out)


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """Peak signal-to-noise ratio of two uint8 pictures, dB."""
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


# ---------------------------------------------------------------------------- Pillow


def _pil(pixels: np.ndarray) -> Image.Image:
    return Image.fromarray(np.ascontiguousarray(pixels), "RGB")


def _save(fmt: str, **kw: object) -> Callable[[np.ndarray, Path], None]:
    def save(pixels: np.ndarray, path: Path) -> None:
        _pil(pixels).save(path, fmt, **kw)
    return save


def _save_rgba(pixels: np.ndarray, path: Path) -> None:
    alpha = np.full(pixels.shape[:2] + (1,), 255, np.uint8)
    Image.fromarray(np.concatenate([pixels, alpha], axis=2), "RGBA").save(path, "PNG")


def palette_ok(pixels: np.ndarray) -> bool:
    """A palette PNG is exact only for a picture of at most 256 colors."""
    flat = pixels.reshape(-1, 3).astype(np.int64)
    keys = (flat[:, 0] << 16) | (flat[:, 1] << 8) | flat[:, 2]
    return len(np.unique(keys)) <= 256


def _save_palette(pixels: np.ndarray, path: Path) -> None:
    flat = pixels.reshape(-1, 3).astype(np.int64)
    keys = (flat[:, 0] << 16) | (flat[:, 1] << 8) | flat[:, 2]
    colors, index = np.unique(keys, return_inverse=True)
    if len(colors) > 256:
        raise ValueError("more than 256 colors: a palette PNG would not be exact")
    im = Image.fromarray(index.reshape(pixels.shape[:2]).astype(np.uint8), "P")
    pal = np.stack([(colors >> 16) & 255, (colors >> 8) & 255, colors & 255], axis=1)
    im.putpalette(pal.astype(np.uint8).reshape(-1).tolist())
    im.save(path, "PNG")


def _save_twice(first: int, second: int) -> Callable[[np.ndarray, Path], None]:
    """Saved as JPEG at `first`, read back and saved again at `second` (an LMS re-encode)."""
    def save(pixels: np.ndarray, path: Path) -> None:
        buf = io.BytesIO()
        _pil(pixels).save(buf, "JPEG", quality=first)
        buf.seek(0)
        Image.open(buf).convert("RGB").save(path, "JPEG", quality=second)
    return save


def _save_numpy_jpeg(quality: int, subsampling: str = "4:2:0",
                     tables: tuple[np.ndarray, np.ndarray] | None = None,
                     ) -> Callable[[np.ndarray, Path], None]:
    def save(pixels: np.ndarray, path: Path) -> None:
        Path(path).write_bytes(numpy_jpeg(pixels, quality, subsampling, tables))
    return save


def _ramp_tables(step: int) -> list[list[int]]:
    """Custom tables, not the standard ones scaled: q = 2 + step·(row + column)."""
    r, c = np.mgrid[0:8, 0:8]
    luma = (2 + step * (r + c)).reshape(64)
    chroma = (4 + 2 * step * (r + c)).reshape(64)
    return [np.clip(luma, 1, 255).tolist(), np.clip(chroma, 1, 255).tolist()]


FLAT_TABLES = [[6] * 64, [9] * 64]  # a flat table (no frequency weighting)


@dataclass(frozen=True)
class Format:
    name: str
    ext: str
    lossy: bool
    quality: int | None
    save: Callable[[np.ndarray, Path], None]


def _formats() -> dict[str, Format]:
    f: list[Format] = [
        Format("png", "png", False, None, _save("PNG")),
        Format("png-rgba", "png", False, None, _save_rgba),
        Format("png-palette", "png", False, None, _save_palette),
        Format("bmp", "bmp", False, None, _save("BMP")),
        Format("tiff", "tif", False, None, _save("TIFF")),
        Format("tiff-lzw", "tif", False, None, _save("TIFF", compression="tiff_lzw")),
        Format("webp-lossless", "webp", False, None, _save("WEBP", lossless=True, method=0)),
    ]
    for q in (50, 75, 85, 90, 95, 98):
        f.append(Format(f"jpeg-q{q}", "jpg", True, q, _save("JPEG", quality=q)))
    f += [
        Format("jpeg-q85-progressive", "jpg", True, 85,
               _save("JPEG", quality=85, progressive=True)),
        Format("jpeg-q90-optimize", "jpg", True, 90, _save("JPEG", quality=90, optimize=True)),
        Format("jpeg-q75-444", "jpg", True, 75, _save("JPEG", quality=75, subsampling=0)),
        Format("jpeg-q90-444", "jpg", True, 90, _save("JPEG", quality=90, subsampling=0)),
        Format("jpeg-q98-420-progressive", "jpg", True, 98,
               _save("JPEG", quality=98, subsampling=2, progressive=True, optimize=True)),
        Format("jpeg-custom-ramp", "jpg", True, None, _save("JPEG", qtables=_ramp_tables(2))),
        Format("jpeg-custom-flat", "jpg", True, None,
               _save("JPEG", qtables=FLAT_TABLES, subsampling=0)),
        Format("jpeg-twice-q90-q85", "jpg", True, 85, _save_twice(90, 85)),
        Format("webp-q80", "webp", True, 80, _save("WEBP", quality=80)),
        Format("webp-q90", "webp", True, 90, _save("WEBP", quality=90)),
        Format("numpy-jpeg-q75", "jpg", True, 75, _save_numpy_jpeg(75)),
        Format("numpy-jpeg-q85", "jpg", True, 85, _save_numpy_jpeg(85)),
        Format("numpy-jpeg-q90-444", "jpg", True, 90, _save_numpy_jpeg(90, "4:4:4")),
    ]
    return {x.name: x for x in f}


FORMATS: dict[str, Format] = _formats()

# every format, for the correct renders (png-palette only where it is exact)
ALL_FORMATS = tuple(FORMATS)
# the defects: PNG, Pillow JPEG 50/75/95, the numpy JPEG 85, WebP 80, the twice-saved JPEG
DEFECT_FORMATS = ("png", "jpeg-q50", "jpeg-q75", "jpeg-q95", "numpy-jpeg-q85", "webp-q80",
                  "jpeg-twice-q90-q85")
# the harmless choices: a lossless, two lossy (Pillow's and the numpy encoder)
HARMLESS_FORMATS = ("png", "jpeg-q90", "numpy-jpeg-q85")


def encode(pixels: np.ndarray, name: str, path: Path) -> Path:
    """Write the picture in format `name` to `path` + the format's extension."""
    fmt = FORMATS[name]
    path = Path(path)
    path = path.parent / f"{path.name}.{fmt.ext}"
    fmt.save(pixels, path)
    return path


def decode(path: Path) -> np.ndarray:
    """Any of the files, read back as (H, W, 3) uint8 RGB."""
    with Image.open(path) as im:
        return np.array(im.convert("RGB"))
