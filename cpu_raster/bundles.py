"""The fragment stage's bundles: numba-compatible NamedTuples, made by
:mod:`cpu_raster.render` and read by name in the kernels (a field read by name cannot be
swapped with another of its type, as an unpacking by position can).

- :class:`Raster`: what the raster stage left (visibility buffer, window depth, Setup rows);
- :class:`Geometry`: the per-triangle attributes of the Prepared arrays;
- :class:`Materials`: per-object state (shading, color, textures as flat texel buffers);
- :class:`Lighting`: the constants of the light and the sampler;
- :class:`Target`: the outputs (color, depth, coverage, and, when asked, the maps of
  docs/contract.md §11, written in the same runs of pixels as the color);
- :class:`Uniforms` and :class:`ObjectState`: the scalars the per-pixel program reads (no
  arrays, so that handing them over updates no reference count), with
  :func:`has_texture`, :func:`has_normal_map` and :func:`has_specular_map` (mesh.frag's
  uniforms of the same names).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from rasterlab.kernel_cache import ship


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
                 view distance, see :func:`~cpu_raster.fragment.window_to_distance`)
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
    corner_light: (F, 3, C) float32 Gouraud's corner terms
                  (:func:`~cpu_raster.gouraud.corner_terms`): per light the signed
                  attenuated diffuse term, then (when any object has a highlight) the
                  rgb sum of the highlights; (0, 3, 1) when no object is Gouraud-shaded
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
    """The scalars of :class:`Lighting` that :func:`cpu_raster.fragment.fragment` reads
    (mesh.frag's light and shadow uniforms): a bundle of no arrays, so that handing it to
    the per-pixel program updates no reference count."""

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
        index=np.int64(k), shading=np.int64(mat.shading[k]),
        color=(np.float64(mat.color[k, 0]), np.float64(mat.color[k, 1]),
               np.float64(mat.color[k, 2])),
        tex=(mat.tex_rows[k, 0], mat.tex_rows[k, 1], mat.tex_rows[k, 2]),
        nm=(mat.nm_rows[k, 0], mat.nm_rows[k, 1], mat.nm_rows[k, 2]),
        spec=(mat.spec_rows[k, 0], mat.spec_rows[k, 1], mat.spec_rows[k, 2]),
        ks=ks, ns=np.float64(mat.shininess[k]),
        ambient=(np.float64(mat.ambient[k, 0]), np.float64(mat.ambient[k, 1]),
                 np.float64(mat.ambient[k, 2])),
        highlights=ks[0] > 0.0 or ks[1] > 0.0 or ks[2] > 0.0)


@njit(cache=True, error_model="numpy", inline="always")
def has_texture(obj):
    """Whether the :class:`ObjectState` ``obj`` has a texture (mesh.frag's has_texture)."""
    return obj.tex[1] > 0


@njit(cache=True, error_model="numpy", inline="always")
def has_normal_map(obj):
    """Whether ``obj`` has a normal map (mesh.frag's has_normal_map)."""
    return obj.nm[1] > 0


@njit(cache=True, error_model="numpy", inline="always")
def has_specular_map(obj):
    """Whether ``obj`` has a specular map (mesh.frag's has_specular_map)."""
    return obj.spec[1] > 0


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
