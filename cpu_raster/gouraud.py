"""Gouraud's vertex stage (mesh.vert's per-corner lighting): at every corner of a
Gouraud-shaded object's triangles, the signed diffuse term per light and the highlights,
which :mod:`cpu_raster.fragment` interpolates per pixel (docs/contract.md §4, §8)."""

from __future__ import annotations

import numpy as np
from numba import njit

from cpu_raster.lights import L_B, L_G, L_R, L_SHADOW, light_row, light_terms
from cpu_raster.shading import lambert, normalize3, specular_term
from cpu_raster.threads import Workers, parts_for, run_parts, thread_count
from rasterlab.enums import Shading
from rasterlab.kernel_cache import ship


@njit(cache=True, error_model="numpy", nogil=True)
def _corner_terms_part(part, parts, normals, world, tri_object, shading, ns, highlights, rows,
                       model, eye, out):
    """:func:`corner_terms` for the triangles of part ``part`` of ``parts`` (contiguous
    ranges), into ``out``."""
    f = normals.shape[0]
    n_lights = rows.shape[0]
    for t in range(f * part // parts, f * (part + 1) // parts):
        k = tri_object[t]
        if shading[k] != Shading.GOURAUD:
            continue
        for v in range(3):
            n = normalize3((np.float64(normals[t, v, 0]), np.float64(normals[t, v, 1]),
                            np.float64(normals[t, v, 2])))
            p = (np.float64(world[t, v, 0]), np.float64(world[t, v, 1]),
                 np.float64(world[t, v, 2]))
            e = (0.0, 0.0, 0.0)
            if highlights:  # the vector to the eye: two roots and divisions, only if used
                e = normalize3((eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]))
            sr = sg = sb = 0.0
            for j in range(n_lights):
                lk = light_row(rows, j)
                l_dir, a = light_terms(lk, p)
                out[t, v, j] = lambert(n, l_dir) * a
                if highlights:
                    h = specular_term(model, n, l_dir, e, ns[k]) * a
                    if lk[L_SHADOW] >= 0.0:  # a shadow map's light
                        out[t, v, n_lights + 3 + np.int64(lk[L_SHADOW])] = h
                    else:
                        sr += lk[L_R] * h
                        sg += lk[L_G] * h
                        sb += lk[L_B] * h
            if highlights:
                out[t, v, n_lights] = sr
                out[t, v, n_lights + 1] = sg
                out[t, v, n_lights + 2] = sb


CORNER_PARTS_PER_THREAD = 4


def corner_terms(normals: np.ndarray, world: np.ndarray, tri_object: np.ndarray,
                 shading: np.ndarray, ns: np.ndarray, highlights: bool, rows: np.ndarray,
                 model: int, eye: tuple, n_shadows: int, *,
                 workers: Workers | None = None) -> np.ndarray:
    """The Gouraud vertex stage: at every corner of a Gouraud-shaded object's triangles,
    per light the signed diffuse term a_k lambert(normalize(n_i), l_k) (a_k the point
    attenuation, 1 for directional lights), then, where ``highlights``, the rgb sum
    sum_k L_k a_k spec_k over the lights without a shadow map, then a_k spec_k of each
    shadowing light in shadow-map order (its radiance and shadow factor are applied per
    pixel). Other objects' corners are 0. The same bytes for any number of threads.

    Parameters
    ----------
    normals : (F, 3, 3) float32
        The unit world corner normals of the F triangles.
    world : (F, 3, 3) float32
        The world corner positions.
    tri_object : (F,) int32
        The object of each triangle.
    shading : (K,) int64
        Each object's :class:`~rasterlab.enums.Shading` value.
    ns : (K,) float64
        Each object's specular exponent.
    highlights : bool
        Whether any Gouraud-shaded object has ks > 0 (the highlights' columns).
    rows : (L, LIGHT_FIELDS) float64
        The light rows (:attr:`rasterlab.prepare.Prepared.lights`).
    model : int
        A :class:`~rasterlab.enums.Specular` value.
    eye : (3,) tuple of float
        The camera position (world).
    n_shadows : int
        The number of shadow maps.
    workers : Workers, optional
        The threads to run on (default: new ones, see :func:`~cpu_raster.threads.run_parts`).

    Returns
    -------
    (F, 3, L + (3 + n_shadows) * highlights) float32
        The corner terms (:attr:`cpu_raster.bundles.Geometry.corner_light`).
    """
    f = normals.shape[0]
    c = rows.shape[0] + (3 + n_shadows if highlights else 0)
    out = np.zeros((f, 3, c), np.float32)
    rows = np.ascontiguousarray(rows, np.float64)
    run_parts(_corner_terms_part, parts_for(thread_count(), CORNER_PARTS_PER_THREAD), normals,
              world, tri_object, shading, ns, bool(highlights), rows, int(model),
              tuple(float(x) for x in eye), out, workers=workers)
    return out


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
