"""The GPU backend (gpu_ref) on small scenes, against the CPU rasterizer and against what
docs/contract.md §4 says: coverage, background, culling, depth, one z-buffer, row order.

Tolerances: coverage mismatch at most 0.01% of the pixels, and at most 0.1% of the pixels
with a channel differing by more than 2 (dEQP style: a threshold plus allowed outliers).
"""

from __future__ import annotations

import numpy as np
import pytest

from cpu_raster.render import draw as cpu_draw
from rasterlab.prepare import prepare_scene
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject
from rasterlab.shapes import grid_plane, uv_sphere
from tests.helpers import (
    FAILURE_DIR,
    KA_QUAD_PIXEL,
    exact_camera,
    ka_quad_scene,
    make_scene,
    px,
    quad_mesh,
    unlit,
)

from .conftest import assert_no_gl_error

COVERAGE_FRACTION = 1e-4  # 0.01 % of the pixels
BAD_FRACTION = 1e-3  # 0.1 % of the pixels ...
MAX_DIFF = 2  # ... with a channel off by more than this
DEPTH_RTOL = 1e-4

BACKGROUND = (12, 34, 56)


def sphere_scene(shading: str = "phong", width: int = 160, height: int = 120, **render_kw):
    return Scene(
        image=Image(width, height, BACKGROUND),
        camera=Camera(eye=(0.3, 0.4, 3.0)),
        lights=(Light(direction=(-0.4, -0.5, -1.0), ambient=0.1),),
        render=RenderSettings(**render_kw),
        objects=(SceneObject(mesh=uv_sphere(12, 24), shading=shading, color=(230, 180, 90)),),
    )


def gpu_draw(renderer, prep):
    frame = renderer.draw(prep)
    assert_no_gl_error(renderer.ctx)
    return frame


def assert_frames_match(gpu, cpu, name: str) -> None:
    from rasterlab.diff.image_check import assert_images_close

    n = gpu.coverage.size
    assert_images_close(
        gpu.color,
        cpu.color,
        max_diff=MAX_DIFF,
        max_bad_fraction=BAD_FRACTION,
        max_coverage_mismatch=int(COVERAGE_FRACTION * n),
        coverage_actual=gpu.coverage,
        coverage_expected=cpu.coverage,
        out_dir=FAILURE_DIR,
        name=name,
    )


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_sphere_matches_cpu(renderer, shading):
    prep = prepare_scene(sphere_scene(shading))
    gpu = gpu_draw(renderer, prep)
    cpu = cpu_draw(prep)
    assert gpu.coverage.sum() > 0.2 * gpu.coverage.size  # the sphere is there
    assert_frames_match(gpu, cpu, f"gpu-sphere-{shading}")


@pytest.mark.parametrize("interpolation", ["perspective", "affine"])
def test_textured_plane_matches_cpu(renderer, tmp_path, interpolation):
    """A tilted, textured plane (nearest, repeat): the texture lookups agree too."""
    from tests.helpers import texture_file

    tex = np.random.default_rng(1).integers(0, 256, (16, 16, 3), dtype=np.uint8)
    scene = Scene(
        image=Image(96, 64, BACKGROUND),
        camera=Camera(eye=(0.0, 1.5, 2.5)),
        lights=(unlit(),),
        render=RenderSettings(interpolation=interpolation),
        objects=(
            SceneObject(
                mesh=grid_plane(4, 4, uv_repeat=1.5),
                texture=texture_file(tmp_path, tex),
                rotate=(-30.0, 0.0, 0.0),
            ),
        ),
    )
    prep = prepare_scene(scene)
    gpu = gpu_draw(renderer, prep)
    cpu = cpu_draw(prep)
    assert gpu.coverage.sum() > 0.2 * gpu.coverage.size
    # nearest-texel lookups may flip at texel edges where the two backends' interpolated uv
    # differ in the last bits: allow the outlier fraction, as for the sphere
    assert_frames_match(gpu, cpu, f"gpu-textured-plane-{interpolation}")


def test_background_is_exact(renderer):
    prep = prepare_scene(sphere_scene())
    gpu = gpu_draw(renderer, prep)
    assert (~gpu.coverage).sum() > 0.2 * gpu.coverage.size
    assert np.all(gpu.color[~gpu.coverage] == BACKGROUND)
    assert np.all(gpu.depth[~gpu.coverage] == 0.0)
    # an empty scene is nothing but background
    empty = make_scene(
        [quad_mesh(*px([(0, 0), (1, 0), (1, 1), (0, 1)], 8))],
        8,
        8,
        background=(1, 254, 128),
        light=unlit(),
    )
    prep = prepare_scene(empty)
    # the quad above is clockwise on screen (rows grow downward): culled
    frame = gpu_draw(renderer, prep)
    assert not frame.coverage.any()
    assert np.all(frame.color == (1, 254, 128))


def screen_quad(cols: tuple[int, int], rows: tuple[int, int], height: int, front: bool):
    """A quad covering pixel columns cols[0]..cols[1]-1 and rows rows[0]..rows[1]-1 (row 0
    at the top) under exact_camera; counter-clockwise on screen (front) or clockwise."""
    (c0, c1), (r0, r1) = cols, rows
    # world y is up: bottom-left, bottom-right, top-right, top-left is counter-clockwise
    corners = px([(c0, r1), (c1, r1), (c1, r0), (c0, r0)], height)
    if not front:
        corners = corners[[0, 3, 2, 1]]
    return quad_mesh(*corners)


@pytest.mark.parametrize("front", [True, False])
def test_cull_back_vs_none(renderer, front):
    w, h = 32, 24
    quad = screen_quad((4, 28), (3, 19), h, front)
    expected = np.zeros((h, w), bool)
    expected[3:19, 4:28] = True
    frames = {}
    for cull in ("back", "none"):
        scene = make_scene(
            [quad],
            w,
            h,
            light=unlit(),
            render=RenderSettings(cull=cull),
            color=(200, 100, 50),
            background=BACKGROUND,
        )
        prep = prepare_scene(scene)
        frames[cull] = gpu_draw(renderer, prep)
        assert np.array_equal(frames[cull].coverage, cpu_draw(prep).coverage)
    assert np.array_equal(frames["none"].coverage, expected)
    assert np.array_equal(frames["back"].coverage, expected if front else np.zeros_like(expected))
    if not front:  # the back face, when drawn, is lit like the front (normal along -z: I = 0)
        assert np.all(frames["none"].color[expected] == (200, 100, 50))


def interior(mask: np.ndarray) -> np.ndarray:
    """Pixels of ``mask`` whose 8 neighbours are all in ``mask`` too."""
    inner = mask.copy()
    padded = np.pad(mask, 1)
    h, w = mask.shape
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            inner &= padded[dy : dy + h, dx : dx + w]
    return inner


def test_depth_matches_cpu(renderer):
    """Depth within DEPTH_RTOL (1e-4) relative on covered pixels away from the silhouette
    (worst measured on llvmpipe 5.9e-5, median 2.7e-6). On the silhouette (a neighbour not
    covered) the triangles are seen at grazing angles, where depth changes by up to ~0.1 per
    pixel, so float32 plane evaluation on the GPU vs float64 barycentrics on the CPU differ
    more: 5e-4 there (worst measured 2.2e-4, on 396 silhouette pixels)."""
    silhouette_rtol = 5e-4
    prep = prepare_scene(sphere_scene())
    gpu = gpu_draw(renderer, prep)
    cpu = cpu_draw(prep)
    both = gpu.coverage & cpu.coverage
    assert both.sum() > 0.2 * both.size
    g, c = gpu.depth.astype(np.float64), cpu.depth.astype(np.float64)
    # the sphere's surface lies at distances 2..3.2 from the eye
    assert g[both].min() > 1.9 and g[both].max() < 3.3
    rel = np.where(both, np.abs(g - c) / np.where(both, c, 1.0), 0.0)
    inner = interior(both)
    assert inner.sum() > 0.8 * both.sum()
    assert rel[inner].max() <= DEPTH_RTOL, f"worst relative depth difference {rel[inner].max():.3g}"
    assert rel.max() <= silhouette_rtol, f"worst on the silhouette {rel.max():.3g}"


@pytest.mark.parametrize("near_first", [True, False])
def test_multiple_objects_share_one_z_buffer(renderer, near_first):
    """Two overlapping quads at different depths: the nearer wins whatever the draw order."""
    far = SceneObject(mesh=grid_plane(1, 1), color=(255, 0, 0), translate=(-0.3, 0.0, -1.0))
    near = SceneObject(
        mesh=grid_plane(1, 1, size=(1.0, 1.0)), color=(0, 255, 0), translate=(0.3, 0.0, 0.0)
    )
    objects = (near, far) if near_first else (far, near)
    scene = Scene(
        Image(64, 48, BACKGROUND),
        Camera(eye=(0.0, 0.0, 3.0)),
        (Light(direction=(1.0, 0.0, 0.0), ambient=1.0),),
        RenderSettings(),
        objects,
    )
    prep = prepare_scene(scene)
    gpu = gpu_draw(renderer, prep)
    cpu = cpu_draw(prep)
    green = np.all(gpu.color == (0, 255, 0), axis=2)
    red = np.all(gpu.color == (255, 0, 0), axis=2)
    assert green.sum() > 100 and red.sum() > 100
    assert green[24, 38] and red[24, 20]  # center of the near quad; far quad alone
    # the near quad is drawn whole: its pixels are never red
    assert np.array_equal(green, np.all(cpu.color == (0, 255, 0), axis=2))
    assert_frames_match(gpu, cpu, f"gpu-two-objects-{near_first}")
    assert np.all(gpu.depth[green] < gpu.depth[red].min())


def test_row_zero_is_the_top(renderer):
    """A quad (two triangles) in the upper left of the image appears in rows < H/2 and
    columns < W/2: row 0 of a Frame is the top."""
    w, h = 40, 30
    tri = quad_mesh(*px([(2, 12), (15, 12), (15, 2), (2, 2)], h))  # counter-clockwise
    scene = make_scene([tri], w, h, light=unlit(), background=BACKGROUND)
    prep = prepare_scene(scene)
    gpu = gpu_draw(renderer, prep)
    rows, cols = np.nonzero(gpu.coverage)
    assert len(rows) == 13 * 10
    assert rows.max() < h // 2 and cols.max() < w // 2
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (2, 11, 2, 14)
    assert np.array_equal(gpu.coverage, cpu_draw(prep).coverage)


def test_exact_camera_depth_is_one(renderer):
    """Under exact_camera (eye at z = 1) a z = 0 quad is at distance 1 exactly-ish."""
    w, h = 16, 12
    scene = make_scene(
        [screen_quad((0, w), (0, h), h, True)], w, h, light=unlit(), camera=exact_camera(w, h)
    )
    gpu = gpu_draw(renderer, prepare_scene(scene))
    assert gpu.coverage.all()
    assert np.allclose(gpu.depth, 1.0, rtol=DEPTH_RTOL, atol=0)


def test_repeated_draws_are_identical(renderer):
    """draw() reuses the uploaded scene: a second draw gives the very same frame."""
    prep = prepare_scene(sphere_scene(width=48, height=32))
    a = gpu_draw(renderer, prep)
    b = gpu_draw(renderer, prep)
    assert np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth)


def test_two_renderers_each_draw_in_their_own_context(gpu_available):
    from gpu_ref import GpuRenderer

    prep = prepare_scene(sphere_scene(width=32, height=24))
    with GpuRenderer() as first:
        expected = first.draw(prep)
        with GpuRenderer() as second:
            again = first.draw(prep)  # the second context is current here
            other = second.draw(prep)
    assert np.array_equal(again.color, expected.color)
    assert np.array_equal(other.color, expected.color)


def test_the_mtl_ka_scales_the_ambient_term(renderer, tmp_path):
    """The GPU draws b · ambient · Ka (tests/helpers.ka_quad_scene: every pixel by hand)."""
    frame = renderer.draw(prepare_scene(ka_quad_scene(tmp_path)))
    assert np.asarray(frame.coverage).all()
    color = np.asarray(frame.color).reshape(-1, 3)
    assert (color == KA_QUAD_PIXEL).all(), np.unique(color, axis=0)
