"""The light rows and the sums over the lights, shared by Gouraud's vertex stage
(:mod:`cpu_raster.gouraud`) and the fragment stage (:mod:`cpu_raster.fragment`).

A light is a row of ``LIGHT_FIELDS`` floats (:attr:`rasterlab.prepare.Prepared.lights`,
columns ``rasterlab.prepare.LIGHT_*``); the kernels take it as a tuple, one name per
column here (``L_*``): numba reads a tuple at a constant index without copying it. The sum
over the lights (:func:`light_sum`) is written out for ``MAX_LIGHTS`` lights, and
:func:`shadow_tuple` for as many shadow factors: a tuple indexed by a variable is copied
to memory at every access. Both are tied to ``MAX_LIGHTS`` and the rows to
``LIGHT_FIELDS`` by :func:`check_layout`, run at import, so that a raised limit or a new
column fails here instead of dropping lights in silence.

The helpers are inlined (``inline="always"``): compiled once and called, they halve the
fragment stage's compile time but make the Phong draws 1.5x slower (the light tuple is
passed by value per pixel); the compile time is the build's (rasterlab.kernel_cache), not
the first render's.
"""

from __future__ import annotations

import inspect
import re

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
from rasterlab.limits import MAX_LIGHTS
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
LIT = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)  # MAX_LIGHTS shadow factors: no shadow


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
def _one_light(acc, lk, n, unit, nn, p, e, model, ns, highlights, vis):
    """acc + light row lk's (diffuse, specular) terms times its shadow factor ``vis``
    (see :func:`light_sum`)."""
    l_dir, a = light_terms(lk, p)
    i = lambert(n, l_dir) if unit else lambert_normalized(n, l_dir)
    i = min(max(i, 0.0), 1.0) * a * vis
    d, sp = acc
    d = (d[0] + lk[L_R] * i, d[1] + lk[L_G] * i, d[2] + lk[L_B] * i)
    if highlights:
        h = specular_term(model, nn, l_dir, e, ns) * a * vis
        sp = (sp[0] + lk[L_R] * h, sp[1] + lk[L_G] * h, sp[2] + lk[L_B] * h)
    return d, sp


@njit(cache=True, error_model="numpy", inline="always")
def light_sum(lights, n_lights, model, n, unit, p, eye, ns, highlights, shadow):
    """(diffuse, specular) rgb: sum_k s_k L_k max(0, -n·l_k) and sum_k s_k L_k spec_k over
    the lights (docs/contract.md §8), at world point p with normal n; ``shadow`` the
    MAX_LIGHTS shadow factors s_k (1.0 lit, 0.0 in shadow; :data:`LIT` for none).

    ``unit``: n is unit (flat, normal-mapped), else only its direction counts (the
    interpolated normal; :func:`~cpu_raster.shading.lambert_normalized`). ``highlights``:
    whether to compute the specular sum (ks > 0), with exponent ns and the eye at ``eye``.
    The loop over the lights is written out (constant indices into the tuple of lights),
    one call per light up to MAX_LIGHTS (:func:`check_layout`).
    """
    nn = n
    e = (0.0, 0.0, 0.0)
    if highlights:
        if not unit:
            nn = normalize3(n)
        e = normalize3((eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]))
    acc = (BLACK, BLACK)
    acc = _one_light(acc, lights[0], n, unit, nn, p, e, model, ns, highlights, shadow[0])
    if n_lights > 1:
        acc = _one_light(acc, lights[1], n, unit, nn, p, e, model, ns, highlights, shadow[1])
        if n_lights > 2:
            acc = _one_light(acc, lights[2], n, unit, nn, p, e, model, ns, highlights, shadow[2])
        if n_lights > 3:
            acc = _one_light(acc, lights[3], n, unit, nn, p, e, model, ns, highlights, shadow[3])
        if n_lights > 4:
            acc = _one_light(acc, lights[4], n, unit, nn, p, e, model, ns, highlights, shadow[4])
        if n_lights > 5:
            acc = _one_light(acc, lights[5], n, unit, nn, p, e, model, ns, highlights, shadow[5])
        if n_lights > 6:
            acc = _one_light(acc, lights[6], n, unit, nn, p, e, model, ns, highlights, shadow[6])
        if n_lights > 7:
            acc = _one_light(acc, lights[7], n, unit, nn, p, e, model, ns, highlights, shadow[7])
    return acc


@njit(cache=True, error_model="numpy", inline="always")
def shadow_tuple(vis):
    """The (MAX_LIGHTS,) float64 shadow factors ``vis`` as a MAX_LIGHTS-tuple (what
    :func:`light_sum` takes)."""
    return (vis[0], vis[1], vis[2], vis[3], vis[4], vis[5], vis[6], vis[7])


def check_layout() -> None:
    """Raise RuntimeError unless the written-out code matches the limits: :func:`light_sum`
    makes MAX_LIGHTS calls, the last for light MAX_LIGHTS - 1 (read from its source),
    :func:`shadow_tuple` and :data:`LIT` have MAX_LIGHTS entries, :func:`light_row` takes
    the LIGHT_FIELDS columns of a row, and every ``L_*`` column is one of them."""
    source = inspect.getsource(light_sum.py_func)
    calls = re.findall(r"_one_light\(acc, lights\[(\d+)\],.*shadow\[(\d+)\]\)", source)
    last = max((max(int(k), int(m)) for k, m in calls), default=-1)
    if len(calls) != MAX_LIGHTS or last != MAX_LIGHTS - 1:
        raise RuntimeError(f"cpu_raster.lights.light_sum is written out for {len(calls)} "
                           f"lights, not the MAX_LIGHTS = {MAX_LIGHTS} of rasterlab.limits: "
                           f"write out one call per light")
    if (len(LIT) != MAX_LIGHTS
            or shadow_tuple.py_func(np.arange(MAX_LIGHTS)) != tuple(range(MAX_LIGHTS))):
        raise RuntimeError(f"cpu_raster.lights.LIT and shadow_tuple must have MAX_LIGHTS = "
                           f"{MAX_LIGHTS} entries (rasterlab.limits)")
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
