"""Meshes built in memory (docs/contract.md §11): Mesh.from_arrays, Mesh.from_trimesh,
their checks (RasterlabError naming the argument, never TypeError / IndexError), and a
Scene of defaults drawing them on the CPU backend."""

from __future__ import annotations

import numpy as np
import pytest

import cpu_raster
from rasterlab import Camera, Image, Light, Mesh, RasterlabError, Scene, SceneObject
from rasterlab.prepare import prepare_scene

TRI = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def test_from_arrays_fields():
    uv = [[0, 0], [1, 0], [0, 1]]
    nrm = [[0, 0, 2.0]] * 3
    m = Mesh.from_arrays(TRI.astype(np.float32), np.array([[0, 1, 2]], np.int64), uv, nrm)
    assert m.positions.dtype == np.float64 and m.face_pos.dtype == np.int32
    np.testing.assert_array_equal(m.positions, TRI)
    np.testing.assert_array_equal(m.face_uv, [[0, 1, 2]])
    np.testing.assert_array_equal(m.face_nrm, [[0, 1, 2]])
    assert m.has_uvs and m.has_normals and m.texture_image is None
    bare = Mesh.from_arrays(TRI, [[0, 1, 2]])
    assert not bare.has_uvs and not bare.has_normals


def test_from_arrays_copies_and_leaves_the_callers_arrays_alone():
    pos = TRI.copy()
    tex = np.zeros((2, 2, 3), np.uint8)
    m = Mesh.from_arrays(pos, [[0, 1, 2]], uvs=np.zeros((3, 2)), texture=tex)
    pos[0, 0] = 5.0
    assert m.positions[0, 0] == 0.0
    assert pos.flags.writeable and tex.flags.writeable
    assert not m.positions.flags.writeable and not m.texture_image.flags.writeable


BAD = [
    ("positions", dict(positions=np.zeros((3, 2)), faces=[[0, 1, 2]]), "shape"),
    ("positions", dict(positions=np.zeros(9), faces=[[0, 1, 2]]), "shape"),
    ("positions", dict(positions=[[0, 0, 0], [1, 0]], faces=[[0, 1, 2]]), "not an array"),
    ("positions", dict(positions=TRI.astype(complex), faces=[[0, 1, 2]]), "dtype"),
    ("positions", dict(positions=np.full((3, 3), "a"), faces=[[0, 1, 2]]), "dtype"),
    ("positions", dict(positions=TRI.astype(bool), faces=[[0, 1, 2]]), "dtype"),
    ("positions", dict(positions=np.where(np.eye(3) > 0, np.nan, TRI), faces=[[0, 1, 2]]),
     "finite"),
    ("positions", dict(positions=np.full((3, 3), np.inf), faces=[[0, 1, 2]]), "finite"),
    ("faces", dict(positions=TRI, faces=[[0, 1, 3]]), "out of range"),
    ("faces", dict(positions=TRI, faces=[[0, -1, 2]]), "out of range"),
    ("faces", dict(positions=TRI, faces=[[0.0, 1.0, 2.0]]), "dtype"),
    ("faces", dict(positions=TRI, faces=[[0, 1]]), "shape"),
    ("faces", dict(positions=TRI, faces=None), "shape"),
    ("uvs", dict(positions=TRI, faces=[[0, 1, 2]], uvs=np.zeros((2, 2))), "shape"),
    ("uvs", dict(positions=TRI, faces=[[0, 1, 2]], uvs=np.full((3, 2), np.nan)), "finite"),
    ("normals", dict(positions=TRI, faces=[[0, 1, 2]], normals=np.zeros((3, 3))), "zero"),
    ("normals", dict(positions=TRI, faces=[[0, 1, 2]], normals=np.ones((3, 2))), "shape"),
    ("texture", dict(positions=TRI, faces=[[0, 1, 2]], texture=np.zeros((2, 2, 3), np.uint8)),
     "needs uvs"),
    ("texture", dict(positions=TRI, faces=[[0, 1, 2]], uvs=np.zeros((3, 2)),
                     texture=np.zeros((2, 2, 3))), "uint8"),
    ("texture", dict(positions=TRI, faces=[[0, 1, 2]], uvs=np.zeros((3, 2)),
                     texture=np.zeros((2, 2, 2), np.uint8)), "shape"),
]


@pytest.mark.parametrize(("name", "kwargs", "why"), BAD, ids=[f"{b[0]}-{b[2]}-{i}"
                                                               for i, b in enumerate(BAD)])
def test_bad_arrays_raise_rasterlab_error_naming_the_argument(name, kwargs, why):
    with pytest.raises(RasterlabError) as e:
        Mesh.from_arrays(**kwargs)
    assert e.value.reason.startswith(name), e.value.reason
    assert why in e.value.reason, e.value.reason


def test_the_out_of_range_message_gives_the_index_and_the_range():
    with pytest.raises(RasterlabError, match=r"faces\[1, 2\] = 7 is out of range.* 0 \.\. 2"):
        Mesh.from_arrays(TRI, [[0, 1, 2], [0, 1, 7]])


def test_scene_defaults_and_an_array_mesh_render_on_the_cpu():
    """Scene(objects=...) alone: the 800x600 image, the default camera (eye (0, 0, 3),
    fov 45) and a headlight; a triangle facing the camera covers the pixels whose centers
    project inside it (fov 45: f = 300 / tan(22.5°) pixels at distance 3)."""
    scene = Scene(objects=[SceneObject(mesh=Mesh.from_arrays(TRI, [[0, 1, 2]]))])
    assert scene.image == Image() and scene.camera == Camera() and scene.lights == (Light(),)
    frame = cpu_raster.render(scene)
    f = 300.0 / np.tan(np.radians(22.5)) / 3.0  # pixels per world unit at z = 0
    jj, ii = np.mgrid[0:600, 0:800]
    x = (ii + 0.5 - 400.0) / f
    y = (300.0 - (jj + 0.5)) / f
    inside, outside = (x > 1e-3) & (y > 1e-3) & (x + y < 1 - 1e-3), (x < -1e-3) | (y < -1e-3)
    outside |= x + y > 1 + 1e-3
    cov = frame.depth > 0
    assert cov[inside].all() and not cov[outside].any()
    np.testing.assert_allclose(frame.depth[cov], 3.0, rtol=1e-6)  # the plane z = 0
    assert (frame.color[inside] == 255).all()  # lit head-on by the headlight


def test_in_memory_texture_is_drawn_with_row_0_at_the_top():
    """A quad filling the view of an intrinsics camera, uv (0, 0) at the bottom left: the
    image's row 0 (red) shows at the top, its last row (blue) at the bottom."""
    tex = np.zeros((2, 1, 3), np.uint8)
    tex[0], tex[1] = (255, 0, 0), (0, 0, 255)
    pos = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    mesh = Mesh.from_arrays(pos, [[0, 1, 2], [0, 2, 3]],
                            uvs=[[0, 0], [1, 0], [1, 1], [0, 1]], texture=tex)
    cam = Camera(fov=None, fx=4.0, fy=4.0, cx=4.0, cy=4.0, eye=(0.0, 0.0, 1.0))
    scene = Scene(Image(8, 8), cam, (Light(intensity=0.0, ambient=1.0),),
                  objects=[SceneObject(mesh=mesh, shading="flat")])
    color = cpu_raster.render(scene).color
    assert (color[:4] == (255, 0, 0)).all() and (color[4:] == (0, 0, 255)).all()
    off = Scene(Image(8, 8), cam, (Light(intensity=0.0, ambient=1.0),),
                objects=[SceneObject(mesh=mesh, shading="flat", use_mtl_texture=False)])
    assert (cpu_raster.render(off).color == 255).all()  # texture = "none": plain color


def test_a_mesh_without_triangles_draws_nothing():
    mesh = Mesh.from_arrays(np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    frame = cpu_raster.render(Scene(Image(16, 8), objects=[SceneObject(mesh=mesh)]))
    assert not (frame.depth > 0).any()


@pytest.fixture
def trimesh():
    """trimesh is optional (the "bench" extra, which CI installs): the tests that take
    this fixture need it."""
    return pytest.importorskip("trimesh")


def test_from_trimesh_box(trimesh):
    box = trimesh.creation.box((2.0, 1.0, 0.5))
    m = Mesh.from_trimesh(box)
    np.testing.assert_array_equal(m.positions, box.vertices)
    np.testing.assert_array_equal(m.face_pos, box.faces)
    assert not m.has_uvs and m.texture_image is None
    # trimesh's faces wind counter-clockwise from outside, as rasterlab's front faces
    prep = prepare_scene(Scene(objects=[SceneObject(mesh=m)]))
    centers = prep.world.astype(np.float64).mean(axis=1)
    assert (np.einsum("ij,ij->i", prep.face_normals, centers) > 0).all()


def test_from_trimesh_takes_uv_and_the_texture_image(trimesh):
    from PIL import Image as PILImage

    box = trimesh.creation.box()
    uv = np.random.default_rng(1).random((len(box.vertices), 2))
    img = PILImage.new("RGB", (3, 2), (10, 20, 30))
    img.putpixel((0, 0), (200, 0, 0))
    tm = trimesh.Trimesh(box.vertices, box.faces, process=False,
                         visual=trimesh.visual.TextureVisuals(uv=uv, image=img))
    m = Mesh.from_trimesh(tm)
    assert m.has_uvs
    np.testing.assert_array_equal(m.uvs, uv)
    assert m.texture_image.shape == (2, 3, 3)
    assert tuple(m.texture_image[0, 0]) == (200, 0, 0)  # row 0 at the top, as the image


def test_from_trimesh_refuses_what_is_not_a_trimesh(trimesh):
    with pytest.raises(RasterlabError, match="trimesh.Scene"):
        Mesh.from_trimesh(trimesh.Scene([trimesh.creation.box()]))
    with pytest.raises(RasterlabError, match="tm must be a trimesh.Trimesh"):
        Mesh.from_trimesh(np.zeros((3, 3)))
