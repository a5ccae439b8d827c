"""Procedural meshes for tests, benchmarks and conformance cases (no files needed).

Each returns a :class:`~cpu_raster.obj.Mesh` exactly as ``load_obj`` would for the
equivalent OBJ file: counter-clockwise triangles seen from outside, +y up.
"""

from __future__ import annotations

import numpy as np

from .obj import Mesh


def _mesh(pos, uv, nrm, face_pos, face_uv=None, face_nrm=None) -> Mesh:
    f = np.asarray(face_pos, np.int32)
    none = np.full(f.shape, -1, np.int32)
    return Mesh(
        positions=np.asarray(pos, np.float64).reshape(-1, 3),
        uvs=np.asarray(uv, np.float64).reshape(-1, 2),
        normals=np.asarray(nrm, np.float64).reshape(-1, 3),
        face_pos=f,
        face_uv=none if face_uv is None else np.asarray(face_uv, np.int32),
        face_nrm=none if face_nrm is None else np.asarray(face_nrm, np.int32),
        face_mat=np.full(len(f), -1, np.int32),
    )


def uv_sphere(rings: int, segments: int, radius: float = 1.0) -> Mesh:
    """A UV sphere with ``2 * segments * (rings - 1)`` triangles, exact unit normals as
    ``vn``, u eastward around +y and v northward (0 at the south pole)."""
    th = np.linspace(0.0, np.pi, rings + 1)  # from the north pole
    ph = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    t, p = np.meshgrid(th, ph, indexing="ij")
    n = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], -1).reshape(-1, 3)
    uv = np.stack([p / (2 * np.pi), 1.0 - t / np.pi], -1).reshape(-1, 2)
    idx = np.arange((rings + 1) * (segments + 1)).reshape(rings + 1, segments + 1)
    a, b = idx[:-1, :-1], idx[:-1, 1:]
    c, d = idx[1:, :-1], idx[1:, 1:]
    # a-b on a ring toward the east, c-d the next ring south: (a, c, d) and (a, d, b) wind
    # counter-clockwise seen from outside
    tri = np.concatenate([np.stack([a, c, d], -1)[1:], np.stack([a, d, b], -1)[:-1]], 0)
    tri = tri.reshape(-1, 3)
    return _mesh(n * radius, uv, n, tri, tri, tri)


def sphere_with_triangles(n_triangles: int, radius: float = 1.0) -> Mesh:
    """A UV sphere with about ``n_triangles`` triangles (segments = 2 · rings)."""
    rings = max(2, int(round(np.sqrt(n_triangles / 4.0))))
    return uv_sphere(rings, 2 * rings, radius)


def grid_plane(nx: int, ny: int, size: tuple[float, float] = (2.0, 2.0),
               uv_repeat: float = 1.0) -> Mesh:
    """An (nx x ny)-cell plane in z = 0 facing +z, centered at the origin, uv 0..uv_repeat."""
    xs = np.linspace(-size[0] / 2, size[0] / 2, nx + 1)
    ys = np.linspace(-size[1] / 2, size[1] / 2, ny + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="xy")
    pos = np.stack([gx, gy, np.zeros_like(gx)], -1).reshape(-1, 3)
    uv = np.stack([(gx - xs[0]) / size[0], (gy - ys[0]) / size[1]], -1).reshape(-1, 2)
    idx = np.arange((ny + 1) * (nx + 1)).reshape(ny + 1, nx + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    tri = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)], 0).reshape(-1, 3)
    nrm = np.array([[0.0, 0.0, 1.0]])
    return _mesh(pos, uv * uv_repeat, nrm, tri, tri, np.zeros_like(tri))
