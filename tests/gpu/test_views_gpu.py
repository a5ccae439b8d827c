"""render_views and the maps on the GPU (docs/contract.md §11): each view is the Frame of
rendering the scene with that camera, the geometry is uploaded once for all views, and
the maps agree with the CPU's (object_id identical wherever both drew)."""

from __future__ import annotations

import dataclasses

import numpy as np

import cpu_raster
from gpu_ref import GpuBackend
from rasterlab import Light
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
