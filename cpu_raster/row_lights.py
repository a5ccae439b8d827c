"""The light sums of the pixels whose sums are long, made a table of pixels at a time.

A pixel's light sum (mesh.frag's ``light_sum``, :func:`cpu_raster.lights.light_sum`) is
short for directional lights without highlights: a dot product and a clamp per light,
made in the run loop of :func:`cpu_raster.fragment._shade_row` (:func:`diffuse_sum`).
With a highlight or a point light it is a chain of square roots, divisions and a power,
each waiting for the one before (about 70 ns per pixel here): made one pixel at a time in
the run loop, no two pixels' chains overlap. So the run loop puts such a flat or Phong
pixel into a table instead (:func:`put_entry`: its base color, ks, normal, world
position, shadow factors and the object's Ns) and, every ``ROW_CHUNK`` entries and at the
row's end, :func:`row_light_sums` makes the sums of the table's entries one light at a
time, a short loop over the entries whose chains the processor runs several at once, and
:func:`row_colors` writes their colors (:func:`lit_color`). The sums are those of
:func:`cpu_raster.lights.light_sum`, term by term and in its order (equal to a few units
in the last place: the fused multiply-adds fall where each function's compile puts them),
and the pictures the bytes they were when the sums were made in the run loop
(``tools/frame_hashes.py``: 426 frames, 1684 arrays, none changed).

The table is ``lane`` (ROW_CHUNK, ENTRY_FIELDS) float64, one row per entry (``E_*``
columns: an entry's numbers side by side, 18 KB in all: in the first-level cache between
the loops; a column per entry, or a table per image row, thrashed it and was 1.3-2x
slower), and ``lane_i`` (ROW_CHUNK, 3) int64: the entry's pixel column, its object, and
its *source*, the entry whose sums it takes: itself, or for a flat face without shadows
the face's first entry in the table (the sums are the same at every pixel of a face, as
mesh.frag makes them from the flat varyings; a face cut by the table's end makes them
again in the next, the same numbers).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cpu_raster.lights import L_B, L_G, L_R, diffuse_term, highlight_vectors, light_row
from cpu_raster.shading import shade_lit, specular_term
from rasterlab.kernel_cache import ship
from rasterlab.limits import MAX_LIGHTS

# the columns of an entry's row in ``lane``
E_BASE = 0  # 3: the base color (the object's color times the texel)
E_KS = 3  # 3: ks (times the specular map's texel)
E_N = 6  # 3: the normal (unit where E_UNIT, else only its direction counts)
E_P = 9  # 3: the world position (a flat face's center)
E_NN = 12  # 3: the unit normal (highlights only)
E_EYE = 15  # 3: the unit vector to the eye (highlights only)
E_DIFFUSE = 18  # 3: the diffuse sum
E_SPECULAR = 21  # 3: the specular sum (before ks)
E_UNIT = 24  # 1.0 where E_N is unit
E_NS = 25  # the object's Ns
E_HIGHLIGHTS = 26  # 1.0 where the object has highlights (ks > 0)
E_VIS = 27  # MAX_LIGHTS: the shadow factor per light (only with shadow maps)
ENTRY_FIELDS = E_VIS + MAX_LIGHTS
# the columns of ``lane_i``
I_PIXEL, I_OBJECT, I_SOURCE = range(3)
ENTRY_INTS = 3
ROW_CHUNK = 64  # entries per table: 18 KB, in the first-level cache between its loops


@njit(cache=True, error_model="numpy", inline="always")
def put_entry(lane, lane_i, d, i, obj, inputs, vis, n_lights, n_shadows, source):
    """Entry d of the row's table: pixel column i of the
    :class:`~cpu_raster.bundles.ObjectState` ``obj``; inputs (base, ks, n, unit, p): its
    base color, ks, normal n (unit or not) and world position p (of
    :func:`cpu_raster.fragment.fragment`); the shadow factors ``vis`` (MAX_LIGHTS,)
    float64 (read only with shadow maps) and the entry whose sums it takes (``source``, d
    itself or an earlier entry)."""
    base, ks, n, unit, p = inputs
    lane[d, E_BASE], lane[d, E_BASE + 1], lane[d, E_BASE + 2] = base
    lane[d, E_KS], lane[d, E_KS + 1], lane[d, E_KS + 2] = ks
    lane[d, E_N], lane[d, E_N + 1], lane[d, E_N + 2] = n
    lane[d, E_P], lane[d, E_P + 1], lane[d, E_P + 2] = p
    lane[d, E_UNIT] = 1.0 if unit else 0.0
    lane[d, E_NS] = obj.ns
    lane[d, E_HIGHLIGHTS] = 1.0 if obj.highlights else 0.0
    if n_shadows > 0:
        for k in range(n_lights):
            lane[d, E_VIS + k] = vis[k]
    lane_i[d, I_PIXEL] = i
    lane_i[d, I_OBJECT] = obj.index
    lane_i[d, I_SOURCE] = source


@njit(cache=True, error_model="numpy", inline="always")
def diffuse_sum(first, rows, n_lights, n, unit, p, vis):
    """The diffuse sum sum_k vis_k L_k max(0, -n·l_k) of a pixel without highlights (see
    :func:`~cpu_raster.lights.diffuse_term`): ``first`` the first light's row as a tuple
    (its numbers stay in registers), rows (MAX_LIGHTS, LIGHT_FIELDS) float64 all the light
    rows, vis (MAX_LIGHTS,) float64 the shadow factors. What the pixels whose sums are
    short make in the run loop (:func:`cpu_raster.fragment._shade_row`); the same numbers
    as :func:`row_light_sums` (to the last place: see the module's docstring)."""
    i = diffuse_term(first, n, unit, p, vis[0])[2]
    dr, dg, db = 0.0 + first[L_R] * i, 0.0 + first[L_G] * i, 0.0 + first[L_B] * i
    for k in range(1, n_lights):
        lk = light_row(rows, k)
        i = diffuse_term(lk, n, unit, p, vis[k])[2]
        dr = dr + lk[L_R] * i
        dg = dg + lk[L_G] * i
        db = db + lk[L_B] * i
    return (dr, dg, db)


@njit(cache=True, error_model="numpy", fastmath=True)
def row_light_sums(lane, lane_i, nd, rows, n_lights, model, eye, n_shadows):
    """The diffuse and specular sums (E_DIFFUSE, E_SPECULAR) of the first ``nd`` entries
    of the table that are their own source: sum_k s_k L_k max(0, -n·l_k) and sum_k s_k L_k
    spec_k over the lights, as :func:`cpu_raster.lights.light_sum` makes them (the same
    terms, added in the same order), one light at a time over the entries.

    rows: (MAX_LIGHTS, LIGHT_FIELDS) float64 the light rows; n_lights of them lights;
    model: a :class:`~rasterlab.enums.Specular` value; eye: the camera position (world);
    n_shadows: the number of shadow maps (0: every shadow factor is 1).
    """
    for d in range(nd):  # the sums start at zero; the vectors of the highlights
        if lane_i[d, I_SOURCE] != d:
            continue
        for c in range(3):
            lane[d, E_DIFFUSE + c] = 0.0
            lane[d, E_SPECULAR + c] = 0.0
        if lane[d, E_HIGHLIGHTS] > 0.0:
            nn, e = highlight_vectors((lane[d, E_N], lane[d, E_N + 1], lane[d, E_N + 2]),
                                      lane[d, E_UNIT] > 0.0,
                                      (lane[d, E_P], lane[d, E_P + 1], lane[d, E_P + 2]), eye)
            lane[d, E_NN], lane[d, E_NN + 1], lane[d, E_NN + 2] = nn
            lane[d, E_EYE], lane[d, E_EYE + 1], lane[d, E_EYE + 2] = e
    for k in range(n_lights):
        add_light(lane, lane_i, nd, light_row(rows, k), k, model, n_shadows)


@njit(cache=True, error_model="numpy", fastmath=True)
def add_light(lane, lane_i, nd, lk, k, model, n_shadows):
    """Add light k's terms (its row lk, a tuple: its numbers stay in registers) to the
    sums of the first ``nd`` entries that are their own source (see
    :func:`row_light_sums`)."""
    for d in range(nd):
        if lane_i[d, I_SOURCE] != d:
            continue
        n = (lane[d, E_N], lane[d, E_N + 1], lane[d, E_N + 2])
        p = (lane[d, E_P], lane[d, E_P + 1], lane[d, E_P + 2])
        vis = lane[d, E_VIS + k] if n_shadows > 0 else 1.0
        l_dir, a, i = diffuse_term(lk, n, lane[d, E_UNIT] > 0.0, p, vis)
        lane[d, E_DIFFUSE] = lane[d, E_DIFFUSE] + lk[L_R] * i
        lane[d, E_DIFFUSE + 1] = lane[d, E_DIFFUSE + 1] + lk[L_G] * i
        lane[d, E_DIFFUSE + 2] = lane[d, E_DIFFUSE + 2] + lk[L_B] * i
        if lane[d, E_HIGHLIGHTS] > 0.0:
            nn = (lane[d, E_NN], lane[d, E_NN + 1], lane[d, E_NN + 2])
            e = (lane[d, E_EYE], lane[d, E_EYE + 1], lane[d, E_EYE + 2])
            h = specular_term(model, nn, l_dir, e, lane[d, E_NS]) * a * vis
            lane[d, E_SPECULAR] = lane[d, E_SPECULAR] + lk[L_R] * h
            lane[d, E_SPECULAR + 1] = lane[d, E_SPECULAR + 1] + lk[L_G] * h
            lane[d, E_SPECULAR + 2] = lane[d, E_SPECULAR + 2] + lk[L_B] * h


@njit(cache=True, error_model="numpy", fastmath=True)
def row_colors(j, lane, lane_i, nd, ambient, color):
    """Write the colors of the first ``nd`` entries into row j of ``color`` (H, W, 3)
    uint8: :func:`lit_color` of the entry's base color and ks with its source's sums and
    its object's ambient term (``ambient`` (K, 3) float64, Materials.ambient)."""
    for d in range(nd):
        s = lane_i[d, I_SOURCE]
        k = lane_i[d, I_OBJECT]
        c = lit_color((lane[d, E_BASE], lane[d, E_BASE + 1], lane[d, E_BASE + 2]),
                      (lane[d, E_KS], lane[d, E_KS + 1], lane[d, E_KS + 2]),
                      ((lane[s, E_DIFFUSE], lane[s, E_DIFFUSE + 1], lane[s, E_DIFFUSE + 2]),
                       (lane[s, E_SPECULAR], lane[s, E_SPECULAR + 1],
                        lane[s, E_SPECULAR + 2])),
                      (ambient[k, 0], ambient[k, 1], ambient[k, 2]))
        i = lane_i[d, I_PIXEL]
        # float -> unorm8 as GL converts: round(c * 255); c is in [0, 1]
        color[j, i, 0] = np.uint8(np.int32(c[0] * 255.0 + 0.5))
        color[j, i, 1] = np.uint8(np.int32(c[1] * 255.0 + 0.5))
        color[j, i, 2] = np.uint8(np.int32(c[2] * 255.0 + 0.5))


@njit(cache=True, error_model="numpy", inline="always")
def lit_color(base, ks, sums, ambient):
    """The end of mesh.frag's main(): the color in 0..1 of the light ``sums`` (diffuse,
    specular) for a base color, ks and ambient term (rgb tuples)."""
    diffuse, specular = sums
    specular = (ks[0] * specular[0], ks[1] * specular[1], ks[2] * specular[2])
    return shade_lit(base, diffuse, specular, ambient)


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
