"""``render(scene) -> Frame``: the CPU backend, end to end.

scene -> :func:`prepare_scene` (numpy, shared with the GPU backend) -> clip space ->
clipping -> setup -> rasterization into a visibility buffer -> one shading pass over the
winning fragments -> Frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from cpu_raster.bundles import Geometry, Lighting, Materials, Raster, Target
from cpu_raster.fragment import shade_pixels
from cpu_raster.gouraud import corner_terms
from cpu_raster.raster import Setup, drawn_triangles, rasterize, setup_triangles
from cpu_raster.shadow import shadow_maps
from cpu_raster.threads import Workers
from rasterlab.backend import Backend
from rasterlab.enums import Cull, Filter, Interpolation, Shading
from rasterlab.frame import Frame
from rasterlab.limits import MAX_LIGHTS, MAX_SHADOWS
from rasterlab.prepare import Prepared, shadow_owners
from rasterlab.scene import Camera, Scene
from rasterlab.shadow import texel_depth

if TYPE_CHECKING:
    from rasterlab.course.conventions import CoursePrepared


def _flat_textures(images: list[np.ndarray | None]) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate textures (h, w, 3) into one (N, 3) uint8 buffer; rows (offset, w, h).
    A texture shared by several objects (the same array) is stored once."""
    rows = np.zeros((len(images), 3), np.int64)
    chunks = []
    placed: dict[int, tuple[int, int, int]] = {}
    off = 0
    for k, im in enumerate(images):
        if im is None:
            continue
        if id(im) not in placed:
            h, w = im.shape[:2]
            placed[id(im)] = (off, w, h)
            chunks.append(im.reshape(-1, 3))
            off += w * h
        rows[k] = placed[id(im)]
    if not chunks:
        return np.zeros((1, 3), np.uint8), rows
    buf = chunks[0] if len(chunks) == 1 else np.concatenate(chunks)
    return np.ascontiguousarray(buf), rows


def read_only(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (no copy). The fragment kernel's inputs are all passed
    read-only: numba compiles one version per writeable flag, and the arrays of a cached
    mesh or texture are read-only while those of an in-memory mesh are not, so mixed
    flags would compile the fragment kernel again for each combination."""
    view = np.asarray(a).view()
    view.flags.writeable = False
    return view


def lighting(prep: Prepared, maps: np.ndarray | None = None) -> Lighting:
    """The :class:`~cpu_raster.bundles.Lighting` bundle of a Prepared: its light rows as
    a tuple of MAX_LIGHTS tuples (zero rows after the lights), the camera and sampler, and
    the shadow maps ``maps`` (N, S, S) float32 of :func:`~cpu_raster.shadow.shadow_maps`
    (None or N = 0: no shadows)."""
    rows = prep.lights
    padded = np.zeros((MAX_LIGHTS, rows.shape[1]), np.float64)
    padded[: len(rows)] = rows
    lights = tuple(tuple(float(x) for x in r) for r in padded)
    eye = tuple(float(x) for x in prep.eye)
    n_shadows = 0 if maps is None else len(maps)
    shadow_m = np.zeros((MAX_SHADOWS, 16), np.float64)
    shadow_light = np.zeros(MAX_SHADOWS, np.int64)
    if n_shadows:
        shadow_m[:n_shadows] = np.asarray(prep.shadow_view_proj, np.float32).reshape(-1, 16)
        shadow_light[:n_shadows] = shadow_owners(rows)
    else:
        maps = np.ones((1, 1, 1), np.float32)
    return Lighting(lights=lights, n_lights=len(rows), model=int(prep.specular_model),
                    eye=eye, wrap=int(prep.wrap), bilinear=prep.filter == Filter.BILINEAR,
                    background=np.asarray(prep.background, np.uint8),
                    shadow_maps=read_only(np.ascontiguousarray(maps, np.float32)),
                    shadow_m=read_only(shadow_m), shadow_light=read_only(shadow_light),
                    n_shadows=n_shadows, shadow_size=float(prep.shadow_map_size),
                    texel_depth=texel_depth(int(prep.shadow_map_size)))


def bundles(prep: Prepared, setup: Setup, ids: np.ndarray, zbuf: np.ndarray, *,
            workers: Workers | None = None, maps: np.ndarray | None = None,
            ) -> tuple[Raster, Geometry, Materials, Lighting]:
    """The fragment stage's inputs (:mod:`cpu_raster.bundles`) for the
    visibility buffer ``ids`` (H, W) int32 and window depth ``zbuf`` (H, W) float32, with
    Gouraud's corner terms computed when an object is Gouraud-shaded; arguments as in
    :func:`shade` (the corner terms of the triangles ``setup`` has rows of only:
    :func:`~cpu_raster.raster.drawn_triangles`). Every array is read-only (see
    :func:`read_only`)."""
    perspective = prep.interpolation == Interpolation.PERSPECTIVE
    objs = prep.objects
    tex, tex_rows = _flat_textures([o.texture for o in objs])
    nm, nm_rows = _flat_textures([o.normal_map for o in objs])
    spec, spec_rows = _flat_textures([o.specular_map for o in objs])
    mat = Materials(
        shading=read_only(np.array([int(o.shading) for o in objs], np.int64)),
        color=read_only(np.array([o.color for o in objs], np.float32)),
        tex_rows=read_only(tex_rows), texels=read_only(tex),
        nm_rows=read_only(nm_rows), nm_texels=read_only(nm),
        specular=read_only(np.array([o.specular for o in objs], np.float32)),
        shininess=read_only(np.array([o.shininess for o in objs], np.float64)),
        ambient=read_only(np.array([o.ambient_color for o in objs], np.float64)
                          * float(prep.ambient)),
        spec_rows=read_only(spec_rows), spec_texels=read_only(spec))
    lig = lighting(prep, maps)
    geo_in = Geometry(tri_object=read_only(prep.tri_object), normals=read_only(prep.normals),
                      face_normals=read_only(prep.face_normals), uvs=read_only(prep.uvs),
                      tangents=read_only(prep.tangents), world=read_only(prep.world),
                      corner_light=None)
    if np.any(mat.shading == Shading.GOURAUD):
        highlights = bool(np.any(mat.specular[mat.shading == Shading.GOURAUD] > 0.0))
        corner_light = corner_terms(geo_in.normals, geo_in.world, geo_in.tri_object, mat.shading,
                                    mat.shininess, highlights, prep.lights,
                                    (lig.model, lig.eye), lig.n_shadows,
                                    corners=prep.corner_index,
                                    live=drawn_triangles(setup, len(prep.world)),
                                    workers=workers)
    else:
        corner_light = np.zeros((0, 3, 1), np.float32)
    ras = Raster(ids=ids, zbuf=zbuf, x=setup.x, y=setup.y, invw=setup.invw, area=setup.area,
                 flip=setup.flip, n_main=setup.n_main, tri=setup.tri,
                 bary=setup.bary if perspective else setup.bary_np, perspective=perspective,
                 proj_zz=float(prep.proj[2, 2]), proj_zw=float(prep.proj[2, 3]))
    geo = geo_in._replace(corner_light=read_only(corner_light))
    return ras, geo, mat, lig


def shade(prep: Prepared, setup: Setup, ids: np.ndarray, zbuf: np.ndarray, *,
          nbands: int | None = None, workers: Workers | None = None,
          maps: np.ndarray | None = None, object_maps: bool = False) -> Frame:
    """The fragment stage: the Frame of the visibility buffer ``ids`` (H, W) int32 and the
    window depth ``zbuf`` (H, W) float32 C-contiguous, which is overwritten: it becomes the
    Frame's depth (each pixel's distance is made from its own window depth, so no other
    buffer is needed). ``nbands``, ``workers``: as in :func:`draw`; ``maps``: the shadow
    maps (:func:`~cpu_raster.shadow.shadow_maps`), None for none; ``object_maps``: also the
    Frame's object_id and normal, written by the same kernel beside the color
    (:class:`~cpu_raster.bundles.Target`; the color's bytes are the same either way)."""
    ras, geo, mat, lig = bundles(prep, setup, ids, zbuf, workers=workers, maps=maps)
    color = np.empty(ids.shape + (3,), np.uint8)  # every pixel is written by shade_pixels
    depth = zbuf  # written in place, pixel by pixel
    cover = np.empty(ids.shape, np.bool_)
    map_shape = ids.shape if object_maps else (1, 1)  # placeholders: one compiled kernel
    object_id = np.empty(map_shape, np.int32)
    normal = np.empty(map_shape + (3,), np.float32)
    out = Target(color=color, depth=depth, cover=cover, object_id=object_id, normal=normal,
                 maps=bool(object_maps))
    shade_pixels(ras, geo, mat, lig, out, parts=nbands, workers=workers)
    if not object_maps:
        return Frame(color=color, depth=depth, coverage=cover)
    return Frame(color=color, depth=depth, coverage=cover, object_id=object_id, normal=normal)


def draw(prep: Prepared, *, nbands: int | None = None, maps: bool = True) -> Frame:
    """Rasterize and shade prepared arrays, on :func:`~cpu_raster.threads.thread_count`
    threads (made once for the draw). ``nbands`` (default: a few per thread) changes only
    how the work is split, never the bytes; ``maps``: also the Frame's object_id and
    normal (docs/contract.md §11)."""
    w, h = prep.width, prep.height
    world = read_only(prep.world)
    positions = None if prep.positions is None else read_only(prep.positions)
    corners = None if prep.corner_index is None else read_only(prep.corner_index)
    with Workers() as workers:
        smaps = shadow_maps(prep, world, positions, corners, workers=workers)
        setup = setup_triangles(world, read_only(prep.view_proj), w, h, prep.cull == Cull.BACK,
                                positions=positions, corners=corners, workers=workers)
        ids, zbuf = rasterize(setup, w, h, nbands, workers=workers)
        return shade(prep, setup, ids, zbuf, nbands=nbands, workers=workers, maps=smaps,
                     object_maps=maps)


class CpuDrawing(Backend):
    """The CPU's draws as a :class:`~rasterlab.backend.Backend` with nothing to warm up:
    :func:`draw` and :func:`cpu_raster.course.draw_course`. What :func:`render` and
    :func:`render_views` draw with; :class:`cpu_raster.backend.CpuBackend` adds the
    warm-up (which compiles through this module, so it cannot live here)."""

    name = "cpu"

    def draw(self, prep: Prepared, maps: bool = True) -> Frame:
        return draw(prep, maps=maps)

    def draw_course(self, prep: CoursePrepared) -> Frame:
        # the course kernels are loaded with the first course scene, not with this module
        from cpu_raster.course import draw_course

        return draw_course(prep)


def render(scene: Scene, maps: bool = True) -> Frame:
    """Render a scene on the CPU (docs/contract.md §5), under its conventions (a course
    scene by :mod:`cpu_raster.course`, §7); ``maps``: also the Frame's object_id and
    normal (§11; a course frame has none)."""
    return CpuDrawing().render(scene, maps)


def render_views(scene: Scene, cameras: Sequence[Camera], maps: bool = True) -> list[Frame]:
    """One Frame per camera (docs/contract.md §11): ``scene`` prepared once, a draw per
    view (:meth:`rasterlab.backend.Backend.render_views`)."""
    return CpuDrawing().render_views(scene, cameras, maps)
