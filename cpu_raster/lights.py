"""The light rows, one light's terms and the sum over the lights (:func:`light_sum`,
mesh.frag's twin), shared by Gouraud's vertex stage (:mod:`cpu_raster.gouraud`) and the
fragment stage's light sums (:mod:`cpu_raster.row_lights`).

A light is a row of ``LIGHT_FIELDS`` floats (:attr:`rasterlab.prepare.Prepared.lights`,
columns ``rasterlab.prepare.LIGHT_*``); the kernels take it as a tuple (:func:`light_row`),
one name per column here (``L_*``): numba reads a tuple at a constant index without
copying it, and a tuple handed to a loop keeps its numbers in registers. The rows are tied
to ``LIGHT_FIELDS`` by :func:`check_layout`, run at import, so that a new column fails
here instead of being read as another.

The per-light helpers (:func:`light_row`, :func:`light_terms`, :func:`diffuse_term`,
:func:`highlight_vectors`) are inlined (``inline="always"``) into the loops that call
them; :func:`light_sum`, the twin, is compiled on its own.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cpu_raster.shading import (
    attenuation,
    lambert,
    lambert_normalized,
    light_direction,
    light_distance,
    normalize3,
    specular_term,
)
from rasterlab.enums import LightType
from rasterlab.kernel_cache import ship
from rasterlab.prepare import (
    LIGHT_ATTENUATION,
    LIGHT_DIRECTION,
    LIGHT_FIELDS,
    LIGHT_POSITION,
    LIGHT_RADIANCE,
    LIGHT_SHADOW,
    LIGHT_TYPE,
)

# the columns of a light row (rasterlab.prepare.LIGHT_*), one name each
L_TYPE = LIGHT_TYPE
L_DIR_X, L_DIR_Y, L_DIR_Z = range(LIGHT_DIRECTION.start, LIGHT_DIRECTION.stop)
L_POS_X, L_POS_Y, L_POS_Z = range(LIGHT_POSITION.start, LIGHT_POSITION.stop)
L_R, L_G, L_B = range(LIGHT_RADIANCE.start, LIGHT_RADIANCE.stop)
L_ATT_C, L_ATT_L, L_ATT_Q = range(LIGHT_ATTENUATION.start, LIGHT_ATTENUATION.stop)
L_SHADOW = LIGHT_SHADOW
BLACK = (0.0, 0.0, 0.0)


@njit(cache=True, error_model="numpy", inline="always")
def light_row(rows, j):
    """Row j of a (L, LIGHT_FIELDS) float64 array of light rows as a LIGHT_FIELDS-tuple."""
    return (rows[j, 0], rows[j, 1], rows[j, 2], rows[j, 3], rows[j, 4], rows[j, 5],
            rows[j, 6], rows[j, 7], rows[j, 8], rows[j, 9], rows[j, 10], rows[j, 11],
            rows[j, 12], rows[j, 13], rows[j, 14], rows[j, 15])


@njit(cache=True, error_model="numpy", inline="always")
def light_terms(lk, p):
    """(l, a): light row lk's unit direction of travel at world point p and its attenuation
    (1 for a directional light)."""
    kind = np.int64(lk[L_TYPE])
    pos = (lk[L_POS_X], lk[L_POS_Y], lk[L_POS_Z])
    l_dir = light_direction(kind, (lk[L_DIR_X], lk[L_DIR_Y], lk[L_DIR_Z]), pos, p)
    a = 1.0
    if kind == LightType.POINT:
        a = attenuation((lk[L_ATT_C], lk[L_ATT_L], lk[L_ATT_Q]), light_distance(kind, pos, p))
    return l_dir, a


@njit(cache=True, error_model="numpy", inline="always")
def diffuse_term(lk, n, unit, p, vis):
    """(l, a, i): light row lk's unit direction of travel l and attenuation a at world
    point p (:func:`light_terms`), and its diffuse factor i = clamp(-n·l, 0, 1) a vis for
    the normal n (unit, else only its direction counts: lambert_normalized) and the
    shadow factor ``vis``: one light of mesh.frag's ``light_sum``."""
    l_dir, a = light_terms(lk, p)
    i = lambert(n, l_dir) if unit else lambert_normalized(n, l_dir)
    return l_dir, a, min(max(i, 0.0), 1.0) * a * vis


@njit(cache=True, error_model="numpy", inline="always")
def highlight_vectors(n, unit, p, eye):
    """(nn, e): the unit normal (n itself where ``unit``) and the unit vector from world
    point p to the eye, for the highlights of mesh.frag's ``light_sum``."""
    nn = n if unit else normalize3(n)
    return nn, normalize3((eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]))


@njit(cache=True, error_model="numpy")
def light_sum(rows, n_lights, model, n, unit, p, eye, ns, highlights, vis):
    """(diffuse, specular) rgb at world point p with normal n: sum_k s_k L_k max(0, -n·l_k)
    and sum_k s_k L_k spec_k over the lights (docs/contract.md §8), s_k = vis[k] the
    shadow factors (1.0 lit, 0.0 in shadow); the twin of mesh.frag's ``light_sum``, one
    pixel at a time.

    rows: (MAX_LIGHTS, LIGHT_FIELDS) float64 the light rows, n_lights of them lights;
    model: a :class:`~rasterlab.enums.Specular` value; unit: n is unit, else only its
    direction counts; highlights: whether to make the specular sum (ks > 0), exponent ns,
    the eye at ``eye``; vis: (MAX_LIGHTS,) float64. The renderer makes the same sums, term
    by term and in this order, a table of pixels at a time
    (:func:`cpu_raster.row_lights.row_light_sums`; compiled inside the fragment kernels,
    where fused multiply-adds fall differently, they agree with this to a few units in
    the last place).
    """
    nn, e = n, (0.0, 0.0, 0.0)
    if highlights:
        nn, e = highlight_vectors(n, unit, p, eye)
    d, sp = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for k in range(n_lights):
        lk = light_row(rows, k)
        l_dir, a, i = diffuse_term(lk, n, unit, p, vis[k])
        d = (d[0] + lk[L_R] * i, d[1] + lk[L_G] * i, d[2] + lk[L_B] * i)
        if highlights:
            h = specular_term(model, nn, l_dir, e, ns) * a * vis[k]
            sp = (sp[0] + lk[L_R] * h, sp[1] + lk[L_G] * h, sp[2] + lk[L_B] * h)
    return d, sp


def check_layout() -> None:
    """Raise RuntimeError unless the written-out code matches the limits: :func:`light_row`
    takes the LIGHT_FIELDS columns of a row, and every ``L_*`` column is one of them."""
    rows = np.arange(2 * LIGHT_FIELDS, dtype=np.float64).reshape(2, LIGHT_FIELDS)
    try:
        row = light_row.py_func(rows, 1)
    except IndexError:
        row = ()
    if row != tuple(rows[1]):
        raise RuntimeError(f"cpu_raster.lights.light_row must take the LIGHT_FIELDS = "
                           f"{LIGHT_FIELDS} columns of a light row (rasterlab.prepare)")
    columns = (L_TYPE, L_DIR_X, L_DIR_Y, L_DIR_Z, L_POS_X, L_POS_Y, L_POS_Z, L_R, L_G, L_B,
               L_ATT_C, L_ATT_L, L_ATT_Q, L_SHADOW)
    if max(columns) >= LIGHT_FIELDS:
        raise RuntimeError(f"a light column is beyond LIGHT_FIELDS = {LIGHT_FIELDS}")


check_layout()
ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
