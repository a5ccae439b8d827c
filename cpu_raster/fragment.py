"""The fragment stage: shade the pixels the visibility buffer says were won.

Only winning fragments are shaded (one pass after all depth tests), so the cost per pixel
does not grow with depth complexity. Bands of rows are shaded in parallel; every pixel
depends only on its own inputs, so the bytes do not depend on the number of threads.

The kernels take five bundles (numba-compatible NamedTuples), made by
:mod:`cpu_raster.render`:

- :class:`Raster`: what the raster stage left (visibility buffer, window depth, Setup rows);
- :class:`Geometry`: the per-triangle attributes of the Prepared arrays;
- :class:`Materials`: per-object state (shading, color, textures as flat texel buffers);
- :class:`Lighting`: the constants of the light and the sampler;
- :class:`Target`: the outputs (color, depth, coverage, and, when asked, the maps of
  docs/contract.md §11, written in the same runs of pixels as the color).

A row is shaded in runs of pixels won by one triangle: when the triangle changes,
:func:`run_weights` and the ``_planes*`` helpers set up the run's attribute planes (the
varyings of mesh.vert), and per pixel :func:`fragment` (the twin of mesh.frag's
``main()``: the shadow factors per light, the diffuse and specular sums of the shading
mode, then :func:`~cpu_raster.shading.shade_lit`) shades from them. Helpers that take an
array have no branch: an array handed to a helper with branches gets its reference count
updated (an atomic operation) on every call, which tripled the time of this stage when
tried (the lesson of cpu_raster.raster). The one exception is :func:`fragment`, inlined
at its one call site and handed :func:`borrowed` views of its arrays (views without a
reference: inlined or not, an array handed to it had its count updated per pixel).
The light helpers (:func:`light_sum`, :func:`_one_light`, :func:`light_terms`) are
inlined too: compiled once and called, they halved this stage's compile time but made
the Phong draws 1.5x slower (the light tuple is passed by value per pixel); the compile
time is the build's (rasterlab.kernel_cache), not the first render's.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.core import cgutils
from numba.extending import intrinsic

from cpu_raster.raster import SUBPIXEL
from cpu_raster.shading import (
    attenuation,
    decode_normal,
    lambert,
    lambert_normalized,
    light_direction,
    light_distance,
    normalize3,
    perturb_normal,
    sample,
    shade_lit,
    shadow_bias,
    shadow_factor,
    specular_term,
)
from cpu_raster.threads import Workers, parts_for, run_parts, thread_count
from rasterlab.enums import LightType, Shading
from rasterlab.kernel_cache import ship
from rasterlab.limits import MAX_LIGHTS
from rasterlab.prepare import (
    LIGHT_ATTENUATION,
    LIGHT_DIRECTION,
    LIGHT_POSITION,
    LIGHT_RADIANCE,
    LIGHT_SHADOW,
    LIGHT_TYPE,
)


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


class Raster(NamedTuple):
    """The raster stage's output and the Setup rows it refers to (H x W pixels).

    ids:         (H, W) int32 winning setup row per pixel, -1 where nothing was drawn
    zbuf:        (H, W) float32 window depth in [0, 1] (written over: becomes the depth)
    x, y:        (T, 3) int32 snapped window corners in 1/SUBPIXEL pixel units
    invw:        (T, 3) float32 1 / w_clip per corner
    area:        (T,) float64 twice the signed area in sub-pixel units squared (> 0)
    flip:        (T,) bool: setup swapped corners 1 and 2 to make the winding positive
    n_main:      int, rows < n_main are submitted triangles, the rest sub-triangles
    tri:         (T,) int32 the submitted triangle of each row
    bary:        (T - n_main, 3, 3) float64 corners of sub-triangles as barycentrics of
                 their submitted triangle (perspective or screen-space, as interpolated)
    perspective: bool, perspective-correct interpolation (else affine)
    proj_zz, proj_zw: float, the projection's entries [2, 2] and [2, 3] (window depth ->
                 view distance, see :func:`window_to_distance`)
    """

    ids: np.ndarray
    zbuf: np.ndarray
    x: np.ndarray
    y: np.ndarray
    invw: np.ndarray
    area: np.ndarray
    flip: np.ndarray
    n_main: int
    tri: np.ndarray
    bary: np.ndarray
    perspective: bool
    proj_zz: float
    proj_zw: float


class Geometry(NamedTuple):
    """Per-triangle attributes, F triangles (the :class:`~rasterlab.prepare.Prepared` ones).

    tri_object:   (F,) int32 the object of each triangle
    normals:      (F, 3, 3) float32 unit world corner normals
    face_normals: (F, 3) float32 unit world triangle normals
    uvs:          (F, 3, 2) float32 texture coordinates
    tangents:     (F, 3, 4) float32 world tangent xyz and handedness w
    world:        (F, 3, 3) float32 world corner positions
    corner_light: (F, 3, C) float32 Gouraud's corner terms (:func:`corner_terms`):
                  per light the signed attenuated diffuse term, then (when any object
                  has a highlight) the rgb sum of the highlights; (0, 3, 1) when no
                  object is Gouraud-shaded
    """

    tri_object: np.ndarray
    normals: np.ndarray
    face_normals: np.ndarray
    uvs: np.ndarray
    tangents: np.ndarray
    world: np.ndarray
    corner_light: np.ndarray


class Materials(NamedTuple):
    """Per-object state, K objects. Textures are flat (N, 3) uint8 texel buffers shared by
    all objects, row 0 of each image at the bottom; an object's rows are (offset, w, h)
    int64, w = 0 meaning none.

    shading:    (K,) int64 :class:`~rasterlab.enums.Shading` values
    color:      (K, 3) float32 in 0..1, multiplies the texture
    tex_rows:   (K, 3) int64 into ``texels``;  texels: (N, 3) uint8
    nm_rows:    (K, 3) int64 into ``nm_texels``;  nm_texels: (M, 3) uint8 normal maps
    specular:   (K, 3) float32 ks per channel, 0..1
    shininess:  (K,) float64 the exponent Ns
    ambient:    (K, 3) float64 the ambient term's color (Ka) times the scene's ambient
    spec_rows:  (K, 3) int64 into ``spec_texels``;  spec_texels: (S, 3) uint8 ks maps
    """

    shading: np.ndarray
    color: np.ndarray
    tex_rows: np.ndarray
    texels: np.ndarray
    nm_rows: np.ndarray
    nm_texels: np.ndarray
    specular: np.ndarray
    shininess: np.ndarray
    ambient: np.ndarray
    spec_rows: np.ndarray
    spec_texels: np.ndarray



# the columns of a light row (rasterlab.prepare.LIGHT_*), one name each: numba reads a
# tuple at a constant index without copying it
L_TYPE = LIGHT_TYPE
L_DIR_X, L_DIR_Y, L_DIR_Z = range(LIGHT_DIRECTION.start, LIGHT_DIRECTION.stop)
L_POS_X, L_POS_Y, L_POS_Z = range(LIGHT_POSITION.start, LIGHT_POSITION.stop)
L_R, L_G, L_B = range(LIGHT_RADIANCE.start, LIGHT_RADIANCE.stop)
L_ATT_C, L_ATT_L, L_ATT_Q = range(LIGHT_ATTENUATION.start, LIGHT_ATTENUATION.stop)
L_SHADOW = LIGHT_SHADOW
# the columns of :func:`_shade_row`'s per-light table: radiance rgb, 1.0 for a point light,
# the direction of travel
R_R, R_G, R_B, R_POINT, R_DIR_X, R_DIR_Y, R_DIR_Z = range(7)
R_FIELDS = 7
_BLACK = (0.0, 0.0, 0.0)
LIT = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)  # MAX_LIGHTS shadow factors: no shadow


class Lighting(NamedTuple):
    """The lights, the camera and the sampler, constant over the picture.

    lights:     MAX_LIGHTS tuples of LIGHT_FIELDS floats, the rows of
                :attr:`rasterlab.prepare.Prepared.lights` (unused ones zero); a tuple of
                scalars, not an array, so that the per-pixel light loop reads no array
    n_lights:   int, how many of them are lights
    model:      int, a :class:`~rasterlab.enums.Specular` value
    eye:        (3,) tuple of float, the camera position (world)
    wrap:       int, a :class:`~rasterlab.enums.Wrap` value
    bilinear:   bool, GL_LINEAR (else GL_NEAREST)
    background: (3,) uint8 where nothing was drawn
    shadow_maps: (N, S, S) float32 the shadow maps, rows from the bottom
                (:func:`cpu_raster.shadow.shadow_maps`); (1, 1, 1) when N = 0
    shadow_m:   (MAX_SHADOWS, 16) float64 each map's light clip matrix, row-major
    shadow_light: (MAX_SHADOWS,) int64 the light (index into ``lights``) of each map
    n_shadows:  int N, the number of shadow maps
    shadow_size: float S, texels per side
    texel_depth: float, the window depth of one texel (:func:`rasterlab.shadow.texel_depth`)
    """

    lights: tuple
    n_lights: int
    model: int
    eye: tuple
    wrap: int
    bilinear: bool
    background: np.ndarray
    shadow_maps: np.ndarray
    shadow_m: np.ndarray
    shadow_light: np.ndarray
    n_shadows: int
    shadow_size: float
    texel_depth: float


class Uniforms(NamedTuple):
    """The scalars of :class:`Lighting` that :func:`fragment` reads (mesh.frag's light and
    shadow uniforms): a bundle of no arrays, so that handing it to the per-pixel program
    updates no reference count."""

    lights: tuple
    n_lights: int
    model: int
    eye: tuple
    n_shadows: int
    shadow_size: float
    texel_depth: float


class Target(NamedTuple):
    """The outputs: color (H, W, 3) uint8; depth (H, W) float32 view distance, 0 where
    nothing was drawn (may be ``Raster.zbuf`` itself); cover (H, W) bool; where ``maps``
    (docs/contract.md §11), object_id (H, W) int32, the object drawn or -1, and normal
    (H, W, 3) float32, the unit world-space normal the pixel is lit with or 0 (else
    placeholders of shape (1, 1) and (1, 1, 3), never written)."""

    color: np.ndarray
    depth: np.ndarray
    cover: np.ndarray
    object_id: np.ndarray
    normal: np.ndarray
    maps: bool


@njit(cache=True, error_model="numpy")
def window_to_distance(z, a, b):
    """One window depth z in [0, 1] -> distance along the view axis, for a projection with
    proj[2, 2] = a and proj[2, 3] = b: z_ndc = (a z_e + b) / (-z_e), so -z_e = b / (z_ndc + a).
    The same formula as the core's :func:`rasterlab.transform.linearize_depth`, per pixel.
    """
    return b / (2.0 * np.float64(z) - 1.0 + a)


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
    The loop over the lights is written out (constant indices into the tuple of lights): a
    tuple indexed by a variable is copied to memory at every access.
    """
    nn = n
    e = (0.0, 0.0, 0.0)
    if highlights:
        if not unit:
            nn = normalize3(n)
        e = normalize3((eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]))
    acc = (_BLACK, _BLACK)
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
def _plane(p, q, x0, x1, x2):
    """(A, B): an attribute's weighted sum along a row, sum_c (p_c di + q_c) x_c, as
    A di + B; p, q 3-tuples of weights of the submitted triangle's corners."""
    return (p[0] * x0 + p[1] * x1 + p[2] * x2, q[0] * x0 + q[1] * x1 + q[2] * x2)


@njit(cache=True, error_model="numpy", inline="always")
def _corner_plane(p, q, a, o, ch):
    """The plane of channel ``ch`` of a (F, 3, C) float32 corner attribute ``a`` of
    triangle o (see :func:`_plane`)."""
    return _plane(p, q, np.float64(a[o, 0, ch]), np.float64(a[o, 1, ch]),
                  np.float64(a[o, 2, ch]))


@njit(cache=True, error_model="numpy", inline="always")
def _at(plane, di):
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
    """The corner weights of setup row t (arrays of :class:`Raster`) along row j from
    pixel i on: (p, q, w) where the
    weight of corner c of the submitted triangle at pixel i + di is p[c] di + q[c], and
    w = (A, B) is the plane of their sum (perspective: 1 / w_clip interpolated).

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


class ObjectState(NamedTuple):
    """What a run needs of its object (scalars only): index, shading, color, the texture
    rows (offset, w, h) of its texture, normal map and specular map (w = 0: none), ks,
    Ns, the ambient term's rgb, and whether it has highlights (ks > 0)."""

    index: int
    shading: int
    color: tuple
    tex: tuple
    nm: tuple
    spec: tuple
    ks: tuple
    ns: float
    ambient: tuple
    highlights: bool


@njit(cache=True, error_model="numpy", inline="always")
def object_state(mat, k):
    """The :class:`ObjectState` of object k of :class:`Materials` ``mat`` (called when
    the object changes, not per pixel)."""
    ks = (np.float64(mat.specular[k, 0]), np.float64(mat.specular[k, 1]),
          np.float64(mat.specular[k, 2]))
    return ObjectState(
        np.int64(k), np.int64(mat.shading[k]),
        (np.float64(mat.color[k, 0]), np.float64(mat.color[k, 1]),
         np.float64(mat.color[k, 2])),
        (mat.tex_rows[k, 0], mat.tex_rows[k, 1], mat.tex_rows[k, 2]),
        (mat.nm_rows[k, 0], mat.nm_rows[k, 1], mat.nm_rows[k, 2]),
        (mat.spec_rows[k, 0], mat.spec_rows[k, 1], mat.spec_rows[k, 2]),
        ks, np.float64(mat.shininess[k]),
        (np.float64(mat.ambient[k, 0]), np.float64(mat.ambient[k, 1]),
         np.float64(mat.ambient[k, 2])),
        ks[0] > 0.0 or ks[1] > 0.0 or ks[2] > 0.0)


class Planes(NamedTuple):
    """The attribute planes (A, B) of one run (set up in :func:`_shade_row`); attributes the
    object does not use are (0, 0). Normals and tangents are left unscaled by the
    perspective denominator (lighting takes only their directions, see
    :func:`~cpu_raster.shading.lambert_normalized` and
    :func:`~cpu_raster.shading.perturb_normal`)."""

    w: tuple  # sum of the weights (perspective: 1 / w_clip)
    uv: tuple  # two planes, u and v
    normal: tuple  # three planes, x y z
    tangent: tuple  # four planes, x y z and handedness
    position: tuple  # three planes, world x y z (point lights, highlights, shadows)
    face_normal: tuple  # the unit face normal (mesh.vert's flat v_face_normal)
    face_center: tuple  # the face center (flat v_face_center, see :func:`_face_center`)


_ZERO = (0.0, 0.0)
_ZERO3 = (_ZERO, _ZERO, _ZERO)
_ZERO4 = (_ZERO, _ZERO, _ZERO, _ZERO)


@njit(cache=True, error_model="numpy", inline="always")
def no_planes():
    """A placeholder :class:`Planes` (of the same numba type as a run's)."""
    return Planes(_ZERO, (_ZERO, _ZERO), _ZERO3, _ZERO4, _ZERO3, _BLACK, _BLACK)


@njit(cache=True, error_model="numpy", inline="always")
def _planes2(a, o, p, q):
    """The planes of the first two channels of a (F, 3, C) corner attribute (uv)."""
    return (_corner_plane(p, q, a, o, 0), _corner_plane(p, q, a, o, 1))


@njit(cache=True, error_model="numpy", inline="always")
def _planes3(a, o, p, q):
    """The planes of the first three channels of a (F, 3, C) corner attribute (normal)."""
    return (_corner_plane(p, q, a, o, 0), _corner_plane(p, q, a, o, 1),
            _corner_plane(p, q, a, o, 2))


@njit(cache=True, error_model="numpy", inline="always")
def _planes4(a, o, p, q):
    """The planes of the four channels of a (F, 3, 4) corner attribute (tangent)."""
    return (_corner_plane(p, q, a, o, 0), _corner_plane(p, q, a, o, 1),
            _corner_plane(p, q, a, o, 2), _corner_plane(p, q, a, o, 3))


@njit(cache=True, error_model="numpy", inline="always")
def _row3(a, o):
    """Row o of a (F, 3) float32 array as a 3-tuple of float64."""
    return (np.float64(a[o, 0]), np.float64(a[o, 1]), np.float64(a[o, 2]))


@njit(cache=True, error_model="numpy", inline="always")
def _face_center(world, o):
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
def _at3(planes, di, s):
    """Three planes at di, times s."""
    return (_at(planes[0], di) * s, _at(planes[1], di) * s, _at(planes[2], di) * s)


@njit(cache=True, error_model="numpy", inline="always")
def fragment(u, obj, pl, di, s, samples, radiance, smaps, sm, slight, gp, vis, flat):
    """One pixel's color in 0..1, di pixels into its run: the twin of mesh.frag's main().

    u: the :class:`Uniforms`; obj: the :class:`ObjectState`; pl: the run's
    :class:`Planes` (the varyings); s the perspective factor (1 / the interpolated
    1 / w_clip, or 1 for affine); samples: (texel, nm_texel, spec_texel), the object's
    texture, normal map and specular map at the pixel's uv (0..1 rgb; unused where the
    object has none); radiance: :func:`_shade_row`'s per-light table (R_*); smaps, sm,
    slight: :class:`Lighting`'s shadow_maps, shadow_m and shadow_light; gp (C, 2) the
    run's Gouraud planes (the columns of ``Geometry.corner_light``: mesh.vert's
    v_diffuse, v_specular, v_shadow_specular); vis (MAX_LIGHTS,) float64 scratch for the
    shadow factors, 1.0 on entry for every light without a map (no entry of it but those
    of the maps' lights is ever written).

    flat: (valid, sums): a flat object's (diffuse, specular) sums without shadows, made at
    the run's first pixel (the same at every pixel of the face; valid False there).

    Returns (color, n, unit, sums): sums the (diffuse, specular) light sums; n the normal
    it lit with (flat: the face's; Phong: the
    interpolated one, normal-mapped or not; Gouraud: none, zeros), ``unit`` whether n is
    unit already (else only its direction counts).

    Inlined at its one call site (a call would pass the tuple of light rows, and more,
    at every pixel), and its arrays are :func:`borrowed` views: given the arrays
    themselves, inlined or called, it updated their reference counts (atomic operations,
    contended between the threads) at every pixel, which made the 100k sphere's draws 1.5
    to 3 times slower.
    """
    texel, nm_texel, spec_texel = samples
    base = obj.color
    if obj.tex[1] > 0:
        base = (base[0] * texel[0], base[1] * texel[1], base[2] * texel[2])
    ks = obj.ks
    if obj.spec[1] > 0:  # the specular map: ks per texel (grey maps: the same per channel)
        ks = (ks[0] * spec_texel[0], ks[1] * spec_texel[1], ks[2] * spec_texel[2])
    # the shadow maps at the pixel's world position, biased by its face's slope
    n_lights = u.n_lights
    n_shadows = u.n_shadows
    shadow = LIT
    if n_shadows > 0:
        pw = _at3(pl.position, di, s)
        for j in range(n_shadows):
            k = slight[j]  # map j shadows light k
            bias = shadow_bias(pl.face_normal, (radiance[k, R_DIR_X], radiance[k, R_DIR_Y],
                                                radiance[k, R_DIR_Z]), u.texel_depth)
            m = (sm[j, 0], sm[j, 1], sm[j, 2], sm[j, 3], sm[j, 4], sm[j, 5], sm[j, 6],
                 sm[j, 7], sm[j, 8], sm[j, 9], sm[j, 10], sm[j, 11], sm[j, 12], sm[j, 13],
                 sm[j, 14], sm[j, 15])
            vis[k] = shadow_factor(smaps, j, m, pw, u.shadow_size, bias)
        shadow = (vis[0], vis[1], vis[2], vis[3], vis[4], vis[5], vis[6], vis[7])
    n = pl.face_normal
    unit = True
    if obj.shading == Shading.FLAT and n_shadows == 0 and flat[0]:
        diffuse, specular = flat[1]  # the run's sums: the same at every pixel of the face
    elif obj.shading == Shading.GOURAUD:  # per light: clamp the interpolated diffuse term
        dr = dg = db = 0.0
        for k in range(n_lights):
            g = min(max((gp[k, 0] * di + gp[k, 1]) * s, 0.0), 1.0) * vis[k]
            dr += radiance[k, R_R] * g
            dg += radiance[k, R_G] * g
            db += radiance[k, R_B] * g
        diffuse = (dr, dg, db)
        specular = _BLACK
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
    else:  # one call of the light sum for flat and Phong: a third of the code
        p = pl.face_center
        if obj.shading != Shading.FLAT:
            n = (_at(pl.normal[0], di), _at(pl.normal[1], di), _at(pl.normal[2], di))
            p = _at3(pl.position, di, s)
            unit = False
            if obj.nm[1] > 0:
                m = decode_normal(nm_texel)
                t = (_at(pl.tangent[0], di), _at(pl.tangent[1], di), _at(pl.tangent[2], di))
                handedness = -1.0 if _at(pl.tangent[3], di) < 0.0 else 1.0
                n = perturb_normal(n, t, handedness, m)
                unit = True
        diffuse, specular = light_sum(u.lights, n_lights, u.model, n, unit, p, u.eye, obj.ns,
                                      obj.highlights, shadow)
    sums = (diffuse, specular)
    specular = (ks[0] * specular[0], ks[1] * specular[1], ks[2] * specular[2])
    return shade_lit(base, diffuse, specular, obj.ambient), n, unit, sums


@njit(cache=True, error_model="numpy", fastmath=True)
def _shade_row(j, ras, geo, mat, lig, out, gp):
    """Shade row j (see :func:`shade_pixels`): runs of pixels of one triangle share their
    planes; every pixel evaluates A (i - i0) + B per attribute, one multiply-add each,
    and one division for the perspective, then :func:`fragment`. ``gp`` (C, 2) float64
    holds a run's Gouraud planes (one per column of ``geo.corner_light``)."""
    # the bundles' arrays as locals: taking an array out of a tuple in the loop would
    # update its reference count (an atomic operation) per pixel
    ids, zbuf, x, y, invw, area, flip, n_main, tri, bary, perspective, proj_zz, proj_zw = ras
    tri_object, normals, face_normals, uvs, tangents, world, corner_light = geo
    texels, nm_texels, spec_texels = mat.texels, mat.nm_texels, mat.spec_texels
    color, depth, cover, object_id, normal, maps = out
    bg = lig.background
    lights, n_lights, model, eye = lig.lights, lig.n_lights, lig.model, lig.eye
    wrap, bilinear = lig.wrap, lig.bilinear
    smaps, sm, slight = lig.shadow_maps, lig.shadow_m, lig.shadow_light
    n_shadows = lig.n_shadows
    uni = Uniforms(lights, n_lights, model, eye, n_shadows, lig.shadow_size,
                   lig.texel_depth)
    # per light: rgb, whether it is a point light, and its direction of travel
    radiance = np.empty((MAX_LIGHTS, R_FIELDS))
    for c, lk in enumerate(lights):
        radiance[c, R_R], radiance[c, R_G], radiance[c, R_B] = lk[L_R], lk[L_G], lk[L_B]
        radiance[c, R_POINT] = (1.0 if np.int64(lk[L_TYPE]) == LightType.POINT and c < n_lights
                                else 0.0)
        radiance[c, R_DIR_X], radiance[c, R_DIR_Y], radiance[c, R_DIR_Z] = (
            lk[L_DIR_X], lk[L_DIR_Y], lk[L_DIR_Z])
    any_point = radiance[:, R_POINT].max() > 0.0  # Phong then needs the world position
    vis = np.ones(MAX_LIGHTS)  # the pixel's shadow factor per light (see fragment)
    # fragment's arrays as views without a reference (see borrowed), made once per row
    b_radiance, b_smaps, b_sm = borrowed(radiance), borrowed(smaps), borrowed(sm)
    b_slight, b_gp, b_vis = borrowed(slight), borrowed(gp), borrowed(vis)
    width = ids.shape[1]
    last = -1
    i0 = 0  # the run's first pixel
    obj = object_state(mat, 0)
    pl = no_planes()
    flat = (False, (_BLACK, _BLACK))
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
            has_nm = obj.nm[1] > 0
            needs_p = obj.highlights or any_point
            flat = (False, (_BLACK, _BLACK))  # a flat run's sums: made at its first pixel
            face_n = _row3(face_normals, o)
            face_c = _face_center(world, o)
            if mode == Shading.GOURAUD:
                for c in range(corner_light.shape[2]):
                    gp[c, 0], gp[c, 1] = _corner_plane(p, q, corner_light, o, c)
            pl = Planes(
                wsum,
                _planes2(uvs, o, p, q) if obj.tex[1] > 0 or has_nm or obj.spec[1] > 0
                else (_ZERO, _ZERO),
                _planes3(normals, o, p, q)
                if mode == Shading.PHONG or (maps and mode == Shading.GOURAUD) else _ZERO3,
                _planes4(tangents, o, p, q) if mode == Shading.PHONG and has_nm else _ZERO4,
                _planes3(world, o, p, q) if (mode == Shading.PHONG and needs_p) or n_shadows > 0
                else _ZERO3,
                face_n, face_c)
        di = np.float64(i - i0)
        if perspective:
            # s = 1 / (interpolated 1 / w) = w = -z_eye: the distance along the view axis
            s = 1.0 / _at(pl.w, di)
            depth[j, i] = s
        else:
            s = 1.0
            depth[j, i] = window_to_distance(zbuf[j, i], proj_zz, proj_zw)
        # the samplers (GLSL's texture()), then the fragment shader
        u = _at(pl.uv[0], di) * s
        v = _at(pl.uv[1], di) * s
        texel = nm_texel = spec_texel = (1.0, 1.0, 1.0)
        if obj.tex[1] > 0:
            texel = sample(texels, obj.tex[0], obj.tex[1], obj.tex[2], u, v, wrap, bilinear)
        if obj.nm[1] > 0:
            nm_texel = sample(nm_texels, obj.nm[0], obj.nm[1], obj.nm[2], u, v, wrap, bilinear)
        if obj.spec[1] > 0:
            spec_texel = sample(spec_texels, obj.spec[0], obj.spec[1], obj.spec[2], u, v,
                                wrap, bilinear)
        c, n, unit, sums = fragment(uni, obj, pl, di, s, (texel, nm_texel, spec_texel),
                                    b_radiance, b_smaps, b_sm, b_slight, b_gp, b_vis, flat)
        flat = (True, sums)
        # float -> unorm8 as GL converts: round(c * 255); c is in [0, 1]
        color[j, i, 0] = np.uint8(np.int32(c[0] * 255.0 + 0.5))
        color[j, i, 1] = np.uint8(np.int32(c[1] * 255.0 + 0.5))
        color[j, i, 2] = np.uint8(np.int32(c[2] * 255.0 + 0.5))
        if maps:  # the maps: the object, and the normal renormalised (GLSL's normalize)
            object_id[j, i] = obj.index
            if obj.shading == Shading.GOURAUD:
                n = (_at(pl.normal[0], di), _at(pl.normal[1], di), _at(pl.normal[2], di))
                unit = False
            if not unit:
                n = normalize3(n)
            normal[j, i, 0], normal[j, i, 1], normal[j, i, 2] = n


SHADE_PARTS_PER_THREAD = 8  # parts of the picture per thread (see threads.run_parts)
SHADE_BAND_ROWS = 16  # rows of a band of :func:`shade_part`; bands are dealt out in turn


@njit(cache=True, error_model="numpy", nogil=True)
def shade_part(part, parts, ras, geo, mat, lig, out):
    """Shade one part of the picture: the bands of ``SHADE_BAND_ROWS`` rows numbered
    part, part + parts, part + 2 parts, ... (see :func:`shade_pixels`)."""
    height = ras.ids.shape[0]
    gp = np.zeros((geo.corner_light.shape[2], 2), np.float64)
    band = part
    while band * SHADE_BAND_ROWS < height:
        for j in range(band * SHADE_BAND_ROWS, min(band * SHADE_BAND_ROWS + SHADE_BAND_ROWS,
                                                   height)):
            _shade_row(j, ras, geo, mat, lig, out, gp)
        band += parts


def shade_pixels(ras: Raster, geo: Geometry, mat: Materials, lig: Lighting, out: Target, *,
                 parts: int | None = None, workers: Workers | None = None) -> None:
    """Shade every pixel whose ``ras.ids`` >= 0 into ``out.color``, and set the others to
    ``lig.background``; bands of rows on :func:`~cpu_raster.threads.thread_count` threads
    (cut into ``parts`` parts, by default ``SHADE_PARTS_PER_THREAD`` per thread, handed out
    as threads come free; any value gives the same bytes, as every pixel depends only on
    its own inputs; ``workers``: see :func:`~cpu_raster.threads.run_parts`). Also writes
    ``out.depth``, the distance along the view axis (0 where nothing was drawn), and
    ``out.cover``, True where something was drawn. With perspective interpolation the
    distance is w, the reciprocal of the interpolated 1 / w; with affine interpolation it
    comes from the window depth ``ras.zbuf`` (see :func:`window_to_distance`).
    """
    if parts is None:
        parts = parts_for(thread_count(), SHADE_PARTS_PER_THREAD)
    run_parts(shade_part, parts, ras, geo, mat, lig, out, workers=workers)


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
