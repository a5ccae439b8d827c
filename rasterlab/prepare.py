"""Scene -> prepared arrays, computed once in numpy and consumed by both backends.

``prepare_scene(scene)`` loads meshes and textures, builds the matrices, and de-indexes
every object into world-space GL-style corners with their normals, texture coordinates and
tangents, all objects concatenated in scene order (so they share one z-buffer and one draw
order on both backends).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from PIL import Image as PILImage

from rasterlab import mesh as meshlib
from rasterlab import obj as objlib
from rasterlab.enums import Cull, Filter, Interpolation, Shading, Wrap, member
from rasterlab.errors import RasterlabError
from rasterlab.mesh import Mesh
from rasterlab.scene import Scene, SceneObject
from rasterlab.transform import look_at, model_matrix, normal_matrix, projection, view_direction


@dataclass(frozen=True, eq=False)
class PreparedObject:
    """One object's slice of the prepared arrays and its material.

    first, count:  its triangles are rows first .. first + count - 1
    shading:       a :class:`~rasterlab.enums.Shading` (a normal map implies Phong)
    color:         (3,) float32 in 0..1, multiplies the texture
    texture:       (h, w, 3) uint8 with row 0 at the BOTTOM (v = 0), or None
    normal_map:    (h, w, 3) uint8, row 0 at the bottom, or None
    """

    name: str
    first: int
    count: int
    shading: Shading
    color: np.ndarray
    texture: np.ndarray | None
    normal_map: np.ndarray | None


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
    light:         (3,) float64 unit direction light travels, world space
    positions, corner_index: (V, 3) float32 world vertex positions and (F, 3) int32 the
                   vertex of each corner, world == positions[corner_index] (the CPU's
                   setup does each shared vertex's work once); None when not known.
                   A copy with other ``world`` corners should replace these too or set
                   them to None (``render.draw`` checks a sample and falls back to world)
    """

    width: int
    height: int
    background: tuple[int, int, int]
    view: np.ndarray
    proj: np.ndarray
    view_proj: np.ndarray
    light: np.ndarray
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


class PreparedPart(NamedTuple):
    """One object's arrays before the scene concatenates them (F triangles, V vertices).

    corners:       (F, 3, 3) float64 world-space corner positions
    normals:       (F, 3, 3) float64 unit world-space corner normals
    face_normals:  (F, 3) float64 unit world-space triangle normals
    uvs:           (F, 3, 2) float64 texture coordinates per corner
    tangents:      (F, 3, 4) float64 unit world tangent xyz and handedness w (zeros
                   without a normal map)
    info:          its :class:`PreparedObject` (slice, shading, color, textures)
    positions:     (V, 3) float64 world-space vertex positions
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


def _corner_normals(obj: SceneObject, mesh: Mesh, model: np.ndarray) -> np.ndarray:
    if obj.normals == "file" and not mesh.has_normals:
        raise RasterlabError(
            "normals = \"file\" but the mesh has no vn indices on every face", obj.mesh
        )
    n = meshlib.corner_normals_model(mesh, obj.normals)
    return meshlib.unit_rows(n @ normal_matrix(model).T)


def prepare_object(obj: SceneObject, mesh: Mesh, first: int, name: str,
                   texture_loader=load_texture) -> PreparedPart:
    """World-space corner arrays of one object, its :class:`PreparedObject`, and its world
    vertex positions with the vertex of each corner, as a :class:`PreparedPart`.

    ``texture_loader(path, what)`` reads an image as :func:`load_texture` does; the scene
    passes one that reads each file once, so objects that share a file share its array."""
    model = model_matrix(obj)
    pos_h = np.c_[mesh.positions, np.ones(len(mesh.positions))]
    world_pos = (pos_h @ model.T)[:, :3]
    corners = world_pos[mesh.face_pos]
    normals = _corner_normals(obj, mesh, model)
    face_n = meshlib.face_normals(corners)
    uvs = meshlib.corner_uvs(mesh)
    texture_path = obj.texture
    if texture_path is None and obj.use_mtl_texture:
        texture_path = mesh.texture_path
        if texture_path is not None and not Path(texture_path).is_file():
            texture_path = None  # the OBJ reader warned about the missing map_Kd image
    texture = texture_loader(texture_path, "texture") if texture_path is not None else None
    normal_map = None
    tangents = np.zeros(corners.shape[:2] + (4,))
    if obj.normal_map is not None:
        normal_map = texture_loader(obj.normal_map, "normal map")
        keys = mesh.face_pos.astype(np.int64) * (len(mesh.uvs) + 1) + (mesh.face_uv + 1)
        model_corners = mesh.positions[mesh.face_pos]
        t = meshlib.corner_tangents(model_corners, uvs, keys, normals)
        t[..., :3] = meshlib.unit_rows(t[..., :3] @ model[:3, :3].T)
        tangents = t
    color = np.asarray(obj.color, dtype=np.float64) / 255.0
    used = mesh.face_mat[mesh.face_mat >= 0] if mesh.materials else mesh.face_mat[:0]
    if texture is None and used.size:  # untextured: the MTL's Kd (of most of its faces)
        color = color * np.asarray(mesh.materials[int(np.bincount(used).argmax())].kd)
    shading = member(Shading, obj.shading)
    if normal_map is not None:
        shading = Shading.PHONG
    info = PreparedObject(name, first, len(corners), shading, color.astype(np.float32),
                          texture, normal_map)
    return PreparedPart(corners=corners, normals=normals, face_normals=face_n, uvs=uvs,
                        tangents=tangents, info=info, positions=world_pos,
                        corner_index=mesh.face_pos)


def prepare_scene(scene: Scene) -> Prepared:
    """Load every object of ``scene`` and compute the arrays both backends draw."""
    w, h = scene.image.width, scene.image.height
    view = look_at(scene.camera.eye, scene.camera.target, scene.camera.up)
    proj = projection(scene.camera, w, h)
    light = (
        np.asarray(scene.light.direction, dtype=np.float64)
        if scene.light.direction is not None
        else view_direction(scene.camera)
    )
    light = light / np.linalg.norm(light)
    parts = []
    first = 0
    meshes: dict[Path, Mesh] = {}
    loaded: list[Mesh] = []  # each mesh once, for its warnings
    images: dict[tuple[Path, str], np.ndarray] = {}

    def texture_loader(path, what: str) -> np.ndarray:
        key = (Path(path), what)
        if key not in images:
            images[key] = load_texture(path, what)
        return images[key]

    for k, obj in enumerate(scene.objects):
        if isinstance(obj.mesh, Mesh):  # an in-memory mesh given through the Python API
            mesh = obj.mesh
            loaded.append(mesh)
        else:
            mesh = meshes.get(obj.mesh)
            if mesh is None:
                mesh = meshes[obj.mesh] = objlib.load_obj(obj.mesh)
                loaded.append(mesh)
        label = Path(mesh.source).name if mesh.source is not None else "mesh"
        part = prepare_object(obj, mesh, first, f"{k}:{label}", texture_loader)
        first += part.info.count
        parts.append(part)

    def cat(field: str) -> np.ndarray:
        return np.concatenate([getattr(p, field) for p in parts]).astype(np.float32)

    tri_object = np.repeat(np.arange(len(parts), dtype=np.int32), [p.info.count for p in parts])
    vertex_first = np.cumsum([0] + [len(p.positions) for p in parts])
    positions = cat("positions")
    corner_index = np.concatenate([np.asarray(p.corner_index, np.int64) + vertex_first[k]
                                   for k, p in enumerate(parts)]).astype(np.int32)
    return Prepared(
        width=w, height=h, background=tuple(scene.image.background), view=view, proj=proj,
        view_proj=(proj @ view).astype(np.float32), light=light,
        ambient=float(scene.light.ambient),
        interpolation=member(Interpolation, scene.render.interpolation),
        filter=member(Filter, scene.render.filter), wrap=member(Wrap, scene.render.wrap),
        cull=member(Cull, scene.render.cull),
        world=cat("corners"), normals=cat("normals"), face_normals=cat("face_normals"),
        uvs=cat("uvs"), tangents=cat("tangents"),
        tri_object=tri_object, objects=tuple(p.info for p in parts),
        warnings=tuple(dict.fromkeys(w for m in loaded for w in m.warnings)),
        positions=positions, corner_index=corner_index,
    )
