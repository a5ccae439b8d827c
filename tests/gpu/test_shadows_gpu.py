"""Shadow maps on both backends (docs/contract.md §8): the GLSL shadow functions against
their numba twins, and each backend's maps of the same scene against each other.

Tolerances:
- shadow_coords: float32 on the GPU (a mat4 times a vec4, then a scale) against float64
  of the same float32 inputs: 4 eps32 of the largest term (|m| |p| size) plus 1e-6.
- shadow_bias: a sqrt and a division of float32 values: the plain float32 bound of
  test_twins (1e-6 + 4 eps32 |cpu|); inputs keep |n.l| away from 0 and from the cap's
  corner (tan = SHADOW_MAX_SLOPE), where either rounding may pick the other branch.
- shadow_visible: exact (one comparison of values chosen away from the threshold).
- the maps: both rasterizers snap to 1/256 texel and apply the same top-left rule, so the
  same texels are covered (an exact tie could go either way only where llvmpipe's float32
  setup and the CPU's float64 one round a corner to different sub-texels: at most 1e-4 of
  the texels allowed, none measured); the stored depths are each one's interpolation of
  the plane through its own snapped corners, so they differ by up to a fraction of a
  sub-texel times the depth slope: measured at most 0.0064 of a texel's depth change
  (shadow-two-lights), 1/64 of it (plus 1e-6) allowed.
"""

from __future__ import annotations

import numpy as np

from cpu_raster import shading
from cpu_raster.shadow import shadow_maps
from rasterlab.conformance.cases.lights import shadow_cases
from rasterlab.prepare import prepare_scene
from rasterlab.shadow import SHADOW_MAX_SLOPE, texel_depth
from tests.gpu.test_twins import (
    EPS32,
    SIDE,
    float32_close,
    pack,
    random_units,
    rng,
    run_fragment,
    twin,
)
from tests.helpers import quad_over_floor_scene

N = SIDE * SIDE


def test_shadow_coords(ctx):
    g = rng()
    m = g.uniform(-1.0, 1.0, (N, 16)).astype(np.float32)
    m[:, 12:15] = 0.0
    m[:, 15] = 1.0  # orthographic: w = 1
    p = g.uniform(-4.0, 4.0, (N, 3)).astype(np.float32)
    size = np.float32(1024.0)
    inputs = [pack(m[:, 4 * r:4 * r + 4]) for r in range(3)] + [pack(p)]
    body = ("mat4 m = transpose(mat4(in0, in1, in2, vec4(0.0, 0.0, 0.0, 1.0)));\n"
            "    f_out = vec4(shadow_coords(m, in3.xyz, 1024.0), 1.0);")
    gpu = run_fragment(ctx, inputs, body).reshape(-1, 4)[:, :3]
    cpu = np.array([shading.shadow_coords(tuple(float(x) for x in m[i]),
                                          tuple(float(x) for x in p[i]), float(size))
                    for i in range(N)])
    scale = (np.abs(m[:, :12]).reshape(N, 3, 4).sum(axis=2) * 4.0 + 1.0)
    scale[:, :2] *= float(size)
    bad = np.abs(gpu - cpu) > 1e-6 + 4 * EPS32 * scale
    assert not bad.any(), f"{int(bad.sum())} coordinates off, worst {np.abs(gpu - cpu).max()}"


def test_shadow_bias(ctx):
    g = rng()
    n = random_units(g, N).astype(np.float32)
    l_dir = random_units(g, N).astype(np.float32)
    c = np.abs(np.sum(n.astype(np.float64) * l_dir, axis=1))
    tan = np.sqrt(np.maximum(1.0 - c * c, 0.0)) / np.maximum(c, 1e-300)
    keep = (c > 1e-3) & (np.abs(tan - SHADOW_MAX_SLOPE) > 1e-2)
    n[~keep] = [0.0, 1.0, 0.0]
    l_dir[~keep] = [0.0, -1.0, 0.0]
    td = np.float32(texel_depth(2048))
    gpu = run_fragment(ctx, [pack(n), pack(l_dir)],
                       f"f_out = vec4(shadow_bias(in0.xyz, in1.xyz, {float(td)!r}), 0.0, 0.0,"
                       " 1.0);").reshape(-1, 4)[:, 0]
    cpu = twin(lambda a, b: shading.shadow_bias(a, b, float(td)), n, l_dir)[:, 0]
    float32_close(gpu, cpu, "shadow_bias")
    assert cpu.min() >= float(td) and cpu.max() <= float(td) * (1 + SHADOW_MAX_SLOPE) * 1.000001


def test_shadow_visible(ctx):
    g = rng()
    depth = g.uniform(0.0, 1.0, N).astype(np.float32)
    bias = g.uniform(1e-3, 1e-2, N).astype(np.float32)
    # stored half a bias nearer than depth - bias (shadow) or half a bias farther (lit)
    stored = (depth - bias * g.choice([1.5, 0.5], N)).astype(np.float32)
    gpu = run_fragment(ctx, [pack(depth, bias, stored)],
                       "f_out = vec4(shadow_visible(in0.x, in0.y, in0.z), 0.0, 0.0, 1.0);")
    cpu = twin(shading.shadow_visible, depth, bias, stored)[:, 0]
    assert np.array_equal(gpu.reshape(-1, 4)[:, 0], cpu)
    assert 0 < cpu.sum() < N  # both outcomes occur


def test_both_backends_draw_the_same_maps(renderer):
    """The disc case's map, the two-light case's two maps and a quad that casts with its
    back face, texel by texel."""
    cases = {c.name: c.scene for c in shadow_cases()}
    cases["quad-back-face"] = quad_over_floor_scene()
    for name in ("analytic-shadow-disc", "shadow-two-lights", "quad-back-face"):
        prep = prepare_scene(cases[name])
        cpu = shadow_maps(prep)
        gpu = renderer.shadow_maps(prep)
        assert cpu.shape == gpu.shape and cpu.shape[0] >= 1
        covered_cpu, covered_gpu = cpu < 1.0, gpu < 1.0
        assert covered_cpu.mean() > 0.05
        mismatch = (covered_cpu != covered_gpu).mean()
        assert mismatch <= 1e-4, f"{name}: coverage differs on {mismatch:.2e} of the texels"
        both = covered_cpu & covered_gpu
        diff = np.abs(cpu.astype(np.float64) - gpu)
        gy, gx = np.gradient(cpu.astype(np.float64), axis=(1, 2))
        allowed = 1e-6 + np.maximum(np.abs(gx), np.abs(gy)) / 64.0
        bad = both & (diff > allowed)
        assert not bad.any(), (f"{name}: {int(bad.sum())} stored depths differ by more than "
                               f"1/64 texel of their slope; worst {diff[both].max():.3g}")


def test_maps_beyond_the_texture_limit_are_a_clear_error(renderer):
    """The GPU stacks the maps in one S x N S texture: past GL_MAX_TEXTURE_SIZE that is a
    RasterlabError saying so, not a GL error."""
    import dataclasses

    import pytest

    from rasterlab.errors import RasterlabError
    from rasterlab.scene import Light, RenderSettings

    base = quad_over_floor_scene()
    size = 8192
    n = renderer.max_texture_size // size + 1
    if n > 4:
        pytest.skip(f"GL_MAX_TEXTURE_SIZE {renderer.max_texture_size}: 4 maps of 8192 fit")
    lights = tuple(Light(direction=(0.1 * k, -1.0, 0.0), shadows=True) for k in range(n))
    scene = dataclasses.replace(base, lights=lights,
                                render=RenderSettings(shadow_map_size=size))
    with pytest.raises(RasterlabError, match="GL_MAX_TEXTURE_SIZE"):
        renderer.draw(prepare_scene(scene))
