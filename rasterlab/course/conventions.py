"""The labs' own conventions (docs/contract.md §7): the prepared arrays of a course scene.

Under ``[render] conventions = "course"`` a scene is drawn the way a correct solution of
the course's labs draws it: the camera is a pinhole at the origin looking along +z,
vertices are moved into camera space by v' = R (s v) + t with the labs' rotation
R = Rx(a) Ry(b) Rz(c), and pixels are sampled at integer coordinates with v counted from
the bottom. This module does the numpy part, once per scene: camera-space vertices,
corner normals rotated by R, corner uvs, the textures (flipped, as the labs flip them),
colors and shadings. The kernels that fill, shade and draw lines are
:mod:`cpu_raster.course`; the GPU reference is :mod:`gpu_ref.course`.

The catalogue of mistakes (:mod:`rasterlab.course.catalogue`, docs/explain.md) is a bit
set: each mistake is a switch of the one stage it changes. Three of them change what is
prepared here (``PREPARE_MISTAKES``); the others are switches of the kernels (raster,
shading) or of the final image (flip, transpose).

Under "course" no MTL file is read (the labs never read one): ``mtllib`` and ``usemtl``
lines are skipped without a word, and a texture is only what ``texture`` names.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rasterlab.course.catalogue import BIT
from rasterlab.enums import Cull, Mode, Projection, Shading, member
from rasterlab.errors import RasterlabError
from rasterlab.io import obj as objlib
from rasterlab.mesh import Mesh
from rasterlab.scene import Scene


def lab_rotation(angles_deg: Iterable[float], usual: bool = False) -> np.ndarray:
    """R = Rx(a) · Ry(b) · Rz(c) (3, 3) float64 for ``angles_deg = (a, b, c)`` degrees.

    The labs' factors (docs/contract.md §7, docs/course.md), as the lab prints them, each
    with +sin above the diagonal: Rx = [[1, 0, 0], [0, cos a, sin a], [0, -sin a, cos a]],
    Ry = [[cos b, 0, sin b], [0, 1, 0], [-sin b, 0, cos b]],
    Rz = [[cos c, sin c, 0], [-sin c, cos c, 0], [0, 0, 1]]. Rx and Rz are the transposes
    of the usual counter-clockwise rotations; Ry is the usual one.
    ``usual=True`` gives the usual three instead (the mistake ``rotation-transposed``:
    Rx and Rz turn the other way, Ry is the same).
    """
    a, b, c = (math.radians(float(x)) for x in angles_deg)
    sign = -1.0 if usual else 1.0
    ca, sa, cb, sb, cc, sc = (math.cos(a), sign * math.sin(a), math.cos(b),
                              math.sin(b), math.cos(c), sign * math.sin(c))
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, sa], [0.0, -sa, ca]])
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    rz = np.array([[cc, sc, 0.0], [-sc, cc, 0.0], [0.0, 0.0, 1.0]])
    return rx @ ry @ rz


def apply_rotation(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R v for rows v (N, 3) float64, written out term by term (x' = r00 x + r01 y + r02 z,
    summed left to right) so that it is the very arithmetic of a per-vertex loop (a BLAS
    product may fuse or reorder it). -> (N, 3) float64."""
    v = np.asarray(v, np.float64)
    out = np.empty_like(v)
    for i in range(3):
        out[:, i] = r[i, 0] * v[:, 0] + r[i, 1] * v[:, 1] + r[i, 2] * v[:, 2]
    return out


@dataclass(frozen=True, eq=False)
class CourseInputs:
    """What a course scene reads from disk, once: each object's mesh and its texture
    (h, w, 3) uint8 already flipped as the labs flip it (row 0 = the image's bottom row,
    so that tex[int(h v), int(w u)] is the lecture's T(w u, h v)), or None."""

    scene: Scene
    meshes: tuple[Mesh, ...]
    textures: tuple[np.ndarray | None, ...]


@dataclass(frozen=True, eq=False)
class CoursePrepared:
    """Everything the course kernels need. P vertices, F triangles, O objects, in all.

    width, height, background: the image ((3,) uint8 background)
    fx, fy, cx, cy:  the labs' ax, ay, u0, v0 in pixels; v counted from the bottom
    perspective:     True: u = fx x / z + cx; False ("scale"): u = fx x + cx
    near:            (perspective) triangles with a corner at z <= near are skipped
    mode:            int, a :class:`~rasterlab.enums.Mode`
    cull:            True for [render] cull = "back"
    light:           (3,) float64 the labs' l in camera space, as given (not normalised)
    vertices:        (P, 3) float64 camera-space v' = R (s v) + t, objects concatenated
    faces:           (F, 3) int64 rows of ``vertices`` per corner
    uvs:             (F, 3, 2) float64 corner texture coordinates ((0, 0) where none)
    normals:         (F, 3, 3) float64 corner normals in camera space, NOT normalised:
                     R vn as written, or the sum of the unit normals of the faces around
                     the vertex (the lecture's average before its division)
    tri_object:      (F,) int64 the object of each triangle
    vertex_object:   (P,) int64 the object of each vertex
    shading:         (O,) int64 each a :class:`~rasterlab.enums.Shading`
    color:           (O, 3) float64 0..255
    texels:          (N, 3) uint8 every texture's (flipped) rows, concatenated
    tex_rows:        (O, 3) int64 (offset into texels, w, h); w = 0: untextured
    """

    width: int
    height: int
    background: np.ndarray
    fx: float
    fy: float
    cx: float
    cy: float
    perspective: bool
    near: float
    mode: int
    cull: bool
    light: np.ndarray
    vertices: np.ndarray
    faces: np.ndarray
    uvs: np.ndarray
    normals: np.ndarray
    tri_object: np.ndarray
    vertex_object: np.ndarray
    shading: np.ndarray
    color: np.ndarray
    texels: np.ndarray
    tex_rows: np.ndarray


def load_course_inputs(scene: Scene) -> CourseInputs:
    """Read every object's mesh and texture once (a missing file is a RasterlabError that
    names it). Objects that name one file share its Mesh and its texture array."""
    # the one texture reader of the project
    from rasterlab.prepare import load_texture, memory_texture

    if scene.render.conventions != "course":
        raise ValueError("load_course_inputs: the scene's conventions are not 'course'")
    meshes: dict[Path, Mesh] = {}
    images: dict[Path, np.ndarray] = {}
    out_meshes, out_tex = [], []
    for obj in scene.objects:
        if isinstance(obj.mesh, Mesh):
            mesh = obj.mesh
        else:
            if obj.mesh not in meshes:
                meshes[obj.mesh] = objlib.load_obj(obj.mesh, materials=False)
            mesh = meshes[obj.mesh]
        path = obj.texture  # never an MTL's map_Kd: the labs read no MTL
        tex = None
        if path is not None:
            if Path(path) not in images:
                images[Path(path)] = load_texture(path, "texture")
            tex = images[Path(path)]
        elif obj.texture is None and obj.use_mtl_texture:
            tex = memory_texture(mesh)  # a mesh made in memory with its own image
        out_meshes.append(mesh)
        out_tex.append(tex)
    return CourseInputs(scene, tuple(out_meshes), tuple(out_tex))


def _shift(index: np.ndarray, count: int, one_based: bool) -> np.ndarray:
    """OBJ indices (already 0-based) as used: +1 under ``one-based-indices`` (the file's
    1-based numbers used without the -1; the last one, past the end, wraps to the first
    element: docs/explain.md)."""
    index = np.asarray(index, np.int64)
    if not one_based or count == 0:
        return index
    return (index + 1) % count


def _face_normal_sums(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Per vertex: the sum of the unit normals (v1 - v2) x (v1 - v0) of the faces that use
    it (zero-area faces add nothing). (P, 3) float64."""
    v0, v1, v2 = (vertices[faces[:, k]] for k in range(3))
    n = np.cross(v1 - v2, v1 - v0)
    length = np.sqrt((n * n).sum(axis=1))
    unit = np.divide(n, length[:, None], out=np.zeros_like(n), where=length[:, None] > 0)
    acc = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(acc, faces[:, k], unit)
    return acc


def prepare_course(source: Scene | CourseInputs, mistakes: int = 0) -> CoursePrepared:
    """The arrays of a course scene (see :class:`CoursePrepared`), with the prepare-stage
    mistakes of the bit set ``mistakes`` (``rotation-transposed``, ``one-based-indices``,
    ``vertex-index-for-uv``) applied; other bits are ignored here."""
    inputs = source if isinstance(source, CourseInputs) else load_course_inputs(source)
    scene = inputs.scene
    usual = bool(mistakes & BIT["rotation-transposed"])
    one_based = bool(mistakes & BIT["one-based-indices"])
    uv_by_vertex = bool(mistakes & BIT["vertex-index-for-uv"])

    verts, faces, uvs, normals, tri_obj, vert_obj = [], [], [], [], [], []
    tex_rows = np.zeros((len(scene.objects), 3), np.int64)
    chunks: list[np.ndarray] = []
    placed: dict[int, tuple[int, int, int]] = {}
    offset = base = 0
    for k, (obj, mesh, tex) in enumerate(zip(scene.objects, inputs.meshes, inputs.textures,
                                             strict=True)):
        r = lab_rotation(obj.rotate, usual=usual)
        scaled = np.asarray(mesh.positions, np.float64) * np.asarray(obj.scale, np.float64)
        v = apply_rotation(r, scaled) + np.asarray(obj.translate, np.float64)
        nv = len(v)
        f = _shift(mesh.face_pos, nv, one_based)
        if mesh.normals.shape[0] and obj.normals != "average" and mesh.has_normals:
            n = apply_rotation(r, mesh.normals)[_shift(mesh.face_nrm, len(mesh.normals),
                                                       one_based)]
        elif obj.normals == "file":
            raise RasterlabError('normals = "file" but the mesh has no vn indices on every '
                                 "face", obj.mesh if not isinstance(obj.mesh, Mesh) else None)
        else:
            n = _face_normal_sums(v, f)[f]
        nt = len(mesh.uvs)
        if nt == 0:
            uv = np.zeros(f.shape + (2,))
        else:
            if uv_by_vertex:
                idx = _shift(mesh.face_pos, nv, one_based) % nt
                uv = np.asarray(mesh.uvs, np.float64)[idx]
            else:
                idx = _shift(np.maximum(mesh.face_uv, 0), nt, one_based)
                uv = np.asarray(mesh.uvs, np.float64)[idx]
                uv[np.asarray(mesh.face_uv) < 0] = 0.0
        verts.append(v)
        faces.append(f + base)
        uvs.append(uv)
        normals.append(n)
        tri_obj.append(np.full(len(f), k, np.int64))
        vert_obj.append(np.full(nv, k, np.int64))
        base += nv
        if tex is not None:
            if id(tex) not in placed:
                h, w = tex.shape[:2]
                placed[id(tex)] = (offset, w, h)
                chunks.append(tex.reshape(-1, 3))
                offset += w * h
            tex_rows[k] = placed[id(tex)]

    cam = scene.camera
    if cam.skew != 0.0:
        raise RasterlabError("the labs' camera (course conventions) has no skew; the camera "
                             f"has skew {cam.skew:g} (Camera.from_opencv with K[0, 1] != 0)")
    direction = scene.lights[0].direction  # the labs' one light (docs/contract.md §7)
    light = direction if direction is not None else (0.0, 0.0, 1.0)
    return CoursePrepared(
        width=scene.image.width, height=scene.image.height,
        background=np.asarray(scene.image.background, np.uint8),
        fx=float(cam.fx), fy=float(cam.fy), cx=float(cam.cx), cy=float(cam.cy),
        perspective=member(Projection, cam.projection) == Projection.PERSPECTIVE,
        near=float(cam.near),
        mode=int(member(Mode, scene.render.mode)),
        cull=member(Cull, scene.render.cull) == Cull.BACK,
        light=np.asarray(light, np.float64),
        vertices=np.ascontiguousarray(np.concatenate(verts)),
        faces=np.ascontiguousarray(np.concatenate(faces)),
        uvs=np.ascontiguousarray(np.concatenate(uvs)),
        normals=np.ascontiguousarray(np.concatenate(normals)),
        tri_object=np.concatenate(tri_obj), vertex_object=np.concatenate(vert_obj),
        shading=np.array([int(member(Shading, o.shading)) for o in scene.objects], np.int64),
        color=np.array([o.color for o in scene.objects], np.float64),
        texels=np.ascontiguousarray(np.concatenate(chunks)) if chunks
        else np.zeros((1, 3), np.uint8),
        tex_rows=tex_rows,
    )


def project(prep: CoursePrepared) -> tuple[np.ndarray, np.ndarray]:
    """Screen positions of every vertex: u = fx x / z + cx, v = fy y / z + cy (perspective)
    or u = fx x + cx, v = fy y + cy ("scale"), v counted from the bottom. Each is the
    scalar formula evaluated left to right, elementwise. -> u, v (P,) float64 (inf or nan
    where z = 0 under perspective: such vertices are behind ``near`` and skipped)."""
    x, y, z = prep.vertices[:, 0], prep.vertices[:, 1], prep.vertices[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        if prep.perspective:
            return prep.fx * x / z + prep.cx, prep.fy * y / z + prep.cy
    return prep.fx * x + prep.cx, prep.fy * y + prep.cy


def face_normals(prep: CoursePrepared) -> np.ndarray:
    """The labs' face normals n = (v1 - v2) x (v1 - v0) in camera space, (F, 3) float64,
    not normalised (culling and flat shading take cos(n, l))."""
    v = prep.vertices
    v0, v1, v2 = (v[prep.faces[:, k]] for k in range(3))
    a, b = v1 - v2, v1 - v0
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def drawn_faces(prep: CoursePrepared, mistakes: int = 0) -> np.ndarray:
    """Which triangles are filled, (F,) bool: every corner in front of ``near`` (perspective
    only) and, with culling, cos(n, l) < 0 for l = [0, 0, 1], i.e. n_z < 0 (the mistakes
    ``cull-inverted``: n_z > 0; ``no-culling``: every triangle)."""
    z = prep.vertices[prep.faces, 2]
    keep = np.ones(len(prep.faces), bool)
    if prep.perspective:
        keep &= np.all(z > prep.near, axis=1)
    if prep.cull and not mistakes & BIT["no-culling"]:
        nz = face_normals(prep)[:, 2]
        keep &= (nz > 0.0) if mistakes & BIT["cull-inverted"] else (nz < 0.0)
    return keep
