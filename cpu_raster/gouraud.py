"""Gouraud's vertex stage (mesh.vert's per-corner lighting): at every corner of a
Gouraud-shaded object's triangles, the signed diffuse term per light and the highlights,
which :mod:`cpu_raster.fragment` interpolates per pixel (docs/contract.md §4, §8)."""

from __future__ import annotations

import numpy as np
from numba import njit

from cpu_raster.lights import L_B, L_G, L_R, L_SHADOW, light_row, light_terms
from cpu_raster.shading import lambert, normalize3, specular_term
from cpu_raster.threads import Workers, parts_for, run_parts, thread_count
from rasterlab.enums import LightType, Shading
from rasterlab.kernel_cache import ship
from rasterlab.prepare import LIGHT_TYPE


@njit(cache=True, error_model="numpy", nogil=True)
def _corner_terms_part(part, parts, normals, world, tri_object, shading, ns, highlights, rows,
                       view, which, out):
    """:func:`corner_terms` for the triangles of part ``part`` of ``parts`` (contiguous
    ranges), into ``out``; view (model, eye). ``which`` (live, corners, n_vertices): live
    (F,) bool the triangles whose terms are made, corners
    (F, 3) int32 the vertex of each corner (or (0, 3): none known), n_vertices how many:
    a corner whose vertex an earlier corner of this part had with the same normal copies
    that corner's terms (the same inputs: the same numbers) instead of making them
    again."""
    f = normals.shape[0]
    n_lights = rows.shape[0]
    model, eye = view
    live, corners, n_vertices = which
    shared = corners.shape[0] == f
    seen = np.full(n_vertices if shared else 0, -1, np.int32)  # vertex -> its corner here
    for t in range(f * part // parts, f * (part + 1) // parts):
        k = tri_object[t]
        if not live[t] or shading[k] != Shading.GOURAUD:
            continue
        for v in range(3):
            if shared:
                c = seen[corners[t, v]]
                if c >= 0 and (normals[c // 3, c % 3, 0] == normals[t, v, 0]
                               and normals[c // 3, c % 3, 1] == normals[t, v, 1]
                               and normals[c // 3, c % 3, 2] == normals[t, v, 2]):
                    for j in range(out.shape[2]):
                        out[t, v, j] = out[c // 3, c % 3, j]
                    continue
                seen[corners[t, v]] = 3 * t + v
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
                 view: tuple, n_shadows: int, *,
                 corners: np.ndarray | None = None, live: np.ndarray | None = None,
                 workers: Workers | None = None) -> np.ndarray:
    """The Gouraud vertex stage: at every corner of a Gouraud-shaded object's triangles,
    per light the signed diffuse term a_k lambert(normalize(n_i), l_k) (a_k the point
    attenuation, 1 for directional lights), then, where ``highlights``, the rgb sum
    sum_k L_k a_k spec_k over the lights without a shadow map, then a_k spec_k of each
    shadowing light in shadow-map order (its radiance and shadow factor are applied per
    pixel). Other objects' corners are 0, and those of the triangles not ``live``. The same
    bytes for any number of threads.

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
    view : (int, (3,) tuple of float)
        (model, eye): a :class:`~rasterlab.enums.Specular` value and the camera position
        (world).
    n_shadows : int
        The number of shadow maps.
    corners : (F, 3) int, optional
        The vertex of each corner (:attr:`rasterlab.prepare.Prepared.corner_index`, world
        == positions[corners]): with highlights or a point light (terms of roots, divisions
        and a power) a vertex's terms are made once per part and copied to its other
        corners of the same normal (the same numbers; a vertex of several normals, a
        crease, makes them per normal). None: every corner makes its own.
    live : (F,) bool, optional
        The triangles whose terms are made (:func:`cpu_raster.raster.drawn_triangles`:
        those the fragment stage can read); the others' are 0, as other objects' are.
        None: all of them.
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
    long_terms = highlights or bool(np.any(rows[:, LIGHT_TYPE] == LightType.POINT))
    if corners is None or not long_terms:  # a short term costs what finding it does
        # read-only, as Prepared's corners are: one compiled version for both
        corners, n_vertices = np.zeros((0, 3), np.int32), 0
        corners.flags.writeable = False
    else:
        corners = np.ascontiguousarray(corners, np.int32)  # Prepared's: no copy
        n_vertices = int(corners.max()) + 1 if corners.size else 0
    live = np.ones(f, np.bool_) if live is None else np.ascontiguousarray(live, np.bool_)
    live = live.view()
    live.flags.writeable = False  # one compiled version for both
    run_parts(_corner_terms_part, parts_for(thread_count(), CORNER_PARTS_PER_THREAD), normals,
              world, tri_object, shading, ns, bool(highlights), rows,
              (int(view[0]), tuple(float(x) for x in view[1])), (live, corners, n_vertices),
              out, workers=workers)
    return out


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
