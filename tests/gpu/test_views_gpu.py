"""render_views and the maps on the GPU (docs/contract.md §11): each view is the Frame of
rendering the scene with that camera, the geometry is uploaded once for all views, and
the maps agree with the CPU's (object_id identical wherever both drew)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cpu_raster
from gpu_ref import GpuBackend
from rasterlab import Camera, Image, Light, Mesh, Scene, SceneObject
from rasterlab.backend import prepare_for_drawing
from tests.unit.test_maps import (
    check_normal_map_handedness,
    check_normal_map_uv,
    check_sphere_normals,
)
from tests.unit.test_views import FIELDS, cameras, small_scene


def test_render_views_equals_one_render_per_camera_on_the_gpu(renderer):
    sc = small_scene((Light(direction=(0.3, -1.0, -0.4), shadows=True), Light()))
    cams = cameras()
    backend = GpuBackend(renderer)
    before = len(renderer._uploaded)
    frames = backend.render_views(sc, cams)
    assert len(renderer._uploaded) == before + 1  # one upload for the five views
    for k, (cam, frame) in enumerate(zip(cams, frames, strict=True)):
        alone = backend.render(dataclasses.replace(sc, camera=cam,
                                                   image=None if cam.size else sc.image))
        for name in FIELDS:
            assert np.array_equal(getattr(frame, name), getattr(alone, name)), (k, name)


def test_gpu_views_maps_agree_with_the_cpu(renderer):
    sc = small_scene()
    gpu = GpuBackend(renderer).render_views(sc, cameras())
    cpu = cpu_raster.render_views(sc, cameras())
    for k, (a, b) in enumerate(zip(cpu, gpu, strict=True)):
        both = a.coverage & b.coverage
        assert both.sum() > 100
        assert np.array_equal(a.object_id[both], b.object_id[both]), k
        assert np.array_equal(b.object_id >= 0, b.coverage), k
        diff = np.linalg.norm(a.normal[both] - b.normal[both], axis=-1)
        assert (diff > 0.01).mean() <= 0.001, (k, float(diff.max()))  # as conformance
        assert not b.normal[~b.coverage].any(), k


def test_maps_false_on_the_gpu_leaves_them_out_and_the_color_unchanged(renderer):
    sc = small_scene()
    backend = GpuBackend(renderer)
    a, b = backend.render(sc), backend.render(sc, maps=False)
    assert b.object_id is None and b.normal is None
    assert np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth)


@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_gpu_smooth_normal_is_the_sphere_normal(renderer, shading):
    check_sphere_normals(GpuBackend(renderer).render, shading, mirror=False)


def test_gpu_normal_map_uv_is_perspective_correct(renderer, tmp_path):
    check_normal_map_uv(GpuBackend(renderer).render, tmp_path)


def test_gpu_normal_map_handedness_flips_the_bitangent(renderer, tmp_path):
    check_normal_map_handedness(GpuBackend(renderer).render, tmp_path)


def textured_quad(rgb) -> Scene:
    """A flat 2 x 2 quad filling the middle of a 32x32 view, with a 2x2 texture of ``rgb``
    and a light that leaves the texture as it is (ambient 1)."""
    quad = Mesh.from_arrays([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                            [[0, 1, 2], [0, 2, 3]], uvs=[[0, 0], [1, 0], [1, 1], [0, 1]],
                            texture=np.full((2, 2, 3), rgb, np.uint8))
    return Scene(image=Image(32, 32), camera=Camera(eye=(0.0, 0.0, 3.0), fov=45.0),
                 lights=(Light(intensity=0.0, ambient=1.0),),
                 objects=[SceneObject(mesh=quad, shading="flat")])


def test_the_upload_is_kept_by_geometry_and_materials(renderer):
    """Two Prepared sharing the corners but not the objects (another texture): each is
    drawn with its own, on one renderer."""
    prep = prepare_for_drawing(textured_quad((255, 0, 0)))[0]
    green = prepare_for_drawing(textured_quad((0, 255, 0)))[0]
    other = dataclasses.replace(prep, objects=green.objects)
    assert other.world is prep.world
    gpu = GpuBackend(renderer)
    assert tuple(gpu.draw(prep).color[16, 16]) == (255, 0, 0)
    assert tuple(gpu.draw(other).color[16, 16]) == (0, 255, 0)
    assert tuple(gpu.draw(prep).color[16, 16]) == (255, 0, 0)


def test_a_maps_draw_after_a_plain_one_gets_the_maps_target(gpu_available):
    """A fresh renderer: a draw without the maps, then one with them, at the same size
    (each needs its own framebuffer: the plain one has no id or normal attachment)."""
    from gpu_ref import GpuRenderer

    prep = prepare_for_drawing(textured_quad((200, 100, 50)))[0]
    with GpuRenderer() as r:
        backend = GpuBackend(r)
        plain = backend.draw(prep, maps=False)
        f = backend.draw(prep, maps=True)
        assert r.ctx.error == "GL_NO_ERROR"
    assert plain.object_id is None
    assert set(np.unique(f.object_id)) == {-1, 0}
    assert np.array_equal(f.object_id >= 0, f.coverage)
    np.testing.assert_array_equal(f.normal[16, 16], (0.0, 0.0, 1.0))
