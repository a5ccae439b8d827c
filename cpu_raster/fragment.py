"""The fragment stage: shade the pixels the visibility buffer says were won.

Only winning fragments are shaded (one pass after all depth tests), so the cost per pixel
does not grow with depth complexity. Rows are shaded in parallel; every pixel depends only
on its own inputs, so the bytes do not depend on the number of threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .raster import SUBPIXEL
from .shading import decode_normal, lambert, normalize3, perturb_normal, sample, shade

FLAT, GOURAUD, PHONG = 0, 1, 2


@njit(cache=True)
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


@njit(cache=True)
def _shade_row(j, ids, sx, sy, invw, area, flip, nmain, extra_orig, bary, perspective,
               tri_object, normals, face_normals, uvs, tangents, intensities,
               obj_shading, obj_color, obj_tex, obj_nm, tex, nm_tex, light, ambient,
               wrap, bilinear, color):
    """Shade row j (see :func:`shade_pixels`)."""
    width = ids.shape[1]
    half = SUBPIXEL // 2
    lt = (light[0], light[1], light[2])
    py = np.int64(j) * SUBPIXEL + half
    for i in range(width):
        t = ids[j, i]
        if t < 0:
            continue
        px = np.int64(i) * SUBPIXEL + half
        ax, bx, cx = np.int64(sx[t, 0]), np.int64(sx[t, 1]), np.int64(sx[t, 2])
        ay, by, cy = np.int64(sy[t, 0]), np.int64(sy[t, 1]), np.int64(sy[t, 2])
        inv_area = 1.0 / area[t]
        l0 = ((cx - bx) * (py - by) - (cy - by) * (px - bx)) * inv_area
        l1 = ((ax - cx) * (py - cy) - (ay - cy) * (px - cx)) * inv_area
        l2 = 1.0 - l0 - l1
        if perspective:
            q0 = l0 * invw[t, 0]
            q1 = l1 * invw[t, 1]
            q2 = l2 * invw[t, 2]
            s = q0 + q1 + q2
            l0, l1, l2 = q0 / s, q1 / s, q2 / s
        if flip[t]:
            l1, l2 = l2, l1
        r = t - nmain
        if r >= 0:
            b0 = l0 * bary[r, 0, 0] + l1 * bary[r, 1, 0] + l2 * bary[r, 2, 0]
            b1 = l0 * bary[r, 0, 1] + l1 * bary[r, 1, 1] + l2 * bary[r, 2, 1]
            b2 = l0 * bary[r, 0, 2] + l1 * bary[r, 1, 2] + l2 * bary[r, 2, 2]
        else:
            b0, b1, b2 = l0, l1, l2
        o = t if r < 0 else extra_orig[r]
        k = tri_object[o]
        base = (np.float64(obj_color[k, 0]), np.float64(obj_color[k, 1]),
                np.float64(obj_color[k, 2]))
        u = 0.0
        v = 0.0
        if obj_tex[k, 1] > 0 or obj_nm[k, 1] > 0:
            u = b0 * uvs[o, 0, 0] + b1 * uvs[o, 1, 0] + b2 * uvs[o, 2, 0]
            v = b0 * uvs[o, 0, 1] + b1 * uvs[o, 1, 1] + b2 * uvs[o, 2, 1]
        if obj_tex[k, 1] > 0:
            c = sample(tex, obj_tex[k, 0], obj_tex[k, 1], obj_tex[k, 2], u, v, wrap,
                       bilinear)
            base = (base[0] * c[0], base[1] * c[1], base[2] * c[2])
        mode = obj_shading[k]
        if mode == FLAT:
            intensity = lambert((np.float64(face_normals[o, 0]),
                                 np.float64(face_normals[o, 1]),
                                 np.float64(face_normals[o, 2])), lt)
        elif mode == GOURAUD:
            intensity = (b0 * intensities[o, 0] + b1 * intensities[o, 1]
                         + b2 * intensities[o, 2])
        else:
            n = (b0 * normals[o, 0, 0] + b1 * normals[o, 1, 0] + b2 * normals[o, 2, 0],
                 b0 * normals[o, 0, 1] + b1 * normals[o, 1, 1] + b2 * normals[o, 2, 1],
                 b0 * normals[o, 0, 2] + b1 * normals[o, 1, 2] + b2 * normals[o, 2, 2])
            if obj_nm[k, 1] > 0:
                tg = (b0 * tangents[o, 0, 0] + b1 * tangents[o, 1, 0]
                      + b2 * tangents[o, 2, 0],
                      b0 * tangents[o, 0, 1] + b1 * tangents[o, 1, 1]
                      + b2 * tangents[o, 2, 1],
                      b0 * tangents[o, 0, 2] + b1 * tangents[o, 1, 2]
                      + b2 * tangents[o, 2, 2])
                hw = (b0 * tangents[o, 0, 3] + b1 * tangents[o, 1, 3]
                      + b2 * tangents[o, 2, 3])
                m = decode_normal(sample(nm_tex, obj_nm[k, 0], obj_nm[k, 1],
                                         obj_nm[k, 2], u, v, wrap, bilinear))
                n = perturb_normal(n, tg, -1.0 if hw < 0.0 else 1.0, m)
            else:
                n = normalize3(n)
            intensity = lambert(n, lt)
        c = shade(base, intensity, ambient)
        for ch in range(3):
            color[j, i, ch] = np.uint8(np.floor(c[ch] * 255.0 + 0.5))


@njit(cache=True, parallel=True)
def shade_pixels(ids, sx, sy, invw, area, flip, nmain, extra_orig, bary, perspective,
                 tri_object, normals, face_normals, uvs, tangents, intensities,
                 obj_shading, obj_color, obj_tex, obj_nm, tex, nm_tex, light, ambient,
                 wrap, bilinear, color):
    """Shade every pixel whose ``ids`` >= 0 into ``color`` (H, W, 3) uint8, rows in
    parallel.

    ids: (H, W) int32 winning setup rows; sx, sy, invw, area, flip, nmain (F), extra_orig,
    bary: the :class:`~cpu_raster.raster.Setup` arrays (rows >= F are sub-triangles); the rest: the
    :class:`~cpu_raster.prepare.Prepared` arrays, ``intensities`` (F, 3) the Gouraud corner
    values, obj_tex / obj_nm (K, 3) int64 rows (offset, w, h) into the flat texel buffers
    ``tex`` / ``nm_tex`` ((N, 3) uint8, row 0 at the bottom), w = 0 meaning none.
    """
    for j in prange(ids.shape[0]):
        _shade_row(j, ids, sx, sy, invw, area, flip, nmain, extra_orig, bary, perspective,
                   tri_object, normals, face_normals, uvs, tangents, intensities,
                   obj_shading, obj_color, obj_tex, obj_nm, tex, nm_tex, light, ambient,
                   wrap, bilinear, color)
    return 0
