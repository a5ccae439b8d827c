"""Clipping of triangles in clip space, as OpenGL does before the perspective divide.

Triangles are cut against the near plane (z >= -w) and the far plane (z <= w), so a
triangle that crosses the near plane is cut, not distorted; and against a guard band
|x|, |y| <= GUARD · w far outside the viewport, which changes no covered pixel but keeps
the fixed-point edge functions of the rasterizer inside 64-bit integers.

A clipped triangle becomes a fan of sub-triangles; each sub-triangle vertex is recorded as
barycentric weights of the ORIGINAL triangle's corners, so attributes are always
interpolated from the original corners.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from rasterlab.kernel_cache import ship

GUARD = 64.0  # guard band, in multiples of w (viewport half-widths)
MAX_POLY = 9  # a triangle cut by 6 planes has at most 3 + 6 vertices


@dataclass(frozen=True)
class Clipped:
    """Sub-triangles after clipping.

    clip:   (M, 3, 4) float64 clip-space vertices of the sub-triangles
    orig:   (M,) int32 index of the original triangle each came from (ascending)
    bary:   (M, 3, 3) float64: bary[r, k] = weights of the original corners for vertex k,
            for perspective-correct attributes (linear in clip space)
    bary_np: (M, 3, 3) float64: the same for ``noperspective`` (affine) attributes, whose
            value at a new vertex is interpolated linearly in screen space along the cut
            edge, as Mesa's clipper does
    """

    clip: np.ndarray
    orig: np.ndarray
    bary: np.ndarray
    bary_np: np.ndarray


@njit(cache=True, error_model="numpy")
def point_plane_distance(c, plane):
    """Signed distance (inside >= 0) of a clip-space point c = (x, y, z, w) to clip plane
    0..5: near z >= -w, far z <= w, then the guard band x <= G w, x >= -G w, y <= G w,
    y >= -G w."""
    x, y, z, w = c[0], c[1], c[2], c[3]
    g = GUARD * w
    if plane == 0:
        return z + w
    if plane == 1:
        return w - z
    if plane == 2:
        return g - x
    if plane == 3:
        return g + x
    if plane == 4:
        return g - y
    return g + y


@njit(cache=True, error_model="numpy")
def plane_distance(pv, k, plane):
    """:func:`point_plane_distance` of vertex k of pv (n, 4)."""
    return point_plane_distance((pv[k, 0], pv[k, 1], pv[k, 2], pv[k, 3]), plane)


@njit(cache=True, error_model="numpy")
def _clip_polygons(clip, cand):
    """Sutherland-Hodgman against the 6 planes for the triangles ``cand``.

    Returns verts (C, MAX_POLY, 4), weights (C, MAX_POLY, 3) for perspective-correct
    attributes, weights (C, MAX_POLY, 3) for noperspective ones, counts (C,).
    """
    c = cand.shape[0]
    verts = np.zeros((c, MAX_POLY, 4))
    wts = np.zeros((c, MAX_POLY, 3))
    wnp = np.zeros((c, MAX_POLY, 3))
    counts = np.zeros(c, np.int64)
    pv = np.empty((MAX_POLY, 4))
    pw = np.empty((MAX_POLY, 3))
    pn = np.empty((MAX_POLY, 3))
    qv = np.empty((MAX_POLY, 4))
    qw = np.empty((MAX_POLY, 3))
    qn = np.empty((MAX_POLY, 3))
    for r in range(c):
        t = cand[r]
        n = 3
        for k in range(3):
            for j in range(4):
                pv[k, j] = clip[t, k, j]
            for j in range(3):
                pw[k, j] = 1.0 if j == k else 0.0
                pn[k, j] = pw[k, j]
        for plane in range(6):
            if n == 0:
                break
            m = 0
            for k in range(n):
                a = k
                b = (k + 1) % n
                da = plane_distance(pv, a, plane)
                db = plane_distance(pv, b, plane)
                if da >= 0.0:
                    for j in range(4):
                        qv[m, j] = pv[a, j]
                    for j in range(3):
                        qw[m, j] = pw[a, j]
                        qn[m, j] = pn[a, j]
                    m += 1
                if (da >= 0.0) != (db >= 0.0):
                    s = da / (da - db)
                    for j in range(4):
                        qv[m, j] = pv[a, j] + s * (pv[b, j] - pv[a, j])
                    # noperspective: the new vertex's position along the edge in screen
                    # space (x, or y where x agrees), as Mesa's draw_pipe_clip computes it
                    sn = s
                    for axis in range(2):
                        if pv[a, axis] != pv[b, axis]:
                            if pv[a, 3] != 0.0 and pv[b, 3] != 0.0 and qv[m, 3] != 0.0:
                                na = pv[a, axis] / pv[a, 3]
                                nb = pv[b, axis] / pv[b, 3]
                                if nb != na:
                                    sn = (qv[m, axis] / qv[m, 3] - na) / (nb - na)
                            break
                    for j in range(3):
                        qw[m, j] = pw[a, j] + s * (pw[b, j] - pw[a, j])
                        qn[m, j] = pn[a, j] + sn * (pn[b, j] - pn[a, j])
                    m += 1
            n = m
            for k in range(n):
                for j in range(4):
                    pv[k, j] = qv[k, j]
                for j in range(3):
                    pw[k, j] = qw[k, j]
                    pn[k, j] = qn[k, j]
        counts[r] = n
        for k in range(n):
            for j in range(4):
                verts[r, k, j] = pv[k, j]
            for j in range(3):
                wts[r, k, j] = pw[k, j]
                wnp[r, k, j] = pn[k, j]
    return verts, wts, wnp, counts


def clip_triangles(clip: np.ndarray) -> Clipped:
    """Cut triangles that cross a clip plane into their visible sub-triangles.

    Parameters
    ----------
    clip : (C, 3, 4) float32
        The clip coordinates of the C triangles' corners (as
        :func:`~cpu_raster.raster.transform_corners` makes them).

    Returns
    -------
    Clipped
        The M sub-triangles, in input order: clip (M, 3, 4) float64, orig (M,) int32 (an
        index into ``clip``), bary and bary_np (M, 3, 3) float64 (see :class:`Clipped`).
    """
    cand = np.arange(len(clip), dtype=np.int64)
    if cand.size == 0:
        return Clipped(
            np.zeros((0, 3, 4)), np.zeros(0, np.int32), np.zeros((0, 3, 3)),
            np.zeros((0, 3, 3)),
        )
    verts, wts, wnp, counts = _clip_polygons(clip, cand)
    ntri = np.maximum(counts - 2, 0)
    rows = np.repeat(np.arange(cand.size), ntri)
    fan = np.arange(int(ntri.sum())) - np.repeat(np.cumsum(ntri) - ntri, ntri)
    idx = np.stack([np.zeros_like(fan), fan + 1, fan + 2], axis=1)
    return Clipped(
        verts[rows[:, None], idx], cand[rows].astype(np.int32), wts[rows[:, None], idx],
        wnp[rows[:, None], idx],
    )


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
