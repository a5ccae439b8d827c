"""Shadow maps of directional lights (docs/contract.md §8): their matrices and bias, made
once in numpy and shared by both backends.

One orthographic shadow map of S x S texels per shadowing directional light, fitted to
the scene's bounds: c is the center of the axis-aligned box of every world corner and r
its half diagonal (every corner is within r of c). The light's eye is at c - 2 r l (l its
unit direction of travel), looking along l; the map covers x, y in [-r, r] of the light's
view and distances 0.5 r to 3.5 r from its eye (the scene is between r and 3 r, so no
caster is clipped). Each backend draws the map with its own rasterizer and the coverage
rules of §4 (no culling: both sides of a face cast), keeping the nearest window depth.

Lookup, per pixel at world point p: (x, y, d) = :func:`shadow_coords` of p, in texels
counted from the map's bottom-left corner and window depth; outside the map a pixel is
lit; else it is in shadow when d - bias > the stored depth of texel (floor x, floor y)
(nearest, no filtering: the same texel on both backends). The bias is slope-scaled:
bias = texel_depth · (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE · min(tan θ, SHADOW_MAX_SLOPE)),
θ the angle between the receiving triangle's normal (its face normal, in every shading
mode) and the light, texel_depth = 2 r / S / (3 r) = 2 / (3 S) the window depth of one
texel's width. Within one texel a receiver's depth moves by at most half a texel
diagonal times tan θ (0.71 texel_depth tan θ), which the slope term covers up to the
cap; the constant term covers the rounding of both depths.
"""

from __future__ import annotations

import numpy as np

from rasterlab.limits import MAX_SHADOWS
from rasterlab.transform import look_at

SHADOW_BIAS_CONSTANT = 1.0  # texels
SHADOW_BIAS_SLOPE = 1.0  # texels per unit of tan(theta)
SHADOW_MAX_SLOPE = 10.0  # tan(theta) is capped here (theta ~84 degrees)

# the light's eye, near and far plane, in units of the scene's radius r
EYE_DISTANCE = 2.0
NEAR = 0.5
FAR = 3.5


def scene_sphere(world: np.ndarray) -> tuple[np.ndarray, float]:
    """(center (3,) float64, radius): the center of the axis-aligned box of the world
    corners (F, 3, 3) and its half diagonal; radius 1 around the origin for no corners,
    and at least 1e-6 (a single point still gets a map)."""
    if world.size == 0:
        return np.zeros(3), 1.0
    pts = np.asarray(world).reshape(-1, 3)
    # min and max in the corners' own dtype, then float64: the same numbers as in float64
    # (the cast is exact and keeps the order), without a float64 copy of every corner
    lo = pts.min(axis=0).astype(np.float64)
    hi = pts.max(axis=0).astype(np.float64)
    center = (lo + hi) / 2.0
    radius = float(np.linalg.norm(hi - lo) / 2.0)
    return center, max(radius, 1e-6)


def orthographic(radius: float, near: float, far: float) -> np.ndarray:
    """The OpenGL orthographic projection (glOrtho) of x, y in [-radius, radius] and
    distances near..far along -z: (4, 4) float64."""
    m = np.zeros((4, 4))
    m[0, 0] = m[1, 1] = 1.0 / radius
    m[2, 2] = -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    m[3, 3] = 1.0
    return m


def light_up(direction: np.ndarray) -> np.ndarray:
    """An up vector for a light's view: the world axis least aligned with ``direction``
    (never parallel to it)."""
    up = np.zeros(3)
    up[int(np.argmin(np.abs(direction)))] = 1.0
    return up


def shadow_view_proj(direction: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    """The (4, 4) float64 matrix world -> the light's clip space (orthographic, w = 1) of
    a directional light travelling along unit ``direction``, fitted to the sphere
    (center, radius) as the module says."""
    d = np.asarray(direction, np.float64)
    d = d / np.linalg.norm(d)
    eye = np.asarray(center, np.float64) - EYE_DISTANCE * radius * d
    view = look_at(eye, center, light_up(d))
    return orthographic(radius, NEAR * radius, FAR * radius) @ view


def shadow_matrices(world: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """(N, 4, 4) float32 the light clip matrices of N shadowing directional lights, unit
    directions of travel (N, 3), all fitted to the corners ``world`` (F, 3, 3)."""
    center, radius = scene_sphere(world)
    out = np.zeros((len(directions), 4, 4), np.float32)
    for k, d in enumerate(np.asarray(directions, np.float64).reshape(-1, 3)):
        out[k] = shadow_view_proj(d, center, radius)
    return out


def texel_depth(size: int) -> float:
    """The window depth of one texel's width in a map of ``size`` texels per side:
    2 r / size over the depth range (FAR - NEAR) r."""
    return 2.0 / (size * (FAR - NEAR))


def glsl_defines() -> dict[str, str]:
    """The bias constants as GLSL #defines (the shaders and the CPU read the same)."""
    return {"MAX_SHADOWS": str(MAX_SHADOWS),
            "SHADOW_BIAS_CONSTANT": repr(SHADOW_BIAS_CONSTANT),
            "SHADOW_BIAS_SLOPE": repr(SHADOW_BIAS_SLOPE),
            "SHADOW_MAX_SLOPE": repr(SHADOW_MAX_SLOPE)}
