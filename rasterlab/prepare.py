"""Scene -> prepared arrays, computed once in numpy and consumed by both backends.

``prepare_scene(scene)`` loads meshes and textures, builds the matrices, and de-indexes
every object into world-space GL-style corners with their normals, texture coordinates and
tangents, all objects concatenated in scene order (so they share one z-buffer and one draw
order on both backends).
"""

from __future__ import annotations

import dataclasses
import os
import threading
import warnings
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from PIL import Image as PILImage

from rasterlab import cache
from rasterlab import mesh as meshlib
from rasterlab.enums import Cull, Filter, Interpolation, LightType, Shading, Specular, Wrap, member
from rasterlab.errors import RasterlabError
from rasterlab.mesh import Mesh
from rasterlab.scene import Light, Scene, SceneObject
from rasterlab.scene.camera_checks import check_camera
from rasterlab.shadow import shadow_matrices
from rasterlab.threads import thread_count
from rasterlab.transform import look_at, model_matrix, normal_matrix, projection, view_direction


def _read_only_fields(obj: object) -> None:
    """Make every numpy array field of the frozen dataclass ``obj`` read-only: a read-only
    view (no copy) in place of each writeable one. Called by :class:`Prepared` and
    :class:`PreparedObject` on construction (``dataclasses.replace`` included), so no field
    can be missed and no caller can change what a cached scene hands to the next one."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, np.ndarray) and value.flags.writeable:
            view = value.view()
            view.flags.writeable = False
            object.__setattr__(obj, f.name, view)


@dataclass(frozen=True, eq=False)
class PreparedObject:
    """One object's slice of the prepared arrays and its material.

    first, count:  its triangles are rows first .. first + count - 1
    shading:       a :class:`~rasterlab.enums.Shading` (a normal map implies Phong)
    color:         (3,) float32 in 0..1, multiplies the texture
    texture:       (h, w, 3) uint8 with row 0 at the BOTTOM (v = 0), or None
    normal_map:    (h, w, 3) uint8, row 0 at the bottom, or None
    specular:      (3,) float32 ks per channel, 0..1 (multiplies the specular map)
    shininess:     float, the exponent Ns
    specular_map:  (h, w, 3) uint8, row 0 at the bottom, or None
    ambient_color: (3,) float32, multiplies base · ambient (the MTL's Ka, else 1)
    mirrored:      its model matrix has a negative determinant; its corners are stored
                   in the order (0, 2, 1), so that its front faces are counter-clockwise
                   again (the front face swapped, docs/contract.md §4)
    """

    name: str
    first: int
    count: int
    shading: Shading
    color: np.ndarray
    texture: np.ndarray | None
    normal_map: np.ndarray | None
    specular: np.ndarray = dataclass_field(default_factory=lambda: np.zeros(3, np.float32))
    shininess: float = 32.0
    specular_map: np.ndarray | None = None
    ambient_color: np.ndarray = dataclass_field(
        default_factory=lambda: np.ones(3, np.float32))
    mirrored: bool = False

    def __post_init__(self) -> None:
        _read_only_fields(self)


@dataclass(frozen=True, eq=False)
class Prepared:
    """Everything a backend needs to draw a scene. F triangles in all.

    world:         (F, 3, 3) float32 world-space corner positions
    normals:       (F, 3, 3) float32 unit world-space corner normals
    face_normals:  (F, 3) float32 unit world-space triangle normals (flat shading)
    uvs:           (F, 3, 2) float32 texture coordinates per corner
    tangents:      (F, 3, 4) float32 unit world tangent xyz and handedness w
    tri_object:    (F,) int32 index into ``objects``
    view, proj:    (4, 4) float64; view_proj = proj @ view as float32 (what both use)
    lights:        (L, LIGHT_FIELDS) float64, one row per light, L = 1..8 (see LIGHT_*)
    eye:           (3,) float64 the camera position, world space
    ambient:       float, the scene's ambient term (:attr:`rasterlab.scene.Scene.ambient`)
    specular_model: a :class:`~rasterlab.enums.Specular`
    shadow_map_size: int, texels per side of a shadow map
    shadow_view_proj: (N, 4, 4) float32 world -> light clip space of the N shadowing
                   directional lights, in their shadow-index order (rasterlab.shadow);
                   None or (0, 4, 4) without shadows
    positions, corner_index: (V, 3) float32 world vertex positions and (F, 3) int32 the
                   vertex of each corner, world == positions[corner_index] (the CPU's
                   setup does each shared vertex's work once); None when not known.
                   A copy with other corners is made by :meth:`with_world`, which drops
                   them; the backends trust them wherever they are set.

    Every array field is read-only (a read-only view where it was given writeable).
    """

    width: int
    height: int
    background: tuple[int, int, int]
    view: np.ndarray
    proj: np.ndarray
    view_proj: np.ndarray
    lights: np.ndarray
    eye: np.ndarray
    ambient: float
    interpolation: Interpolation
    filter: Filter
    wrap: Wrap
    cull: Cull
    world: np.ndarray
    normals: np.ndarray
    face_normals: np.ndarray
    uvs: np.ndarray
    tangents: np.ndarray
    tri_object: np.ndarray
    objects: tuple[PreparedObject, ...]
    warnings: tuple[str, ...] = ()  # from reading the meshes, each once, in load order
    positions: np.ndarray | None = None
    corner_index: np.ndarray | None = None
    specular_model: Specular = Specular.BLINN
    shadow_map_size: int = 2048
    shadow_view_proj: np.ndarray | None = None

    def __post_init__(self) -> None:
        _read_only_fields(self)
        if (self.positions is None) != (self.corner_index is None):
            raise ValueError("Prepared: positions and corner_index go together (both or None)")
        if self.corner_index is not None and self.corner_index.shape != (len(self.world), 3):
            raise ValueError(f"Prepared: corner_index {self.corner_index.shape} does not match "
                             f"world {self.world.shape} (a copy with other corners: with_world)")

    def with_world(self, world: np.ndarray) -> Prepared:
        """This scene with other world-space corners ``world`` (F, 3, 3) float32 (the same
        F and order: every other array still describes triangle f); the vertex sharing
        (``positions``, ``corner_index``) is dropped, so each corner is set up from
        ``world`` itself."""
        world = np.ascontiguousarray(world, np.float32)
        if world.shape != self.world.shape:
            raise ValueError(f"with_world: expected {self.world.shape}, got {world.shape}")
        return dataclasses.replace(self, world=world, positions=None, corner_index=None)


# The columns of a light row (Prepared.lights): type (a LightType), unit direction of
# travel (directional), position (point), radiance rgb = color / 255 · intensity,
# attenuation (c, l, q) (point), shadow map index (-1: none).
LIGHT_TYPE = 0
LIGHT_DIRECTION = slice(1, 4)
LIGHT_POSITION = slice(4, 7)
LIGHT_RADIANCE = slice(7, 10)
LIGHT_ATTENUATION = slice(10, 13)
LIGHT_SHADOW = 13
LIGHT_FIELDS = 16


def face_centers(world: np.ndarray) -> np.ndarray:
    """(F, 3) float32 the mean of each triangle's corners, world (F, 3, 3) float32: the
    point where flat shading lights a face (both backends use these numbers)."""
    return (world.astype(np.float64).sum(axis=1) / 3.0).astype(np.float32)


def light_rows(lights: tuple[Light, ...], headlight: np.ndarray) -> np.ndarray:
    """The (L, LIGHT_FIELDS) float64 rows of ``lights``; a directional light without a
    direction travels along ``headlight`` (3,). Shadow indices count the shadowing
    directional lights in order."""
    rows = np.zeros((len(lights), LIGHT_FIELDS), np.float64)
    shadow = 0
    for k, src in enumerate(lights):
        kind = member(LightType, src.type)
        rows[k, LIGHT_TYPE] = float(kind)
        if kind == LightType.DIRECTIONAL:
            d = np.asarray(src.direction if src.direction is not None else headlight,
                           np.float64)
            rows[k, LIGHT_DIRECTION] = d / np.linalg.norm(d)
        rows[k, LIGHT_POSITION] = src.position
        rows[k, LIGHT_RADIANCE] = np.asarray(src.color, np.float64) / 255.0 * src.intensity
        rows[k, LIGHT_ATTENUATION] = src.attenuation
        rows[k, LIGHT_SHADOW] = -1.0
        if src.shadows and kind == LightType.DIRECTIONAL:
            rows[k, LIGHT_SHADOW] = float(shadow)
            shadow += 1
    return rows


class PreparedPart(NamedTuple):
    """One object's arrays before the scene concatenates them (F triangles, V vertices).

    All float32: each the float32 of the float64 value (computed in float64).

    corners:       (F, 3, 3) world-space corner positions
    normals:       (F, 3, 3) unit world-space corner normals
    face_normals:  (F, 3) unit world-space triangle normals
    uvs:           (F, 3, 2) texture coordinates per corner
    tangents:      (F, 3, 4) unit world tangent xyz and handedness w (zeros without a
                   normal map)
    info:          its :class:`PreparedObject` (slice, shading, color, textures)
    positions:     (V, 3) world-space vertex positions
    corner_index:  (F, 3) int the vertex of each corner: corners == positions[corner_index]
    """

    corners: np.ndarray
    normals: np.ndarray
    face_normals: np.ndarray
    uvs: np.ndarray
    tangents: np.ndarray
    info: PreparedObject
    positions: np.ndarray
    corner_index: np.ndarray


def load_texture(path: str | os.PathLike[str], what: str = "texture") -> np.ndarray:
    """Read an image in any Pillow mode as (h, w, 3) uint8 RGB with row 0 at the BOTTOM,
    so that row floor(v · h) is the lectures' T(w·u, h·v). Alpha is ignored."""
    path = Path(path)
    if not path.is_file():
        kind = "is a directory" if path.is_dir() else "no such file"
        raise RasterlabError(f"{what}: {kind}", path)
    try:
        with warnings.catch_warnings(record=True) as caught, PILImage.open(path) as im:
            warnings.simplefilter("always", PILImage.DecompressionBombWarning)
            im.load()
            if im.mode in ("I;16", "I;16B", "I;16L", "I", "F"):
                a = np.asarray(im, dtype=np.float64)
                top = 65535.0 if im.mode.startswith("I;16") or a.max() > 255 else 255.0
                g = np.clip(np.rint(a / top * 255.0), 0, 255).astype(np.uint8)
                rgb = np.repeat(g[..., None], 3, axis=2)
            else:
                rgb = np.asarray(im.convert("RGB"), dtype=np.uint8)
    except PILImage.DecompressionBombError as e:
        raise RasterlabError(f"{what} is too large to decode safely ({e})", path) from None
    except (OSError, ValueError, SyntaxError) as e:
        raise RasterlabError(f"cannot read {what}: {e}", path) from None
    for w in caught:
        warnings.warn(f"{path}: {what}: {w.message}", UserWarning, stacklevel=2)
    return np.ascontiguousarray(rgb[::-1])


def memory_texture(mesh: Mesh) -> np.ndarray | None:
    """The in-memory texture of ``mesh`` (:attr:`Mesh.texture_image`, row 0 at the top) as
    :func:`load_texture` gives an image: (h, w, 3) uint8, row 0 at the BOTTOM; or None."""
    if mesh.texture_image is None:
        return None
    return np.ascontiguousarray(mesh.texture_image[::-1])


def _vertex_normals(obj: SceneObject, mesh: Mesh,
                    model: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The unit world normals (K, 3) float64 and the (F, 3) index of each corner's."""
    if obj.normals == "file" and not mesh.has_normals:
        raise RasterlabError(
            "normals = \"file\" but the mesh has no vn indices on every face", obj.mesh
        )
    # each distinct normal transformed once, then spread to the corners (the same numbers
    # as transforming every corner: the same operations on the same values)
    n, index = meshlib.vertex_normals_model(mesh, obj.normals)
    return meshlib.unit_rows(meshlib.rows_product(n, normal_matrix(model).T)), index


#: From this many triangles on, an object's face normals are made on a thread of their
#: own while :func:`prepare_object` gathers its corner arrays.
BACKGROUND_FACES = 4 * meshlib.BLOCK


def _meanwhile(background: bool, fn, *args):
    """Start ``fn(*args)`` on a thread of its own when ``background`` (numpy lets go of the
    GIL in its loops), else call it now; returns the function that gives its result (or
    raises its exception), waiting for the thread if need be."""
    box: list = []

    def run() -> None:
        try:
            box.append((True, fn(*args)))
        except BaseException as e:  # handed to the caller of result()
            box.append((False, e))

    if not background:
        run()
        thread = None
    else:
        thread = threading.Thread(target=run, name="rasterlab-prepare", daemon=True)
        thread.start()

    def result():
        if thread is not None:
            thread.join()
        ok, value = box[0]
        if not ok:
            raise value
        return value

    return result


def prepare_object(obj: SceneObject, mesh: Mesh, first: int, name: str,
                   texture_loader=load_texture) -> PreparedPart:
    """World-space corner arrays of one object, its :class:`PreparedObject`, and its world
    vertex positions with the vertex of each corner, as a :class:`PreparedPart`.

    ``texture_loader(path, what)`` reads an image as :func:`load_texture` does; the scene
    passes one that reads each file once, so objects that share a file share its array."""
    model = model_matrix(obj)
    pos_h = np.c_[mesh.positions, np.ones(len(mesh.positions))]
    world_pos = meshlib.rows_product(pos_h, model.T)[:, :3]  # on this thread
    # float32 corner arrays gathered from float32 vertex arrays: the float32 of each
    # float64 corner value, without the float64 (F, 3, ...) arrays
    mirrored = bool(np.linalg.det(model[:3, :3]) < 0.0)
    order = [0, 2, 1]  # a mirrored object's corners (counter-clockwise front faces again)
    face_pos = mesh.face_pos[:, order] if mirrored else mesh.face_pos
    # the face normals (outward: from the corners in their final order) on another thread
    # while this one gathers the corner arrays
    face_normals = _meanwhile(len(face_pos) >= BACKGROUND_FACES, meshlib.face_normals_indexed,
                              world_pos, face_pos, np.float32,
                              max(1, thread_count() - 1))
    corners = meshlib.gather_rows(world_pos, mesh.face_pos)
    vertex_normals, normal_index = _vertex_normals(obj, mesh, model)
    normals = meshlib.gather_rows(vertex_normals, normal_index)
    uvs = meshlib.corner_uvs(mesh, np.float32)
    texture_path = obj.texture
    if texture_path is None and obj.use_mtl_texture:
        texture_path = mesh.texture_path
        if texture_path is not None and not Path(texture_path).is_file():
            texture_path = None  # the OBJ reader warned about the missing map_Kd image
    texture = texture_loader(texture_path, "texture") if texture_path is not None else None
    if texture is None and obj.texture is None and obj.use_mtl_texture:
        texture = memory_texture(mesh)
    normal_map = None
    tangents = np.zeros(corners.shape[:2] + (4,), np.float32)
    if obj.normal_map is not None:
        normal_map = texture_loader(obj.normal_map, "normal map")
        keys = mesh.face_pos.astype(np.int64) * (len(mesh.uvs) + 1) + (mesh.face_uv + 1)
        model_corners = mesh.positions[mesh.face_pos]
        t = meshlib.corner_tangents(model_corners, meshlib.corner_uvs(mesh), keys,
                                    vertex_normals[normal_index])
        t[..., :3] = meshlib.unit_rows(t[..., :3] @ model[:3, :3].T)
        tangents = t.astype(np.float32)
    color = np.asarray(obj.color, dtype=np.float64) / 255.0
    used = mesh.face_mat[mesh.face_mat >= 0] if mesh.materials else mesh.face_mat[:0]
    main = mesh.materials[int(np.bincount(used).argmax())] if used.size else None
    if texture is None and main is not None:  # untextured: the MTL's Kd (of most faces)
        color = color * np.asarray(main.kd)
    shading = member(Shading, obj.shading)
    if normal_map is not None:
        shading = Shading.PHONG
    specular_map = None
    map_ks = obj.specular_map
    if map_ks is None and obj.use_mtl_specular_map and main is not None:
        map_ks = main.map_ks
    if map_ks is not None:
        specular_map = texture_loader(map_ks, "specular map")
    ks = obj.specular
    if ks is None and main is not None and main.ks is not None:
        ks = main.ks
    if ks is None:  # a specular map alone gives ks = 1 (the map is ks per texel)
        ks = (1.0, 1.0, 1.0) if specular_map is not None else (0.0, 0.0, 0.0)
    ns = obj.shininess
    if ns is None:
        ns = main.ns if main is not None and main.ns is not None else 32.0
    ka = (1.0, 1.0, 1.0)
    if main is not None and main.ka is not None and max(main.ka) > 0.0:
        ka = main.ka  # "Ka 0 0 0", which many exporters write, counts as unset
    if mirrored:  # corners (0, 2, 1): counter-clockwise front faces, outward face normals
        corners, normals, uvs = corners[:, order], normals[:, order], uvs[:, order]
        tangents = tangents[:, order].copy()
        tangents[..., 3] *= -1.0  # a mirror flips the bitangent: B = -cross(N, T) w
    face_n = face_normals()
    info = PreparedObject(name, first, len(corners), shading, color.astype(np.float32),
                          texture, normal_map,
                          specular=np.clip(np.asarray(ks, np.float64), 0.0, 1.0).astype(
                              np.float32),
                          shininess=float(ns), specular_map=specular_map,
                          ambient_color=np.asarray(ka, np.float32), mirrored=mirrored)
    return PreparedPart(corners=corners, normals=normals, face_normals=face_n, uvs=uvs,
                        tangents=tangents, info=info,
                        positions=world_pos.astype(np.float32), corner_index=face_pos)


def prepare_scene(scene: Scene) -> Prepared:
    """Load every object of ``scene`` and compute the arrays both backends draw. (A scene
    with ``[render] conventions = "course"`` is prepared by
    :func:`rasterlab.course.conventions.prepare_course` instead.)

    A scene whose meshes are all files is kept in :mod:`rasterlab.cache` with what it was
    made from: preparing it again while those files are unchanged returns the same
    (read-only) arrays."""
    if scene.render.conventions == "course":
        raise ValueError("prepare_scene: a course scene is prepared by "
                         "rasterlab.course.conventions.prepare_course (docs/course.md)")
    from_files = all(not isinstance(o.mesh, Mesh) for o in scene.objects)
    if from_files:
        hit = cache.get_prepared(scene)
        if hit is not None:
            return hit
    deps: list = []
    prepared = _prepare_scene(scene, deps)
    if from_files and cache.enabled():
        cache.put_prepared(scene, tuple(deps), prepared)  # its arrays are read-only
    return prepared


def _prepare_scene(scene: Scene, deps: list) -> Prepared:
    """:func:`prepare_scene` without the cache of prepared scenes; appends to ``deps``
    (current, made_from) for each mesh and image read."""
    check_camera(scene.camera, "Scene camera")  # a camera made in code: file ones are
    w, h = scene.image.width, scene.image.height  # checked by the reader already
    view = look_at(scene.camera.eye, scene.camera.target, scene.camera.up)
    proj = projection(scene.camera, w, h)
    headlight = view_direction(scene.camera)
    lights = light_rows(scene.lights, headlight)
    parts = []
    first = 0
    meshes: dict[Path, Mesh] = {}
    loaded: list[Mesh] = []  # each mesh once, for its warnings
    images: dict[tuple[Path, str], np.ndarray] = {}

    def texture_loader(path, what: str) -> np.ndarray:
        key = (Path(path), what)
        if key not in images:
            images[key] = cache.load_image(path, what, load_texture)
            images[key].setflags(write=False)  # ours; shared by the objects that name it
            deps.append((lambda p=path, w=what: cache.load_image(p, w, load_texture),
                         images[key]))
        return images[key]

    for k, obj in enumerate(scene.objects):
        if isinstance(obj.mesh, Mesh):  # an in-memory mesh given through the Python API
            mesh = obj.mesh
            loaded.append(mesh)
        else:
            mesh = meshes.get(obj.mesh)
            if mesh is None:
                mesh = meshes[obj.mesh] = cache.load_mesh(obj.mesh)
                deps.append((lambda p=obj.mesh: cache.load_mesh(p), mesh))
                loaded.append(mesh)
        label = Path(mesh.source).name if mesh.source is not None else "mesh"
        part = prepare_object(obj, mesh, first, f"{k}:{label}", texture_loader)
        first += part.info.count
        parts.append(part)

    def cat(field: str) -> np.ndarray:
        if len(parts) == 1:  # the part's own float32 array (made for this scene)
            return getattr(parts[0], field)
        return np.concatenate([getattr(p, field) for p in parts], dtype=np.float32)

    tri_object = np.repeat(np.arange(len(parts), dtype=np.int32), [p.info.count for p in parts])
    vertex_first = np.cumsum([0] + [len(p.positions) for p in parts])
    positions = cat("positions")
    world = cat("corners")
    corner_index = np.concatenate([np.asarray(p.corner_index, np.int64) + vertex_first[k]
                                   for k, p in enumerate(parts)]).astype(np.int32)
    return Prepared(
        width=w, height=h, background=tuple(scene.image.background), view=view, proj=proj,
        view_proj=(proj @ view).astype(np.float32), lights=lights,
        eye=np.asarray(scene.camera.eye, np.float64), ambient=scene.ambient,
        interpolation=member(Interpolation, scene.render.interpolation),
        filter=member(Filter, scene.render.filter), wrap=member(Wrap, scene.render.wrap),
        cull=member(Cull, scene.render.cull),
        world=world, normals=cat("normals"), face_normals=cat("face_normals"),
        uvs=cat("uvs"), tangents=cat("tangents"),
        tri_object=tri_object, objects=tuple(p.info for p in parts),
        warnings=tuple(dict.fromkeys(w for m in loaded for w in m.warnings)),
        positions=positions, corner_index=corner_index,
        specular_model=member(Specular, scene.render.specular),
        shadow_map_size=int(scene.render.shadow_map_size),
        shadow_view_proj=shadow_view_proj(world, lights),
    )


def shadow_view_proj(world: np.ndarray, lights: np.ndarray) -> np.ndarray:
    """:func:`rasterlab.shadow.shadow_matrices` of the shadowing lights among the light
    rows (L, LIGHT_FIELDS): (N, 4, 4) float32; without one, the (0, 4, 4) result without
    fitting the scene's bounds to the corners (F, 3, 3) (250 ms for 1M triangles)."""
    directions = shadow_directions(lights)
    if len(directions) == 0:
        return np.zeros((0, 4, 4), np.float32)
    return shadow_matrices(world, directions)


def shadow_owners(rows: np.ndarray) -> np.ndarray:
    """(N,) int64 the light (row of ``rows`` (L, LIGHT_FIELDS)) of each of the N shadow
    maps, in shadow-index order."""
    idx = rows[:, LIGHT_SHADOW]
    lit = np.flatnonzero(idx >= 0)
    return lit[np.argsort(idx[lit])].astype(np.int64)


def shadow_directions(rows: np.ndarray) -> np.ndarray:
    """(N, 3) float64 the directions of travel of the shadowing lights of light rows
    (L, LIGHT_FIELDS), in their shadow-index order."""
    return rows[shadow_owners(rows)][:, LIGHT_DIRECTION]
