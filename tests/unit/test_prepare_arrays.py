"""The prepared arrays are computed without the float64 (F, 3, ...) corner arrays (float32
gathers, face normals by blocks): they must be, bit for bit, the float32 of the float64
formulas written out plainly here (the code before that change)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from rasterlab import mesh as meshlib
from rasterlab import shapes
from rasterlab.mesh import Mesh
from rasterlab.prepare import prepare_scene
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject
from rasterlab.transform import model_matrix, normal_matrix


def _plain_face_normals(corners):
    c = np.asarray(corners, np.float64)
    return meshlib.unit_rows(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]))


def _plain_averaged_normals(positions, face_pos):
    fn = _plain_face_normals(positions[face_pos])
    acc = np.zeros((len(positions), 3))
    np.add.at(acc, face_pos.T.reshape(-1), np.tile(fn, (3, 1)))
    return meshlib.unit_rows(acc)


def _random_mesh(seed: int, nv: int, nf: int, degenerate: bool = True) -> Mesh:
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(nv, 3)) * rng.choice([1e-3, 1.0, 1e3], size=(nv, 1))
    faces = rng.integers(0, nv, size=(nf, 3)).astype(np.int32)
    if degenerate and nf > 4:
        faces[:3, 1] = faces[:3, 0]  # zero-area triangles: zero normals
        pos[faces[3, 1]] = pos[faces[3, 0]]
    uvs = rng.random((nv, 2))
    face_uv = faces.copy()
    face_uv[::7, 1] = -1  # some corners without a texture coordinate
    nrm = rng.normal(size=(nv, 3))
    return Mesh(pos, uvs, nrm, faces, face_uv, faces.copy(), np.full(nf, -1, np.int32))


@pytest.mark.parametrize("nf", [1, 2, meshlib.BLOCK - 1, meshlib.BLOCK, meshlib.BLOCK + 1,
                                3 * meshlib.BLOCK + 5])
def test_block_face_normals_equal_the_plain_formula(nf: int):
    m = _random_mesh(nf, max(3, nf // 2), nf)
    want = _plain_face_normals(m.positions[m.face_pos])
    got = meshlib.face_normals_indexed(m.positions, m.face_pos)
    assert got.tobytes() == want.tobytes()
    got32 = meshlib.face_normals_indexed(m.positions, m.face_pos, np.float32)
    assert got32.tobytes() == want.astype(np.float32).tobytes()
    for threads in (1, 2, 3, 7):  # the blocks shared among threads: the same bits
        got = meshlib.face_normals_indexed(m.positions, m.face_pos, np.float32, threads)
        assert got.tobytes() == got32.tobytes()


def test_gather_rows_is_the_cast_of_the_gather():
    m = _random_mesh(3, 1000, 5000)
    for table, index in ((m.positions, m.face_pos), (m.uvs, np.maximum(m.face_uv, 0)),
                         (m.normals[::2], m.face_nrm // 2)):
        want = table[index].astype(np.float32)
        assert meshlib.gather_rows(table, index).tobytes() == want.tobytes()


@pytest.mark.parametrize("seed", [0, 1])
def test_averaged_normals_sum_as_add_at(seed: int):
    m = _random_mesh(seed, 700, 3000)
    want = _plain_averaged_normals(m.positions, m.face_pos)
    assert meshlib.averaged_normals(m.positions, m.face_pos).tobytes() == want.tobytes()


def test_corner_uvs_dtypes():
    m = _random_mesh(5, 300, 900)
    want = m.uvs[np.maximum(m.face_uv, 0)]
    want[m.face_uv < 0] = 0.0
    assert meshlib.corner_uvs(m).tobytes() == want.tobytes()
    assert meshlib.corner_uvs(m, np.float32).tobytes() == want.astype(np.float32).tobytes()
    full = replace(m, face_uv=np.abs(m.face_uv))
    assert meshlib.corner_uvs(full, np.float32).tobytes() == (
        full.uvs[full.face_uv].astype(np.float32).tobytes())


def _plain_object_arrays(obj: SceneObject, mesh: Mesh):
    """world corners, corner normals, face normals, uvs of one object, float64, the plain
    way (mirrored objects' corners in the order 0, 2, 1)."""
    model = model_matrix(obj)
    world_pos = (np.c_[mesh.positions, np.ones(len(mesh.positions))] @ model.T)[:, :3]
    corners = world_pos[mesh.face_pos]
    n, index = meshlib.vertex_normals_model(mesh, obj.normals)
    normals = meshlib.unit_rows(n @ normal_matrix(model).T)[index]
    uvs = mesh.uvs[np.maximum(mesh.face_uv, 0)]
    uvs[mesh.face_uv < 0] = 0.0
    if np.linalg.det(model[:3, :3]) < 0.0:
        order = [0, 2, 1]
        corners, normals, uvs = corners[:, order], normals[:, order], uvs[:, order]
    return world_pos, corners, normals, _plain_face_normals(corners), uvs


@pytest.mark.parametrize("rows", [0, 1, 2, 3, meshlib.PRODUCT_ROWS - 1, meshlib.PRODUCT_ROWS,
                                  meshlib.PRODUCT_ROWS + 1, meshlib.PRODUCT_ROWS + 2,
                                  2 * meshlib.PRODUCT_ROWS + 1, 3 * meshlib.PRODUCT_ROWS + 5,
                                  8 * meshlib.PRODUCT_ROWS + 3])
def test_rows_product_is_the_product(rows: int):
    """The product by blocks of rows (each on the calling thread) has the bits of ``a @ m``,
    for the shapes prepare uses: homogeneous positions by a model matrix's transpose,
    normals by a normal matrix's transpose (one row left over: numpy's gemv rounds
    otherwise than gemm, which this test found)."""
    rng = np.random.default_rng(rows)
    model = model_matrix(SceneObject(mesh="m.obj", rotate=(10.0, 20.0, 30.0),
                                     scale=(-1.0, 2.0, 0.5), translate=(1.0, -2.0, 3.0)))
    pos_h = np.c_[rng.normal(size=(rows, 3)) * 1e3, np.ones(rows)]
    n = rng.normal(size=(rows, 3))
    for a, m in ((pos_h, model.T), (n, normal_matrix(model).T), (pos_h, rng.normal(size=(4, 4)))):
        got = meshlib.rows_product(a, m)
        want = a @ m
        assert got.dtype == want.dtype and got.shape == want.shape
        assert got.tobytes() == want.tobytes()


@pytest.mark.parametrize("nv", [400, 2 * meshlib.PRODUCT_ROWS + 7])
def test_prepared_arrays_are_the_float32_of_the_plain_float64_arrays(nv: int):
    """Several objects (one mirrored, averaged and file normals, a texture-less plane), so
    that the scene concatenates parts; and one object alone (its arrays used as they are);
    with fewer and with more vertices than one block of :func:`rasterlab.mesh.rows_product`."""
    mesh = _random_mesh(11, nv, 1500, degenerate=False)
    objs = (SceneObject(mesh=mesh, normals="file", rotate=(10.0, 20.0, 30.0)),
            SceneObject(mesh=mesh, normals="average", scale=(-1.0, 2.0, 1.0)),
            SceneObject(mesh=shapes.grid_plane(3, 2), translate=(0.0, 0.0, -1.0)))
    base = Scene(Image(32, 32), Camera(eye=(0.0, 0.0, 5.0)), (Light(),), RenderSettings(),
                 objs)
    for scene in (base, replace(base, objects=objs[1:2])):
        prep = prepare_scene(scene)
        plain = [_plain_object_arrays(o, o.mesh) for o in scene.objects]
        for k, name in ((1, "world"), (2, "normals"), (3, "face_normals"), (4, "uvs")):
            want = np.concatenate([p[k] for p in plain]).astype(np.float32)
            got = getattr(prep, name)
            assert got.dtype == np.float32 and got.tobytes() == want.tobytes(), name
        want_pos = np.concatenate([p[0] for p in plain]).astype(np.float32)
        assert prep.positions.tobytes() == want_pos.tobytes()
        assert np.array_equal(prep.positions[prep.corner_index], prep.world)


@pytest.mark.parametrize("scale", [1e-30, 1e-12, 1e-3, 1.0, 1e3, 1e12, 1e30])
def test_face_normals_by_columns_at_every_scale(scale: float):
    """The face normals computed on columns (x, y, z apart) have the bits of
    ``face_normals(points[faces])`` (np.cross, np.linalg.norm) from tiny to huge
    coordinates, with repeated points and zero-area triangles."""
    rng = np.random.default_rng(int(np.log10(scale)) + 40)
    points = rng.normal(size=(3000, 3)) * scale * rng.choice([1e-6, 1.0, 1e6], size=(3000, 1))
    points[::97] = points[1::97]
    faces = rng.integers(0, 3000, size=(meshlib.BLOCK + 100, 3))
    faces[::13, 1] = faces[::13, 0]
    want = meshlib.face_normals(points[faces])
    for dtype in (np.float64, np.float32):
        got = meshlib.face_normals_indexed(points, faces, dtype)
        assert got.tobytes() == want.astype(dtype).tobytes()


def _numpy_unit_rows(v):
    v = np.asarray(v, np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


@pytest.mark.parametrize("shape", [(0, 3), (1, 3), (7, 3), (5000, 3), (300, 3, 3), (3,),
                                   (40, 4), (2, 0)])
def test_unit_rows_is_numpys_formula(shape):
    """unit_rows on columns has the bits of np.linalg.norm and np.divide(where=) on rows:
    zeros, tiny and huge rows, inf and nan, strided and float32 input."""
    rng = np.random.default_rng(len(shape) * 100 + shape[0])
    v = rng.normal(size=shape) * rng.choice([1e-200, 1e-30, 1.0, 1e30, 1e150], size=shape)
    flat = v.reshape(-1)
    if flat.size > 10:
        flat[:3] = 0.0
        flat[4], flat[7], flat[9] = np.inf, np.nan, -np.inf
    with np.errstate(invalid="ignore", over="ignore"):
        for a in (v, v.astype(np.float32), v[::-1] if v.ndim else v):
            got, want = meshlib.unit_rows(a), _numpy_unit_rows(a)
            assert got.dtype == want.dtype and got.shape == want.shape
            assert got.tobytes() == want.tobytes()
