"""The fragment stage: shade the pixels the visibility buffer says were won.

Only winning fragments are shaded (one pass after all depth tests), so the cost per pixel
does not grow with depth complexity. Bands of rows are shaded in parallel; every pixel
depends only on its own inputs, so the bytes do not depend on the number of threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cpu_raster.raster import SUBPIXEL
from cpu_raster.shading import (
    decode_normal,
    lambert,
    lambert_normalized,
    normalize3,
    perturb_normal,
    sample,
    shade,
)
from cpu_raster.threads import Workers, parts_for, run_parts, thread_count

FLAT, GOURAUD, PHONG = 0, 1, 2


@njit(cache=True, error_model="numpy")
def window_to_distance(z, a, b):
    """One window depth z in [0, 1] -> distance along the view axis, for a projection with
    proj[2, 2] = a and proj[2, 3] = b: z_ndc = (a z_e + b) / (-z_e), so -z_e = b / (z_ndc + a).
    The same formula as the core's :func:`rasterlab.transform.linearize_depth`, per pixel.
    """
    return b / (2.0 * np.float64(z) - 1.0 + a)


@njit(cache=True, error_model="numpy")
def corner_intensities(normals, light):
    """The Gouraud vertex stage: I_i = lambert(normalize(n_i), l) at every corner.

    normals: (F, 3, 3) float32; light: (3,) float64 unit -> (F, 3) float32 signed.
    """
    f = normals.shape[0]
    out = np.empty((f, 3), np.float32)
    lt = (light[0], light[1], light[2])
    for t in range(f):
        for k in range(3):
            n = normalize3((np.float64(normals[t, k, 0]), np.float64(normals[t, k, 1]),
                            np.float64(normals[t, k, 2])))
            out[t, k] = lambert(n, lt)
    return out


@njit(cache=True, error_model="numpy", inline="always")
def _plane(p, q, x0, x1, x2):
    """(A, B): an attribute's weighted sum along a row, sum_k (p_k di + q_k) x_k, as
    A di + B; p, q 3-tuples of weights of the submitted triangle's corners."""
    return (p[0] * x0 + p[1] * x1 + p[2] * x2, q[0] * x0 + q[1] * x1 + q[2] * x2)


@njit(cache=True, error_model="numpy", inline="always")
def _to_corners(w0, w1, w2, r, bary):
    """Weights of a setup row's corners (in the sub-triangle's vertex order) as weights of
    the submitted triangle's corners: themselves for r < 0, else through ``bary[r]``."""
    if r < 0:
        return (w0, w1, w2)
    return (w0 * bary[r, 0, 0] + w1 * bary[r, 1, 0] + w2 * bary[r, 2, 0],
            w0 * bary[r, 0, 1] + w1 * bary[r, 1, 1] + w2 * bary[r, 2, 1],
            w0 * bary[r, 0, 2] + w1 * bary[r, 1, 2] + w2 * bary[r, 2, 2])


@njit(cache=True, error_model="numpy", fastmath=True)
def _shade_row(j, ids, sx, sy, invw, area, flip, nmain, tri, bary, perspective,
               tri_object, normals, face_normals, uvs, tangents, intensities,
               obj_shading, obj_color, obj_tex, obj_nm, tex, nm_tex, light, ambient,
               wrap, bilinear, background, zbuf, za, zb, color, depth, cover):
    """Shade row j (see :func:`shade_pixels`).

    The screen-space barycentrics of a triangle are affine in the pixel index along a row:
    lambda_k(i) = lambda_k(i0) + (i - i0) d_k, from the same snapped fixed-point vertices
    the rasterizer used. With perspective interpolation an attribute is
    sum_k (lambda_k / w_k) x_k / sum_k (lambda_k / w_k): numerator and denominator are
    affine in i too. So when the triangle changes along the row (at pixel i0), each
    attribute gets its two coefficients, A and B, and every pixel of the run evaluates
    A (i - i0) + B: one multiply-add per attribute, and one division for the run's
    perspective. Normals and tangents are left unscaled by the denominator (lighting takes
    only their directions, see :func:`~cpu_raster.shading.lambert_normalized` and
    :func:`~cpu_raster.shading.perturb_normal`).
    """
    width = ids.shape[1]
    half = SUBPIXEL // 2
    lt = (light[0], light[1], light[2])
    last = -1
    # per-run state, set when t changes: the coefficients of the run's planes
    i0 = 0
    ad = bd = 0.0  # sum of the weights (perspective: 1 / w)
    au = bu = av = bv = 0.0
    anx = bnx = any_ = bny = anz = bnz = 0.0
    atx = btx = aty = bty = atz = btz = ahw = bhw = 0.0
    ai = bi = 0.0  # Gouraud intensity
    k = -1  # no object yet
    mode = 0
    has_tex = False
    has_nm = False
    has_uv = False
    flat_i = 0.0
    base0 = (1.0, 1.0, 1.0)
    tw = th = toff = 0
    for i in range(width):
        t = ids[j, i]
        if t < 0:
            color[j, i, 0] = background[0]
            color[j, i, 1] = background[1]
            color[j, i, 2] = background[2]
            depth[j, i] = 0.0
            cover[j, i] = False
            continue
        cover[j, i] = True
        if t != last:
            last = t
            i0 = i
            ax, bx, cx = np.int64(sx[t, 0]), np.int64(sx[t, 1]), np.int64(sx[t, 2])
            ay, by, cy = np.int64(sy[t, 0]), np.int64(sy[t, 1]), np.int64(sy[t, 2])
            inv_area = 1.0 / area[t]
            py = np.int64(j) * SUBPIXEL + half
            px = np.int64(i) * SUBPIXEL + half
            # the barycentrics at pixel i0 and their steps per pixel
            l0 = ((cx - bx) * (py - by) - (cy - by) * (px - bx)) * inv_area
            l1 = ((ax - cx) * (py - cy) - (ay - cy) * (px - cx)) * inv_area
            l2 = 1.0 - l0 - l1
            d0 = -(cy - by) * SUBPIXEL * inv_area
            d1 = -(ay - cy) * SUBPIXEL * inv_area
            d2 = -(d0 + d1)
            if perspective:
                w0, w1, w2 = (np.float64(invw[t, 0]), np.float64(invw[t, 1]),
                              np.float64(invw[t, 2]))
                p0, p1, p2 = d0 * w0, d1 * w1, d2 * w2
                q0, q1, q2 = l0 * w0, l1 * w1, l2 * w2
                ad = p0 + p1 + p2
                bd = q0 + q1 + q2
            else:
                p0, p1, p2 = d0, d1, d2
                q0, q1, q2 = l0, l1, l2
            if flip[t]:  # setup swapped corners 1 and 2 to make the winding positive
                p1, p2 = p2, p1
                q1, q2 = q2, q1
            r = t - nmain
            pw = _to_corners(p0, p1, p2, r, bary)
            qw = _to_corners(q0, q1, q2, r, bary)
            o = tri[t]
            if tri_object[o] != k:  # the object's state, reloaded only when it changes
                k = tri_object[o]
                mode = obj_shading[k]
                toff, tw, th = obj_tex[k, 0], obj_tex[k, 1], obj_tex[k, 2]
                has_tex = tw > 0
                has_nm = obj_nm[k, 1] > 0
                has_uv = has_tex or has_nm
                base0 = (np.float64(obj_color[k, 0]), np.float64(obj_color[k, 1]),
                         np.float64(obj_color[k, 2]))
            if has_uv:
                au, bu = _plane(pw, qw, np.float64(uvs[o, 0, 0]),
                                np.float64(uvs[o, 1, 0]), np.float64(uvs[o, 2, 0]))
                av, bv = _plane(pw, qw, np.float64(uvs[o, 0, 1]),
                                np.float64(uvs[o, 1, 1]), np.float64(uvs[o, 2, 1]))
            if mode == PHONG:
                anx, bnx = _plane(pw, qw, np.float64(normals[o, 0, 0]),
                                  np.float64(normals[o, 1, 0]), np.float64(normals[o, 2, 0]))
                any_, bny = _plane(pw, qw, np.float64(normals[o, 0, 1]),
                                   np.float64(normals[o, 1, 1]),
                                   np.float64(normals[o, 2, 1]))
                anz, bnz = _plane(pw, qw, np.float64(normals[o, 0, 2]),
                                  np.float64(normals[o, 1, 2]), np.float64(normals[o, 2, 2]))
                if has_nm:
                    atx, btx = _plane(pw, qw, np.float64(tangents[o, 0, 0]),
                                      np.float64(tangents[o, 1, 0]),
                                      np.float64(tangents[o, 2, 0]))
                    aty, bty = _plane(pw, qw, np.float64(tangents[o, 0, 1]),
                                      np.float64(tangents[o, 1, 1]),
                                      np.float64(tangents[o, 2, 1]))
                    atz, btz = _plane(pw, qw, np.float64(tangents[o, 0, 2]),
                                      np.float64(tangents[o, 1, 2]),
                                      np.float64(tangents[o, 2, 2]))
                    ahw, bhw = _plane(pw, qw, np.float64(tangents[o, 0, 3]),
                                      np.float64(tangents[o, 1, 3]),
                                      np.float64(tangents[o, 2, 3]))
            elif mode == GOURAUD:
                ai, bi = _plane(pw, qw, np.float64(intensities[o, 0]),
                                np.float64(intensities[o, 1]), np.float64(intensities[o, 2]))
            else:
                flat_i = lambert((np.float64(face_normals[o, 0]),
                                  np.float64(face_normals[o, 1]),
                                  np.float64(face_normals[o, 2])), lt)
        di = np.float64(i - i0)
        if perspective:
            # s = 1 / (interpolated 1 / w) = w = -z_eye: the distance along the view axis
            s = 1.0 / (ad * di + bd)
            depth[j, i] = s
        else:
            s = 1.0
            depth[j, i] = window_to_distance(zbuf[j, i], za, zb)
        base = base0
        u = 0.0
        v = 0.0
        if has_uv:
            u = (au * di + bu) * s
            v = (av * di + bv) * s
        if has_tex:
            c = sample(tex, toff, tw, th, u, v, wrap, bilinear)
            base = (base[0] * c[0], base[1] * c[1], base[2] * c[2])
        if mode == FLAT:
            intensity = flat_i
        elif mode == GOURAUD:
            intensity = (ai * di + bi) * s
        else:
            n = (anx * di + bnx, any_ * di + bny, anz * di + bnz)
            if has_nm:
                m = decode_normal(sample(nm_tex, obj_nm[k, 0], obj_nm[k, 1], obj_nm[k, 2],
                                         u, v, wrap, bilinear))
                intensity = lambert(perturb_normal(
                    n, (atx * di + btx, aty * di + bty, atz * di + btz),
                    -1.0 if ahw * di + bhw < 0.0 else 1.0, m), lt)
            else:
                intensity = lambert_normalized(n, lt)
        c = shade(base, intensity, ambient)
        # float -> unorm8 as GL converts: round(c * 255); c is in [0, 1]
        color[j, i, 0] = np.uint8(np.int32(c[0] * 255.0 + 0.5))
        color[j, i, 1] = np.uint8(np.int32(c[1] * 255.0 + 0.5))
        color[j, i, 2] = np.uint8(np.int32(c[2] * 255.0 + 0.5))


SHADE_PARTS_PER_THREAD = 8  # parts of the picture per thread (see threads.run_parts)
SHADE_BAND_ROWS = 16  # rows of a band of :func:`shade_part`; bands are dealt out in turn


@njit(cache=True, error_model="numpy", nogil=True)
def shade_part(part, parts, ids, sx, sy, invw, area, flip, nmain, tri, bary,
               perspective, tri_object, normals, face_normals, uvs, tangents, intensities,
               obj_shading, obj_color, obj_tex, obj_nm, tex, nm_tex, light, ambient, wrap,
               bilinear, background, zbuf, za, zb, color, depth, cover):
    """Shade one part of the picture: the bands of ``SHADE_BAND_ROWS`` rows numbered
    part, part + parts, part + 2 parts, ... (see :func:`shade_pixels`)."""
    height = ids.shape[0]
    band = part
    while band * SHADE_BAND_ROWS < height:
        for j in range(band * SHADE_BAND_ROWS, min(band * SHADE_BAND_ROWS + SHADE_BAND_ROWS,
                                                   height)):
            _shade_row(j, ids, sx, sy, invw, area, flip, nmain, tri, bary,
                       perspective, tri_object, normals, face_normals, uvs, tangents,
                       intensities, obj_shading, obj_color, obj_tex, obj_nm, tex, nm_tex,
                       light, ambient, wrap, bilinear, background, zbuf, za, zb, color,
                       depth, cover)
        band += parts


def shade_pixels(*args: object, parts: int | None = None,
                 workers: Workers | None = None) -> None:
    """Shade every pixel whose ``ids`` >= 0 into ``color`` (H, W, 3) uint8, and set the
    others to ``background`` (3,) uint8; bands of rows on :func:`~cpu_raster.threads.
    thread_count` threads (cut into ``parts`` parts, by default ``SHADE_PARTS_PER_THREAD``
    per thread, handed out as threads come free; any value gives the same bytes, as every
    pixel depends only on its own inputs; ``workers``: see
    :func:`~cpu_raster.threads.run_parts`). Also writes ``depth`` (H, W) float32, the
    distance along the view axis (0 where nothing was drawn), and ``cover`` (H, W) bool,
    True where something was drawn. With perspective interpolation the distance is w, the
    reciprocal of the interpolated 1 / w; with affine interpolation it comes from the
    window depth ``zbuf`` (projection entries za, zb; see
    :func:`window_to_distance`).

    ``args``, in order: ids (H, W) int32 winning setup rows; sx, sy, invw, area, flip,
    nmain (F), tri, bary: the :class:`~cpu_raster.raster.Setup` arrays (rows >= F
    are sub-triangles); perspective; tri_object, normals, face_normals, uvs, tangents: the
    :class:`~rasterlab.prepare.Prepared` arrays; intensities (F, 3) the Gouraud corner
    values; obj_shading, obj_color; obj_tex / obj_nm (K, 3) int64 rows (offset, w, h) into
    the flat texel buffers tex / nm_tex ((N, 3) uint8, row 0 at the bottom), w = 0 meaning
    none; light, ambient, wrap, bilinear, background, zbuf, za, zb; then the outputs
    color, depth, cover.
    """
    if parts is None:
        parts = parts_for(thread_count(), SHADE_PARTS_PER_THREAD)
    run_parts(shade_part, parts, *args, workers=workers)
