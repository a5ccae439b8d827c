"""The lights-and-materials functions of shaders/lighting.glsl against their numba twins
(docs/contract.md §8), on the harness of tests/gpu/test_twins.py.

Tolerances (float32 on the GPU against float64 on the CPU, same float32 inputs):
- attenuation, light_direction, light_distance, shade_lit: the plain float32 bound of
  test_twins (1e-6 + 4 eps32 |cpu|).
- blinn, phong_specular, specular_term: pow(c, ns) multiplies the relative error of c
  (a few float32 roundings in normalize and dot) by ns, and llvmpipe's pow is
  exp2(ns log2 c) in float32: SPEC_TOL below, relative to the value, plus 1e-6. Inputs
  are kept away from the cut-offs (-n·l and the cosine within 1e-3 of 0), where the two
  may legitimately decide differently.
"""

from __future__ import annotations

import numpy as np
import pytest

from cpu_raster import shading
from rasterlab.enums import LightType, Specular
from tests.gpu.test_twins import (
    SIDE,
    float32_close,
    pack,
    random_units,
    rng,
    run_fragment,
    twin,
)

N = SIDE * SIDE
# pow's relative error: ns (up to 200) times ~6 float32 roundings of c, and exp2/log2 in
# float32 on llvmpipe; the worst measured on this grid is given in the test's message
SPEC_TOL = 2e-4


def spec_close(gpu: np.ndarray, cpu: np.ndarray, what: str) -> None:
    diff = np.abs(np.asarray(gpu, np.float64) - cpu)
    bad = ~(diff <= 1e-6 + SPEC_TOL * np.abs(cpu))
    assert not bad.any(), (f"{what}: {int(bad.sum())} of {cpu.size} values off; worst "
                           f"{np.nanmax(diff):.3g}")


def test_attenuation(ctx):
    g = rng()
    att = g.uniform(0.0, 2.0, (N, 3))
    att[:, 0] += 0.05  # c > 0: finite everywhere
    att[:4] = [[1, 0, 0], [1, 1, 0], [0.5, 0, 1], [1, 0.1, 0.01]]
    d = g.uniform(0.0, 10.0, N)
    d[:4] = [0.0, 1.0, 2.0, 10.0]
    att, d = att.astype(np.float32), d.astype(np.float32)
    gpu = run_fragment(ctx, [pack(att, d)],
                       "f_out = vec4(attenuation(in0.xyz, in0.w), 0.0, 0.0, 1.0);")
    cpu = twin(shading.attenuation, att, d)[:, 0]
    float32_close(gpu.reshape(-1, 4)[:, 0], cpu, "attenuation")
    assert cpu[0] == 1.0 and cpu[1] == 0.5  # 1 / (1 + 0) and 1 / (1 + 1)


def test_light_direction_and_distance(ctx):
    g = rng()
    direction = random_units(g, N).astype(np.float32)
    position = g.uniform(-5.0, 5.0, (N, 3)).astype(np.float32)
    p = g.uniform(-5.0, 5.0, (N, 3)).astype(np.float32)
    kind = np.where(np.arange(N) % 2 == 0, int(LightType.DIRECTIONAL),
                    int(LightType.POINT)).astype(np.float32)
    body = ("int kind = int(in0.w);\n    f_out = vec4(light_direction(kind, in0.xyz, in1.xyz, "
            "in2.xyz), light_distance(kind, in1.xyz, in2.xyz));")
    gpu = run_fragment(ctx, [pack(direction, kind), pack(position), pack(p)],
                       body).reshape(-1, 4)
    ld = twin(lambda k, dd, pp, q: shading.light_direction(int(k), dd, pp, q),
              kind, direction, position, p)
    dist = twin(lambda k, pp, q: shading.light_distance(int(k), pp, q), kind, position,
                p)[:, 0]
    float32_close(gpu[:, :3], ld, "light_direction")
    float32_close(gpu[:, 3], dist, "light_distance")
    d = kind == int(LightType.DIRECTIONAL)
    assert np.array_equal(ld[d], direction[d].astype(np.float64)) and not dist[d].any()
    v = p[~d].astype(np.float64) - position[~d]
    np.testing.assert_allclose(ld[~d], v / np.linalg.norm(v, axis=1, keepdims=True),
                               atol=1e-12)


def spec_inputs(g: np.random.Generator):
    """Unit n, l (direction of travel), e and ns in 1..200, away from the cut-offs."""
    n = random_units(g, N)
    e = random_units(g, N)
    # light from the front half-space of n mostly, some from behind
    l_dir = random_units(g, N)
    keep = np.abs(np.sum(n * l_dir, axis=1)) > 1e-3
    l_dir[~keep] = -n[~keep]
    ns = g.uniform(1.0, 200.0, N)
    ns[:8] = [1, 2, 8, 16, 32, 64, 128, 200]
    return (n.astype(np.float32), l_dir.astype(np.float32), e.astype(np.float32),
            ns.astype(np.float32))


def _away_from_cutoff(fn_cos, n, l_dir, e):
    """Cases whose highlight cosine is not within 1e-3 of 0."""
    c = fn_cos(n.astype(np.float64), l_dir.astype(np.float64), e.astype(np.float64))
    return np.abs(c) > 1e-3


def _blinn_cos(n, l_dir, e):
    h = e - l_dir
    h = h / np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-300)
    return np.sum(n * h, axis=1)


def _phong_cos(n, l_dir, e):
    nl = np.sum(n * l_dir, axis=1, keepdims=True)
    return np.sum((l_dir - 2.0 * nl * n) * e, axis=1)


@pytest.mark.parametrize("name, model, cos", [
    ("blinn", Specular.BLINN, _blinn_cos), ("phong_specular", Specular.PHONG, _phong_cos)])
def test_highlights(ctx, name, model, cos):
    g = rng()
    n, l_dir, e, ns = spec_inputs(g)
    inputs = [pack(n, ns), pack(l_dir), pack(e)]
    gpu = run_fragment(
        ctx, inputs,
        f"f_out = vec4({name}(in0.xyz, in1.xyz, in2.xyz, in0.w), "
        f"specular_term({int(model)}, in0.xyz, in1.xyz, in2.xyz, in0.w), 0.0, 1.0);",
    ).reshape(-1, 4)
    fn = getattr(shading, name)
    cpu = twin(fn, n, l_dir, e, ns)[:, 0]
    term = twin(lambda a, b, c, d: shading.specular_term(int(model), a, b, c, d),
                n, l_dir, e, ns)[:, 0]
    np.testing.assert_allclose(term, cpu, rtol=1e-12, atol=0)  # it picks the model
    ok = _away_from_cutoff(cos, n, l_dir, e)
    spec_close(gpu[ok, 0], cpu[ok], name)
    spec_close(gpu[ok, 1], cpu[ok], f"specular_term {name}")
    behind = -np.sum(n.astype(np.float64) * l_dir, axis=1) < -1e-3
    assert behind.any() and np.all(cpu[behind] == 0.0) and np.all(gpu[behind, 0] == 0.0)
    assert (cpu > 0.01).sum() > N // 50  # some real highlights among the cases


def test_blinn_peaks_at_the_mirror_direction():
    n = (0.0, 0.0, 1.0)
    l_dir = (0.0, -0.6, -0.8)  # travelling towards -z, from +y
    e = (0.0, -0.6, 0.8)  # the mirror direction reflect(l, n): h = n
    assert shading.blinn(n, l_dir, e, 50.0) == pytest.approx(1.0, abs=1e-12)
    assert shading.phong_specular(n, l_dir, e, 50.0) == pytest.approx(1.0, abs=1e-12)
    off = (0.0, 0.0, 1.0)
    assert shading.blinn(n, l_dir, off, 50.0) < 1.0
    assert shading.phong_specular(n, l_dir, off, 50.0) < shading.blinn(n, l_dir, off, 50.0)


def test_shade_lit(ctx):
    g = rng()
    base = g.uniform(0.0, 1.0, (N, 3)).astype(np.float32)
    diffuse = g.uniform(0.0, 2.0, (N, 3)).astype(np.float32)
    specular = g.uniform(0.0, 1.0, (N, 3)).astype(np.float32)
    ambient = g.uniform(0.0, 1.0, (N, 3)).astype(np.float32)
    specular[::3] = 0.0
    # case 1 by hand: clamp(0.5 (0.6 + 0.2) + 0.1, 0.5 (0.2 + 0.2) + 0, 0.5 (1 + 0.2) + 0.9)
    base[1], diffuse[1] = (0.5, 0.5, 0.5), (0.6, 0.2, 1.0)
    specular[1], ambient[1] = (0.1, 0.0, 0.9), (0.2, 0.2, 0.2)
    gpu = run_fragment(ctx, [pack(base), pack(diffuse), pack(specular), pack(ambient)],
                       "f_out = vec4(shade_lit(in0.xyz, in1.xyz, in2.xyz, in3.xyz), 1.0);")
    cpu = twin(shading.shade_lit, base, diffuse, specular, ambient)
    float32_close(gpu.reshape(-1, 4)[:, :3], cpu, "shade_lit")
    # one white light, ks = 0, Ka = 1: section 4's clamp(base (clamp(I, 0, 1) + ambient),
    # 0, 1), bit for bit
    i = diffuse[:, 0].astype(np.float64)
    for k in range(0, N, 97):
        a = float(ambient[k, 0])
        d = min(max(float(i[k]), 0.0), 1.0)
        section4 = tuple(min(max(float(b) * (d + a), 0.0), 1.0) for b in base[k])
        new = shading.shade_lit(tuple(map(float, base[k])), (d, d, d), (0.0, 0.0, 0.0),
                                (a, a, a))
        assert section4 == new
    # the hand case on both: (0.5, 0.2, 1.0), blue clamped; 1e-6: the float32 inputs
    # (0.6 and 0.2 are not exact in float32: ~1e-8 each) and float32 arithmetic on the GPU
    np.testing.assert_allclose(cpu[1], [0.5, 0.2, 1.0], rtol=0, atol=1e-6)
    np.testing.assert_allclose(gpu.reshape(-1, 4)[1, :3], [0.5, 0.2, 1.0], rtol=0, atol=1e-6)
