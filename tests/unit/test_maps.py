"""Frame.object_id and Frame.normal on the CPU (docs/contract.md §11, written by the color
kernel, cpu_raster.fragment):
which object each pixel shows and the unit world-space normal it was lit with, by hand."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import cpu_raster
from rasterlab import Camera, Image, Light, Mesh, Scene, SceneObject, shapes
from rasterlab.prepare import prepare_scene
from rasterlab.scene import RenderSettings

CAM = Camera(eye=(0.0, 0.0, 4.0), fov=40.0, near=0.5, far=20.0)


def scene(*objects: SceneObject, w: int = 64, h: int = 48, **kw) -> Scene:
    return Scene(image=Image(w, h), camera=CAM, objects=objects, **kw)


def test_object_id_names_the_object_in_front_and_is_minus_one_elsewhere():
    """Three objects: a big back plane (0), an empty mesh (1, drawn nowhere: its index
    still counts), a small box in front of the plane's middle (2)."""
    empty = Mesh.from_arrays(np.zeros((0, 3)), np.zeros((0, 3), int))
    f = cpu_raster.render(scene(
        SceneObject(mesh=shapes.grid_plane(1, 1, (1.0, 1.0)), translate=(-0.4, 0.0, 0.0)),
        SceneObject(mesh=empty),
        SceneObject(mesh=shapes.box(0.5), translate=(0.0, 0.0, 1.0)),
    ))
    assert f.object_id.dtype == np.int32 and f.object_id.shape == (48, 64)
    assert np.array_equal(f.object_id >= 0, f.coverage)
    assert set(np.unique(f.object_id)) == {-1, 0, 2}
    assert f.object_id[24, 32] == 2  # the box, in front, at the image center
    assert f.object_id[24, 20] == 0  # left of the box: the plane
    assert f.object_id[2, 62] == -1  # the top right corner: nothing


def test_flat_normal_is_the_face_normal_bit_for_bit():
    obj = SceneObject(mesh=shapes.grid_plane(2, 2), shading="flat", rotate=(30.0, 40.0, 0.0))
    sc = scene(obj)
    f = cpu_raster.render(sc)
    face = prepare_scene(sc).face_normals[0]
    assert f.coverage.sum() > 500
    assert (f.normal[f.coverage] == face).all()
    assert not f.normal[~f.coverage].any()
    np.testing.assert_allclose(face, [np.sin(np.radians(40)) * np.cos(np.radians(30)),
                                      -np.sin(np.radians(30)),
                                      np.cos(np.radians(40)) * np.cos(np.radians(30))],
                               atol=1e-6)


@pytest.mark.parametrize("mirror", [False, True])
@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_smooth_normal_is_the_sphere_normal(shading, mirror):
    check_sphere_normals(cpu_raster.render, shading, mirror)


def check_sphere_normals(render, shading: str, mirror: bool) -> None:
    """A fine UV sphere of radius 1 at the origin (also mirrored by a negative scale, which
    leaves a sphere as it is): at each pixel the interpolated normal, renormalised, is
    within the tessellation's error of the analytic one at the ray's hit."""
    sx = -1.0 if mirror else 1.0
    sc = scene(SceneObject(mesh=shapes.uv_sphere(48, 96), shading=shading,
                           scale=(sx, 1.0, 1.0)), w=96, h=96)
    f = render(sc)
    length = np.linalg.norm(f.normal.astype(np.float64), axis=-1)
    assert np.abs(length[f.coverage] - 1.0).max() < 1e-5
    # the hit point of each drawn pixel from its depth (distance along the view axis)
    j, i = np.nonzero(f.coverage)
    t = np.tan(np.radians(20.0))
    x = ((i + 0.5) / 96 * 2 - 1) * t
    y = (1 - (j + 0.5) / 96 * 2) * t
    z = f.depth[j, i].astype(np.float64)
    p = np.c_[x * z, y * z, 4.0 - z]
    expect = p / np.linalg.norm(p, axis=1, keepdims=True)
    err = np.linalg.norm(f.normal[j, i] - expect, axis=1)
    assert np.median(err) < 2e-3 and err.max() < 0.05, (np.median(err), err.max())


def test_gouraud_and_phong_give_the_same_normals():
    mesh = shapes.uv_sphere(12, 24)
    a, b = (cpu_raster.render(scene(SceneObject(mesh=mesh, shading=s, rotate=(20, 10, 0))))
            for s in ("gouraud", "phong"))
    assert np.array_equal(a.coverage, b.coverage)
    assert np.array_equal(a.normal, b.normal)


def test_a_normal_map_tilts_the_normal_through_the_tangent_frame():
    """A plane facing +z (tangent +x, bitangent +y: u along x, v along y) with a constant
    map texel (255, 128, 64): m = texel / 255 * 2 - 1, the normal normalize(m) in world
    space (T = x, B = y, N = z)."""
    texel = np.array([255, 128, 64], np.uint8)
    nmap = np.broadcast_to(texel, (4, 4, 3)).copy()
    mesh = shapes.grid_plane(1, 1)
    f = cpu_raster.render(scene(SceneObject(mesh=mesh, shading="phong", normal_map=None)))
    assert np.allclose(f.normal[f.coverage], (0.0, 0.0, 1.0))
    sc = scene(SceneObject(mesh=mesh, shading="phong"))
    prep = prepare_scene(sc)
    mapped = replace(prep, objects=(replace(prep.objects[0], normal_map=nmap),))
    tangents = np.zeros_like(prep.tangents)
    tangents[..., 0] = 1.0
    tangents[..., 3] = 1.0
    mapped = replace(mapped, tangents=tangents)
    g = cpu_raster.draw(mapped)
    m = texel / 255.0 * 2.0 - 1.0
    np.testing.assert_allclose(g.normal[g.coverage], np.broadcast_to(
        m / np.linalg.norm(m), (int(g.coverage.sum()), 3)), atol=1e-6)


def test_maps_false_leaves_them_out_and_the_color_unchanged():
    sc = scene(SceneObject(mesh=shapes.uv_sphere(8, 16), shading="phong"),
               lights=(Light(direction=(0.3, -0.5, -1.0), shadows=True),),
               render=RenderSettings(shadow_map_size=64))
    with_maps, without = cpu_raster.render(sc), cpu_raster.render(sc, maps=False)
    assert without.object_id is None and without.normal is None
    assert np.array_equal(with_maps.color, without.color)
    assert np.array_equal(with_maps.depth, without.depth)


def test_maps_do_not_depend_on_the_number_of_parts():
    sc = scene(SceneObject(mesh=shapes.uv_sphere(16, 32), shading="phong"),
               SceneObject(mesh=shapes.box(0.8), shading="flat", translate=(0.6, 0.3, 0.5)),
               w=80, h=70)
    prep = prepare_scene(sc)
    frames = [cpu_raster.draw(prep, nbands=n) for n in (1, 3, 16)]
    for f in frames[1:]:
        assert np.array_equal(f.object_id, frames[0].object_id)
        assert np.array_equal(f.normal, frames[0].normal)


def test_a_course_frame_has_no_maps():
    """Under the course conventions the labs draw color only (docs/contract.md §11)."""
    course = Scene(Image(16, 16), Camera(fx=8.0, fy=8.0, cx=8.0, cy=8.0), (Light(),),
                   RenderSettings(conventions="course", cull="none"),
                   (SceneObject(shapes.grid_plane(1, 1), shading="gouraud",
                                translate=(0.0, 0.0, 2.0)),))
    f = cpu_raster.render(course)
    assert f.coverage.any() and f.object_id is None and f.normal is None


def normal_map_scene(tmp_path, texels, mirrored: bool = False) -> Scene:
    """A 2 x 2 quad facing the camera from 3 units away (64x64, nearest), u along +x (or
    along -x when ``mirrored``), v along +y, with the normal map ``texels`` (h, w, 3)
    uint8 (row 0 at the top, as a file is) saved to a PNG."""
    from PIL import Image as PILImage

    path = tmp_path / "nm.png"
    PILImage.fromarray(np.asarray(texels, np.uint8)).save(path)
    uvs = [[1, 0], [0, 0], [0, 1], [1, 1]] if mirrored else [[0, 0], [1, 0], [1, 1], [0, 1]]
    quad = Mesh.from_arrays([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                            [[0, 1, 2], [0, 2, 3]], uvs=uvs)
    return Scene(image=Image(64, 64), camera=Camera(eye=(0.0, 0.0, 3.0), fov=45.0),
                 objects=[SceneObject(mesh=quad, shading="phong", normal_map=path)])


def mapped(texel) -> np.ndarray:
    """The unit normal of a map texel on the quad: T = +x, B = +y, N = +z."""
    m = np.asarray(texel, float) / 255.0 * 2.0 - 1.0
    return m / np.linalg.norm(m)


def check_normal_map_uv(render, tmp_path) -> None:
    """The left texel (255, 128, 128) tilts the normal to +x, the right one (0, 128, 128)
    to -x: the map's uv is perspective-correct (divided by the interpolated 1 / w)."""
    f = render(normal_map_scene(tmp_path, [[[255, 128, 128], [0, 128, 128]]]))
    row = f.normal[32]
    assert f.coverage[32, 8:56].all()
    np.testing.assert_allclose(row[12:28], np.broadcast_to(mapped((255, 128, 128)), (16, 3)),
                               atol=1e-5)
    np.testing.assert_allclose(row[36:52], np.broadcast_to(mapped((0, 128, 128)), (16, 3)),
                               atol=1e-5)


def check_normal_map_handedness(render, tmp_path) -> None:
    """u running along -x (a mirrored uv layout): the tangent is -x, the handedness
    negative, the bitangent still +y (the way v grows); a texel leaning toward +v
    (128, 218, 218) leans the normal toward +y."""
    f = render(normal_map_scene(tmp_path, [[[128, 218, 218]]], mirrored=True))
    m = np.asarray((128, 218, 218), float) / 255.0 * 2.0 - 1.0
    expect = np.array([-m[0], m[1], m[2]]) / np.linalg.norm(m)
    assert expect[1] > 0.7
    np.testing.assert_allclose(f.normal[f.coverage], np.broadcast_to(
        expect, (int(f.coverage.sum()), 3)), atol=1e-5)


def test_normal_map_uv_is_perspective_correct(tmp_path):
    check_normal_map_uv(cpu_raster.render, tmp_path)


def test_normal_map_handedness_flips_the_bitangent(tmp_path):
    check_normal_map_handedness(cpu_raster.render, tmp_path)
