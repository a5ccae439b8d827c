"""The fragment stage: shade the pixels the visibility buffer says were won.

Only winning fragments are shaded (one pass after all depth tests), so the cost per pixel
does not grow with depth complexity. Bands of rows are shaded in parallel; every pixel
depends only on its own inputs, so the bytes do not depend on the number of threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .raster import SUBPIXEL
from .shading import (
    decode_normal,
    lambert,
    lambert_normalized,
    normalize3,
    perturb_normal,
    sample,
    shade,
)
from .threads import run_parts, thread_count
from .transform import window_to_distance

FLAT, GOURAUD, PHONG = 0, 1, 2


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


@njit(cache=True, error_model="numpy", fastmath=True)
def _shade_row(j, ids, sx, sy, invw, area, flip, nmain, tri, bary, perspective,
               tri_object, normals, face_normals, uvs, tangents, intensities,
               obj_shading, obj_color, obj_tex, obj_nm, tex, nm_tex, light, ambient,
               wrap, bilinear, background, zbuf, za, zb, color, depth, cover):
    """Shade row j (see :func:`shade_pixels`).

    The screen-space barycentrics of a triangle are affine in the pixel indices:
    lambda_k = a_k i + b_k j + c_k, from the same snapped fixed-point vertices the
    rasterizer used. The coefficients depend only on the triangle, so they are made when
    the triangle changes along the row and reused while it does not.
    """
    width = ids.shape[1]
    half = SUBPIXEL // 2
    lt = (light[0], light[1], light[2])
    last = -1
    # per-triangle state, set when t changes
    a0 = b0j = a1 = b1j = 0.0
    w0 = w1 = w2 = 1.0
    flipped = False
    r = -1
    o = 0
    k = -1  # no object yet
    mode = 0
    has_tex = False
    has_nm = False
    flat_i = 0.0
    base0 = (1.0, 1.0, 1.0)
    tw = th = toff = 0
    ua = ub = uc = va = vb = vc = 0.0  # the triangle's corner uvs
    na = nb = nc = (0.0, 0.0, 0.0)  # its corner normals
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
            ax, bx, cx = np.int64(sx[t, 0]), np.int64(sx[t, 1]), np.int64(sx[t, 2])
            ay, by, cy = np.int64(sy[t, 0]), np.int64(sy[t, 1]), np.int64(sy[t, 2])
            inv_area = 1.0 / area[t]
            py = np.int64(j) * SUBPIXEL + half
            # lambda_0 at pixel i is a0 * i + b0j; likewise lambda_1
            a0 = -(cy - by) * SUBPIXEL * inv_area
            b0j = ((cx - bx) * (py - by) - (cy - by) * (half - bx)) * inv_area
            a1 = -(ay - cy) * SUBPIXEL * inv_area
            b1j = ((ax - cx) * (py - cy) - (ay - cy) * (half - cx)) * inv_area
            w0, w1, w2 = np.float64(invw[t, 0]), np.float64(invw[t, 1]), np.float64(invw[t, 2])
            flipped = flip[t]
            r = t - nmain
            o = tri[t]
            if tri_object[o] != k:  # the object's state, reloaded only when it changes
                k = tri_object[o]
                mode = obj_shading[k]
                toff, tw, th = obj_tex[k, 0], obj_tex[k, 1], obj_tex[k, 2]
                has_tex = tw > 0
                has_nm = obj_nm[k, 1] > 0
                base0 = (np.float64(obj_color[k, 0]), np.float64(obj_color[k, 1]),
                         np.float64(obj_color[k, 2]))
            if has_tex or has_nm:
                ua, ub, uc = uvs[o, 0, 0], uvs[o, 1, 0], uvs[o, 2, 0]
                va, vb, vc = uvs[o, 0, 1], uvs[o, 1, 1], uvs[o, 2, 1]
            if mode == PHONG:
                na = (normals[o, 0, 0], normals[o, 0, 1], normals[o, 0, 2])
                nb = (normals[o, 1, 0], normals[o, 1, 1], normals[o, 1, 2])
                nc = (normals[o, 2, 0], normals[o, 2, 1], normals[o, 2, 2])
            if mode == FLAT:
                flat_i = lambert((np.float64(face_normals[o, 0]),
                                  np.float64(face_normals[o, 1]),
                                  np.float64(face_normals[o, 2])), lt)
        l0 = a0 * i + b0j
        l1 = a1 * i + b1j
        l2 = 1.0 - l0 - l1
        if perspective:
            q0 = l0 * w0
            q1 = l1 * w1
            q2 = l2 * w2
            s = 1.0 / (q0 + q1 + q2)
            l0, l1, l2 = q0 * s, q1 * s, q2 * s
            # s = 1 / (interpolated 1 / w) = w = -z_eye: the distance along the view axis
            depth[j, i] = s
        else:
            depth[j, i] = window_to_distance(zbuf[j, i], za, zb)
        if flipped:
            l1, l2 = l2, l1
        if r >= 0:
            c0 = l0 * bary[r, 0, 0] + l1 * bary[r, 1, 0] + l2 * bary[r, 2, 0]
            c1 = l0 * bary[r, 0, 1] + l1 * bary[r, 1, 1] + l2 * bary[r, 2, 1]
            c2 = l0 * bary[r, 0, 2] + l1 * bary[r, 1, 2] + l2 * bary[r, 2, 2]
            l0, l1, l2 = c0, c1, c2
        base = base0
        u = 0.0
        v = 0.0
        if has_tex or has_nm:
            u = l0 * ua + l1 * ub + l2 * uc
            v = l0 * va + l1 * vb + l2 * vc
        if has_tex:
            c = sample(tex, toff, tw, th, u, v, wrap, bilinear)
            base = (base[0] * c[0], base[1] * c[1], base[2] * c[2])
        if mode == FLAT:
            intensity = flat_i
        elif mode == GOURAUD:
            intensity = (l0 * intensities[o, 0] + l1 * intensities[o, 1]
                         + l2 * intensities[o, 2])
        else:
            n = (l0 * na[0] + l1 * nb[0] + l2 * nc[0],
                 l0 * na[1] + l1 * nb[1] + l2 * nc[1],
                 l0 * na[2] + l1 * nb[2] + l2 * nc[2])
            if has_nm:
                tg = (l0 * tangents[o, 0, 0] + l1 * tangents[o, 1, 0] + l2 * tangents[o, 2, 0],
                      l0 * tangents[o, 0, 1] + l1 * tangents[o, 1, 1] + l2 * tangents[o, 2, 1],
                      l0 * tangents[o, 0, 2] + l1 * tangents[o, 1, 2] + l2 * tangents[o, 2, 2])
                hw = l0 * tangents[o, 0, 3] + l1 * tangents[o, 1, 3] + l2 * tangents[o, 2, 3]
                m = decode_normal(sample(nm_tex, obj_nm[k, 0], obj_nm[k, 1], obj_nm[k, 2],
                                         u, v, wrap, bilinear))
                intensity = lambert(perturb_normal(n, tg, -1.0 if hw < 0.0 else 1.0, m), lt)
            else:
                intensity = lambert_normalized(n, lt)
        c = shade(base, intensity, ambient)
        # float -> unorm8 as GL converts: round(c * 255); c is in [0, 1]
        color[j, i, 0] = np.uint8(np.int32(c[0] * 255.0 + 0.5))
        color[j, i, 1] = np.uint8(np.int32(c[1] * 255.0 + 0.5))
        color[j, i, 2] = np.uint8(np.int32(c[2] * 255.0 + 0.5))


SHADE_BAND_ROWS = 8  # rows of a band of :func:`shade_part`; bands are dealt out in turn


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


def shade_pixels(*args: object, parts: int | None = None) -> None:
    """Shade every pixel whose ``ids`` >= 0 into ``color`` (H, W, 3) uint8, and set the
    others to ``background`` (3,) uint8; bands of rows on :func:`~cpu_raster.threads.
    thread_count` threads (``parts`` bands at a time; any value gives the same bytes, as
    every pixel depends only on its own inputs). Also writes ``depth`` (H, W) float32, the
    distance along the view axis (0 where nothing was drawn), and ``cover`` (H, W) bool,
    True where something was drawn. With perspective interpolation the distance is w, the
    reciprocal of the interpolated 1 / w; with affine interpolation it comes from the
    window depth ``zbuf`` (projection entries za, zb; see
    :func:`~cpu_raster.transform.window_to_distance`).

    ``args``, in order: ids (H, W) int32 winning setup rows; sx, sy, invw, area, flip,
    nmain (F), tri, bary: the :class:`~cpu_raster.raster.Setup` arrays (rows >= F
    are sub-triangles); perspective; tri_object, normals, face_normals, uvs, tangents: the
    :class:`~cpu_raster.prepare.Prepared` arrays; intensities (F, 3) the Gouraud corner
    values; obj_shading, obj_color; obj_tex / obj_nm (K, 3) int64 rows (offset, w, h) into
    the flat texel buffers tex / nm_tex ((N, 3) uint8, row 0 at the bottom), w = 0 meaning
    none; light, ambient, wrap, bilinear, background, zbuf, za, zb; then the outputs
    color, depth, cover.
    """
    run_parts(shade_part, thread_count() if parts is None else parts, *args)
