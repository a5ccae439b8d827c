"""Coverage and depth: the compiled kernels of the CPU rasterizer (docs/contract.md §4).

Pipeline (each step one function over arrays):

1. :func:`setup_triangles`: world-space corners -> clip space (float32, as a vertex
   shader computes it), near / far / guard-band classification, perspective divide,
   viewport (row 0 at the top), snapping to 1/256 pixel, winding and culling, bounding
   boxes: one fused pass over the triangles, which keeps only the rows that can cover a
   pixel (see :class:`Setup`). Given the shared vertices of the corners, the per-corner
   arithmetic is done once per vertex first (:func:`_vertex_part`), then the triangles
   only gather it (:func:`_setup_part_indexed`): the same results, a third less time on
   a closed mesh. The few triangles that cross a clip plane are cut by
   ``clip.clip_triangles`` and their sub-triangles set up after the others.
2. :func:`rasterize`: pixel centers at (i + 1/2, j + 1/2), integer edge functions with the
   top-left rule of GL's bottom-up rows (see :func:`edge_bias`), depth test LESS in
   float32; writes the visibility buffer (which setup row won each pixel) and the depth
   buffer. Rows are split into interleaved bands of ``BAND_ROWS`` rows, a few bands per
   thread (``BANDS_PER_THREAD``, handed out as threads come free); every band walks the
   rows in submission order, so the result is byte-identical for any number of threads.
   :func:`rasterize_depth` is the same pass for a shadow map: depth only, written with
   its rows from the bottom straight into the map (no winner buffer, no flipped copy).

Fixed point: window coordinates are integers in units of 1/256 pixel (``SUBPIXEL``); edge
functions are exact 64-bit integers, so ties are decided exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from cpu_raster.clip import GUARD, clip_triangles, point_plane_distance
from cpu_raster.threads import Workers, parts_for, run_parts, thread_count
from rasterlab.kernel_cache import ship

SUBPIXEL = 256  # 8 bits of sub-pixel precision, as GPUs (and llvmpipe) snap
BAND_ROWS = 16
SETUP_PARTS_PER_THREAD = 4  # contiguous ranges of triangles (see threads.run_parts)
BANDS_PER_THREAD = 2  # few: each band walks every row of the setup


@dataclass(frozen=True)
class Setup:
    """Window-space triangles ready for rasterization, stored compactly: only the rows
    that can cover a pixel.

    The submitted triangles were set up in P parts (contiguous ranges, in order); part p
    wrote its rows densely from row ``run_start[p]`` on, ``run_count[p]`` of them, in
    submission order. Rows past a run are never written (nor touched: an uninitialised
    array's pages cost no memory until written). A triangle that is culled, degenerate,
    outside a clip plane or covers no pixel center has no row. A triangle cut by a clip
    plane (``status`` 2) has a row with ``area`` 0 that stands for its sub-triangles: rows
    F + r (F = :attr:`n_main`, the number of submitted triangles), found through
    ``sub_first`` / ``sub_count``, drawn in its place; a sub-triangle row that covers
    nothing has an empty bounding box.

    x, y:      (M, 3) int32 snapped window coordinates in 1/256 px, y down (row 0 at the
               top), winding normalised so that ``area`` > 0 (``flip``: corners 1, 2 swapped)
    z:         (M, 3) float32 window depth in [0, 1]
    invw:      (M, 3) float32 1 / w_clip, for perspective-correct interpolation
    area:      (M,) int64 twice the area in (1/256 px)^2
    bbox:      (M, 4) int32 xmin, xmax, ymin, ymax in pixels, inclusive
    flip:      (M,) bool
    tri:       (M,) int32 the submitted triangle of each row (of a sub-triangle: the one
               it was cut from)
    run_start, run_count: (P,) int64 the runs of rows of the parts
    status:    (F,) int8: 0 inside, 1 outside a plane (dropped), 2 cut
    sub_first: (F,) int32 first sub-triangle row of a cut triangle; sub_count (F,) int32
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
    tri: np.ndarray
    run_start: np.ndarray
    run_count: np.ndarray
    status: np.ndarray
    sub_first: np.ndarray
    sub_count: np.ndarray
    bary: np.ndarray
    bary_np: np.ndarray

    @property
    def n_main(self) -> int:
        return int(self.status.shape[0])


class Viewport(NamedTuple):
    """The window the setup snaps to: width, height in pixels, and whether back faces are
    culled (the scalars of :func:`_setup_part_indexed` and :func:`_setup_sub`)."""

    width: int
    height: int
    cull_back: bool


class Vertices(NamedTuple):
    """The per-vertex half of setup (:func:`_vertex_part`), V vertices: x, y (V,) int32
    snapped window coordinates (meaningful where the vertex is inside every clip plane),
    z, invw (V,) float32 window depth and 1 / w_clip, code (V,) int8 the outcode."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    invw: np.ndarray
    code: np.ndarray


class Rows(NamedTuple):
    """The per-row arrays of a :class:`Setup` (M rows), as the setup kernels write them and
    :func:`_raster_band` reads them: x, y, z, invw, area, bbox, flip, tri."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    invw: np.ndarray
    area: np.ndarray
    bbox: np.ndarray
    flip: np.ndarray
    tri: np.ndarray


class Runs(NamedTuple):
    """Where :func:`_raster_band` finds a :class:`Setup`'s rows: the parts' runs
    (run_start, run_count) and the cut triangles' sub-triangle rows (sub_first, sub_count)."""

    run_start: np.ndarray
    run_count: np.ndarray
    sub_first: np.ndarray
    sub_count: np.ndarray


@njit(cache=True, error_model="numpy", inline="always")
def _matrix(m):
    """A (4, 4) float32 matrix as a 16-tuple, row-major (held in registers by the kernels,
    which then pass no array to their per-triangle helpers: each such pass would cost a
    reference-count update, an atomic operation, per triangle)."""
    return (m[0, 0], m[0, 1], m[0, 2], m[0, 3], m[1, 0], m[1, 1], m[1, 2], m[1, 3],
            m[2, 0], m[2, 1], m[2, 2], m[2, 3], m[3, 0], m[3, 1], m[3, 2], m[3, 3])


@njit(cache=True, error_model="numpy", inline="always")
def _corner_clip(x, y, z, m):
    """m · (x, y, z, 1) as a float32 4-tuple, as a vertex shader computes it (m: the
    16-tuple of :func:`_matrix`; x, y, z float32)."""
    return (m[0] * x + m[1] * y + m[2] * z + m[3],
            m[4] * x + m[5] * y + m[6] * z + m[7],
            m[8] * x + m[9] * y + m[10] * z + m[11],
            m[12] * x + m[13] * y + m[14] * z + m[15])


def transform_corners(world: np.ndarray, view_proj: np.ndarray) -> np.ndarray:
    """Clip coordinates (F, 3, 4) float32 of world corners (F, 3, 3) float32."""
    return _transform_corners(np.ascontiguousarray(world, np.float32),
                              np.ascontiguousarray(view_proj, np.float32))


@njit(cache=True, error_model="numpy")
def _transform_corners(world, m):
    f = world.shape[0]
    mt = _matrix(m)
    out = np.empty((f, 3, 4), np.float32)
    for t in range(f):
        for corner in range(3):
            c = _corner_clip(world[t, corner, 0], world[t, corner, 1], world[t, corner, 2], mt)
            out[t, corner, 0], out[t, corner, 1], out[t, corner, 2], out[t, corner, 3] = c
    return out


@njit(cache=True, error_model="numpy", inline="always")
def _outcode(c):
    """Bit p set where the clip-space 4-tuple c is outside clip plane p (0..5, as
    :func:`~cpu_raster.clip.point_plane_distance` numbers them)."""
    return ((point_plane_distance(c, 0) < 0.0) | ((point_plane_distance(c, 1) < 0.0) << 1)
            | ((point_plane_distance(c, 2) < 0.0) << 2)
            | ((point_plane_distance(c, 3) < 0.0) << 3)
            | ((point_plane_distance(c, 4) < 0.0) << 4)
            | ((point_plane_distance(c, 5) < 0.0) << 5))


@njit(cache=True, error_model="numpy", inline="always")
def _inside(c):
    """True where the clip-space 4-tuple c is inside every clip plane: |x|, |y| <= G w and
    |z| <= w, which is exactly no bit of :func:`_outcode` set for finite coordinates (a
    difference of two floats has the sign of their order). NaN gives False, which leaves
    the decision to the outcodes."""
    g = GUARD * c[3]
    return max(abs(c[0]), abs(c[1])) <= g and abs(c[2]) <= c[3]


@njit(cache=True, error_model="numpy", inline="always")
def _window(c, hw, hh):
    """A clip-space 4-tuple -> (x, y) snapped to 1/256 px (row 0 at the top), window z in
    [0, 1], and 1 / w."""
    iw = 1.0 / np.float64(c[3])
    x = np.int64(np.rint((c[0] * iw * hw + hw) * SUBPIXEL))
    y = np.int64(np.rint((hh - c[1] * iw * hh) * SUBPIXEL))
    return x, y, c[2] * iw * 0.5 + 0.5, iw


@njit(cache=True, error_model="numpy", inline="always")
def _setup_snapped(c0, c1, c2, width, height, cull_back):
    """Set up one triangle from its corners in window space, each a tuple (x, y, z, w) as
    :func:`_window` makes it (x, y int64 snapped, z, w = 1 / w_clip).

    Returns (area, xs, ys, zs, iws, box, front): area 0 for a triangle that is not drawn
    (degenerate or culled; the rest is then meaningless), else twice its area in
    (1/256 px)^2, made positive by swapping corners 1 and 2 when ``front``; xs, ys the
    snapped corners, zs the window depths, iws the 1 / w; box (xmin, xmax, ymin, ymax) in
    pixels, inclusive.
    """
    x0, y0, z0, w0 = c0
    x1, y1, z1, w1 = c1
    x2, y2, z2, w2 = c2
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    # y is down: a counter-clockwise (front) triangle of GL window space has area < 0 here
    front = area < 0
    if cull_back and not front:
        area = np.int64(0)
    if front:
        area = -area
        x1, x2 = x2, x1
        y1, y2 = y2, y1
        z1, z2 = z2, z1
        w1, w2 = w2, w1
    half = SUBPIXEL // 2
    xmin = min(x0, min(x1, x2))
    xmax = max(x0, max(x1, x2))
    ymin = min(y0, min(y1, y2))
    ymax = max(y0, max(y1, y2))
    # pixel i has its center at SUBPIXEL * i + half
    box = (max((xmin - half + SUBPIXEL - 1) // SUBPIXEL, 0),
           min((xmax - half) // SUBPIXEL, width - 1),
           max((ymin - half + SUBPIXEL - 1) // SUBPIXEL, 0),
           min((ymax - half) // SUBPIXEL, height - 1))
    return area, (x0, x1, x2), (y0, y1, y2), (z0, z1, z2), (w0, w1, w2), box, front


@njit(cache=True, error_model="numpy", inline="always")
def _setup_one(c0, c1, c2, width, height, cull_back):
    """Set up one triangle of clip-space 4-tuples (float64): :func:`_window` of each corner,
    then :func:`_setup_snapped`."""
    hw = 0.5 * width
    hh = 0.5 * height
    return _setup_snapped(_window(c0, hw, hh), _window(c1, hw, hh), _window(c2, hw, hh),
                          width, height, cull_back)


@njit(cache=True, error_model="numpy", nogil=True)
def _vertex_part(part, parts, positions, m, width, height, vx, vy, vz, viw, vcode):
    """The per-vertex half of setup, for vertices part of ``parts`` (contiguous ranges):
    clip space as :func:`_corner_clip` computes it, its outcode (:func:`_outcode`) into
    ``vcode`` (V,) int8, and :func:`_window` into ``vx``, ``vy`` (V,) int32 (meaningful
    where the vertex is inside every plane, the only case they are read), ``vz``, ``viw``
    (V,) float32, the values a triangle's row stores. positions: (V, 3) float32 world."""
    n = positions.shape[0]
    mt = _matrix(m)
    hw = 0.5 * width
    hh = 0.5 * height
    for v in range(n * part // parts, n * (part + 1) // parts):
        p = _corner_clip(positions[v, 0], positions[v, 1], positions[v, 2], mt)
        vcode[v] = 0 if _inside(p) else _outcode(p)
        # float32 -> float64 is exact: the corner keeps its float32 values
        c = (np.float64(p[0]), np.float64(p[1]), np.float64(p[2]), np.float64(p[3]))
        x, y_, z_, w_ = _window(c, hw, hh)
        vx[v] = x
        vy[v] = y_
        vz[v] = z_
        viw[v] = w_


@njit(cache=True, error_model="numpy", nogil=True)
def _setup_part_indexed(part, parts, corners, verts, view, status, run_count, rows):
    """The per-triangle half of setup for triangles whose corners are vertices
    ``corners`` (F, 3) int32 of :func:`_vertex_part`'s arrays (:class:`Vertices`), range
    part of ``parts``, in the :class:`Viewport` ``view``, into the :class:`Rows` ``rows``
    (see :class:`Setup`): each gets its ``status`` (0 inside every clip plane, 1 outside
    one: dropped, 2 crossing one: cut, from the corners' outcodes); those that can cover a
    pixel get a row (:func:`_setup_snapped`), written densely from the first row of the
    range on, and a cut one a stand-in row (area 0); ``run_count[part]`` is how many rows
    were written. Each vertex's arithmetic is done once for all its triangles."""
    # the bundles' arrays as locals, taken out once (see :func:`_raster_band`)
    vx, vy, vz, viw, vcode = verts
    width, height, cull_back = view
    x, y, z, iw, area, bbox, flip, tri = rows
    n = corners.shape[0]
    lo = n * part // parts
    out = lo
    for q in range(lo, n * (part + 1) // parts):
        k0, k1, k2 = corners[q, 0], corners[q, 1], corners[q, 2]
        o0, o1, o2 = vcode[k0], vcode[k1], vcode[k2]
        st = 1 if o0 & o1 & o2 else (2 if o0 | o1 | o2 else 0)
        status[q] = st
        if st == 1:
            continue
        tri[out] = q
        if st == 2:
            area[out] = 0
            out += 1
            continue
        a, xs, ys, zs, ws, box, front = _setup_snapped(
            (np.int64(vx[k0]), np.int64(vy[k0]), vz[k0], viw[k0]),
            (np.int64(vx[k1]), np.int64(vy[k1]), vz[k1], viw[k1]),
            (np.int64(vx[k2]), np.int64(vy[k2]), vz[k2], viw[k2]), width, height, cull_back)
        if a == 0 or box[0] > box[1] or box[2] > box[3]:
            continue
        area[out] = a
        flip[out] = front
        x[out, 0], x[out, 1], x[out, 2] = xs
        y[out, 0], y[out, 1], y[out, 2] = ys
        z[out, 0], z[out, 1], z[out, 2] = zs
        iw[out, 0], iw[out, 1], iw[out, 2] = ws
        bbox[out, 0], bbox[out, 1], bbox[out, 2], bbox[out, 3] = box
        out += 1
    run_count[part] = out - lo


@njit(cache=True, error_model="numpy")
def _setup_sub(sub_clip, sub_tri, first, view, rows):
    """Set up the sub-triangles of the cut triangles, from their clip-space corners
    ``sub_clip[r]`` (R, 3, 4) float64 and their submitted triangles ``sub_tri[r]``, into
    rows first + r of the :class:`Rows` ``rows``, each written (one that covers nothing
    gets area 0 and an empty box), in the :class:`Viewport` ``view``.
    The row is stored as :func:`_setup_part_indexed` stores one, written out in both: a
    helper given the arrays would update their reference counts per triangle."""
    width, height, cull_back = view
    x, y, z, iw, area, bbox, flip, tri = rows
    for q in range(sub_clip.shape[0]):
        out = first + q
        tri[out] = sub_tri[q]
        c0 = (sub_clip[q, 0, 0], sub_clip[q, 0, 1], sub_clip[q, 0, 2], sub_clip[q, 0, 3])
        c1 = (sub_clip[q, 1, 0], sub_clip[q, 1, 1], sub_clip[q, 1, 2], sub_clip[q, 1, 3])
        c2 = (sub_clip[q, 2, 0], sub_clip[q, 2, 1], sub_clip[q, 2, 2], sub_clip[q, 2, 3])
        a, xs, ys, zs, ws, box, front = _setup_one(c0, c1, c2, width, height, cull_back)
        if a == 0 or box[0] > box[1] or box[2] > box[3]:
            area[out] = 0
            bbox[out, 0], bbox[out, 1], bbox[out, 2], bbox[out, 3] = 1, 0, 1, 0
            flip[out] = False
            continue
        area[out] = a
        flip[out] = front
        x[out, 0], x[out, 1], x[out, 2] = xs
        y[out, 0], y[out, 1], y[out, 2] = ys
        z[out, 0], z[out, 1], z[out, 2] = zs
        iw[out, 0], iw[out, 1], iw[out, 2] = ws
        bbox[out, 0], bbox[out, 1], bbox[out, 2], bbox[out, 3] = box


SUB_RESERVE = 8192  # rows set aside for sub-triangles; more cost one copy of the arrays


def _allocate(rows: int) -> Rows:
    """Uninitialised per-row setup arrays (:class:`Rows`)."""
    return Rows(np.empty((rows, 3), np.int32), np.empty((rows, 3), np.int32),
            np.empty((rows, 3), np.float32), np.empty((rows, 3), np.float32),
            np.empty(rows, np.int64), np.empty((rows, 4), np.int32), np.empty(rows, np.bool_),
            np.empty(rows, np.int32))


def drawn_triangles(setup: Setup, n: int) -> np.ndarray:
    """(n,) bool: whether submitted triangle i has a row in ``setup`` (a triangle cut by a
    clip plane has one, standing for its sub-triangles): the triangles whose corners the
    fragment stage can read. The rows of the parts' runs only (the rows past them are
    never written)."""
    live = np.zeros(n, np.bool_)
    for start, count in zip(setup.run_start.tolist(), setup.run_count.tolist(), strict=True):
        live[setup.tri[start:start + count]] = True
    return live


def empty_setup() -> Setup:
    """A Setup of no triangles, typed exactly as :func:`setup_triangles` returns one (so
    kernels can be compiled for it without drawing anything)."""
    return Setup(*_allocate(0), np.zeros(1, np.int64), np.zeros(1, np.int64),
                 np.zeros(0, np.int8), np.zeros(0, np.int32), np.zeros(0, np.int32),
                 np.zeros((0, 3, 3)), np.zeros((0, 3, 3)))


def setup_triangles(world: np.ndarray, view_proj: np.ndarray, width: int, height: int,
                    cull_back: bool, *, positions: np.ndarray | None = None,
                    corners: np.ndarray | None = None,
                    workers: Workers | None = None) -> Setup:
    """Transform, clip, project, snap and cull triangles given by their world corners.

    Parameters
    ----------
    world : (F, 3, 3) float32
        The world corners of the F submitted triangles.
    view_proj : (4, 4) float32
        The projection times the view matrix (world -> clip space).
    width, height : int
        The viewport in pixels.
    cull_back : bool
        Drop the triangles whose window winding is clockwise.
    positions : (V, 3) float32, optional
        With ``corners``: the same corners as shared vertices (world ==
        positions[corners]), so that each vertex is transformed and snapped once rather
        than once per triangle, with the same results.
    corners : (F, 3) int32, optional
        Each triangle's vertex indices into ``positions``.
    workers : Workers, optional
        The threads to use (see :func:`~cpu_raster.threads.run_parts`).

    Returns
    -------
    Setup
        The rows that can cover a pixel, sub-triangles of the clipped ones after the
        others (see :class:`Setup` for its arrays' shapes and dtypes).
    """
    world = np.ascontiguousarray(world, np.float32)
    m = np.ascontiguousarray(view_proj, np.float32)
    f = world.shape[0]
    parts = parts_for(thread_count(), SETUP_PARTS_PER_THREAD)
    status = np.empty(f, np.int8)
    run_count = np.zeros(parts, np.int64)
    run_start = np.array([f * p // parts for p in range(parts)], np.int64)
    arrays = _allocate(f + SUB_RESERVE)
    if positions is None or corners is None:  # every corner its own vertex
        positions = world.reshape(-1, 3)
        corners = np.arange(3 * f, dtype=np.int32).reshape(f, 3)
    positions = np.ascontiguousarray(positions, np.float32)
    corners = np.ascontiguousarray(corners, np.int32)
    nv = positions.shape[0]
    verts = Vertices(np.empty(nv, np.int32), np.empty(nv, np.int32), np.empty(nv, np.float32),
                     np.empty(nv, np.float32), np.empty(nv, np.int8))
    view = Viewport(int(width), int(height), bool(cull_back))
    run_parts(_vertex_part, parts, positions, m, width, height, *verts, workers=workers)
    run_parts(_setup_part_indexed, parts, corners, verts, view, status, run_count, arrays,
              workers=workers)
    cand = np.flatnonzero(status == 2)
    cut = clip_triangles(transform_corners(world[cand], m)) if cand.size else None
    n_sub = 0 if cut is None else len(cut.orig)
    sub_first = np.zeros(f, np.int32)
    sub_count = np.zeros(f, np.int32)
    bary = bary_np = np.zeros((0, 3, 3))
    if cut is not None:
        if n_sub > SUB_RESERVE:
            arrays = Rows(*(np.concatenate([a[:f], np.empty((n_sub,) + a.shape[1:], a.dtype)])
                            for a in arrays))
        sub_tri = cand[cut.orig].astype(np.int32)  # cut.orig indexes ``cand``
        _setup_sub(cut.clip, sub_tri, f, view, arrays)
        starts = np.flatnonzero(np.r_[True, sub_tri[1:] != sub_tri[:-1]])
        sub_first[sub_tri[starts]] = f + starts
        np.add.at(sub_count, sub_tri, 1)
        bary, bary_np = cut.bary, cut.bary_np
    rows = tuple(a[:f + n_sub] for a in arrays)
    return Setup(*rows, run_start, run_count, status, sub_first, sub_count, bary, bary_np)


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


@njit(cache=True, error_model="numpy", nogil=True)
def _raster_band(band, nbands, rows, runs, depth, ids, bottom_up):
    """Clear the rows of one band, then rasterize every row of the setup (its :class:`Rows`
    and :class:`Runs`) into them, in submission order (the runs in order; see
    :class:`Setup`). ``ids`` of shape (0, 0): depth only (no winner is kept);
    ``bottom_up``: picture row j is written to row H - 1 - j of ``depth`` (GL's order, as
    a shadow map is stored), with the same coverage and depths.

    The loop over a triangle's pixels is written out here rather than in a helper: a helper
    given the arrays would update their reference counts (atomic operations) per triangle.
    For the same reason the bundles' arrays are taken out once, here, into locals.
    """
    x, y, z, _, area, bbox, _, tri = rows
    run_start, run_count, sub_first, sub_count = runs
    height = depth.shape[0]
    keep_ids = ids.shape[0] > 0
    half = SUBPIXEL // 2
    # the band owns the tiles (runs of BAND_ROWS rows) band, band + nbands, band + 2 nbands...
    tile = band
    while tile * BAND_ROWS < height:
        for jp in range(tile * BAND_ROWS, min(tile * BAND_ROWS + BAND_ROWS, height)):
            j = height - 1 - jp if bottom_up else jp  # the row of depth (and of ids)
            depth[j, :] = 1.0
            if keep_ids:
                ids[j, :] = -1
        tile += nbands
    for p in range(run_start.shape[0]):
        for row in range(run_start[p], run_start[p] + run_count[p]):
            # a cut triangle's row stands for its sub-triangles, drawn in its place
            if area[row] == 0:
                lo = np.int64(sub_first[tri[row]])
                hi = lo + sub_count[tri[row]]
            else:
                lo, hi = row, row + 1
            for t in range(lo, hi):
                y0p = bbox[t, 2]
                y1p = bbox[t, 3]
                if y0p > y1p or bbox[t, 0] > bbox[t, 1]:
                    continue
                # first tile of this band at or after row y0p; nbands is a power of two, so the
                # band of a tile is tile & (nbands - 1), without a division
                top_tile = y0p // BAND_ROWS
                first_tile = top_tile + ((band - (top_tile & (nbands - 1))) & (nbands - 1))
                if first_tile * BAND_ROWS > y1p:
                    continue
                ax, bx, cx = np.int64(x[t, 0]), np.int64(x[t, 1]), np.int64(x[t, 2])
                ay, by, cy = np.int64(y[t, 0]), np.int64(y[t, 1]), np.int64(y[t, 2])
                # E0: edge 1->2 (weight of corner 0), E1: 2->0, E2: 0->1
                b0 = edge_bias(bx, by, cx, cy)
                b1 = edge_bias(cx, cy, ax, ay)
                b2 = edge_bias(ax, ay, bx, by)
                # window depth (0..1) of corner 0, and of corners 1, 2 relative to it
                win_z0 = np.float64(z[t, 0])
                win_dz1 = z[t, 1] - win_z0
                win_dz2 = z[t, 2] - win_z0
                inv_area = 1.0 / area[t]
                i0 = bbox[t, 0]
                i1 = bbox[t, 1]
                px0 = np.int64(i0) * SUBPIXEL + half
                s0 = -(cy - by) * SUBPIXEL
                s1 = -(ay - cy) * SUBPIXEL
                s2 = -(by - ay) * SUBPIXEL
                win_dzdx = (s1 * win_dz1 + s2 * win_dz2) * inv_area
                tile = first_tile
                while tile * BAND_ROWS <= y1p:
                    jr0 = max(tile * BAND_ROWS, y0p)
                    jr1 = min(tile * BAND_ROWS + BAND_ROWS - 1, y1p)
                    for jp in range(jr0, jr1 + 1):  # the picture's rows, top-down
                        py = np.int64(jp) * SUBPIXEL + half
                        j = height - 1 - jp if bottom_up else jp  # the row of depth and ids
                        e0 = (cx - bx) * (py - by) - (cy - by) * (px0 - bx) + b0
                        e1 = (ax - cx) * (py - cy) - (ay - cy) * (px0 - cx) + b1
                        e2 = (bx - ax) * (py - ay) - (by - ay) * (px0 - ax) + b2
                        # window depth is affine in i along the row:
                        # win_z = win_zrow + (i - i0) win_dzdx
                        win_zrow = win_z0 + ((e1 - b1) * win_dz1 + (e2 - b2) * win_dz2) * inv_area
                        for i in range(i0, i1 + 1):
                            if (e0 | e1 | e2) >= 0:
                                win_z = np.float32(win_zrow + (i - i0) * win_dzdx)
                                if win_z < depth[j, i]:
                                    depth[j, i] = win_z
                                    if keep_ids:
                                        ids[j, i] = t
                            e0 += s0
                            e1 += s1
                            e2 += s2
                    tile += nbands


def rasterize(setup: Setup, width: int, height: int, nbands: int | None = None, *,
              workers: Workers | None = None):
    """Coverage and depth test of every triangle, in submission order.

    Parameters
    ----------
    setup : Setup
        The rows of :func:`setup_triangles` for this viewport.
    width, height : int
        W and H, the viewport in pixels.
    nbands : int, optional
        The bands of rows to deal out to the threads (default ``BANDS_PER_THREAD`` per
        thread, see :func:`~cpu_raster.threads.thread_count`), rounded down to a power of
        two; any value gives the same bytes.
    workers : Workers, optional
        The threads to use (see :func:`~cpu_raster.threads.run_parts`).

    Returns
    -------
    ids : (H, W) int32
        The winning row of ``setup`` per pixel, -1 where nothing was drawn.
    depth : (H, W) float32
        The window depth in [0, 1], 1.0 (the cleared value) where nothing was drawn.
    """
    depth = np.empty((height, width), np.float32)  # cleared by the bands
    ids = np.empty((height, width), np.int32)
    _run_bands(setup, nbands, depth, ids, False, workers)
    return ids, depth


def rasterize_depth(setup: Setup, out: np.ndarray, *, workers: Workers | None = None) -> None:
    """:func:`rasterize`'s depth alone, written into ``out`` (H, W) float32 C-contiguous
    with its rows from the BOTTOM (row 0 is the picture's last row: GL's order, a shadow
    map's), the same numbers as ``rasterize(setup, W, H)[1][::-1]``: no winner is kept
    and no second buffer made (a shadow map's pass, :func:`cpu_raster.shadow.shadow_maps`).
    """
    _run_bands(setup, None, out, np.empty((0, 0), np.int32), True, workers)


def _run_bands(setup: Setup, nbands: int | None, depth: np.ndarray, ids: np.ndarray,
               bottom_up: bool, workers: Workers | None) -> None:
    """:func:`_raster_band` over ``nbands`` bands (None: ``BANDS_PER_THREAD`` per thread;
    rounded down to a power of two) on the threads, into ``depth`` and ``ids``."""
    if nbands is None:
        nbands = parts_for(thread_count(), BANDS_PER_THREAD)
    nbands = 1 << (max(1, int(nbands)).bit_length() - 1)  # a power of two, at most nbands
    rows = Rows(setup.x, setup.y, setup.z, setup.invw, setup.area, setup.bbox, setup.flip,
                setup.tri)
    runs = Runs(setup.run_start, setup.run_count, setup.sub_first, setup.sub_count)
    run_parts(_raster_band, nbands, rows, runs, depth, ids, bottom_up, workers=workers)


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
