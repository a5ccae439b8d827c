"""The interpolation of the varyings (mesh.vert's outputs) along a run of pixels.

A row is shaded in runs of pixels won by one triangle. At a run's first pixel
:func:`run_weights` gives the weights of the submitted triangle's corners as affine
functions of the pixel offset di (perspective: before the division by their sum), and the
``planes*`` helpers turn each corner attribute into a plane (A, B), evaluated per pixel as
A di + B (:func:`at`): one multiply-add per channel. Each helper takes one array and has no
branch: an array handed to a helper with branches gets its reference count updated (an
atomic operation) on every call (the lesson of cpu_raster.raster).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from cpu_raster.lights import BLACK
from cpu_raster.raster import SUBPIXEL
from rasterlab.kernel_cache import ship


@njit(cache=True, error_model="numpy", inline="always")
def _plane(p, q, x0, x1, x2):
    """(A, B): an attribute's weighted sum along a row, sum_c (p_c di + q_c) x_c, as
    A di + B; p, q 3-tuples of weights of the submitted triangle's corners."""
    return (p[0] * x0 + p[1] * x1 + p[2] * x2, q[0] * x0 + q[1] * x1 + q[2] * x2)


@njit(cache=True, error_model="numpy", inline="always")
def corner_plane(p, q, a, o, ch):
    """The plane of channel ``ch`` of a (F, 3, C) float32 corner attribute ``a`` of
    triangle o (see :func:`_plane`)."""
    return _plane(p, q, np.float64(a[o, 0, ch]), np.float64(a[o, 1, ch]),
                  np.float64(a[o, 2, ch]))


@njit(cache=True, error_model="numpy", inline="always")
def at(plane, di):
    """An attribute plane (A, B) at di pixels from the run's first pixel."""
    return plane[0] * di + plane[1]


@njit(cache=True, error_model="numpy", inline="always")
def _to_corners(w0, w1, w2, r, bary):
    """Weights of a setup row's corners (in the sub-triangle's vertex order) as weights of
    the submitted triangle's corners: themselves for r < 0, else through ``bary[r]``."""
    if r < 0:
        return (w0, w1, w2)
    return (w0 * bary[r, 0, 0] + w1 * bary[r, 1, 0] + w2 * bary[r, 2, 0],
            w0 * bary[r, 0, 1] + w1 * bary[r, 1, 1] + w2 * bary[r, 2, 1],
            w0 * bary[r, 0, 2] + w1 * bary[r, 1, 2] + w2 * bary[r, 2, 2])


@njit(cache=True, error_model="numpy", inline="always")
def run_weights(x, y, invw, area, flip, bary, n_main, perspective, t, i, j):
    """The corner weights of setup row t (arrays of :class:`~cpu_raster.bundles.Raster`)
    along row j from pixel i on: (p, q, w) where the weight of corner c of the submitted
    triangle at pixel i + di is p[c] di + q[c], and w = (A, B) is the plane of their sum
    (perspective: 1 / w_clip interpolated).

    The screen-space barycentrics of a triangle are affine in the pixel index along a row:
    lambda_c(i) = lambda_c(i0) + (i - i0) d_c, from the same snapped fixed-point vertices
    the rasterizer used. With perspective interpolation an attribute is
    sum_c (lambda_c / w_c) x_c / sum_c (lambda_c / w_c): numerator and denominator are
    affine in i too, so each attribute gets two coefficients per run.
    """
    ax, bx, cx = np.int64(x[t, 0]), np.int64(x[t, 1]), np.int64(x[t, 2])
    ay, by, cy = np.int64(y[t, 0]), np.int64(y[t, 1]), np.int64(y[t, 2])
    inv_area = 1.0 / area[t]
    half = SUBPIXEL // 2
    py = np.int64(j) * SUBPIXEL + half
    px = np.int64(i) * SUBPIXEL + half
    # the barycentrics at pixel i and their steps per pixel
    l0 = ((cx - bx) * (py - by) - (cy - by) * (px - bx)) * inv_area
    l1 = ((ax - cx) * (py - cy) - (ay - cy) * (px - cx)) * inv_area
    l2 = 1.0 - l0 - l1
    d0 = -(cy - by) * SUBPIXEL * inv_area
    d1 = -(ay - cy) * SUBPIXEL * inv_area
    d2 = -(d0 + d1)
    wsum = (0.0, 0.0)
    if perspective:
        w0, w1, w2 = (np.float64(invw[t, 0]), np.float64(invw[t, 1]),
                      np.float64(invw[t, 2]))
        p0, p1, p2 = d0 * w0, d1 * w1, d2 * w2
        q0, q1, q2 = l0 * w0, l1 * w1, l2 * w2
        wsum = (p0 + p1 + p2, q0 + q1 + q2)
    else:
        p0, p1, p2 = d0, d1, d2
        q0, q1, q2 = l0, l1, l2
    if flip[t]:  # setup swapped corners 1 and 2 to make the winding positive
        p1, p2 = p2, p1
        q1, q2 = q2, q1
    r = t - n_main
    return _to_corners(p0, p1, p2, r, bary), _to_corners(q0, q1, q2, r, bary), wsum


class Planes(NamedTuple):
    """The attribute planes (A, B) of one run (set up by
    :func:`cpu_raster.fragment.shade_part`); attributes the object does not use are (0, 0).
    Normals and tangents are left unscaled by the
    perspective denominator (lighting takes only their directions, see
    :func:`~cpu_raster.shading.lambert_normalized` and
    :func:`~cpu_raster.shading.perturb_normal`)."""

    w: tuple  # sum of the weights (perspective: 1 / w_clip)
    uv: tuple  # two planes, u and v
    normal: tuple  # three planes, x y z
    tangent: tuple  # four planes, x y z and handedness
    position: tuple  # three planes, world x y z (point lights, highlights, shadows)
    face_normal: tuple  # the unit face normal (mesh.vert's flat v_face_normal)
    face_center: tuple  # the face center (flat v_face_center, see :func:`face_center`)


ZERO = (0.0, 0.0)
ZERO3 = (ZERO, ZERO, ZERO)
ZERO4 = (ZERO, ZERO, ZERO, ZERO)


@njit(cache=True, error_model="numpy", inline="always")
def no_planes():
    """A placeholder :class:`Planes` (of the same numba type as a run's)."""
    return Planes(ZERO, (ZERO, ZERO), ZERO3, ZERO4, ZERO3, BLACK, BLACK)


@njit(cache=True, error_model="numpy", inline="always")
def planes2(a, o, p, q):
    """The planes of the first two channels of a (F, 3, C) corner attribute (uv)."""
    return (corner_plane(p, q, a, o, 0), corner_plane(p, q, a, o, 1))


@njit(cache=True, error_model="numpy", inline="always")
def planes3(a, o, p, q):
    """The planes of the first three channels of a (F, 3, C) corner attribute (normal)."""
    return (corner_plane(p, q, a, o, 0), corner_plane(p, q, a, o, 1),
            corner_plane(p, q, a, o, 2))


@njit(cache=True, error_model="numpy", inline="always")
def planes4(a, o, p, q):
    """The planes of the four channels of a (F, 3, 4) corner attribute (tangent)."""
    return (corner_plane(p, q, a, o, 0), corner_plane(p, q, a, o, 1),
            corner_plane(p, q, a, o, 2), corner_plane(p, q, a, o, 3))


@njit(cache=True, error_model="numpy", inline="always")
def row3(a, o):
    """Row o of a (F, 3) float32 array as a 3-tuple of float64."""
    return (np.float64(a[o, 0]), np.float64(a[o, 1]), np.float64(a[o, 2]))


@njit(cache=True, error_model="numpy", inline="always")
def face_center(world, o):
    """Triangle o's face center as :func:`rasterlab.prepare.face_centers` makes it (the
    mean of its world corners (F, 3, 3) float32, in float64, rounded to float32: the
    numbers the GPU gets), as a 3-tuple of float64."""
    return (np.float64(np.float32((np.float64(world[o, 0, 0]) + np.float64(world[o, 1, 0])
                                   + np.float64(world[o, 2, 0])) / 3.0)),
            np.float64(np.float32((np.float64(world[o, 0, 1]) + np.float64(world[o, 1, 1])
                                   + np.float64(world[o, 2, 1])) / 3.0)),
            np.float64(np.float32((np.float64(world[o, 0, 2]) + np.float64(world[o, 1, 2])
                                   + np.float64(world[o, 2, 2])) / 3.0)))


@njit(cache=True, error_model="numpy", inline="always")
def at3(planes, di, s):
    """Three planes at di, times s."""
    return (at(planes[0], di) * s, at(planes[1], di) * s, at(planes[2], di) * s)


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
