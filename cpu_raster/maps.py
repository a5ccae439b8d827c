"""The maps beside the color (docs/contract.md §11): which object each pixel shows, and the
unit world-space normal that lit it.

One pass over the visibility buffer the raster stage left, in runs of pixels won by one
triangle, as :mod:`cpu_raster.fragment` walks it (the same corner weights,
:func:`~cpu_raster.fragment.run_weights`, and attribute planes), but apart from the color
kernel: a render that does not ask for the maps pays nothing, and the color kernel stays
as it was. The normal is the one mesh.frag lights with: the face normal (flat), the
interpolated corner normals renormalised (Gouraud and Phong; GLSL's
``normalize(v_normal)``), or the normal-mapped one
(:func:`~cpu_raster.shading.perturb_normal`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cpu_raster.fragment import (
    _ZERO,
    _ZERO3,
    _ZERO4,
    Geometry,
    Lighting,
    Materials,
    Raster,
    _at,
    _planes2,
    _planes3,
    _planes4,
    _row3,
    run_weights,
)
from cpu_raster.shading import decode_normal, normalize3, perturb_normal, sample
from cpu_raster.threads import Workers, parts_for, run_parts, thread_count
from rasterlab.enums import Shading
from rasterlab.kernel_cache import ship

MAPS_PARTS_PER_THREAD = 8  # parts of the picture per thread (see threads.run_parts)
MAPS_BAND_ROWS = 16  # rows of a band; bands are dealt out to the parts in turn


@njit(cache=True, error_model="numpy", nogil=True)
def maps_part(part, parts, ras, geo, mat, lig, object_id, normal):
    """The maps of the bands of ``MAPS_BAND_ROWS`` rows numbered part, part + parts, ...
    into ``object_id`` (H, W) int32 and ``normal`` (H, W, 3) float32 (see
    :func:`draw_maps`). The loop is written out here, as in
    :func:`~cpu_raster.fragment._shade_row`, and the bundles' arrays taken out once: a
    helper given the arrays would update their reference counts per pixel."""
    ids, _, x, y, invw, area, flip, n_main, tri, bary, perspective, _, _ = ras
    tri_object, normals, face_normals, uvs, tangents, _, _ = geo
    shading, nm_rows, nm_texels = mat.shading, mat.nm_rows, mat.nm_texels
    wrap, bilinear = lig.wrap, lig.bilinear
    height, width = ids.shape
    band = part
    while band * MAPS_BAND_ROWS < height:
        for j in range(band * MAPS_BAND_ROWS, min(band * MAPS_BAND_ROWS + MAPS_BAND_ROWS,
                                                   height)):
            last = -1
            i0 = 0
            k = np.int64(0)
            mode = np.int64(Shading.FLAT)
            nm = (np.int64(0), np.int64(0), np.int64(0))
            face_n = (0.0, 0.0, 0.0)
            pn = _ZERO3
            pt = _ZERO4
            puv = (_ZERO, _ZERO)
            wsum = _ZERO
            for i in range(width):
                t = ids[j, i]
                if t < 0:
                    object_id[j, i] = -1
                    normal[j, i, 0] = normal[j, i, 1] = normal[j, i, 2] = 0.0
                    continue
                if t != last:  # a new run: its triangle's planes
                    last = t
                    i0 = i
                    p, q, wsum = run_weights(x, y, invw, area, flip, bary, n_main,
                                             perspective, t, i, j)
                    o = tri[t]
                    k = np.int64(tri_object[o])
                    mode = np.int64(shading[k])
                    nm = (nm_rows[k, 0], nm_rows[k, 1], nm_rows[k, 2])
                    face_n = _row3(face_normals, o)
                    if mode != Shading.FLAT:
                        pn = _planes3(normals, o, p, q)
                    if mode == Shading.PHONG and nm[1] > 0:
                        pt = _planes4(tangents, o, p, q)
                        puv = _planes2(uvs, o, p, q)
                object_id[j, i] = k
                di = np.float64(i - i0)
                if mode == Shading.FLAT:
                    n = face_n
                else:
                    # the planes of the normals are not divided by the perspective
                    # denominator: only their direction counts
                    n = (_at(pn[0], di), _at(pn[1], di), _at(pn[2], di))
                    if mode == Shading.PHONG and nm[1] > 0:
                        s = 1.0 / _at(wsum, di) if perspective else 1.0
                        m = decode_normal(sample(nm_texels, nm[0], nm[1], nm[2],
                                                 _at(puv[0], di) * s, _at(puv[1], di) * s,
                                                 wrap, bilinear))
                        tan = (_at(pt[0], di), _at(pt[1], di), _at(pt[2], di))
                        handedness = -1.0 if _at(pt[3], di) < 0.0 else 1.0
                        n = perturb_normal(n, tan, handedness, m)
                    else:
                        n = normalize3(n)
                normal[j, i, 0] = np.float32(n[0])
                normal[j, i, 1] = np.float32(n[1])
                normal[j, i, 2] = np.float32(n[2])
        band += parts


def draw_maps(ras: Raster, geo: Geometry, mat: Materials, lig: Lighting, *,
              parts: int | None = None, workers: Workers | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
    """``(object_id, normal)`` of the visibility buffer ``ras.ids`` (H, W) int32: object_id
    (H, W) int32, the object (``geo.tri_object`` of the pixel's triangle) or -1, and normal
    (H, W, 3) float32, the unit world-space shading normal or 0 (see the module). The
    bundles are those :func:`cpu_raster.render.shade` makes (``ras.zbuf`` is not read, so
    it may have been written over); ``parts``, ``workers``: as in
    :func:`~cpu_raster.fragment.shade_pixels` (any value gives the same bytes)."""
    h, w = ras.ids.shape
    object_id = np.empty((h, w), np.int32)
    normal = np.empty((h, w, 3), np.float32)
    if parts is None:
        parts = parts_for(thread_count(), MAPS_PARTS_PER_THREAD)
    run_parts(maps_part, parts, ras, geo, mat, lig, object_id, normal, workers=workers)
    return object_id, normal


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
