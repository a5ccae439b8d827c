"""Coverage and depth: the compiled kernels of the CPU rasterizer (SPEC section 4).

Pipeline (each step one function over arrays):

1. :func:`transform_corners`: world-space corners -> clip space (float32, as a GPU does).
2. ``clip.classify`` / ``clip.clip_triangles``: near, far and guard-band clipping.
3. :func:`setup_triangles`: perspective divide, viewport (row 0 at the top), snapping to
   1/256 pixel, winding and culling, bounding boxes. One row per sub-triangle.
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

from .clip import classify, clip_triangles

SUBPIXEL = 256  # 8 bits of sub-pixel precision, as GPUs (and llvmpipe) snap
BAND_ROWS = 8


@dataclass(frozen=True)
class Setup:
    """Window-space sub-triangles ready for rasterization; M rows.

    x, y:    (M, 3) int64 snapped window coordinates in 1/256 px, y down (row 0 at top);
             winding normalised so that ``area`` > 0 (``flip`` says corners 1, 2 swapped)
    z:       (M, 3) float64 window depth in [0, 1]
    invw:    (M, 3) float64 1 / w_clip, for perspective-correct interpolation
    area:    (M,) int64 twice the signed area in (1/256 px)^2, > 0; 0 for skipped rows
    bbox:    (M, 4) int32 xmin, xmax, ymin, ymax in pixels (inclusive); empty for skipped
    flip:    (M,) bool
    orig:    (M,) int32 original triangle index
    ref:     (M,) int32 row of ``bary`` for cut triangles, -1 for untouched ones
    bary:    (C, 3, 3) float64 weights of the original corners for each sub-vertex
    bary_np: (C, 3, 3) float64 the same for noperspective (affine) attributes
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    invw: np.ndarray
    area: np.ndarray
    bbox: np.ndarray
    flip: np.ndarray
    orig: np.ndarray
    ref: np.ndarray
    bary: np.ndarray
    bary_np: np.ndarray


@njit(cache=True)
def transform_corners(world, view_proj):
    """clip = view_proj · (p, 1) for every corner, in float32 like a vertex shader.

    world: (F, 3, 3) float32; view_proj: (4, 4) float32 -> (F, 3, 4) float32.
    """
    f = world.shape[0]
    out = np.empty((f, 3, 4), np.float32)
    m = view_proj
    for t in range(f):
        for k in range(3):
            x, y, z = world[t, k, 0], world[t, k, 1], world[t, k, 2]
            for r in range(4):
                out[t, k, r] = m[r, 0] * x + m[r, 1] * y + m[r, 2] * z + m[r, 3]
    return out


@njit(cache=True)
def _setup_one(cv, width, height, cull_back, out_x, out_y, out_z, out_iw, out_area,
               out_bbox, out_flip, o):
    """Set up one clip-space triangle cv (3, 4) into row o of the output arrays."""
    hw = 0.5 * width
    hh = 0.5 * height
    for k in range(3):
        iw = 1.0 / cv[k, 3]
        out_x[o, k] = np.int64(np.rint((cv[k, 0] * iw * hw + hw) * SUBPIXEL))
        out_y[o, k] = np.int64(np.rint((hh - cv[k, 1] * iw * hh) * SUBPIXEL))
        out_z[o, k] = cv[k, 2] * iw * 0.5 + 0.5
        out_iw[o, k] = iw
    x0, x1, x2 = out_x[o, 0], out_x[o, 1], out_x[o, 2]
    y0, y1, y2 = out_y[o, 0], out_y[o, 1], out_y[o, 2]
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    # y is down: a counter-clockwise (front) triangle of GL window space has area < 0 here
    front = area < 0
    if area == 0 or (cull_back and not front):
        out_area[o] = 0
        out_bbox[o, 0] = 1
        out_bbox[o, 1] = 0
        out_bbox[o, 2] = 1
        out_bbox[o, 3] = 0
        out_flip[o] = False
        return
    if front:
        area = -area
        out_x[o, 1], out_x[o, 2] = x2, x1
        out_y[o, 1], out_y[o, 2] = y2, y1
        out_z[o, 1], out_z[o, 2] = out_z[o, 2], out_z[o, 1]
        out_iw[o, 1], out_iw[o, 2] = out_iw[o, 2], out_iw[o, 1]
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


@njit(cache=True, parallel=True)
def _setup_kernel(clip, status, offset, sub_clip, sub_first, sub_count, width, height,
                  cull_back, out_x, out_y, out_z, out_iw, out_area, out_bbox, out_flip,
                  out_orig, out_ref):
    f = clip.shape[0]
    for t in prange(f):
        o = offset[t]
        if status[t] == 0:
            _setup_one(clip[t], width, height, cull_back, out_x, out_y, out_z, out_iw,
                       out_area, out_bbox, out_flip, o)
            out_orig[o] = t
            out_ref[o] = -1
        elif status[t] == 2:
            for s in range(sub_count[t]):
                r = sub_first[t] + s
                _setup_one(sub_clip[r], width, height, cull_back, out_x, out_y, out_z,
                           out_iw, out_area, out_bbox, out_flip, o + s)
                out_orig[o + s] = t
                out_ref[o + s] = r


def setup_triangles(clip: np.ndarray, width: int, height: int, cull_back: bool) -> Setup:
    """Clip, project, snap and cull triangles given in clip space.

    clip: (F, 3, 4) float32 -> :class:`Setup` with one row per surviving sub-triangle,
    in submission order (the order of ``clip``, sub-triangles of a cut one together).
    """
    status = classify(clip)
    cut = clip_triangles(clip, status)
    sub_count = np.zeros(len(clip), np.int64)
    sub_count[status == 0] = 1
    if cut.orig.size:
        np.add.at(sub_count, cut.orig, 1)
    sub_first = np.zeros(len(clip), np.int64)
    if cut.orig.size:
        firsts = np.flatnonzero(np.r_[True, cut.orig[1:] != cut.orig[:-1]])
        sub_first[cut.orig[firsts]] = firsts
    offset = np.cumsum(sub_count) - sub_count
    m = int(sub_count.sum())
    x = np.empty((m, 3), np.int64)
    y = np.empty((m, 3), np.int64)
    z = np.empty((m, 3), np.float64)
    iw = np.empty((m, 3), np.float64)
    area = np.empty(m, np.int64)
    bbox = np.empty((m, 4), np.int32)
    flip = np.empty(m, np.bool_)
    orig = np.empty(m, np.int32)
    ref = np.empty(m, np.int32)
    _setup_kernel(clip, status, offset, cut.clip, sub_first, sub_count, width, height,
                  cull_back, x, y, z, iw, area, bbox, flip, orig, ref)
    return Setup(x, y, z, iw, area, bbox, flip, orig, ref, cut.bary, cut.bary_np)


@njit(cache=True, inline="always")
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


@njit(cache=True)
def _raster_band(band, x, y, z, area, bbox, nbands, depth, ids):
    """Rasterize every triangle into the rows of one band (see :func:`rasterize`)."""
    m = x.shape[0]
    half = SUBPIXEL // 2
    for t in range(m):
        y0p = bbox[t, 2]
        y1p = bbox[t, 3]
        if y0p > y1p or bbox[t, 0] > bbox[t, 1]:
            continue
        # first row of this band at or after y0p
        tile = y0p // BAND_ROWS
        r = tile % nbands
        first_tile = tile + ((band - r) % nbands)
        if first_tile * BAND_ROWS > y1p:
            continue
        ax, bx, cx = x[t, 0], x[t, 1], x[t, 2]
        ay, by, cy = y[t, 0], y[t, 1], y[t, 2]
        # E0: edge 1->2 (weight of corner 0), E1: 2->0, E2: 0->1
        b0 = edge_bias(bx, by, cx, cy)
        b1 = edge_bias(cx, cy, ax, ay)
        b2 = edge_bias(ax, ay, bx, by)
        za = z[t, 0]
        dz1 = z[t, 1] - za
        dz2 = z[t, 2] - za
        inv_area = 1.0 / area[t]
        i0 = bbox[t, 0]
        i1 = bbox[t, 1]
        px0 = np.int64(i0) * SUBPIXEL + half
        tl = first_tile
        while tl * BAND_ROWS <= y1p:
            jr0 = max(tl * BAND_ROWS, y0p)
            jr1 = min(tl * BAND_ROWS + BAND_ROWS - 1, y1p)
            for j in range(jr0, jr1 + 1):
                py = np.int64(j) * SUBPIXEL + half
                e0 = (cx - bx) * (py - by) - (cy - by) * (px0 - bx) + b0
                e1 = (ax - cx) * (py - cy) - (ay - cy) * (px0 - cx) + b1
                e2 = (bx - ax) * (py - ay) - (by - ay) * (px0 - ax) + b2
                s0 = -(cy - by) * SUBPIXEL
                s1 = -(ay - cy) * SUBPIXEL
                s2 = -(by - ay) * SUBPIXEL
                for i in range(i0, i1 + 1):
                    if (e0 | e1 | e2) >= 0:
                        zz = np.float32(za + ((e1 - b1) * dz1 + (e2 - b2) * dz2) * inv_area)
                        if zz < depth[j, i]:
                            depth[j, i] = zz
                            ids[j, i] = t
                    e0 += s0
                    e1 += s1
                    e2 += s2
            tl += nbands


@njit(cache=True, parallel=True)
def _raster_kernel(x, y, z, area, bbox, nbands, depth, ids):
    for band in prange(nbands):
        _raster_band(band, x, y, z, area, bbox, nbands, depth, ids)
    return 0


def rasterize(setup: Setup, width: int, height: int, nbands: int | None = None):
    """Coverage and depth test of every sub-triangle, in order.

    Returns ``(ids, depth)``: ids (H, W) int32, the winning row of ``setup`` per pixel or
    -1; depth (H, W) float32 window depth, 1.0 (the cleared value) where nothing was drawn.
    ``nbands`` defaults to the number of numba threads; any value gives the same bytes.
    """
    if nbands is None:
        nbands = numba.get_num_threads()
    depth = np.ones((height, width), np.float32)
    ids = np.full((height, width), -1, np.int32)
    _raster_kernel(setup.x, setup.y, setup.z, setup.area, setup.bbox, max(1, nbands),
                   depth, ids)
    return ids, depth
