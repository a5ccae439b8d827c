"""The triangulated mesh (:class:`Mesh`, what the OBJ reader and rasterlab.shapes make) and
its preparation shared by both backends: normals, tangents, de-indexing to GL corners.

Everything here runs once per render in numpy; both backends consume the results, so the
only thing that differs between them is rasterization and per-fragment arithmetic.
Corner arrays are "GL style": one entry per triangle corner, shape (F, 3, ...).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rasterlab.arrays import mesh_fields, trimesh_fields
from rasterlab.io.mtl import Material
from rasterlab.threads import thread_count


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangulated OBJ mesh.

    positions:   (P, 3) float64, the ``v`` lines (a w component or vertex colors dropped)
    uvs:         (T, 2) float64, the ``vt`` lines (u, v; a third value dropped, a missing v is 0)
    normals:     (N, 3) float64, the ``vn`` lines as written (not normalised)
    face_pos:    (F, 3) int32, 0-based indices into positions
    face_uv:     (F, 3) int32, 0-based indices into uvs, -1 where the face gave none
    face_nrm:    (F, 3) int32, 0-based indices into normals, -1 where the face gave none
    face_mat:    (F,)   int32, index into materials, -1 where no ``usemtl`` applied
    materials:   the materials named by ``usemtl``, in first-use order
    source:      the file it came from
    warnings:    human-readable warnings met while reading (missing MTL, ignored elements)
    texture_image: (h, w, 3) uint8, row 0 at the TOP, an image in memory used as the
                 texture where an OBJ's is its MTL's map_Kd (:meth:`from_arrays`,
                 :meth:`from_trimesh`); None for a mesh read from a file

    A mesh made in memory: :meth:`from_arrays` or :meth:`from_trimesh` (checked arrays).
    """

    positions: np.ndarray
    uvs: np.ndarray
    normals: np.ndarray
    face_pos: np.ndarray
    face_uv: np.ndarray
    face_nrm: np.ndarray
    face_mat: np.ndarray
    materials: tuple[Material, ...] = ()
    source: Path | None = None
    warnings: tuple[str, ...] = field(default_factory=tuple)
    texture_image: np.ndarray | None = None

    @classmethod
    def from_arrays(cls, positions: Any, faces: Any, uvs: Any = None, normals: Any = None,
                    *, texture: Any = None) -> Mesh:
        """A mesh from arrays: ``positions`` (n, 3) float, ``faces`` (m, 3) int (0-based
        indices into positions, counter-clockwise front), optional per-vertex ``uvs``
        (n, 2) and ``normals`` (n, 3), and an optional ``texture`` image (h, w, 3) uint8
        (row 0 at the top) or PIL image, drawn with the uvs. A bad array raises
        RasterlabError naming it (:func:`rasterlab.arrays.mesh_fields`)."""
        return cls(**mesh_fields(positions, faces, uvs, normals, texture))

    @classmethod
    def from_trimesh(cls, tm: Any, smooth: bool = True) -> Mesh:
        """A mesh from a ``trimesh.Trimesh``, as pyrender's ``from_trimesh(tm, smooth=)``:
        its uvs and texture image when it has them, its vertex normals (``smooth=True``:
        the file's normals where it gave them) or each face's own normal
        (``smooth=False``: flat sides; :func:`rasterlab.arrays.trimesh_fields`; trimesh
        itself is optional)."""
        return cls(**trimesh_fields(tm, smooth))

    @property
    def has_uvs(self) -> bool:
        """True when every face has texture indices."""
        return self.face_uv.size > 0 and bool(np.all(self.face_uv >= 0))

    @property
    def has_normals(self) -> bool:
        """True when every face has normal indices."""
        return self.face_nrm.size > 0 and bool(np.all(self.face_nrm >= 0))

    @property
    def texture_path(self) -> Path | None:
        """The ``map_Kd`` of the first material that has one (the object's texture), else None."""
        for m in self.materials:
            if m.map_kd is not None:
                return m.map_kd
        return None


def unit_rows(v: np.ndarray) -> np.ndarray:
    """Rows of v (..., 3) divided by their length; zero rows stay zero. float64.

    The length is np.linalg.norm's, the square root of (x² + y²) + z², computed on the x,
    y, z columns (half the time of norm's (..., 3) temporaries; the same bits)."""
    v = np.asarray(v, dtype=np.float64)
    if v.ndim == 0 or v.shape[-1] != 3:
        n = np.linalg.norm(v, axis=-1, keepdims=True)
        return np.divide(v, n, out=np.zeros_like(v), where=n > 0)
    flat = v.reshape(-1, 3)
    x, y, z = flat[:, 0], flat[:, 1], flat[:, 2]
    length = np.sqrt((x * x + y * y) + z * z)
    out = np.zeros(flat.shape)
    ok = length > 0
    for k in range(3):
        np.divide(flat[:, k], length, out=out[:, k], where=ok)
    return out.reshape(v.shape)


def face_normals(corners: np.ndarray) -> np.ndarray:
    """Unit normals of triangles from their corners: normalize((p1 - p0) x (p2 - p0)).

    corners: (F, 3, 3) float -> (F, 3) float64; zero-area triangles get (0, 0, 0).
    """
    c = np.asarray(corners, dtype=np.float64)
    return unit_rows(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]))


#: Triangles per block in :func:`face_normals_indexed`: the temporaries of a block stay in
#: the caches, and their memory is reused from one block to the next instead of being
#: allocated for the whole mesh.
BLOCK = 1 << 14


def _face_normals_columns(px: np.ndarray, py: np.ndarray, pz: np.ndarray,
                          faces: np.ndarray) -> np.ndarray:
    """:func:`face_normals` of the triangles ``faces`` (n, 3) int of the points whose x, y,
    z are px, py, pz (P,) float64 -> (n, 3) float64, computed on (n,) columns: the same
    operations on the same values as ``face_normals`` (np.cross: a1 b2 - a2 b1,
    a2 b0 - a0 b2, a0 b1 - a1 b0; np.linalg.norm: the square root of (x² + y²) + z²;
    a zero length gives zeros), so the same bits, without its strided (n, 3) temporaries."""
    i0, i1, i2 = faces[:, 0], faces[:, 1], faces[:, 2]
    x0, y0, z0 = np.take(px, i0), np.take(py, i0), np.take(pz, i0)
    ax, ay, az = np.take(px, i1) - x0, np.take(py, i1) - y0, np.take(pz, i1) - z0
    bx, by, bz = np.take(px, i2) - x0, np.take(py, i2) - y0, np.take(pz, i2) - z0
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    length = np.sqrt((cx * cx + cy * cy) + cz * cz)
    out = np.zeros((len(faces), 3))
    ok = length > 0
    for k, c in enumerate((cx, cy, cz)):
        np.divide(c, length, out=out[:, k], where=ok)
    return out


def face_normals_indexed(points: np.ndarray, faces: np.ndarray,
                         dtype: type = np.float64, threads: int | None = None) -> np.ndarray:
    """``face_normals(points[faces])`` as ``dtype``, computed by blocks of BLOCK triangles:
    the same arithmetic on the same values, row by row, so the same bits, without the
    (F, 3, 3) corners. points (P, 3) float, faces (F, 3) int -> (F, 3).

    The blocks are shared among ``threads`` threads (default
    :func:`rasterlab.threads.thread_count`; numpy lets go of the GIL in its loops): each
    block's rows are its own, so any number of threads gives the same bits."""
    points = np.asarray(points, np.float64)
    px, py, pz = (np.ascontiguousarray(points[:, k]) for k in range(3))
    out = np.empty((len(faces), 3), dtype)

    def block(s: int) -> None:
        out[s:s + BLOCK] = _face_normals_columns(px, py, pz, faces[s:s + BLOCK])

    starts = range(0, len(faces), BLOCK)
    nthreads = min(threads or thread_count(), len(starts))
    if nthreads > 1:
        with ThreadPoolExecutor(nthreads) as pool:
            list(pool.map(block, starts))
    else:
        for s in starts:
            block(s)
    return out


#: Rows per call in :func:`rows_product`: rows · K · N stays under OpenBLAS's threshold for
#: running a product on its threads (65536 · 4 multiply-adds), so that each product runs
#: on the calling thread. Under load its threads could take 130-200 ms instead of 4 ms
#: for the 500k world positions: they spin against other processes for the two cores.
PRODUCT_ROWS = 1 << 13


def rows_product(a: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``a @ m`` for many rows a (M, K) float64 and a small m (K, N) float64 (K, N <= 4),
    by blocks of PRODUCT_ROWS rows -> (M, N) float64. Each row of the result is the same
    dot products of that row and m's columns as in one product (the blocks split only the
    rows, never the sums), so the same bits. No block has a single row: numpy multiplies
    a (1, K) matrix by gemv instead of gemm, whose sums can round otherwise."""
    a = np.asarray(a, np.float64)
    if len(a) <= PRODUCT_ROWS:
        return a @ m
    stops = list(range(PRODUCT_ROWS, len(a), PRODUCT_ROWS)) + [len(a)]
    if stops[-1] - stops[-2] == 1:
        del stops[-2]  # the last row goes with the block before it
    out = np.empty((len(a), m.shape[1]), np.result_type(a, m))
    start = 0
    for stop in stops:
        np.matmul(a[start:stop], m, out=out[start:stop])
        start = stop
    return out


def gather_rows(table: np.ndarray, index: np.ndarray, dtype: type = np.float32) -> np.ndarray:
    """``table[index].astype(dtype)`` (the cast of each element commutes with the gather),
    without the full-size table[index] in the table's dtype; by ``np.take``, a few times
    faster than fancy indexing for rows. table (K, C), index (...) int -> (..., C)."""
    return np.take(np.ascontiguousarray(table, dtype), index, axis=0)


def averaged_normals(positions: np.ndarray, face_pos: np.ndarray) -> np.ndarray:
    """Per-position normals: the unit sum of the unit normals of every triangle that uses
    the position (docs/contract.md §4). positions (P, 3), face_pos (F, 3) int -> (P, 3) float64.

    The sums are made as ``np.add.at`` adds (corner 0 of every face in face order, then
    corner 1, then corner 2), by ``np.bincount`` per column."""
    fn = face_normals_indexed(positions, face_pos)
    index = face_pos.T.reshape(-1)
    out = np.empty((len(positions), 3))
    for c in range(3):
        out[:, c] = np.bincount(index, weights=np.tile(fn[:, c], 3), minlength=len(positions))
    return unit_rows(out)


def _scatter_add(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """out[index[i]] += values[i] in the order of i, as ``np.add.at`` adds (so the same
    float64 sums), by ``np.bincount`` per column. index (M,) int, values (M, C) -> (n, C)."""
    out = np.empty((n, values.shape[1]))
    for c in range(values.shape[1]):
        out[:, c] = np.bincount(index, weights=values[:, c], minlength=n)
    return out


def corner_tangents(
    corners: np.ndarray, uvs: np.ndarray, keys: np.ndarray, corner_normals: np.ndarray
) -> np.ndarray:
    """Per-corner tangents from the UV layout, averaged like normals over corners that share
    a key (a (position, uv) index pair, so UV seams keep their own tangents).

    corners (F, 3, 3), uvs (F, 3, 2), keys (F, 3) int64, corner_normals (F, 3, 3) unit.
    Returns (F, 3, 4) float64: xyz the unit tangent (direction of increasing u), w the
    handedness +1 or -1 (B = cross(N, T) · w points along increasing v).
    """
    p = np.asarray(corners, dtype=np.float64)
    t = np.asarray(uvs, dtype=np.float64)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    r = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(r) > 1e-20
    inv = np.where(ok, 1.0 / np.where(ok, r, 1.0), 0.0)[:, None]
    tan = unit_rows((e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv)
    bit = unit_rows((e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv)
    fn = face_normals(p)
    hand = np.where(np.einsum("ij,ij->i", np.cross(fn, tan), bit) < 0.0, -1.0, 1.0)
    uniq, inverse = np.unique(keys.reshape(-1), return_inverse=True)
    inverse = inverse.reshape(-1)
    acc_t = _scatter_add(inverse, np.repeat(tan, 3, axis=0), len(uniq))
    acc_h = np.bincount(inverse, weights=np.repeat(hand, 3), minlength=len(uniq))
    out = np.empty(keys.shape + (4,))
    out[..., :3] = unit_rows(acc_t)[inverse].reshape(keys.shape + (3,))
    out[..., 3] = np.where(acc_h[inverse] < 0.0, -1.0, 1.0).reshape(keys.shape)
    # A corner whose averaged tangent vanished (no usable UVs): any vector orthogonal to n.
    bad = ~np.any(out[..., :3] != 0.0, axis=-1)
    if np.any(bad):
        n = corner_normals[bad]
        helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        out[bad, :3] = unit_rows(np.cross(helper, n))
    return out


def corner_normals_model(mesh: Mesh, mode: str) -> np.ndarray:
    """Model-space unit normals per corner, (F, 3, 3) float64.

    mode "file": the ``vn`` of each corner (normalised); "average": averaged normals;
    "auto": "file" when every face has normal indices, else "average".
    """
    normals, index = vertex_normals_model(mesh, mode)
    return normals[index]


def vertex_normals_model(mesh: Mesh, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """The normals of :func:`corner_normals_model` before they are spread to the corners:
    (K, 3) float64 unit normals and the (F, 3) int index of each corner's normal (the
    ``vn`` and ``face_nrm``, or the averaged normals and ``face_pos``)."""
    if mode == "auto":
        mode = "file" if mesh.has_normals else "average"
    if mode == "file":
        return unit_rows(mesh.normals), mesh.face_nrm
    return averaged_normals(mesh.positions, mesh.face_pos), mesh.face_pos


def corner_uvs(mesh: Mesh, dtype: type = np.float64) -> np.ndarray:
    """(F, 3, 2) texture coordinates per corner as ``dtype``; (0, 0) where a face has none."""
    if mesh.uvs.shape[0] == 0:
        return np.zeros(mesh.face_pos.shape + (2,), dtype)
    missing = mesh.face_uv < 0
    if missing.any():
        uv = gather_rows(mesh.uvs, np.maximum(mesh.face_uv, 0), dtype)
        uv[missing] = 0.0
        return uv
    return gather_rows(mesh.uvs, mesh.face_uv, dtype)
