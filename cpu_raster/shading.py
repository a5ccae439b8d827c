"""Per-fragment arithmetic: lighting, normal maps and texture sampling (docs/contract.md §4).

Each function here that has a GLSL twin carries the same name as the GLSL function in
``shaders/lighting.glsl``; ``tests/gpu/test_twins.py`` evaluates both on a grid of inputs
and holds them to each other. The functions are numba ``@njit`` scalar functions over
tuples of floats: the renderer's kernels call them per fragment, and they are callable from
Python too (one fragment at a time), which is how the twin tests use them.

Vectors are 3-tuples (x, y, z) of float64; colors are 3-tuples in 0..1.
Textures are flattened (N, 3) uint8 arrays with row 0 at the BOTTOM of the image (v = 0),
addressed as ``tex[off + row * w + col]`` so that several objects' textures share one buffer.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rasterlab.enums import LightType, Specular, Wrap
from rasterlab.kernel_cache import ship
from rasterlab.shadow import SHADOW_BIAS_CONSTANT, SHADOW_BIAS_SLOPE, SHADOW_MAX_SLOPE


@njit(cache=True, error_model="numpy")
def lambert(n, l):  # noqa: E741 - the lectures' name for the light direction
    """The lectures' diffuse term I = -(n · l) for unit n and unit light direction l.

    Signed and unclamped: Gouraud interpolates the signed corner values; the pixel
    clamps (:func:`shade_lit`'s diffuse). GLSL twin: ``float lambert(vec3 n, vec3 l)``.
    """
    return -(n[0] * l[0] + n[1] * l[1] + n[2] * l[2])


@njit(cache=True, error_model="numpy")
def lambert_normalized(n, l):  # noqa: E741 - the lectures' name for the light direction
    """The diffuse term of the direction of n (n need not be unit): lambert(normalize(n), l)
    computed as -(n · l) / |n|, so that the square root and the dot product do not wait for
    each other; 0 where n = 0. Phong's per-pixel term for an interpolated normal.

    GLSL twin: ``float lambert_normalized(vec3 n, vec3 l)``.
    """
    nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2]
    if nn > 0.0:
        return lambert(n, l) / math.sqrt(nn)
    return 0.0


@njit(cache=True, error_model="numpy")
def normalize3(v):
    """v / |v| (GLSL's builtin ``normalize``); a zero vector stays zero."""
    s = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if s == 0.0:
        return (0.0, 0.0, 0.0)
    r = 1.0 / s
    return (v[0] * r, v[1] * r, v[2] * r)


@njit(cache=True, error_model="numpy")
def decode_normal(texel):
    """A normal-map texel in 0..1 (rgb/255) to a tangent-space vector: texel · 2 - 1.

    GLSL twin: ``vec3 decode_normal(vec3 texel)``.
    """
    return (texel[0] * 2.0 - 1.0, texel[1] * 2.0 - 1.0, texel[2] * 2.0 - 1.0)


@njit(cache=True, error_model="numpy")
def perturb_normal(n, t, handedness, m):
    """Map a tangent-space normal m through the TBN basis of the interpolated normal n and
    tangent t (neither need be unit): N = normalize(n), T = normalize(t - N (N·t)),
    B = cross(N, T) · handedness, result normalize(T m.x + B m.y + N m.z).

    GLSL twin: ``vec3 perturb_normal(vec3 n, vec3 t, float handedness, vec3 m)``.
    """
    nn = normalize3(n)
    d = nn[0] * t[0] + nn[1] * t[1] + nn[2] * t[2]
    tt = normalize3((t[0] - nn[0] * d, t[1] - nn[1] * d, t[2] - nn[2] * d))
    b = (
        (nn[1] * tt[2] - nn[2] * tt[1]) * handedness,
        (nn[2] * tt[0] - nn[0] * tt[2]) * handedness,
        (nn[0] * tt[1] - nn[1] * tt[0]) * handedness,
    )
    return normalize3(
        (
            tt[0] * m[0] + b[0] * m[1] + nn[0] * m[2],
            tt[1] * m[0] + b[1] * m[1] + nn[1] * m[2],
            tt[2] * m[0] + b[2] * m[1] + nn[2] * m[2],
        )
    )


@njit(cache=True, error_model="numpy")
def wrap_index(i, size, wrap):
    """An integer texel index after the wrap mode: GL_REPEAT (i mod size) or
    GL_CLAMP_TO_EDGE (clamped to 0..size-1)."""
    if 0 <= i < size:  # the common case, without an integer division
        return i
    if wrap == Wrap.REPEAT:
        r = i % size
        return r + size if r < 0 else r
    return min(max(i, 0), size - 1)


INV255 = 1.0 / 255.0


@njit(cache=True, error_model="numpy", inline="always")
def texel(tex, k):
    """Texel k of a flat (N, 3) uint8 texture as 0..1 floats (GL's unorm8 -> float)."""
    return (tex[k, 0] * INV255, tex[k, 1] * INV255, tex[k, 2] * INV255)


@njit(cache=True, error_model="numpy")
def ifloor(x):
    """floor(x) as an integer, without a call to libm."""
    i = np.int64(x)
    return i - 1 if x < i else i


@njit(cache=True, error_model="numpy", inline="always")
def nearest_index(w, h, u, v, wrap):
    """GL_NEAREST: the row-major index (row from the bottom) of the texel at column
    floor(u·w), row floor(v·h), after wrap: the lectures' T(w·u, h·v)."""
    col = wrap_index(ifloor(u * w), w, wrap)
    row = wrap_index(ifloor(v * h), h, wrap)
    return row * w + col


@njit(cache=True, error_model="numpy", inline="always")
def bilinear_taps(w, h, u, v, wrap):
    """GL_LINEAR without mipmaps: the four texels around (u·w - 1/2, v·h - 1/2), each
    index wrapped, and the fractional weights (a along u, b along v).

    Returns (k00, k10, k01, k11, a, b): row-major indices of (col0, row0), (col1, row0),
    (col0, row1), (col1, row1)."""
    x = u * w - 0.5
    y = v * h - 0.5
    x0 = ifloor(x)
    y0 = ifloor(y)
    c0 = wrap_index(x0, w, wrap)
    c1 = wrap_index(x0 + 1, w, wrap)
    r0 = wrap_index(y0, h, wrap) * w
    r1 = wrap_index(y0 + 1, h, wrap) * w
    return r0 + c0, r0 + c1, r1 + c0, r1 + c1, x - x0, y - y0


@njit(cache=True, error_model="numpy", inline="always")
def sample_nearest(tex, off, w, h, u, v, wrap):
    """GL_NEAREST sampling (see :func:`nearest_index`); 0..1 floats.
    Twin of GLSL ``texture()`` with a NEAREST sampler."""
    return texel(tex, off + nearest_index(w, h, u, v, wrap))


@njit(cache=True, error_model="numpy", inline="always")
def sample_bilinear(tex, off, w, h, u, v, wrap):
    """GL_LINEAR sampling (see :func:`bilinear_taps`); 0..1 floats.
    Twin of GLSL ``texture()`` with a LINEAR sampler."""
    k00, k10, k01, k11, a, b = bilinear_taps(w, h, u, v, wrap)
    return (blend(tex, off, k00, k10, k01, k11, a, b, 0),
            blend(tex, off, k00, k10, k01, k11, a, b, 1),
            blend(tex, off, k00, k10, k01, k11, a, b, 2))


@njit(cache=True, error_model="numpy")
def blend(tex, off, k00, k10, k01, k11, a, b, ch):
    """Channel ch of the bilinear blend of four texels, 0..1."""
    top = tex[off + k00, ch] * (1.0 - a) + tex[off + k10, ch] * a
    bot = tex[off + k01, ch] * (1.0 - a) + tex[off + k11, ch] * a
    return (top * (1.0 - b) + bot * b) * INV255


@njit(cache=True, error_model="numpy", inline="always")
def sample(tex, off, w, h, u, v, wrap, bilinear):
    """Nearest or bilinear sampling, as the sampler state says."""
    if bilinear:
        return sample_bilinear(tex, off, w, h, u, v, wrap)
    return sample_nearest(tex, off, w, h, u, v, wrap)


# --------------------------------------------------------------------------------------------
# Lights and materials (docs/contract.md §8)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def attenuation(att, d):
    """A point light's factor 1 / (c + l d + q d^2) at distance d, att = (c, l, q).

    GLSL twin: ``float attenuation(vec3 att, float d)``.
    """
    return 1.0 / (att[0] + att[1] * d + att[2] * d * d)


@njit(cache=True, error_model="numpy")
def light_direction(kind, direction, position, p):
    """The unit direction light k travels at world point p: ``direction`` for a
    directional light (kind 0), normalize(p - position) for a point light (kind 1).

    GLSL twin: ``vec3 light_direction(int kind, vec3 direction, vec3 position, vec3 p)``.
    """
    if kind == LightType.POINT:
        return normalize3((p[0] - position[0], p[1] - position[1], p[2] - position[2]))
    return direction


@njit(cache=True, error_model="numpy")
def light_distance(kind, position, p):
    """|p - position| for a point light, 0 for a directional one.

    GLSL twin: ``float light_distance(int kind, vec3 position, vec3 p)``.
    """
    if kind == LightType.POINT:
        dx, dy, dz = p[0] - position[0], p[1] - position[1], p[2] - position[2]
        return math.sqrt(dx * dx + dy * dy + dz * dz)
    return 0.0


SQUARED_POWERS = 1024  # the largest Ns whose power is made by squaring


@njit(cache=True, error_model="numpy")
def specular_power(c, ns):
    """c^ns for 0 < c <= 1 (the highlights' pow): by repeated squaring where ns is a whole
    number up to SQUARED_POWERS (the usual MTL Ns), else libm's pow.

    Squaring is 3-4x faster than pow; its result is within ns/2 units in the last place
    of c^ns (pow's within one), far below the 1/255 of a color's byte. GLSL twin: the
    ``pow`` of ``blinn`` and ``phong_specular`` (float, on the GPU).
    """
    k = np.int64(ns)
    if k != ns or k < 0 or k > SQUARED_POWERS:
        return math.pow(c, ns)
    r = 1.0
    while k > 0:
        if k & 1:
            r *= c
        k >>= 1
        c *= c
    return r


@njit(cache=True, error_model="numpy")
def blinn(n, l, e, ns):  # noqa: E741 - the lectures' name for the light direction
    """Blinn's highlight max(0, n·h)^ns, h = normalize(e - l), for unit n, unit direction of
    travel l and unit vector to the eye e; 0 where the light is behind (-n·l <= 0).

    GLSL twin: ``float blinn(vec3 n, vec3 l, vec3 e, float ns)``.
    """
    if lambert(n, l) <= 0.0:
        return 0.0
    h = normalize3((e[0] - l[0], e[1] - l[1], e[2] - l[2]))
    c = n[0] * h[0] + n[1] * h[1] + n[2] * h[2]
    return specular_power(c, ns) if c > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def phong_specular(n, l, e, ns):  # noqa: E741 - the lectures' name for the light direction
    """Phong's highlight max(0, r·e)^ns, r = reflect(l, n) = l - 2 (n·l) n, for unit n, l, e;
    0 where the light is behind (-n·l <= 0).

    GLSL twin: ``float phong_specular(vec3 n, vec3 l, vec3 e, float ns)``.
    """
    nl = n[0] * l[0] + n[1] * l[1] + n[2] * l[2]
    if -nl <= 0.0:
        return 0.0
    r = (l[0] - 2.0 * nl * n[0], l[1] - 2.0 * nl * n[1], l[2] - 2.0 * nl * n[2])
    c = r[0] * e[0] + r[1] * e[1] + r[2] * e[2]
    return specular_power(c, ns) if c > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def specular_term(model, n, l, e, ns):  # noqa: E741 - the lectures' name for the light direction
    """:func:`blinn` (model 0, Specular.BLINN) or :func:`phong_specular` (Specular.PHONG).

    GLSL twin: ``float specular_term(int model, vec3 n, vec3 l, vec3 e, float ns)``.
    """
    if model == Specular.PHONG:
        return phong_specular(n, l, e, ns)
    return blinn(n, l, e, ns)


@njit(cache=True, error_model="numpy")
def shade_lit(base, diffuse, specular, ambient):
    """color = clamp(base · (diffuse + ambient) + specular, 0, 1) per channel: the sum of
    docs/contract.md §8 with diffuse = sum_k s_k L_k max(0, -n·l_k), specular =
    ks · sum_k s_k L_k spec_k and ambient = ambient · Ka (all rgb). With one white light,
    ks = 0 and Ka = 1 it is §4's clamp(base · (clamp(I, 0, 1) + ambient), 0, 1), bit for
    bit.

    GLSL twin: ``vec3 shade_lit(vec3 base, vec3 diffuse, vec3 specular, vec3 ambient)``.
    """
    return (
        min(max(base[0] * (diffuse[0] + ambient[0]) + specular[0], 0.0), 1.0),
        min(max(base[1] * (diffuse[1] + ambient[1]) + specular[1], 0.0), 1.0),
        min(max(base[2] * (diffuse[2] + ambient[2]) + specular[2], 0.0), 1.0),
    )


# --------------------------------------------------------------------------------------------
# Shadow maps (docs/contract.md §8, rasterlab.shadow)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def shadow_coords(m, p, size):
    """World point p in a shadow map: (x, y, depth), x and y in texels from the map's
    bottom-left corner (texel (floor x, floor y) holds p), depth the window depth in [0, 1]
    (outside it: beyond the map's depth range). m: the light's clip matrix as a 16-tuple,
    row-major (orthographic: w = 1); size: texels per side.

    GLSL twin: ``vec3 shadow_coords(mat4 m, vec3 p, float size)``.
    """
    qx = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3]
    qy = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7]
    qz = m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11]
    return ((qx * 0.5 + 0.5) * size, (qy * 0.5 + 0.5) * size, qz * 0.5 + 0.5)


@njit(cache=True, error_model="numpy")
def shadow_bias(n, l, texel_depth):  # noqa: E741 - the lectures' name for the light direction
    """The slope-scaled depth bias of a receiver with unit face normal n under a light of
    unit direction l: texel_depth · (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE ·
    min(tan θ, SHADOW_MAX_SLOPE)), cos θ = |n · l| (rasterlab.shadow).

    GLSL twin: ``float shadow_bias(vec3 n, vec3 l, float texel_depth)``.
    """
    c = abs(n[0] * l[0] + n[1] * l[1] + n[2] * l[2])
    t = SHADOW_MAX_SLOPE
    if c > 0.0:
        t = min(math.sqrt(max(1.0 - c * c, 0.0)) / c, SHADOW_MAX_SLOPE)
    return texel_depth * (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE * t)


@njit(cache=True, error_model="numpy")
def shadow_visible(depth, bias, stored):
    """1.0 where a receiver at window depth ``depth`` is lit by the light whose map holds
    ``stored`` at its texel, 0.0 where it is in shadow (depth - bias > stored).

    GLSL twin: ``float shadow_visible(float depth, float bias, float stored)``.
    """
    return 0.0 if depth - bias > stored else 1.0


@njit(cache=True, error_model="numpy", inline="always")
def shadow_factor(maps, j, m, p, size, bias):
    """Shadow map j's factor at world point p: 1.0 lit (also outside the map), 0.0 in
    shadow. maps: (N, S, S) float32 rows from the bottom; m: map j's matrix as a 16-tuple;
    size: S as a float; bias: :func:`shadow_bias` of the receiver.

    GLSL twin: ``float shadow_factor(int j, vec3 p, float bias)`` (mesh.frag).
    """
    x, y, depth = shadow_coords(m, p, size)
    if x >= 0.0 and y >= 0.0 and x < size and y < size:
        return shadow_visible(depth, bias, maps[j, np.int64(y), np.int64(x)])
    return 1.0


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
