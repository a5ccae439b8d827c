"""The fragment stage: shade the pixels the visibility buffer says were won.

Only winning fragments are shaded (one pass after all depth tests), so the cost per pixel
does not grow with depth complexity. Bands of rows are shaded in parallel; every pixel
depends only on its own inputs, so the bytes do not depend on the number of threads.

The kernels take the bundles of :mod:`cpu_raster.bundles` (made by
:mod:`cpu_raster.render`). A row is shaded in runs of pixels won by one triangle: when the
triangle changes, :func:`~cpu_raster.interpolate.run_weights` and the ``planes*`` helpers
of :mod:`cpu_raster.interpolate` set up the run's attribute planes (the varyings of
mesh.vert), and per pixel :func:`fragment` (mesh.frag's ``main()`` up to its light sums:
the base color, the shadow factors per light, Gouraud's interpolated sums, the normal and
point that flat and Phong are lit with) works from them. The light sums of directional
diffuse light are made there too (:func:`~cpu_raster.row_lights.diffuse_sum`), and the
pixel's color (:func:`~cpu_raster.row_lights.lit_color`, then
:func:`~cpu_raster.shading.shade_lit`); those with highlights or point lights are put in
a table and lit a table at a time (:mod:`cpu_raster.row_lights`: the same bytes, a
third less time). Helpers that take an array have no branch: an array handed to a
helper with branches gets its reference count updated (an atomic operation) on every call,
which triples the time of this stage (the lesson of cpu_raster.raster). The one exception
is :func:`fragment`, inlined at its one call site and handed :func:`borrowed` views of its
arrays (views without a reference: inlined or not, an array handed to it has its count
updated per pixel).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.core import cgutils
from numba.extending import intrinsic

from cpu_raster.bundles import (
    Geometry,
    Lighting,
    Materials,
    Raster,
    Target,
    Uniforms,
    has_normal_map,
    has_specular_map,
    has_texture,
    object_state,
)
from cpu_raster.interpolate import (
    ZERO,
    ZERO3,
    ZERO4,
    Planes,
    at,
    at3,
    corner_plane,
    face_center,
    no_planes,
    planes2,
    planes3,
    planes4,
    row3,
    run_weights,
)
from cpu_raster.lights import (
    BLACK,
    L_B,
    L_DIR_X,
    L_DIR_Y,
    L_DIR_Z,
    L_G,
    L_R,
    L_TYPE,
)
from cpu_raster.row_lights import (
    ENTRY_FIELDS,
    ENTRY_INTS,
    ROW_CHUNK,
    diffuse_sum,
    lit_color,
    put_entry,
    row_colors,
    row_light_sums,
)
from cpu_raster.shading import (
    decode_normal,
    normalize3,
    perturb_normal,
    sample,
    shadow_bias,
    shadow_factor,
)
from cpu_raster.threads import Workers, parts_for, run_parts, thread_count
from rasterlab.enums import LightType, Shading
from rasterlab.kernel_cache import ship
from rasterlab.limits import MAX_LIGHTS
from rasterlab.prepare import LIGHT_FIELDS


@intrinsic
def borrowed(typingctx, arr):
    """A view of array ``arr`` that holds no reference to it (its meminfo is NULL, and
    numba's reference-count updates skip a NULL one): handing it to a helper costs no
    atomic operation. Valid only while ``arr`` lives (:func:`_shade_row` makes them of
    its own locals, once per row)."""

    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, value=args[0])
        out = context.make_array(sig.return_type)(context, builder)
        for name in ("nitems", "itemsize", "data", "shape", "strides", "parent"):
            setattr(out, name, getattr(src, name))
        out.meminfo = cgutils.get_null_value(out.meminfo.type)
        return out._getvalue()

    return arr(arr), codegen


# the columns of :func:`_shade_row`'s per-light table: radiance rgb, 1.0 for a point light,
# the direction of travel
R_R, R_G, R_B, R_POINT, R_DIR_X, R_DIR_Y, R_DIR_Z = range(7)
R_FIELDS = 7


@njit(cache=True, error_model="numpy")
def window_to_distance(z, a, b):
    """One window depth z in [0, 1] -> distance along the view axis, for a projection with
    proj[2, 2] = a and proj[2, 3] = b: z_ndc = (a z_e + b) / (-z_e), so -z_e = b / (z_ndc + a).
    The same formula as the core's :func:`rasterlab.transform.linearize_depth`, per pixel.
    """
    return b / (2.0 * np.float64(z) - 1.0 + a)


@njit(cache=True, error_model="numpy", inline="always")
def fragment(u, obj, pl, di, s, samples, radiance, smaps, sm, slight, gp, vis):
    """One pixel of mesh.frag's main(), di pixels into its run, up to its light sums.

    u: the :class:`~cpu_raster.bundles.Uniforms`; obj: the
    :class:`~cpu_raster.bundles.ObjectState`; pl: the run's
    :class:`~cpu_raster.interpolate.Planes` (the varyings); s the perspective factor (1 /
    the interpolated 1 / w_clip, or 1 for affine); samples: (texel, nm_texel, spec_texel),
    the object's texture, normal map and specular map at the pixel's uv (0..1 rgb; unused
    where the object has none); radiance: :func:`_shade_row`'s per-light table (R_*);
    smaps, sm, slight: :class:`~cpu_raster.bundles.Lighting`'s shadow_maps, shadow_m and
    shadow_light; gp (C, 2) the run's Gouraud planes (the columns of
    ``Geometry.corner_light``: mesh.vert's v_diffuse, v_specular, v_shadow_specular); vis
    (MAX_LIGHTS,) float64 scratch for the shadow factors, 1.0 on entry for every light
    without a map (no entry of it but those of the maps' lights is ever written): on
    return it holds the pixel's.

    Returns (base, ks, n, unit, p, sums): the base color and ks at the pixel; n the normal
    it is lit with (flat: the face's; Phong: the interpolated one, normal-mapped or not;
    Gouraud: the face's, unused), ``unit`` whether n is unit already (else only its
    direction counts), p the world point it is lit at (flat: the face center); sums the
    Gouraud (diffuse, specular) light sums, for flat and Phong zeros: their sums are made
    from n, unit, p and vis by :func:`cpu_raster.row_lights.diffuse_sum` (directional
    light only) or a table at a time (highlights, point lights:
    :func:`cpu_raster.row_lights.row_light_sums`). The color is
    :func:`cpu_raster.row_lights.lit_color` of them.

    Inlined at its one call site (a call would pass the tuple of light rows, and more,
    at every pixel), and its arrays are :func:`borrowed` views: given the arrays
    themselves, inlined or called, it updates their reference counts (atomic operations,
    contended between the threads) at every pixel, which makes the 100k sphere's draws 1.5
    to 3 times slower.
    """
    texel, nm_texel, spec_texel = samples
    base = obj.color
    if has_texture(obj):
        base = (base[0] * texel[0], base[1] * texel[1], base[2] * texel[2])
    ks = obj.ks
    if has_specular_map(obj):  # the specular map: ks per texel (grey maps: the same per channel)
        ks = (ks[0] * spec_texel[0], ks[1] * spec_texel[1], ks[2] * spec_texel[2])
    # the shadow maps at the pixel's world position, biased by its face's slope
    n_lights = u.n_lights
    n_shadows = u.n_shadows
    if n_shadows > 0:
        pw = at3(pl.position, di, s)
        for j in range(n_shadows):
            k = slight[j]  # map j shadows light k
            bias = shadow_bias(pl.face_normal, (radiance[k, R_DIR_X], radiance[k, R_DIR_Y],
                                                radiance[k, R_DIR_Z]), u.texel_depth)
            m = (sm[j, 0], sm[j, 1], sm[j, 2], sm[j, 3], sm[j, 4], sm[j, 5], sm[j, 6],
                 sm[j, 7], sm[j, 8], sm[j, 9], sm[j, 10], sm[j, 11], sm[j, 12], sm[j, 13],
                 sm[j, 14], sm[j, 15])
            vis[k] = shadow_factor(smaps, j, m, pw, u.shadow_size, bias)
    n = pl.face_normal
    p = pl.face_center
    unit = True
    sums = (BLACK, BLACK)
    if obj.shading == Shading.GOURAUD:  # per light: clamp the interpolated diffuse term
        dr = dg = db = 0.0
        for k in range(n_lights):
            g = min(max((gp[k, 0] * di + gp[k, 1]) * s, 0.0), 1.0) * vis[k]
            dr += radiance[k, R_R] * g
            dg += radiance[k, R_G] * g
            db += radiance[k, R_B] * g
        diffuse = (dr, dg, db)
        specular = BLACK
        if gp.shape[0] > n_lights:  # the highlights' columns
            specular = ((gp[n_lights, 0] * di + gp[n_lights, 1]) * s,
                        (gp[n_lights + 1, 0] * di + gp[n_lights + 1, 1]) * s,
                        (gp[n_lights + 2, 0] * di + gp[n_lights + 2, 1]) * s)
            for j in range(n_shadows):  # the shadowing lights' highlights
                k = slight[j]
                h = (gp[n_lights + 3 + j, 0] * di + gp[n_lights + 3 + j, 1]) * s * vis[k]
                specular = (specular[0] + radiance[k, R_R] * h,
                            specular[1] + radiance[k, R_G] * h,
                            specular[2] + radiance[k, R_B] * h)
        sums = (diffuse, specular)
    elif obj.shading != Shading.FLAT:
        n = (at(pl.normal[0], di), at(pl.normal[1], di), at(pl.normal[2], di))
        p = at3(pl.position, di, s)
        unit = False
        if has_normal_map(obj):
            m = decode_normal(nm_texel)
            t = (at(pl.tangent[0], di), at(pl.tangent[1], di), at(pl.tangent[2], di))
            handedness = -1.0 if at(pl.tangent[3], di) < 0.0 else 1.0
            n = perturb_normal(n, t, handedness, m)
            unit = True
    return base, ks, n, unit, p, sums


@njit(cache=True, error_model="numpy", fastmath=True)
def _shade_row(j, ras, geo, mat, lig, out, gp, lane, lane_i, rows):
    """Shade row j (see :func:`shade_pixels`): runs of pixels of one triangle share their
    planes; every pixel evaluates A (i - i0) + B per attribute, one multiply-add each,
    and one division for the perspective, then :func:`fragment`. ``gp`` (C, 2) float64
    holds a run's Gouraud planes (one per column of ``geo.corner_light``)."""
    # the bundles' arrays as locals, read once by name: taking an array out of a tuple in
    # the loop would update its reference count (an atomic operation) per pixel
    ids, zbuf, x, y, invw = ras.ids, ras.zbuf, ras.x, ras.y, ras.invw
    area, flip, n_main, tri, bary = ras.area, ras.flip, ras.n_main, ras.tri, ras.bary
    perspective, proj_zz, proj_zw = ras.perspective, ras.proj_zz, ras.proj_zw
    tri_object, normals, face_normals = geo.tri_object, geo.normals, geo.face_normals
    uvs, tangents, world, corner_light = geo.uvs, geo.tangents, geo.world, geo.corner_light
    texels, nm_texels, spec_texels = mat.texels, mat.nm_texels, mat.spec_texels
    color, depth, cover = out.color, out.depth, out.cover
    object_id, normal, maps = out.object_id, out.normal, out.maps
    bg = lig.background
    lights, n_lights, model, eye = lig.lights, lig.n_lights, lig.model, lig.eye
    wrap, bilinear = lig.wrap, lig.bilinear
    smaps, sm, slight = lig.shadow_maps, lig.shadow_m, lig.shadow_light
    n_shadows = lig.n_shadows
    uni = Uniforms(lights=lights, n_lights=n_lights, model=model, eye=eye,
                   n_shadows=n_shadows, shadow_size=lig.shadow_size,
                   texel_depth=lig.texel_depth)
    # per light: rgb, whether it is a point light, and its direction of travel
    radiance = np.empty((MAX_LIGHTS, R_FIELDS))
    for c, lk in enumerate(lights):
        radiance[c, R_R], radiance[c, R_G], radiance[c, R_B] = lk[L_R], lk[L_G], lk[L_B]
        radiance[c, R_POINT] = (1.0 if np.int64(lk[L_TYPE]) == LightType.POINT and c < n_lights
                                else 0.0)
        radiance[c, R_DIR_X], radiance[c, R_DIR_Y], radiance[c, R_DIR_Z] = (
            lk[L_DIR_X], lk[L_DIR_Y], lk[L_DIR_Z])
    any_point = False  # Phong then needs the world position
    for c in range(MAX_LIGHTS):
        any_point = any_point or radiance[c, R_POINT] > 0.0
    vis = np.ones(MAX_LIGHTS)  # the pixel's shadow factor per light (see fragment)
    # fragment's arrays as views without a reference (see borrowed), made once per row
    b_radiance, b_smaps, b_sm = borrowed(radiance), borrowed(smaps), borrowed(sm)
    b_slight, b_gp, b_vis = borrowed(slight), borrowed(gp), borrowed(vis)
    b_lane, b_lane_i, b_rows = borrowed(lane), borrowed(lane_i), borrowed(rows)
    b_ambient, b_color = borrowed(mat.ambient), borrowed(color)
    width = ids.shape[1]
    last = -1
    i0 = 0  # the run's first pixel
    obj = object_state(mat, 0)
    pl = no_planes()
    # the table's entries (flat and Phong pixels with long sums: row_lights); an int64
    # from the start: a literal 0 would compile a second version of each row_lights kernel
    nd = np.int64(0)
    first = 0  # the entry of the run's first pixel
    long_sums = False
    for i in range(width):
        t = ids[j, i]
        if t < 0:
            color[j, i, 0] = bg[0]
            color[j, i, 1] = bg[1]
            color[j, i, 2] = bg[2]
            depth[j, i] = 0.0
            cover[j, i] = False
            if maps:
                object_id[j, i] = -1
                normal[j, i, 0] = normal[j, i, 1] = normal[j, i, 2] = 0.0
            continue
        cover[j, i] = True
        if t != last:  # a new run
            last = t
            i0 = i
            p, q, wsum = run_weights(x, y, invw, area, flip, bary, n_main, perspective, t, i, j)
            o = tri[t]
            k = np.int64(tri_object[o])
            if k != obj.index:  # the object's state, reloaded only when it changes
                obj = object_state(mat, k)
            # the run's varyings (mesh.vert's outputs) as planes; each helper takes one
            # array and has no branch, so no reference count is updated per run
            mode = obj.shading
            has_nm = has_normal_map(obj)
            needs_p = obj.highlights or any_point
            # a highlight or a point light: chains of roots and divisions, made in a table
            long_sums = needs_p and mode != Shading.GOURAUD
            # the face's normal and center only where read (flat; the shadows' bias): two
            # rows of the triangle's arrays fetched and three divisions less per run
            face_n = row3(face_normals, o) if mode == Shading.FLAT or n_shadows > 0 else BLACK
            face_c = face_center(world, o) if mode == Shading.FLAT else BLACK
            if mode == Shading.GOURAUD:
                for c in range(corner_light.shape[2]):
                    gp[c, 0], gp[c, 1] = corner_plane(p, q, corner_light, o, c)
            pl = Planes(
                w=wsum,
                uv=planes2(uvs, o, p, q)
                if has_texture(obj) or has_nm or has_specular_map(obj) else (ZERO, ZERO),
                normal=planes3(normals, o, p, q)
                if mode == Shading.PHONG or (maps and mode == Shading.GOURAUD) else ZERO3,
                tangent=planes4(tangents, o, p, q)
                if mode == Shading.PHONG and has_nm else ZERO4,
                position=planes3(world, o, p, q)
                if (mode == Shading.PHONG and needs_p) or n_shadows > 0 else ZERO3,
                face_normal=face_n, face_center=face_c)
        di = np.float64(i - i0)
        if perspective:
            # s = 1 / (interpolated 1 / w) = w = -z_eye: the distance along the view axis
            s = 1.0 / at(pl.w, di)
            depth[j, i] = s
        else:
            s = 1.0
            depth[j, i] = window_to_distance(zbuf[j, i], proj_zz, proj_zw)
        # the samplers (GLSL's texture()), then the fragment shader
        u = at(pl.uv[0], di) * s
        v = at(pl.uv[1], di) * s
        texel = nm_texel = spec_texel = (1.0, 1.0, 1.0)
        if has_texture(obj):
            texel = sample(texels, obj.tex[0], obj.tex[1], obj.tex[2], u, v, wrap, bilinear)
        if has_normal_map(obj):
            nm_texel = sample(nm_texels, obj.nm[0], obj.nm[1], obj.nm[2], u, v, wrap, bilinear)
        if has_specular_map(obj):
            spec_texel = sample(spec_texels, obj.spec[0], obj.spec[1], obj.spec[2], u, v,
                                wrap, bilinear)
        base, ks, n, unit, p, sums = fragment(
            uni, obj, pl, di, s, (texel, nm_texel, spec_texel), b_radiance, b_smaps, b_sm,
            b_slight, b_gp, b_vis)
        if mode != Shading.GOURAUD and not long_sums:  # directional diffuse light only
            sums = (diffuse_sum(lights[0], b_rows, n_lights, n, unit, p, b_vis), BLACK)
        if mode == Shading.GOURAUD or not long_sums:  # its color now
            c = lit_color(base, ks, sums, obj.ambient)
            # float -> unorm8 as GL converts: round(c * 255); c is in [0, 1]
            color[j, i, 0] = np.uint8(np.int32(c[0] * 255.0 + 0.5))
            color[j, i, 1] = np.uint8(np.int32(c[1] * 255.0 + 0.5))
            color[j, i, 2] = np.uint8(np.int32(c[2] * 255.0 + 0.5))
        else:  # highlights, point lights: the sums are made ROW_CHUNK pixels at a time
            if i == i0 or first < 0:
                first = nd  # the run's first entry in the table
            put_entry(b_lane, b_lane_i, nd, i, obj, (base, ks, n, unit, p), b_vis, n_lights,
                      n_shadows, first if mode == Shading.FLAT and n_shadows == 0 else nd)
            nd += 1
            if nd == ROW_CHUNK:
                row_light_sums(b_lane, b_lane_i, nd, b_rows, n_lights, model, eye, n_shadows)
                row_colors(j, b_lane, b_lane_i, nd, b_ambient, b_color)
                nd = 0
                first = -1  # a flat face's next pixel makes its sums again (the same)
        if maps:  # the maps: the object, and the normal renormalised (GLSL's normalize)
            object_id[j, i] = obj.index
            if obj.shading == Shading.GOURAUD:
                n = (at(pl.normal[0], di), at(pl.normal[1], di), at(pl.normal[2], di))
                unit = False
            if not unit:
                n = normalize3(n)
            normal[j, i, 0], normal[j, i, 1], normal[j, i, 2] = n
    if nd > 0:
        row_light_sums(b_lane, b_lane_i, nd, b_rows, n_lights, model, eye, n_shadows)
        row_colors(j, b_lane, b_lane_i, nd, b_ambient, b_color)


SHADE_PARTS_PER_THREAD = 8  # parts of the picture per thread (see threads.run_parts)
SHADE_BAND_ROWS = 16  # rows of a band of :func:`shade_part`; bands are dealt out in turn


@njit(cache=True, error_model="numpy", nogil=True)
def shade_part(part, parts, ras, geo, mat, lig, out):
    """Shade one part of the picture: the bands of ``SHADE_BAND_ROWS`` rows numbered
    part, part + parts, part + 2 parts, ... (see :func:`shade_pixels`)."""
    height = ras.ids.shape[0]
    gp = np.zeros((geo.corner_light.shape[2], 2), np.float64)
    lane = np.empty((ROW_CHUNK, ENTRY_FIELDS), np.float64)  # a table of entries (row_lights)
    lane_i = np.empty((ROW_CHUNK, ENTRY_INTS), np.int64)
    rows = np.zeros((MAX_LIGHTS, LIGHT_FIELDS), np.float64)  # the light rows as an array
    for c, lk in enumerate(lig.lights):
        for f in range(LIGHT_FIELDS):
            rows[c, f] = lk[f]
    band = part
    while band * SHADE_BAND_ROWS < height:
        for j in range(band * SHADE_BAND_ROWS, min(band * SHADE_BAND_ROWS + SHADE_BAND_ROWS,
                                                   height)):
            _shade_row(j, ras, geo, mat, lig, out, gp, lane, lane_i, rows)
        band += parts


def shade_pixels(ras: Raster, geo: Geometry, mat: Materials, lig: Lighting, out: Target, *,
                 parts: int | None = None, workers: Workers | None = None) -> None:
    """Shade every pixel whose ``ras.ids`` >= 0 into ``out.color``, and set the others to
    ``lig.background``, in bands of rows on :func:`~cpu_raster.threads.thread_count`
    threads (the same bytes for any number of threads or parts, as every pixel depends
    only on its own inputs). Also writes ``out.depth``, the distance along the view axis
    (0 where nothing was drawn: with perspective interpolation w, the reciprocal of the
    interpolated 1 / w; with affine interpolation made from the window depth ``ras.zbuf``,
    see :func:`window_to_distance`), ``out.cover``, and where ``out.maps`` the maps.

    Parameters
    ----------
    ras : Raster
        The raster stage's output for H x W pixels: ids (H, W) int32, zbuf (H, W)
        float32 and the Setup rows (:class:`~cpu_raster.bundles.Raster`).
    geo : Geometry
        The per-triangle attributes, (F, 3, ...) float32
        (:class:`~cpu_raster.bundles.Geometry`).
    mat : Materials
        The per-object state, (K, ...) (:class:`~cpu_raster.bundles.Materials`).
    lig : Lighting
        The lights, camera, sampler and shadow maps
        (:class:`~cpu_raster.bundles.Lighting`).
    out : Target
        Written: color (H, W, 3) uint8, depth (H, W) float32 (may be ``ras.zbuf``), cover
        (H, W) bool, and where ``out.maps`` object_id (H, W) int32 and normal (H, W, 3)
        float32 (:class:`~cpu_raster.bundles.Target`).
    parts : int, optional
        The parts the bands are dealt into, handed out as threads come free (default
        ``SHADE_PARTS_PER_THREAD`` per thread).
    workers : Workers, optional
        The threads to run on (see :func:`~cpu_raster.threads.run_parts`).

    Returns
    -------
    None
        The results are in ``out``.
    """
    if parts is None:
        parts = parts_for(thread_count(), SHADE_PARTS_PER_THREAD)
    run_parts(shade_part, parts, ras, geo, mat, lig, out, workers=workers)


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
