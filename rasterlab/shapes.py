"""Procedural meshes for tests, benchmarks and conformance cases (no files needed).

Each returns a :class:`~rasterlab.mesh.Mesh` exactly as ``load_obj`` would for the
equivalent OBJ file: counter-clockwise triangles seen from outside, +y up.
"""

from __future__ import annotations

import numpy as np

from rasterlab.mesh import Mesh


def indexed_mesh(pos, uv, nrm, face_pos, face_uv=None, face_nrm=None) -> Mesh:
    """A Mesh of positions, uvs and normals with the OBJ's own index triples per face
    corner (``face_uv`` / ``face_nrm`` None: no uv / normal), no material."""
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
    # counter-clockwise seen from outside. At the north pole a and b are the same point, so
    # (a, d, b) is degenerate there; at the south pole c and d are, and (a, c, d) is: each
    # is left out on its pole's band (the caps stay closed)
    tri = np.concatenate([np.stack([a, c, d], -1)[:-1], np.stack([a, d, b], -1)[1:]], 0)
    tri = tri.reshape(-1, 3)
    return indexed_mesh(n * radius, uv, n, tri, tri, tri)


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
    return indexed_mesh(pos, uv * uv_repeat, nrm, tri, tri, np.zeros_like(tri))


def box(size: float = 1.0) -> Mesh:
    """An axis-aligned cube of edge ``size`` centered at the origin: 12 triangles, one
    ``vn`` per face (flat-looking under any shading), uv 0..1 on every face."""
    h = size / 2.0
    faces = [  # (normal, u axis, v axis)
        ((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
        ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
    ]
    pos, uv, tri, nrm_idx = [], [], [], []
    for k, (n, u, v) in enumerate(faces):
        n, u, v = (np.asarray(a, np.float64) for a in (n, u, v))
        base = len(pos)
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append(h * (n + su * u + sv * v))
            uv.append(((su + 1) / 2, (sv + 1) / 2))
        tri += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        nrm_idx += [(k, k, k)] * 2
    return indexed_mesh(pos, uv, [f[0] for f in faces], tri, tri, nrm_idx)


def lattice_tiling(width: int, height: int, cell: int = 8, seed: int = 0):
    """A mesh tiling the rectangle [0, width] x [0, height] exactly, for coverage tests.

    A grid of cells of ``cell`` pixels whose inner vertices are jittered by whole
    half-pixels, at most 1.5 px and at most cell / 2 - 1 half-pixels (so pixel centers
    fall exactly on many edges and vertices: ties), each quad split along a random
    diagonal. Positions are in PIXELS with y down
    (x = column, y = row, z = 0); map them with :func:`pixel_plane_mesh`.
    Returns (positions (P, 2) float64, triangles (F, 3) int32, color classes (F,) int32)
    where two triangles of one class never share a vertex.
    """
    rng = np.random.default_rng(seed)
    nx, ny = width // cell, height // cell
    gx = np.linspace(0, width, nx + 1)
    gy = np.linspace(0, height, ny + 1)
    px, py = np.meshgrid(gx, gy, indexing="xy")
    # up to 1.5 px, and less for small cells so that no quad folds over
    steps = min(3, cell // 2 - 1)
    jitter = rng.integers(-steps, steps + 1, size=(2,) + px.shape) * 0.5
    jitter[0][:, [0, -1]] = 0.0  # keep the border on the border
    jitter[1][[0, -1], :] = 0.0
    pos = np.stack([px + jitter[0], py + jitter[1]], -1).reshape(-1, 2)
    idx = np.arange((ny + 1) * (nx + 1)).reshape(ny + 1, nx + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    diag = rng.integers(0, 2, size=a.shape).astype(bool)
    t1 = np.where(diag[..., None], np.stack([a, b, d], -1), np.stack([a, b, c], -1))
    t2 = np.where(diag[..., None], np.stack([a, d, c], -1), np.stack([b, d, c], -1))
    cy, cx = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    klass = (cy % 3) * 3 + (cx % 3)
    tris = np.concatenate([t1.reshape(-1, 3), t2.reshape(-1, 3)])
    classes = np.concatenate([klass.reshape(-1) * 2, klass.reshape(-1) * 2 + 1])
    return pos, tris.astype(np.int32), classes.astype(np.int32)


def pixel_plane_mesh(pixels: np.ndarray, tris: np.ndarray, width: int, height: int) -> Mesh:
    """Triangles given in pixel coordinates (x = column, y = row from the top) as a mesh in
    the plane z = 0 for :func:`pixel_camera`, wound counter-clockwise on screen... as given:
    the winding is whatever ``tris`` says (use cull "none" for mixed windings)."""
    pos = np.c_[pixels[:, 0], -pixels[:, 1], np.zeros(len(pixels))]
    return indexed_mesh(pos, np.zeros((0, 2)), np.zeros((0, 3)), tris)


def write_obj(path, mesh: Mesh, fmt: str = "%.9g", *, header: str | None = None,
              mtl: tuple[str, str] | None = None) -> None:
    """Write ``mesh`` as an OBJ file: its ``v``, ``vt``, ``vn`` lines (numbers in ``fmt``)
    and one ``f`` line per triangle in the form its indices allow (``v``, ``v/vt``,
    ``v//vn`` or ``v/vt/vn``; 1-based). ``header``: the comment lines on top (each line
    of it after ``# ``; default a line naming this function); ``mtl`` = (mtllib file,
    usemtl name): one material for every face (``mtllib`` after the header, ``usemtl``
    before the faces). ``load_obj`` reads back the same indices and, with
    ``fmt="%r"``-exact numbers, the same positions."""
    if header is None:
        header = "written by rasterlab.shapes.write_obj"
    parts = [f"# {line}\n" for line in header.splitlines()]
    if mtl is not None:
        parts.append(f"mtllib {mtl[0]}\n")
    for kw, arr in (("v", mesh.positions), ("vt", mesh.uvs), ("vn", mesh.normals)):
        if len(arr):
            line = kw + (" " + fmt) * arr.shape[1] + "\n"
            parts.append((line * len(arr)) % tuple(np.asarray(arr, np.float64).ravel().tolist()))
    if mtl is not None:
        parts.append(f"usemtl {mtl[1]}\n")
    has_t = mesh.face_uv.size > 0 and bool(np.all(mesh.face_uv >= 0))
    has_n = mesh.face_nrm.size > 0 and bool(np.all(mesh.face_nrm >= 0))
    cols = [mesh.face_pos + 1]
    corner = "%d"
    if has_t and has_n:
        cols += [mesh.face_uv + 1, mesh.face_nrm + 1]
        corner = "%d/%d/%d"
    elif has_t:
        cols.append(mesh.face_uv + 1)
        corner = "%d/%d"
    elif has_n:
        cols.append(mesh.face_nrm + 1)
        corner = "%d//%d"
    idx = np.stack(cols, axis=-1).reshape(len(mesh.face_pos), -1)  # (F, 3 * len(cols))
    line = "f " + " ".join([corner] * 3) + "\n"
    parts.append((line * len(idx)) % tuple(idx.ravel().tolist()))
    with open(path, "w", encoding="ascii", newline="\n") as f:
        f.writelines(parts)
