"""Coverage and depth: the compiled kernels of the CPU rasterizer (SPEC section 4).

Pipeline (each step one function over arrays):

1. :func:`setup_triangles`: world-space corners -> clip space (float32, as a vertex
   shader computes it), near / far / guard-band classification, perspective divide,
   viewport (row 0 at the top), snapping to 1/256 pixel, winding and culling, bounding
   boxes: one fused pass over the triangles. The few triangles that cross a clip plane
   are cut by ``clip.clip_triangles`` and their sub-triangles set up after the others.
4. :func:`rasterize`: pixel centers at (i + 1/2, j + 1/2), integer edge functions with the
   top-left rule of GL's bottom-up rows (see :func:`edge_bias`), depth test LESS in
   float32; writes the visibility buffer (which sub-triangle won each pixel) and the
   depth buffer. Rows are split into interleaved bands of ``BAND_ROWS`` rows, one band
   per thread; every band walks the triangles in submission order, so the result is
   byte-identical for any number of threads.

Fixed point: window coordinates are integers in units of 1/256 pixel (``SUBPIXEL``); edge
functions are exact 64-bit integers, so ties are decided exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from .clip import clip_triangles, point_plane_distance

SUBPIXEL = 256  # 8 bits of sub-pixel precision, as GPUs (and llvmpipe) snap
BAND_ROWS = 8


@dataclass(frozen=True)
class Setup:
    """Window-space triangles ready for rasterization.

    Rows 0 .. F-1 are the submitted triangles, in order; rows F .. M-1 the sub-triangles of
    the triangles that were cut by a clip plane (``status`` 2), found through
    ``sub_first`` / ``sub_count``. A row that is not drawn (culled, degenerate, cut or
    outside) has an empty bounding box.

    x, y:      (M, 3) int32 snapped window coordinates in 1/256 px, y down (row 0 at the
               top), winding normalised so that ``area`` > 0 (``flip``: corners 1, 2 swapped)
    z:         (M, 3) float32 window depth in [0, 1]
    invw:      (M, 3) float32 1 / w_clip, for perspective-correct interpolation
    area:      (M,) int64 twice the area in (1/256 px)^2
    bbox:      (M, 4) int32 xmin, xmax, ymin, ymax in pixels, inclusive
    flip:      (M,) bool
    status:    (F,) int8: 0 inside, 1 outside a plane (dropped), 2 cut
    sub_first: (F,) int32 first sub-triangle row of a cut triangle; sub_count (F,) int32
    extra_orig:(M - F,) int32 the original triangle of each sub-triangle
    bary, bary_np: (M - F, 3, 3) float64 weights of the original corners for each
               sub-vertex, for perspective-correct and for noperspective attributes
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    invw: np.ndarray
    area: np.ndarray
    bbox: np.ndarray
    flip: np.ndarray
    status: np.ndarray
    sub_first: np.ndarray
    sub_count: np.ndarray
    extra_orig: np.ndarray
    bary: np.ndarray
    bary_np: np.ndarray

    @property
    def n_main(self) -> int:
        return int(self.status.shape[0])


@njit(cache=True, error_model="numpy", inline="always")
def _corner_clip(world, t, k, m):
    """m · (world[t, k], 1) as a float32 4-tuple, as a vertex shader computes it."""
    x, y, z = world[t, k, 0], world[t, k, 1], world[t, k, 2]
    return (m[0, 0] * x + m[0, 1] * y + m[0, 2] * z + m[0, 3],
            m[1, 0] * x + m[1, 1] * y + m[1, 2] * z + m[1, 3],
            m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + m[2, 3],
            m[3, 0] * x + m[3, 1] * y + m[3, 2] * z + m[3, 3])


def transform_corners(world: np.ndarray, view_proj: np.ndarray) -> np.ndarray:
    """Clip coordinates (F, 3, 4) float32 of world corners (F, 3, 3) float32."""
    return _transform_corners(np.ascontiguousarray(world, np.float32),
                              np.ascontiguousarray(view_proj, np.float32))


@njit(cache=True, error_model="numpy")
def _transform_corners(world, m):
    f = world.shape[0]
    out = np.empty((f, 3, 4), np.float32)
    for t in range(f):
        for k in range(3):
            c = _corner_clip(world, t, k, m)
            out[t, k, 0], out[t, k, 1], out[t, k, 2], out[t, k, 3] = c
    return out


@njit(cache=True, error_model="numpy", inline="always")
def _plane_status(c0, c1, c2):
    """0 inside all planes, 1 outside one plane (dropped), 2 crossing a plane (cut), for
    a triangle of clip-space 4-tuples."""
    allin = True
    for plane in range(6):
        nout = ((point_plane_distance(c0, plane) < 0.0) + (point_plane_distance(c1, plane) < 0.0)
                + (point_plane_distance(c2, plane) < 0.0))
        if nout == 3:
            return 1
        if nout > 0:
            allin = False
    return 0 if allin else 2


@njit(cache=True, error_model="numpy", inline="always")
def _empty_row(o, bbox, area, flip):
    area[o] = 0
    bbox[o, 0] = 1
    bbox[o, 1] = 0
    bbox[o, 2] = 1
    bbox[o, 3] = 0
    flip[o] = False


@njit(cache=True, error_model="numpy", inline="always")
def _window(c, hw, hh):
    """A clip-space 4-tuple -> (x, y) snapped to 1/256 px (row 0 at the top), window z in
    [0, 1], and 1 / w."""
    iw = 1.0 / np.float64(c[3])
    x = np.int64(np.rint((c[0] * iw * hw + hw) * SUBPIXEL))
    y = np.int64(np.rint((hh - c[1] * iw * hh) * SUBPIXEL))
    return x, y, c[2] * iw * 0.5 + 0.5, iw


@njit(cache=True, error_model="numpy", inline="always")
def _setup_one(c0, c1, c2, width, height, cull_back, out_x, out_y, out_z, out_iw, out_area,
               out_bbox, out_flip, o):
    """Set up one triangle of clip-space 4-tuples into row o of the output arrays."""
    hw = 0.5 * width
    hh = 0.5 * height
    x0, y0, z0, w0 = _window(c0, hw, hh)
    x1, y1, z1, w1 = _window(c1, hw, hh)
    x2, y2, z2, w2 = _window(c2, hw, hh)
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    # y is down: a counter-clockwise (front) triangle of GL window space has area < 0 here
    front = area < 0
    if area == 0 or (cull_back and not front):
        _empty_row(o, out_bbox, out_area, out_flip)
        return
    if front:
        area = -area
        x1, x2 = x2, x1
        y1, y2 = y2, y1
        z1, z2 = z2, z1
        w1, w2 = w2, w1
    out_x[o, 0], out_x[o, 1], out_x[o, 2] = x0, x1, x2
    out_y[o, 0], out_y[o, 1], out_y[o, 2] = y0, y1, y2
    out_z[o, 0], out_z[o, 1], out_z[o, 2] = z0, z1, z2
    out_iw[o, 0], out_iw[o, 1], out_iw[o, 2] = w0, w1, w2
    out_flip[o] = front
    out_area[o] = area
    half = SUBPIXEL // 2
    xmin = min(x0, min(x1, x2))
    xmax = max(x0, max(x1, x2))
    ymin = min(y0, min(y1, y2))
    ymax = max(y0, max(y1, y2))
    # pixel i has its center at SUBPIXEL * i + half
    out_bbox[o, 0] = max((xmin - half + SUBPIXEL - 1) // SUBPIXEL, 0)
    out_bbox[o, 1] = min((xmax - half) // SUBPIXEL, width - 1)
    out_bbox[o, 2] = max((ymin - half + SUBPIXEL - 1) // SUBPIXEL, 0)
    out_bbox[o, 3] = min((ymax - half) // SUBPIXEL, height - 1)


@njit(cache=True, error_model="numpy", parallel=True)
def _classify_kernel(world, m):
    f = world.shape[0]
    status = np.empty(f, np.int8)
    for t in prange(f):
        status[t] = _plane_status(_corner_clip(world, t, 0, m), _corner_clip(world, t, 1, m),
                                  _corner_clip(world, t, 2, m))
    return status


@njit(cache=True, error_model="numpy", parallel=True)
def _setup_main(world, m, status, width, height, cull_back, x, y, z, iw, area, bbox, flip):
    f = world.shape[0]
    for t in prange(f):
        if status[t] != 0:
            _empty_row(t, bbox, area, flip)
            continue
        _setup_one(_corner_clip(world, t, 0, m), _corner_clip(world, t, 1, m),
                   _corner_clip(world, t, 2, m), width, height, cull_back, x, y, z, iw, area,
                   bbox, flip, t)


@njit(cache=True, error_model="numpy")
def _setup_extra(sub_clip, first, width, height, cull_back, x, y, z, iw, area, bbox, flip):
    for r in range(sub_clip.shape[0]):
        c = sub_clip[r]
        _setup_one((c[0, 0], c[0, 1], c[0, 2], c[0, 3]), (c[1, 0], c[1, 1], c[1, 2], c[1, 3]),
                   (c[2, 0], c[2, 1], c[2, 2], c[2, 3]), width, height, cull_back, x, y, z,
                   iw, area, bbox, flip, first + r)


def _allocate(rows: int):
    """Uninitialised per-row setup arrays: x, y, z, invw, area, bbox, flip."""
    return (np.empty((rows, 3), np.int32), np.empty((rows, 3), np.int32),
            np.empty((rows, 3), np.float32), np.empty((rows, 3), np.float32),
            np.empty(rows, np.int64), np.empty((rows, 4), np.int32), np.empty(rows, np.bool_))


def empty_setup() -> Setup:
    """A Setup of no triangles, typed exactly as :func:`setup_triangles` returns one (so
    kernels can be compiled for it without drawing anything)."""
    return Setup(*_allocate(0), np.zeros(0, np.int8), np.zeros(0, np.int32),
                 np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros((0, 3, 3)),
                 np.zeros((0, 3, 3)))


def setup_triangles(world: np.ndarray, view_proj: np.ndarray, width: int, height: int,
                    cull_back: bool) -> Setup:
    """Transform, clip, project, snap and cull triangles given by their world corners.

    world: (F, 3, 3) float32; view_proj: (4, 4) float32. Returns a :class:`Setup`.
    """
    world = np.ascontiguousarray(world, np.float32)
    m = np.ascontiguousarray(view_proj, np.float32)
    f = world.shape[0]
    status = _classify_kernel(world, m)
    cand = np.flatnonzero(status == 2)
    cut = None
    n_extra = 0
    if cand.size:
        cut = clip_triangles(transform_corners(world[cand], m))
        n_extra = len(cut.orig)
    x, y, z, iw, area, bbox, flip = _allocate(f + n_extra)
    _setup_main(world, m, status, width, height, cull_back, x, y, z, iw, area, bbox, flip)
    sub_first = np.zeros(f, np.int32)
    sub_count = np.zeros(f, np.int32)
    extra_orig = np.zeros(0, np.int32)
    bary = bary_np = np.zeros((0, 3, 3))
    if cut is not None:
        _setup_extra(cut.clip, f, width, height, cull_back, x, y, z, iw, area, bbox, flip)
        extra_orig = cand[cut.orig].astype(np.int32)  # cut.orig indexes ``cand``
        starts = np.flatnonzero(np.r_[True, extra_orig[1:] != extra_orig[:-1]])
        sub_first[extra_orig[starts]] = f + starts
        np.add.at(sub_count, extra_orig, 1)
        bary, bary_np = cut.bary, cut.bary_np
    return Setup(x, y, z, iw, area, bbox, flip, status, sub_first, sub_count, extra_orig,
                 bary, bary_np)


@njit(cache=True, error_model="numpy", inline="always")
def edge_bias(ax, ay, bx, by):
    """0 for a left or bottom edge a->b (winding with area > 0, y down), else -1: a pixel
    center exactly on an edge is covered only for left edges and for horizontal edges with
    the triangle above them.

    This is the top-left rule applied in OpenGL's framebuffer rows, which run bottom-up
    (row 0 is the bottom of the picture): seen in the picture, row 0 at the top, it
    includes bottom edges. llvmpipe was measured to do exactly this (tests/gpu).
    """
    dy = by - ay
    if dy < 0 or (dy == 0 and bx < ax):
        return 0
    return -1


@njit(cache=True, error_model="numpy", inline="always")
def _raster_tri(t, band, nbands, x, y, z, area, bbox, depth, ids):
    """Rasterize setup row t into the rows of one band."""
    half = SUBPIXEL // 2
    y0p = bbox[t, 2]
    y1p = bbox[t, 3]
    if y0p > y1p or bbox[t, 0] > bbox[t, 1]:
        return
    # first tile of this band at or after row y0p
    tile = y0p // BAND_ROWS
    # nbands is a power of two: the band of a tile is tile & (nbands - 1), no division
    first_tile = tile + ((band - (tile & (nbands - 1))) & (nbands - 1))
    if first_tile * BAND_ROWS > y1p:
        return
    ax, bx, cx = np.int64(x[t, 0]), np.int64(x[t, 1]), np.int64(x[t, 2])
    ay, by, cy = np.int64(y[t, 0]), np.int64(y[t, 1]), np.int64(y[t, 2])
    # E0: edge 1->2 (weight of corner 0), E1: 2->0, E2: 0->1
    b0 = edge_bias(bx, by, cx, cy)
    b1 = edge_bias(cx, cy, ax, ay)
    b2 = edge_bias(ax, ay, bx, by)
    za = np.float64(z[t, 0])
    dz1 = z[t, 1] - za
    dz2 = z[t, 2] - za
    inv_area = 1.0 / area[t]
    i0 = bbox[t, 0]
    i1 = bbox[t, 1]
    px0 = np.int64(i0) * SUBPIXEL + half
    s0 = -(cy - by) * SUBPIXEL
    s1 = -(ay - cy) * SUBPIXEL
    s2 = -(by - ay) * SUBPIXEL
    dzdx = (s1 * dz1 + s2 * dz2) * inv_area
    tl = first_tile
    while tl * BAND_ROWS <= y1p:
        jr0 = max(tl * BAND_ROWS, y0p)
        jr1 = min(tl * BAND_ROWS + BAND_ROWS - 1, y1p)
        for j in range(jr0, jr1 + 1):
            py = np.int64(j) * SUBPIXEL + half
            e0 = (cx - bx) * (py - by) - (cy - by) * (px0 - bx) + b0
            e1 = (ax - cx) * (py - cy) - (ay - cy) * (px0 - cx) + b1
            e2 = (bx - ax) * (py - ay) - (by - ay) * (px0 - ax) + b2
            # window depth is affine in i along the row: z = zrow + (i - i0) dzdx
            zrow = za + ((e1 - b1) * dz1 + (e2 - b2) * dz2) * inv_area
            for i in range(i0, i1 + 1):
                if (e0 | e1 | e2) >= 0:
                    zz = np.float32(zrow + (i - i0) * dzdx)
                    if zz < depth[j, i]:
                        depth[j, i] = zz
                        ids[j, i] = t
                e0 += s0
                e1 += s1
                e2 += s2
        tl += nbands


@njit(cache=True, error_model="numpy")
def _raster_band(band, nbands, x, y, z, area, bbox, status, sub_first, sub_count, depth,
                 ids):
    """Clear the rows of one band, then rasterize every triangle into them, in submission
    order."""
    height = depth.shape[0]
    tl = band
    while tl * BAND_ROWS < height:
        for j in range(tl * BAND_ROWS, min(tl * BAND_ROWS + BAND_ROWS, height)):
            depth[j, :] = 1.0
            ids[j, :] = -1
        tl += nbands
    for t in range(status.shape[0]):
        # a triangle is its own row; a cut one is drawn as its sub-triangles, in its place
        s = status[t]
        if s == 1:
            continue
        lo, hi = (t, t + 1) if s == 0 else (sub_first[t], sub_first[t] + sub_count[t])
        for row in range(lo, hi):
            _raster_tri(row, band, nbands, x, y, z, area, bbox, depth, ids)


@njit(cache=True, error_model="numpy", parallel=True)
def _raster_kernel(nbands, x, y, z, area, bbox, status, sub_first, sub_count, depth, ids):
    for band in prange(nbands):
        _raster_band(band, nbands, x, y, z, area, bbox, status, sub_first, sub_count, depth,
                     ids)
    return 0


def rasterize(setup: Setup, width: int, height: int, nbands: int | None = None):
    """Coverage and depth test of every triangle, in submission order.

    Returns ``(ids, depth)``: ids (H, W) int32, the winning row of ``setup`` per pixel or
    -1; depth (H, W) float32 window depth, 1.0 (the cleared value) where nothing was drawn.
    ``nbands`` defaults to the number of numba threads (rounded down to a power of two);
    any value gives the same bytes.
    """
    if nbands is None:
        nbands = numba.get_num_threads()
    nbands = 1 << (max(1, int(nbands)).bit_length() - 1)  # a power of two, at most nbands
    depth = np.empty((height, width), np.float32)  # cleared by the bands
    ids = np.empty((height, width), np.int32)
    _raster_kernel(nbands, setup.x, setup.y, setup.z, setup.area, setup.bbox,
                   setup.status, setup.sub_first, setup.sub_count, depth, ids)
    return ids, depth
