"""When does a picture match a variant? The rules behind explain's verdict.

(docs/contract.md §9, docs/explain.md "The verdict".) "Correct" means no difference from
the correct render that the file's format or a harmless implementation choice cannot
explain, judged on the drawn region (the pixels drawn in either picture):

- **Lossless files** (:func:`lossless_fit`): a pixel may differ by up to ``MAX_DIFF``
  (±1 rounding, truncation against rounding) anywhere, and by any amount where it lies
  on an edge of a drawn triangle (within ``EDGE_TOLERANCE`` px: the tie pixels that a
  ``>`` for the labs' ``>=``, float32 arithmetic or another algebraic order of the
  barycentrics decide otherwise; :func:`edge_mask`). At most ``max(UNEXPLAINED_MIN,
  UNEXPLAINED_FRACTION`` of the drawn region) other pixels may differ, and no 2x2 block
  of them: a region wider than an edge line (a hole, a patch, a wrong texture on a
  part) is never harmless, whatever its share of the image.
- **Lossy files** (:func:`lossy_fit`): the student's file and the variant saved the same
  way (the file's own quantisation tables and chroma subsampling) are compared where the
  format loses information, in its 8x8 DCT blocks of Y, Cb and Cr: an encoder's
  rounding, a second save, ±1 in the picture before it was saved move a coefficient by
  about one quantisation step; a difference in the picture moves the low frequencies by
  many (a hole of 3 pixels: 7 steps of the DC at quality 75). Each coefficient's
  difference is measured in units of (its step + ``COEF_FLOOR``); a variant explains
  the file when no block is off by more than ``LOSSY_HARD`` units and at most
  ``LOSSY_SOFT_BLOCKS`` (or ``LOSSY_SOFT_FRACTION`` of the drawn blocks) by more than
  ``LOSSY_SOFT``. The nearest variant that explains it is told apart from another one
  when the file is nearer it by a part of their separation, and by more than its noise
  can move it (:func:`told_apart`).

Numpy over whole arrays: no loop over pixels or triangles (the region search walks the
8x8 blocks that hold differing pixels).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

MAX_DIFF = 2  # a channel difference above this makes a pixel "bad" (as rasterlab diff)
#: a lossy file's pixel is bad above this channel difference from a variant saved the same
#: way (the ranking's bad_fraction and where a region is looked for; not the verdict)
LOSSY_MAX_DIFF = 6
#: px: a pixel this close to a triangle's edge is a tie pixel: float32 instead of float64
#: moves an edge by less than 1e-3 px at coordinates of 1000 px
EDGE_TOLERANCE = 0.01
#: bad pixels off every edge that a match still allows: a texel read at an exact texel
#: boundary can go either way in float32, on a handful of pixels of a whole picture
UNEXPLAINED_MIN = 4
UNEXPLAINED_FRACTION = 1e-4
#: a lossy coefficient's difference is measured in units of (its quantisation step + this):
#: ±1 in the picture before it was saved moves a coefficient by about 0.8 (its std), so
#: at quality 95 (steps of 1 to 3) the step alone would make that noise look large
COEF_FLOOR = 4.0
#: no 8x8 block of an explaining variant is off by more than this many units (measured:
#: a second save at a higher quality first, 2.4; another encoder's rounding, 1.3)
LOSSY_HARD = 4.0
#: blocks off by more than this many units: at most LOSSY_SOFT_BLOCKS, or this fraction
#: of the drawn blocks (a second save: 13 of 15,625 blocks at quality 75)
LOSSY_SOFT = 1.5
LOSSY_SOFT_BLOCKS = 16
LOSSY_SOFT_FRACTION = 0.01
#: told apart: the file is nearer one variant than the other by at least this part of
#: their squared separation (1.0: the file is one of the two; a second save pulls it
#: about a quarter of the way to the other, measured on lab 4) ...
TOLD_APART = 0.2
#: ... and by this many times what the file's noise can move it (2 <noise, difference>
#: has the spread 2 sigma |difference|: 3 of those)
TOLD_APART_SIGMAS = 6.0
#: units: a coefficient difference of at most one quantisation step (step / (step +
#: COEF_FLOOR) < 1) is a rounding flip, which any noise makes
ONE_STEP = 1.0
#: a lossy file of a lower quality is never called correct: a defect of a few pixels can
#: drown in its noise (docs/explain.md)
MIN_CORRECT_QUALITY = 75
BLOCK = 8

# the JPEG (JFIF) colour transform
_YCC = np.array([[0.299, 0.587, 0.114],
                 [-0.168736, -0.331264, 0.5],
                 [0.5, -0.418688, -0.081312]], np.float32)


def _dct_matrix() -> np.ndarray:
    k = np.arange(BLOCK)
    d = np.sqrt(2.0 / BLOCK) * np.cos((2 * k[None, :] + 1) * k[:, None] * np.pi / (2 * BLOCK))
    d[0] /= np.sqrt(2.0)
    return d.astype(np.float32)


def drawn_mask(a: np.ndarray, b: np.ndarray, background) -> np.ndarray:
    """(H, W) bool: the pixels drawn in either (H, W, 3) uint8 picture (off the
    background in some channel)."""
    return drawn(a, background) | drawn(b, background)


def drawn(a: np.ndarray, background) -> np.ndarray:
    """(H, W) bool: the pixels of one (H, W, 3) uint8 picture off the background."""
    bg = [int(c) for c in np.asarray(background).reshape(3)]
    return (a[..., 0] != bg[0]) | (a[..., 1] != bg[1]) | (a[..., 2] != bg[2])


def channel_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(H, W) uint8: the largest channel difference of two (H, W, 3) uint8 pictures."""
    d = np.maximum(a, b) - np.minimum(a, b)
    return np.maximum(np.maximum(d[..., 0], d[..., 1]), d[..., 2])


# ------------------------------------------------------------------------- edges


def edge_pixels(u: np.ndarray, v: np.ndarray, faces: np.ndarray, width: int, height: int,
                tol: float = EDGE_TOLERANCE) -> np.ndarray:
    """(height, width) bool, rows = v: the integer points within ``tol`` px of an edge of
    the triangles ``faces`` (F, 3) over the screen positions ``u``, ``v`` (P,) float64."""
    mask = np.zeros((height, width), bool)
    if len(faces) == 0:
        return mask
    a = faces.reshape(-1)
    b = faces[:, [1, 2, 0]].reshape(-1)
    xa, ya, xb, yb = u[a], v[a], u[b], v[b]
    ok = np.isfinite(xa) & np.isfinite(ya) & np.isfinite(xb) & np.isfinite(yb)
    xa, ya, xb, yb = xa[ok], ya[ok], xb[ok], yb[ok]
    dx, dy = xb - xa, yb - ya
    length = np.hypot(dx, dy)
    keep = length > 0
    xa, ya, dx, dy, length = xa[keep], ya[keep], dx[keep], dy[keep], length[keep]
    major = np.abs(dx) >= np.abs(dy)
    # walk the major axis over the integers, the minor coordinate on the line
    for along, across, d_along, d_across, limit_a, limit_c, swap in (
            (xa[major], ya[major], dx[major], dy[major], width, height, False),
            (ya[~major], xa[~major], dy[~major], dx[~major], height, width, True)):
        ln = np.hypot(d_along, d_across)
        lo = np.maximum(np.ceil(np.minimum(along, along + d_along) - tol), 0)
        hi = np.minimum(np.floor(np.maximum(along, along + d_along) + tol), limit_a - 1)
        n = np.maximum(hi - lo + 1, 0).astype(np.int64)
        total = int(n.sum())
        if total == 0:
            continue
        idx = np.repeat(np.arange(len(n)), n)
        start = np.cumsum(n) - n
        t = lo[idx] + (np.arange(total) - start[idx])
        c = across[idx] + (t - along[idx]) * d_across[idx] / d_along[idx]
        cr = np.rint(c)
        near = (np.abs(c - cr) * np.abs(d_along[idx]) / ln[idx] <= tol) & (cr >= 0) & (
            cr <= limit_c - 1)
        t, cr = t[near].astype(np.int64), cr[near].astype(np.int64)
        if swap:
            mask[t, cr] = True
        else:
            mask[cr, t] = True
    return mask


def edge_mask(prep, bits: int) -> np.ndarray:
    """(H, W) bool in image rows (row 0 at the top): the tie pixels of the course variant
    ``bits`` of ``prep`` (a :class:`rasterlab.course.conventions.CoursePrepared` made with that
    variant's prepare mistakes): the pixels on an edge of a triangle it fills, moved by
    its raster and output mistakes as its picture is. Wireframe and points: none."""
    from cpu_raster.course import finish
    from rasterlab.course.catalogue import BIT, OUTPUT_MISTAKES, stage_bits
    from rasterlab.course.conventions import drawn_faces, project

    h, w = prep.height, prep.width
    if prep.mode != 0:
        return np.zeros((h, w), bool)
    u, v = project(prep)
    offset = 0.5 if bits & BIT["pixel-centers"] else 0.0
    faces = prep.faces[drawn_faces(prep, bits)]
    mask = edge_pixels(u - offset, v - offset, faces, w, h)
    return finish(mask[..., None], stage_bits(bits, OUTPUT_MISTAKES), False)[..., 0]


# ------------------------------------------------------------------------- regions


@dataclass(frozen=True)
class Region:
    """The largest connected region of differing pixels (connected through 8x8 blocks
    that hold some): its pixel count, center (x, y) and box (x0, y0, x1, y1), image
    coordinates."""

    pixels: int
    x: int
    y: int
    box: tuple[int, int, int, int]

    def text(self) -> str:
        return (f"differs from the correct render in a region of {self.pixels} pixels "
                f"around (x, y) = ({self.x}, {self.y})")

    def to_dict(self) -> dict:
        return {"pixels": self.pixels, "x": self.x, "y": self.y, "box": list(self.box)}


def largest_region(mask: np.ndarray) -> Region | None:
    """The largest region of ``mask`` (H, W) bool, through 8-connected 8x8 blocks; None
    when nothing is set. The search runs over the blocks (at most (H/8)(W/8))."""
    h, w = mask.shape
    bh, bw = -(-h // BLOCK), -(-w // BLOCK)
    padded = np.zeros((bh * BLOCK, bw * BLOCK), bool)
    padded[:h, :w] = mask
    counts = padded.reshape(bh, BLOCK, bw, BLOCK).sum(axis=(1, 3))
    seen = np.zeros((bh, bw), bool)
    best: list[tuple[int, int]] = []
    best_n = 0
    for by, bx in zip(*np.nonzero(counts), strict=True):
        if seen[by, bx]:
            continue
        seen[by, bx] = True
        queue, comp, n = deque([(int(by), int(bx))]), [], 0
        while queue:
            cy, cx = queue.popleft()
            comp.append((cy, cx))
            n += int(counts[cy, cx])
            for ny in (cy - 1, cy, cy + 1):
                for nx in (cx - 1, cx, cx + 1):
                    if 0 <= ny < bh and 0 <= nx < bw and not seen[ny, nx] and counts[ny, nx]:
                        seen[ny, nx] = True
                        queue.append((ny, nx))
        if n > best_n:
            best, best_n = comp, n
    if not best_n:
        return None
    sel = np.zeros((bh, bw), bool)
    sel[tuple(np.array(best).T)] = True
    full = np.repeat(np.repeat(sel, BLOCK, 0), BLOCK, 1)[:h, :w] & mask
    ys, xs = np.nonzero(full)
    return Region(int(len(ys)), int(round(xs.mean())), int(round(ys.mean())),
                  (int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())))


# ------------------------------------------------------------------------- lossless


@dataclass(frozen=True)
class Fit:
    """How well one variant's picture explains the student's file.

    explains:    the rule of the module docstring holds
    bad:         pixels off by more than MAX_DIFF (lossless) / blocks off by more than
                 LOSSY_SOFT units (lossy)
    unexplained: lossless: bad pixels off every edge; lossy: blocks off by more than
                 LOSSY_HARD units
    allowed:     how many ``unexplained`` the rule allows (lossless), or soft blocks (lossy)
    worst:       lossless: 1 if a 2x2 block is unexplained, else 0; lossy: the largest
                 deviation in units
    energy:      lossy: the sum of the squared deviations (units²); lossless: bad pixels
    drawn:       pixels drawn in either picture
    """

    explains: bool
    bad: int
    unexplained: int
    allowed: int
    worst: float
    energy: float
    drawn: int

    def to_dict(self) -> dict:
        return {"explains": self.explains, "bad": self.bad, "unexplained": self.unexplained,
                "allowed": self.allowed, "worst": round(float(self.worst), 3),
                "energy": round(float(self.energy), 3), "drawn": self.drawn}


def lossless_fit(student: np.ndarray, picture: np.ndarray, background,
                 edges: np.ndarray | None) -> tuple[Fit, np.ndarray]:
    """The lossless rule (module docstring) for two (H, W, 3) uint8 pictures; ``edges``
    (H, W) bool the variant's tie pixels (None: none). -> (Fit, the unexplained pixels
    (H, W) bool)."""
    bad = channel_diff(student, picture) > MAX_DIFF
    unexplained = bad if edges is None else bad & ~edges
    n_drawn = int(np.count_nonzero(drawn_mask(student, picture, background)))
    n = int(np.count_nonzero(unexplained))
    allowed = max(UNEXPLAINED_MIN, int(math.ceil(UNEXPLAINED_FRACTION * n_drawn)))
    block = bool((unexplained[:-1, :-1] & unexplained[1:, :-1] & unexplained[:-1, 1:]
                  & unexplained[1:, 1:]).any()) if n >= 4 else False
    fit = Fit(n <= allowed and not block, int(np.count_nonzero(bad)), n, allowed,
              float(block), float(np.count_nonzero(bad)), n_drawn)
    return fit, unexplained


def lossless_fit_in(student: np.ndarray, picture: np.ndarray, background,
                    edges: np.ndarray | None, box: tuple[slice, slice], bad_total: int
                    ) -> tuple[Fit, np.ndarray]:
    """:func:`lossless_fit` on the crop ``box`` when every one of the ``bad_total`` bad
    pixels of the whole pictures lies in it and the box holds all that either draws
    (the caller's box), else on the whole pictures. The unexplained pixels come back at
    the whole image's size."""
    fit, part = lossless_fit(student[box], picture[box], background,
                             None if edges is None else edges[box])
    if fit.bad != bad_total:
        return lossless_fit(student, picture, background, edges)
    unexplained = np.zeros(student.shape[:2], bool)
    unexplained[box] = part
    return fit, unexplained


# ------------------------------------------------------------------------- lossy


def _pad(plane: np.ndarray) -> np.ndarray:
    h, w = plane.shape
    ph, pw = -h % BLOCK, -w % BLOCK
    return np.pad(plane, ((0, ph), (0, pw)), mode="edge") if ph or pw else plane


def _blocks_dct(plane: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(by, bx, 64) float32: each 8x8 block's DCT, in one matrix product with D (x) D."""
    p = _pad(plane)
    h, w = p.shape
    blocks = p.reshape(h // BLOCK, BLOCK, w // BLOCK, BLOCK).transpose(0, 2, 1, 3)
    flat = np.ascontiguousarray(blocks).reshape(-1, BLOCK * BLOCK)
    return (flat @ np.kron(d, d).T).reshape(h // BLOCK, w // BLOCK, BLOCK * BLOCK)


def coefficients(image: np.ndarray, tables: tuple[np.ndarray, np.ndarray],
                 subsampling: int) -> list[np.ndarray]:
    """The 8x8 DCT coefficients of Y, Cb, Cr of ``image`` (H, W, 3) uint8, each
    divided by (its quantisation step + COEF_FLOOR): [(by, bx, 64) float32] * 3.
    ``tables``: luma, chroma (8, 8) steps; ``subsampling`` 0 4:4:4, 1 4:2:2, 2 4:2:0
    (chroma averaged over 2x1 / 2x2 pixels first, as the encoder does)."""
    d = _dct_matrix()
    ycc = image.astype(np.float32) @ _YCC.T
    out = []
    for c in range(3):
        plane = ycc[..., c] - (128.0 if c == 0 else 0.0)
        if c and subsampling in (1, 2):
            plane = _pad2(plane, subsampling)
        q = tables[0 if c == 0 else 1].astype(np.float32).reshape(-1) + COEF_FLOOR
        out.append(_blocks_dct(plane, d) / q)
    return out


def _pad2(plane: np.ndarray, subsampling: int) -> np.ndarray:
    h, w = plane.shape
    fy = 2 if subsampling == 2 else 1
    p = np.pad(plane, ((0, -h % fy), (0, -w % 2)), mode="edge")
    if fy == 1:
        return (p[:, 0::2] + p[:, 1::2]) * 0.5
    return (p[0::2, 0::2] + p[0::2, 1::2] + p[1::2, 0::2] + p[1::2, 1::2]) * 0.25


def sparse_drawn(picture: np.ndarray, background: np.ndarray, step: int = 4) -> np.ndarray:
    """(H, W) bool: the drawn pixels of ``picture`` on every ``step``-th row and column
    only (a box around them, grown by crop_box's margin, holds the whole drawing but for
    specks thinner than ``step``), ``step``² times cheaper than the full mask."""
    out = np.zeros(picture.shape[:2], bool)
    out[::step, ::step] = (picture[::step, ::step] != background).any(axis=2)
    return out


def crop_box(masks: list[np.ndarray], margin: int = 2 * BLOCK) -> tuple[slice, slice]:
    """The box (rows, columns) around everything set in ``masks`` (H, W) bool, grown by
    ``margin`` and aligned to 16 px from the origin (the JPEG's blocks and 4:2:0 MCUs
    stay where they are); the whole image when nothing is set."""
    h, w = masks[0].shape
    rows = np.zeros(h, bool)
    cols = np.zeros(w, bool)
    for m in masks:
        rows |= m.any(axis=1)
        cols |= m.any(axis=0)
    if not rows.any():
        return slice(0, h), slice(0, w)
    r, c = np.nonzero(rows)[0], np.nonzero(cols)[0]
    a = 2 * BLOCK

    def span(lo: int, hi: int, n: int) -> slice:
        return slice(max(0, (lo - margin) // a * a), min(n, -(-(hi + 1 + margin) // a) * a))
    return span(int(r[0]), int(r[-1]), h), span(int(c[0]), int(c[-1]), w)


def lossy_fit(student_coefs: list[np.ndarray], coefs: list[np.ndarray],
              drawn_blocks: int) -> Fit:
    """The lossy rule (module docstring): the student's file's coefficients against a
    variant's saved the same way (both from :func:`coefficients`)."""
    energy, worst, hard, soft = 0.0, 0.0, 0, 0
    for s, c in zip(student_coefs, coefs, strict=True):
        dev = np.abs(s - c)
        energy += float(np.square(dev, dtype=np.float64).sum())
        per_block = dev.max(axis=2)
        worst = max(worst, float(per_block.max()))
        hard += int(np.count_nonzero(per_block > LOSSY_HARD))
        soft += int(np.count_nonzero(per_block > LOSSY_SOFT))
    allowed = max(LOSSY_SOFT_BLOCKS, int(LOSSY_SOFT_FRACTION * drawn_blocks))
    return Fit(hard == 0 and soft <= allowed, soft, hard, allowed, worst, energy,
               drawn_blocks * BLOCK * BLOCK)


def told_apart(student: list[np.ndarray], nearer: list[np.ndarray],
               farther: list[np.ndarray]) -> bool:
    """Is the file (its coefficients ``student``) told to be ``nearer``'s picture rather
    than ``farther``'s (each saved like the file; :func:`coefficients`)?

    Only the coefficients where the two copies differ by more than one unit (one
    quantisation step and the floor) can tell them apart: a coefficient near its rounding
    boundary flips by one step under any noise, so two pictures that differ only by such
    flips are too close for a lossy file. On those, the file must be nearer by
    TOLD_APART of their squared separation and by TOLD_APART_SIGMAS times the spread
    the file's noise gives that gain (the noise measured there, as the residual against
    ``nearer``)."""
    gain = sep = noise = 0.0
    count = 0
    for s, b, o in zip(student, nearer, farther, strict=True):
        d = b - o
        where = np.abs(d) > ONE_STEP
        if not where.any():
            continue
        rb = s[where] - b[where]
        ro = s[where] - o[where]
        e_b = float(np.square(rb, dtype=np.float64).sum())
        gain += float(np.square(ro, dtype=np.float64).sum()) - e_b
        sep += float(np.square(d[where], dtype=np.float64).sum())
        noise += e_b
        count += rb.size
    if sep == 0.0:
        return False
    sigma = math.sqrt(noise / count)
    return gain >= max(TOLD_APART * sep, TOLD_APART_SIGMAS * sigma * math.sqrt(sep))


def drawn_block_count(mask: np.ndarray) -> int:
    """How many 8x8 blocks hold a drawn pixel of ``mask`` (H, W) bool."""
    h, w = mask.shape
    p = np.zeros((-(-h // BLOCK) * BLOCK, -(-w // BLOCK) * BLOCK), bool)
    p[:h, :w] = mask
    return int(np.count_nonzero(p.reshape(p.shape[0] // BLOCK, BLOCK, -1, BLOCK).any(
        axis=(1, 3))))
