"""The course mode on the CPU (docs/contract.md §7): the labs' pictures, pixel for pixel.

Stages, each a switch of the mistakes it can make (a bit set of
:data:`rasterlab.course.conventions.MISTAKES`, so that ``rasterlab explain`` turns them on one at a
time and in pairs and re-uses the stages a mistake does not change):

1. :func:`rasterize` (fill): every integer pixel (x, y) of each triangle's bounding box,
   the labs' barycentric formulas in float64, edges inclusive (>= 0), a z-buffer on the
   interpolated camera z (initial +inf, drawn where z < zbuf), triangles in file order.
   The result is a visibility buffer: the winning triangle and its (l0, l1) per pixel.
   Mistakes: ``pixel-centers``, ``no-zbuffer``, ``zbuffer-reversed`` (here) and the
   culling ones (in :func:`rasterlab.course.conventions.drawn_faces`).
2. :func:`shade`: flat / Gouraud / Phong by the lecture's formulas, texel
   tex[int(h v), int(w u)] of the flipped texture, clamped, ``np.clip(..).astype(uint8)``.
   Mistakes: ``light-sign``, ``no-clamp``, ``unnormalized-normals``,
   ``flat-instead-of-gouraud``, ``texture-not-flipped``, ``uv-swapped``,
   ``perspective-correct``.
3. :func:`finish`: the final flip (``no-final-flip``) and ``transposed``.

Wireframe (the labs' integer Bresenham) and points are :func:`draw_lines` and
:func:`draw_points`. The GLSL of the GPU reference (shaders/course.*) has a twin here of
each of its functions, of the same name: :func:`course_cos`, :func:`course_texel`,
:func:`course_quantize`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from rasterlab.course.catalogue import BIT, mistake_bits
from rasterlab.course.conventions import CoursePrepared, drawn_faces, face_normals, project
from rasterlab.enums import Mode, Shading
from rasterlab.frame import Frame
from rasterlab.kernel_cache import ship

# the kernels' switches (the bits of rasterlab.course.conventions.BIT, as plain ints for numba)
TEXTURE_NOT_FLIPPED = BIT["texture-not-flipped"]
UV_SWAPPED = BIT["uv-swapped"]
LIGHT_SIGN = BIT["light-sign"]
NO_CLAMP = BIT["no-clamp"]
UNNORMALIZED = BIT["unnormalized-normals"]
FLAT_INSTEAD = BIT["flat-instead-of-gouraud"]
PERSPECTIVE_CORRECT = BIT["perspective-correct"]
Z_LESS, Z_NONE, Z_GREATER = 0, 1, 2
FAR_LIMIT = 1e5  # px: a line end point farther than this from the image is not drawn
# Filling a wide triangle tests, per row, only the pixels between where its three edges
# cross the row, SPAN_MARGIN px wider on each side; every pixel tested still gets the
# labs' exact test, so the bytes are the same. The crossing of an edge with a slope
# |dy| < SPAN_MIN_SLOPE px per row is not used (the whole row is tested): there float64
# rounding of the labs' l_i could move the crossing by more than the margin; above it,
# by less than 1e-3 px for coordinates up to 1e5 px.
SPAN_MIN_WIDTH = 8.0
SPAN_MIN_SLOPE = 1e-3
SPAN_MARGIN = 2.0

# the shading codes as plain ints (compile-time constants of the kernels)
FLAT = int(Shading.FLAT)
GOURAUD = int(Shading.GOURAUD)


@dataclass(frozen=True, eq=False)
class Visibility:
    """The fill stage's result (rows with v counted from the bottom, as the labs' img[v, u]).

    ids:   (H, W) int64 the winning triangle, -1 where none
    l0,l1: (H, W) float64 its barycentric coordinates at the pixel (l2 = 1 - l0 - l1)
    z:     (H, W) float64 its interpolated camera z (+-inf where none)
    """

    ids: np.ndarray
    l0: np.ndarray
    l1: np.ndarray
    z: np.ndarray


# ----------------------------------------------------------------------------- fill


@njit(cache=True)
def lab_den(x0, y0, x1, y1, x2, y2):
    """The labs' denominator of l0 and l1: (x0 - x2)(y1 - y2) - (x1 - x2)(y0 - y2) (0 for a
    triangle of zero area, which is not filled). Used by :func:`_fill` and the trace."""
    return (x0 - x2) * (y1 - y2) - (x1 - x2) * (y0 - y2)


@njit(cache=True)
def lab_barycentric(x, y, x0, y0, x1, y1, x2, y2, den):
    """The labs' barycentric coordinates of the point (x, y) in the triangle of screen
    corners (x_i, y_i), ``den`` = :func:`lab_den` of them:
    l0 = ((x - x2)(y1 - y2) - (x1 - x2)(y - y2)) / den,
    l1 = ((x0 - x2)(y - y2) - (x - x2)(y0 - y2)) / den, l2 = 1 - l0 - l1 (float64, in this
    order). -> (l0, l1, l2). Used by :func:`_fill` and the trace."""
    l0 = ((x - x2) * (y1 - y2) - (x1 - x2) * (y - y2)) / den
    l1 = ((x0 - x2) * (y - y2) - (x - x2) * (y0 - y2)) / den
    return l0, l1, 1.0 - l0 - l1


@njit(cache=True)
def lab_blend(l0, l1, l2, a0, a1, a2):
    """An attribute interpolated with the screen-space barycentric coordinates:
    l0 a0 + l1 a1 + l2 a2 (summed left to right). The z of :func:`_fill`, and Gouraud's
    intensity, Phong's normal and the uv of :func:`shade_course` (and of the trace)."""
    return l0 * a0 + l1 * a1 + l2 * a2


@njit(cache=True)
def _fill(u, v, zc, faces, keep, offset, zmode, ids, b0, b1, zbuf):
    """Fill every kept triangle (file order) into ids, b0, b1, zbuf (H, W), in place.
    u, v, zc (P,) float64 screen positions and camera z of the vertices; faces (F, 3)."""
    h, w = ids.shape
    for f in range(faces.shape[0]):
        if not keep[f]:
            continue
        i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
        x0, y0, z0 = u[i0], v[i0], zc[i0]
        x1, y1, z1 = u[i1], v[i1], zc[i1]
        x2, y2, z2 = u[i2], v[i2], zc[i2]
        if not (math.isfinite(x0) and math.isfinite(x1) and math.isfinite(x2)
                and math.isfinite(y0) and math.isfinite(y1) and math.isfinite(y2)):
            continue
        den = lab_den(x0, y0, x1, y1, x2, y2)
        if den == 0.0:
            continue  # zero area: the labs' division has no result
        xmin = max(math.floor(min(x0, x1, x2)), 0.0)
        xmax = min(math.ceil(max(x0, x1, x2)), w - 1.0)
        ymin = max(math.floor(min(y0, y1, y2)), 0.0)
        ymax = min(math.ceil(max(y0, y1, y2)), h - 1.0)
        if xmin > xmax or ymin > ymax:
            continue
        spans = xmax - xmin > SPAN_MIN_WIDTH
        a0, a1, a2 = y1 - y2, y2 - y0, y0 - y1  # d(numerator of l_i) / dx
        up = den > 0.0
        for yi in range(int(ymin), int(ymax) + 1):
            y = yi + offset
            lo, hi = xmin, xmax
            if spans:  # the row's pixels that can be inside, with SPAN_MARGIN to spare
                if abs(a0) >= SPAN_MIN_SLOPE:
                    xs = x2 + (x1 - x2) * (y - y2) / (y1 - y2) - offset
                    if (a0 > 0.0) == up:
                        lo = max(lo, math.floor(xs) - SPAN_MARGIN)
                    else:
                        hi = min(hi, math.ceil(xs) + SPAN_MARGIN)
                if abs(a1) >= SPAN_MIN_SLOPE:
                    xs = x2 + (x0 - x2) * (y - y2) / (y0 - y2) - offset
                    if (a1 > 0.0) == up:
                        lo = max(lo, math.floor(xs) - SPAN_MARGIN)
                    else:
                        hi = min(hi, math.ceil(xs) + SPAN_MARGIN)
                if abs(a2) >= SPAN_MIN_SLOPE:
                    xs = x0 + (x1 - x0) * (y - y0) / (y1 - y0) - offset
                    if (a2 > 0.0) == up:
                        lo = max(lo, math.floor(xs) - SPAN_MARGIN)
                    else:
                        hi = min(hi, math.ceil(xs) + SPAN_MARGIN)
                if lo > hi:
                    continue
            for xi in range(int(lo), int(hi) + 1):
                x = xi + offset
                l0, l1, l2 = lab_barycentric(x, y, x0, y0, x1, y1, x2, y2, den)
                if l0 >= 0.0 and l1 >= 0.0 and l2 >= 0.0:
                    z = lab_blend(l0, l1, l2, z0, z1, z2)
                    if zmode == Z_NONE or (zmode == Z_LESS and z < zbuf[yi, xi]) or (
                            zmode == Z_GREATER and z > zbuf[yi, xi]):
                        zbuf[yi, xi] = z
                        ids[yi, xi] = f
                        b0[yi, xi] = l0
                        b1[yi, xi] = l1


def rasterize(prep: CoursePrepared, mistakes: int = 0) -> Visibility:
    """The fill stage (see the module docstring), with the raster and culling mistakes of
    the bit set ``mistakes``."""
    u, v = project(prep)
    h, w = prep.height, prep.width
    zmode = Z_LESS
    if mistakes & BIT["no-zbuffer"]:
        zmode = Z_NONE
    elif mistakes & BIT["zbuffer-reversed"]:
        zmode = Z_GREATER
    ids = np.full((h, w), -1, np.int64)
    b0 = np.zeros((h, w))
    b1 = np.zeros((h, w))
    zbuf = np.full((h, w), -np.inf if zmode == Z_GREATER else np.inf)
    offset = 0.5 if mistakes & BIT["pixel-centers"] else 0.0
    _fill(u, v, np.ascontiguousarray(prep.vertices[:, 2]), prep.faces,
          drawn_faces(prep, mistakes), offset, zmode, ids, b0, b1, zbuf)
    return Visibility(ids, b0, b1, zbuf)


# ----------------------------------------------------------------------------- shading


@njit(cache=True)
def course_cos(nx, ny, nz, lx, ly, lz, normalized):
    """cos(n, l) = (n . l) / (|n| |l|), the lectures' l . n / (||l|| ||n||); without
    ``normalized`` (the mistake ``unnormalized-normals``) just n . l. A zero normal (a
    degenerate triangle) gives 0: unlit (the labs' numpy gives NaN there, which their
    uint8 cast makes 0 on x86)."""
    d = nx * lx + ny * ly + nz * lz
    if not normalized:
        return d
    s = math.sqrt(nx * nx + ny * ny + nz * nz) * math.sqrt(lx * lx + ly * ly + lz * lz)
    return d / s if s > 0.0 else 0.0


@njit(cache=True)
def course_texel(s, n):
    """The texel index of a coordinate s along an axis of n texels (s = h v for the row,
    w u for the column): Python's int() (truncation toward 0), clamped to 0 .. n - 1."""
    if s != s:
        return 0
    s = min(max(s, -1.0), float(n))  # int() of it is then clamped the same way
    return min(max(int(s), 0), n - 1)


@njit(cache=True)
def course_quantize(value, clamp):
    """A color channel to 8 bits: np.clip(value, 0, 255).astype(np.uint8) (truncation);
    without ``clamp`` (the mistake ``no-clamp``) the uint8 wrap-around of the truncated
    value (int(value) mod 256). NaN gives 0."""
    if value != value:
        return 0
    if clamp:
        return int(min(max(value, 0.0), 255.0))
    value = min(max(value, -9.0e18), 9.0e18)
    return int(value) & 255


@njit(cache=True)
def _cosines(normals, fnorm, light, normalized, corner_cos, face_cos):
    """The per-triangle part of the lighting, once: corner_cos (F, 3) = cos(n_i, l) (the
    Gouraud vertex stage), face_cos (F,) = cos(n_face, l) (flat)."""
    lx, ly, lz = light[0], light[1], light[2]
    for f in range(normals.shape[0]):
        for i in range(3):
            corner_cos[f, i] = course_cos(normals[f, i, 0], normals[f, i, 1],
                                          normals[f, i, 2], lx, ly, lz, normalized)
        face_cos[f] = course_cos(fnorm[f, 0], fnorm[f, 1], fnorm[f, 2], lx, ly, lz,
                                 normalized)


class Surface(NamedTuple):
    """What :func:`shade_course` reads per triangle (F of them) and vertex: faces (F, 3) the
    vertex indices, vz (P,) float64 the vertices' camera z, normals (F, 3, 3) the corner
    normals, corner_cos (F, 3) and face_cos (F,) of :func:`_cosines`, uvs (F, 3, 2),
    tri_object (F,) the object of each triangle."""

    faces: np.ndarray
    vz: np.ndarray
    normals: np.ndarray
    corner_cos: np.ndarray
    face_cos: np.ndarray
    uvs: np.ndarray
    tri_object: np.ndarray


class Paint(NamedTuple):
    """What :func:`shade_course` reads per object: shading (K,) 0 flat, 1 Gouraud, 2 Phong; color
    (K, 3); the textures as one flat texel buffer ``texels`` (N, 3) and each object's rows
    ``tex_rows`` (K, 3) (offset, w, h; w = 0: none)."""

    shading: np.ndarray
    color: np.ndarray
    texels: np.ndarray
    tex_rows: np.ndarray


@njit(cache=True)
def shade_course(ids, b0, b1, surface, paint, light, flags, out):
    """Shade every won pixel of the visibility buffer (ids, b0, b1 of :class:`Visibility`)
    into out (H, W, 3) uint8 (rows from the bottom), from the :class:`Surface` and
    :class:`Paint` bundles. Background pixels are left as they are."""
    # the bundles' arrays as locals, taken out once (not per pixel)
    faces, vz, normals, corner_cos, face_cos, uvs, tri_object = surface
    shading, color, texels, tex_rows = paint
    h, w = ids.shape
    lx, ly, lz = light[0], light[1], light[2]
    normalized = (flags & UNNORMALIZED) == 0
    sign = 1.0 if (flags & LIGHT_SIGN) else -1.0
    clamp = (flags & NO_CLAMP) == 0
    for y in range(h):
        for x in range(w):
            f = ids[y, x]
            if f < 0:
                continue
            l0 = b0[y, x]
            l1 = b1[y, x]
            l2 = 1.0 - l0 - l1
            if flags & PERSPECTIVE_CORRECT:
                q0 = l0 / vz[faces[f, 0]]
                q1 = l1 / vz[faces[f, 1]]
                q2 = l2 / vz[faces[f, 2]]
                qs = q0 + q1 + q2
                l0, l1, l2 = q0 / qs, q1 / qs, q2 / qs
            o = tri_object[f]
            mode = shading[o]
            if mode != FLAT and (flags & FLAT_INSTEAD):
                mode = FLAT
            if mode == FLAT:
                inten = sign * face_cos[f]
            elif mode == GOURAUD:
                inten = sign * lab_blend(l0, l1, l2, corner_cos[f, 0], corner_cos[f, 1],
                                         corner_cos[f, 2])
            else:
                nx = lab_blend(l0, l1, l2, normals[f, 0, 0], normals[f, 1, 0],
                               normals[f, 2, 0])
                ny = lab_blend(l0, l1, l2, normals[f, 0, 1], normals[f, 1, 1],
                               normals[f, 2, 1])
                nz = lab_blend(l0, l1, l2, normals[f, 0, 2], normals[f, 1, 2],
                               normals[f, 2, 2])
                inten = sign * course_cos(nx, ny, nz, lx, ly, lz, normalized)
            tw = tex_rows[o, 1]
            if tw == 0:
                for k in range(3):
                    out[y, x, k] = course_quantize(inten * color[o, k], clamp)
            else:
                th = tex_rows[o, 2]
                tu = lab_blend(l0, l1, l2, uvs[f, 0, 0], uvs[f, 1, 0], uvs[f, 2, 0])
                tv = lab_blend(l0, l1, l2, uvs[f, 0, 1], uvs[f, 1, 1], uvs[f, 2, 1])
                if flags & UV_SWAPPED:  # tex[int(w u), int(h v)]
                    row = course_texel(tw * tu, th)
                    col = course_texel(th * tv, tw)
                else:  # tex[int(h v), int(w u)]
                    row = course_texel(th * tv, th)
                    col = course_texel(tw * tu, tw)
                if flags & TEXTURE_NOT_FLIPPED:
                    row = th - 1 - row
                t = tex_rows[o, 0] + row * tw + col
                for k in range(3):
                    value = texels[t, k] * inten * (color[o, k] / 255.0)
                    out[y, x, k] = course_quantize(value, clamp)


def bundles(prep: CoursePrepared, mistakes: int = 0,
            fnorm: np.ndarray | None = None) -> tuple[Surface, Paint]:
    """What :func:`shade_course` reads (and the trace of a pixel): the :class:`Surface`
    (with the cosines of :func:`_cosines`, made once per triangle) and the :class:`Paint`
    of the prepared arrays, under the mistakes of the bit set ``mistakes``. ``fnorm``: the face
    normals if already made (F, 3) float64."""
    if fnorm is None:
        fnorm = face_normals(prep)
    f = len(prep.faces)
    corner_cos, face_cos = np.empty((f, 3)), np.empty(f)
    _cosines(prep.normals, np.ascontiguousarray(fnorm), prep.light,
             not mistakes & UNNORMALIZED, corner_cos, face_cos)
    surface = Surface(prep.faces, np.ascontiguousarray(prep.vertices[:, 2]), prep.normals,
                      corner_cos, face_cos, prep.uvs, prep.tri_object)
    return surface, Paint(prep.shading, prep.color, prep.texels, prep.tex_rows)


def shade(prep: CoursePrepared, vis: Visibility, mistakes: int = 0,
          fnorm: np.ndarray | None = None) -> np.ndarray:
    """The shading stage: (H, W, 3) uint8, rows from the bottom (v), the background where
    no triangle won. ``fnorm``: the face normals if already made (F, 3) float64."""
    out = np.empty((prep.height, prep.width, 3), np.uint8)
    out[:] = prep.background
    surface, paint = bundles(prep, mistakes, fnorm)
    shade_course(vis.ids, vis.l0, vis.l1, surface, paint, prep.light, int(mistakes), out)
    return out


def shade_at(surface: Surface, paint: Paint, light: np.ndarray, f: int, l0: float, l1: float,
             mistakes: int = 0) -> np.ndarray:
    """The shading kernel :func:`shade_course` itself on one pixel: triangle ``f`` at the
    barycentric (l0, l1), the bundles of :func:`bundles`. -> (3,) uint8 (what the trace of
    a pixel checks its own numbers against, before the render's pixel)."""
    out = np.zeros((1, 1, 3), np.uint8)
    shade_course(np.full((1, 1), f, np.int64), np.full((1, 1), l0), np.full((1, 1), l1),
                 surface, paint, light, int(mistakes), out)
    return out[0, 0]


# ----------------------------------------------------------------------------- lines, points


@njit(cache=True)
def _plot(out, x, y, c0, c1, c2):
    h, w = out.shape[0], out.shape[1]
    if 0 <= x < w and 0 <= y < h:
        out[y, x, 0] = c0
        out[y, x, 1] = c1
        out[y, x, 2] = c2


@njit(cache=True)
def bresenham(out, x0, y0, x1, y1, c0, c1, c2):
    """The labs' integer Bresenham from (x0, y0) to (x1, y1), both end points drawn, into
    out[y, x] (pixels outside the image are not drawn): swap x and y when |dy| > |dx|,
    walk x from the left end, derror += 2|dy|, step y when derror > dx, derror -= 2 dx."""
    steep = False
    if abs(x0 - x1) < abs(y0 - y1):
        x0, y0 = y0, x0
        x1, y1 = y1, x1
        steep = True
    if x0 > x1:
        x0, x1 = x1, x0
        y0, y1 = y1, y0
    y = y0
    dy = 2 * abs(y1 - y0)
    derror = 0
    step = 1 if y1 > y0 else -1
    for x in range(x0, x1 + 1):
        if steep:
            _plot(out, y, x, c0, c1, c2)
        else:
            _plot(out, x, y, c0, c1, c2)
        derror += dy
        if derror > (x1 - x0):
            derror -= 2 * (x1 - x0)
            y += step


@njit(cache=True)
def _lines(u, v, faces, keep, tri_object, color, out):
    h, w = out.shape[0], out.shape[1]
    lim = FAR_LIMIT + max(h, w)
    for f in range(faces.shape[0]):
        if not keep[f]:
            continue
        o = tri_object[f]
        c0, c1, c2 = np.uint8(color[o, 0]), np.uint8(color[o, 1]), np.uint8(color[o, 2])
        for e in range(3):
            a = faces[f, e]
            b = faces[f, (e + 1) % 3]
            ok = True
            for s in (u[a], v[a], u[b], v[b]):
                if not (abs(s) <= lim):  # also false for nan
                    ok = False
            if ok:
                bresenham(out, int(u[a]), int(v[a]), int(u[b]), int(v[b]), c0, c1, c2)


@njit(cache=True)
def _points(u, v, keep, vertex_object, color, out):
    h, w = out.shape[0], out.shape[1]
    for i in range(u.shape[0]):
        if not keep[i] or not (abs(u[i]) <= 2.0 * (w + h)) or not (abs(v[i]) <= 2.0 * (w + h)):
            continue
        o = vertex_object[i]
        _plot(out, int(u[i]), int(v[i]), np.uint8(color[o, 0]), np.uint8(color[o, 1]),
              np.uint8(color[o, 2]))


def draw_lines(prep: CoursePrepared) -> np.ndarray:
    """``mode = "wireframe"``: every face's edges (0, 1), (1, 2), (2, 0) from
    (int(u), int(v)) with :func:`bresenham` in the object's color, no culling, no z-buffer,
    file order; under perspective a face with a corner at z <= near is skipped.
    -> (H, W, 3) uint8, rows from the bottom."""
    out = np.empty((prep.height, prep.width, 3), np.uint8)
    out[:] = prep.background
    u, v = project(prep)
    keep = np.ones(len(prep.faces), bool)
    if prep.perspective:
        keep = np.all(prep.vertices[prep.faces, 2] > prep.near, axis=1)
    _lines(u, v, prep.faces, keep, prep.tri_object, prep.color, out)
    return out


def draw_points(prep: CoursePrepared) -> np.ndarray:
    """``mode = "points"``: the pixel (int(u), int(v)) of every vertex (every ``v`` line)
    in its object's color; under perspective vertices at z <= near are skipped.
    -> (H, W, 3) uint8, rows from the bottom."""
    out = np.empty((prep.height, prep.width, 3), np.uint8)
    out[:] = prep.background
    u, v = project(prep)
    keep = prep.vertices[:, 2] > prep.near if prep.perspective else np.ones(len(u), bool)
    _points(u, v, keep, prep.vertex_object, prep.color, out)
    return out


# ----------------------------------------------------------------------------- output


def draw_course(prep: CoursePrepared, mistakes: int | tuple[str, ...] = 0) -> Frame:
    """The course picture of prepared arrays (any mode) with the mistakes of ``mistakes``
    (a bit set, or catalogue names) in the raster, shading and output stages (the prepare
    stage's are applied by :func:`rasterlab.course.conventions.prepare_course`). -> Frame,
    row 0 at the top; depth: the camera z of the pixel's triangle (0 where none, and in the line and
    point modes)."""
    bits = mistakes if isinstance(mistakes, int) else mistake_bits(mistakes)
    if prep.mode == Mode.FILL:
        vis = rasterize(prep, bits)
        buf = shade(prep, vis, bits)
        drawn = vis.ids >= 0
        depth = np.where(drawn, vis.z, 0.0).astype(np.float32)
    else:
        buf = draw_lines(prep) if prep.mode == Mode.WIREFRAME else draw_points(prep)
        drawn = np.any(buf != prep.background, axis=2)
        depth = np.zeros(drawn.shape, np.float32)
    return Frame(color=finish(buf, bits, prep.background),
                 depth=finish(depth, bits, 0.0), coverage=finish(drawn, bits, False))


def finish(buf: np.ndarray, mistakes: int, fill) -> np.ndarray:
    """The labs' last step: the image flipped vertically (row 0 = the highest v), unless
    ``no-final-flip``. ``transposed`` (img[x, y] written instead of img[y, x]) first puts
    the buffer's (y, x) at (x, y), for x and y below min(H, W); the rest is ``fill`` (the
    background). buf (H, W, ...) -> a new array of the same shape."""
    out = buf
    if mistakes & BIT["transposed"]:
        h, w = buf.shape[:2]
        m = min(h, w)
        out = np.empty_like(buf)
        out[:] = fill
        out[:m, :m] = np.swapaxes(buf[:m, :m], 0, 1)
    if not mistakes & BIT["no-final-flip"]:
        out = out[::-1]
    return np.ascontiguousarray(out)


# ----------------------------------------------------------------------------- explain


@njit(cache=True)
def image_distance(a, b, background, max_diff):
    """The metrics explain ranks by, in one pass over two (H, W, 3) uint8 images: the
    number of pixels whose largest channel difference exceeds ``max_diff``, the sum of
    all absolute channel differences, and the pixels that are ``background`` (3,) uint8
    in one image and not in the other (rasterlab.diff.compare's definitions).
    -> (bad_pixels, abs_sum, coverage_mismatch) int64."""
    h, w = a.shape[0], a.shape[1]
    bad = 0
    total = 0
    cov = 0
    for y in range(h):
        for x in range(w):
            dmax = 0
            ina = False
            inb = False
            for k in range(3):
                va = np.int64(a[y, x, k])
                vb = np.int64(b[y, x, k])
                d = abs(va - vb)
                total += d
                dmax = max(dmax, d)
                ina = ina or va != background[k]
                inb = inb or vb != background[k]
            if dmax > max_diff:
                bad += 1
            if ina != inb:
                cov += 1
    return bad, total, cov


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
