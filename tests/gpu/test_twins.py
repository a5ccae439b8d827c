"""Each GLSL function of shaders/lighting.glsl against its numba twin in cpu_raster/shading.py,
and GLSL ``texture()`` against shading.sample_nearest / sample_bilinear.

A fragment shader that includes lighting.glsl reads one test case per pixel with texelFetch
from RGBA32F input textures, calls the function, and writes the result to an RGBA32F color
attachment; the result is read back as float32 and compared with the twin evaluated (in
float64) on the very same float32 inputs.

Tolerances (measured on Mesa llvmpipe, LLVM 15, moderngl 5.13):
- lambert, decode_normal: |gpu - cpu| <= 1e-6 + 4 eps32 |cpu| (float32 rounding);
  worst measured 8.3e-8 and 3.0e-8.
- perturb_normal: PERTURB_TOL below; three normalize()s and a Gram-Schmidt step in float32
  on inputs kept away from degeneracy (t at least ~6 degrees off n, |m| >= 0.5).
- nearest: the texel is exactly the twin's (compared as 8-bit values) away from texel
  boundaries; on a boundary computed in float32 it is one of the two texels either side.
- bilinear: BILINEAR_TOL = 1.5/255 below (llvmpipe filters 8-bit texels with 8-bit
  weights and rounds the result to 8 bits).
"""

from __future__ import annotations

import numpy as np
import pytest

from cpu_raster import shading
from gpu_ref.shaders import read_shader
from rasterlab.enums import Wrap, glsl_defines, member
from rasterlab.limits import MAX_LIGHTS
from rasterlab.shadow import glsl_defines as shadow_defines

SIDE = 64  # a SIDE x SIDE grid of cases per function
EPS32 = float(np.finfo(np.float32).eps)
# perturb_normal: worst measured |gpu - cpu| on llvmpipe 9.8e-7 on this grid, 0.92 of the
# plain float32 bound (1e-6 + 4 eps |cpu|), so the absolute term is doubled for headroom:
# three normalize()s (inversesqrt) and a Gram-Schmidt step, each rounding in float32. With
# no guard against degeneracy (t almost along n, |m| small) the worst seen was 2.2e-6.
PERTURB_TOL = 2e-6
# bilinear: llvmpipe filters unorm8 texels in 8-bit fixed point: weights quantized to 1/256
# (up to ~1/255 of the largest neighbour difference, per axis) and the result rounded to 8
# bits (0.5/255). Worst measured |gpu - cpu| 1.33/255 = 5.2e-3 (full-contrast checker and
# the random texture with repeat); 1/255 alone is exceeded by ~0.4% of the random cases.
BILINEAR_TOL = 1.5 / 255.0 + 1e-6

VERTEX = """#version 330 core
void main() {
    // one full-screen triangle
    vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));
    gl_Position = vec4(p, 0.0, 1.0);
}
"""


def fragment_source(n_inputs: int, body: str, extra: str = "") -> str:
    """``#version`` first, lighting.glsl, then a main() with inputs in0..in{n-1} (vec4)."""
    decls = "".join(f"uniform sampler2D u_in{k};\n" for k in range(n_inputs))
    fetch = "".join(
        f"    vec4 in{k} = texelFetch(u_in{k}, ivec2(gl_FragCoord.xy), 0);\n"
        for k in range(n_inputs)
    )
    defines = {**glsl_defines(), **shadow_defines(), "MAX_LIGHTS": str(MAX_LIGHTS)}
    return (
        "#version 330 core\n"
        + "".join(f"#define {k} {v}\n" for k, v in defines.items())
        + "#line 1 1\n"
        + read_shader("lighting.glsl")
        + "\n#line 1 2\n"
        + decls
        + extra
        + "out vec4 f_out;\nvoid main() {\n"
        + fetch
        + "    "
        + body
        + "\n}\n"
    )


def run_fragment(
    ctx,
    inputs: list[np.ndarray],
    body: str,
    extra: str = "",
    textures: dict[str, object] | None = None,
) -> np.ndarray:
    """Draw one full-screen pass; ``inputs`` are (H, W, 4) float32 arrays where [y, x] is
    texel (x, y); returns (H, W, 4) float32 with the same indexing."""
    import moderngl

    h, w = inputs[0].shape[:2]
    prog = ctx.program(
        vertex_shader=VERTEX, fragment_shader=fragment_source(len(inputs), body, extra)
    )
    texs = []
    for k, a in enumerate(inputs):
        t = ctx.texture((w, h), 4, np.ascontiguousarray(a, np.float32).tobytes(), dtype="f4")
        t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        t.use(k)
        prog[f"u_in{k}"].value = k
        texs.append(t)
    for unit, (name, t) in enumerate((textures or {}).items(), start=len(inputs)):
        t.use(unit)
        prog[name].value = unit
    out = ctx.texture((w, h), 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[out])
    vao = ctx.vertex_array(prog, [])
    previous = ctx.fbo or ctx.detect_framebuffer(0)
    try:
        fbo.use()
        ctx.viewport = (0, 0, w, h)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        fbo.clear(np.nan, np.nan, np.nan, np.nan)
        vao.render(moderngl.TRIANGLES, vertices=3)
        res = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(h, w, 4)
    finally:
        # rebind the previous framebuffer first: moderngl rebinds the bound one after
        # making a new framebuffer, and a deleted one is GL_INVALID_OPERATION
        previous.use()
        for r in [vao, fbo, out, prog, *texs]:
            r.release()
    assert ctx.error == "GL_NO_ERROR"
    return res.copy()


def pack(*vectors: np.ndarray) -> np.ndarray:
    """(N, k) float arrays, k <= 4 in total -> one (SIDE, SIDE, 4) float32 input texture."""
    cols = np.concatenate(
        [np.asarray(v, np.float32).reshape(SIDE * SIDE, -1) for v in vectors], axis=1
    )
    out = np.zeros((SIDE * SIDE, 4), np.float32)
    out[:, : cols.shape[1]] = cols
    return out.reshape(SIDE, SIDE, 4)


def twin(fn, *args: np.ndarray) -> np.ndarray:
    """The numba twin over N cases: each arg (N,) or (N, 3) float32, given as float64
    Python floats / 3-tuples (exactly the float32 values)."""
    n = len(args[0])
    rows = []
    for i in range(n):
        call = [tuple(float(x) for x in a[i]) if a.ndim == 2 else float(a[i]) for a in args]
        rows.append(fn(*call))
    return np.asarray(rows, np.float64).reshape(n, -1)


def float32_close(gpu: np.ndarray, cpu: np.ndarray, what: str, tol: float = 1e-6) -> float:
    """Assert |gpu - cpu| <= tol + 4 eps32 |cpu| everywhere; returns the worst |gpu - cpu|."""
    gpu = np.asarray(gpu, np.float64)
    diff = np.abs(gpu - cpu)
    bound = tol + 4 * EPS32 * np.abs(cpu)
    bad = ~(diff <= bound)  # NaN fails
    if bad.any():
        i = np.argwhere(bad)[0]
        pytest.fail(
            f"{what}: {int(bad.sum())} values off by more than the float32 tolerance; "
            f"worst {np.nanmax(diff):.3g}, first at {tuple(i)}: gpu {gpu[tuple(i)]!r} "
            f"cpu {cpu[tuple(i)]!r}"
        )
    return float(diff.max())


# ------------------------------------------------------------------------------------------
# inputs
# ------------------------------------------------------------------------------------------


def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


def octant_units() -> np.ndarray:
    """Unit vectors on the axes, along the diagonals of all 8 octants, and in between."""
    axes = np.concatenate([np.eye(3), -np.eye(3)])
    signs = np.array(
        [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], np.float64
    )
    diag = signs / np.sqrt(3.0)
    edge = np.concatenate([signs * [1, 1, 0], signs * [0, 1, 1], signs * [1, 0, 1]])
    edge = np.unique(edge, axis=0) / np.sqrt(2.0)
    return np.concatenate([axes, diag, edge])


def random_units(g: np.random.Generator, n: int) -> np.ndarray:
    v = g.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def unit_cases(g: np.random.Generator) -> np.ndarray:
    """SIDE * SIDE unit vectors: edge cases first, the rest random, as float32."""
    e = octant_units()
    return np.concatenate([e, random_units(g, SIDE * SIDE - len(e))]).astype(np.float32)


def with_edges(edges, randoms: np.ndarray) -> np.ndarray:
    e = np.asarray(edges, np.float64).reshape(len(edges), *randoms.shape[1:])
    return np.concatenate([e, randoms[len(e) :]]).astype(np.float32)


# ------------------------------------------------------------------------------------------
# lighting.glsl
# ------------------------------------------------------------------------------------------


def test_lambert(ctx):
    g = rng()
    n = unit_cases(g)
    # every edge vector against every other one first (all octants), then random pairs
    e = octant_units()
    pairs = np.array([(i, j) for i in range(len(e)) for j in range(len(e))])
    ln = np.concatenate([e[pairs[:, 1]], random_units(g, SIDE * SIDE)])[: SIDE * SIDE]
    n = np.concatenate([e[pairs[:, 0]], n.astype(np.float64)])[: SIDE * SIDE]
    n, ln = n.astype(np.float32), ln.astype(np.float32)
    gpu = run_fragment(
        ctx, [pack(n), pack(ln)], "f_out = vec4(lambert(in0.xyz, in1.xyz), 0.0, 0.0, 1.0);"
    )
    cpu = twin(shading.lambert, n, ln)[:, 0]
    float32_close(gpu.reshape(-1, 4)[:, 0], cpu, "lambert")
    # the exact cases are exact: l = -n on an axis gives 1, orthogonal axes give 0
    assert gpu.reshape(-1, 4)[0, 0] == -float(np.dot(e[0], e[0]))  # n = x, l = x: -1


def test_lambert_normalized(ctx):
    g = rng()
    n_cases = SIDE * SIDE
    # interpolated normals are not unit: lengths from 1e-3 to 1e3, the axes, and zero
    lengths = np.exp(g.uniform(np.log(1e-3), np.log(1e3), n_cases))[:, None]
    n = with_edges([[0, 0, 0], [2, 0, 0], [0, -0.5, 0], [0, 0, 3], [1, 1, 1]],
                   random_units(g, n_cases) * lengths)
    ln = unit_cases(g)
    gpu = run_fragment(
        ctx, [pack(n), pack(ln)],
        "f_out = vec4(lambert_normalized(in0.xyz, in1.xyz), 0.0, 0.0, 1.0);",
    )
    cpu = twin(shading.lambert_normalized, n, ln)[:, 0]
    float32_close(gpu.reshape(-1, 4)[:, 0], cpu, "lambert_normalized")
    assert gpu.reshape(-1, 4)[0, 0] == 0.0 and cpu[0] == 0.0  # n = 0
    # it is lambert of the normalized vector
    unit = n[1:] / np.linalg.norm(n[1:].astype(np.float64), axis=1, keepdims=True)
    np.testing.assert_allclose(cpu[1:], -np.sum(unit * ln[1:], axis=1), atol=1e-12)


def test_decode_normal(ctx):
    g = rng()
    n = SIDE * SIDE
    k = np.arange(256) / 255.0  # every 8-bit texel value, as the sampler gives them
    texel = g.uniform(0.0, 1.0, (n, 3))
    texel[:256] = np.stack([k, k[::-1], np.full(256, 0.5)], axis=1)
    texel[256:264] = [[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)]
    texel = texel.astype(np.float32)
    gpu = run_fragment(ctx, [pack(texel)], "f_out = vec4(decode_normal(in0.xyz), 1.0);")
    cpu = twin(shading.decode_normal, texel)
    float32_close(gpu.reshape(-1, 4)[:, :3], cpu, "decode_normal")
    # texels 0 and 1 decode to exactly -1 and +1
    assert np.array_equal(gpu.reshape(-1, 4)[256:264, :3], 2.0 * texel[256:264] - 1.0)


def perturb_cases():
    """n, t (both non-unit, t at least ~6 degrees off n), handedness +-1, m = decoded texels
    with |m| >= 0.5 (a normal map's texels decode to about unit length)."""
    g = rng()
    n_cases = SIDE * SIDE
    nn = unit_cases(g).astype(np.float64)
    scale_n = g.uniform(0.2, 5.0, (n_cases, 1))
    scale_n[:26] = 1.0
    n = nn * scale_n
    # t: a random direction with its component along n limited, then scaled
    t = random_units(g, n_cases)
    along = np.sum(t * nn, axis=1, keepdims=True)
    perp = t - along * nn
    perp /= np.linalg.norm(perp, axis=1, keepdims=True)
    angle = g.uniform(0.1, np.pi - 0.1, (n_cases, 1))  # angle between t and n
    t = (np.cos(angle) * nn + np.sin(angle) * perp) * g.uniform(0.2, 5.0, (n_cases, 1))
    hand = np.where(g.uniform(size=n_cases) < 0.5, -1.0, 1.0)
    texel = g.integers(0, 256, (n_cases, 3)) / 255.0
    m = texel * 2.0 - 1.0
    short = np.linalg.norm(m, axis=1) < 0.5
    m[short] = [0.0, 0.0, 1.0]
    corners = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
    m[:8] = corners  # texels 0 and 1 in every combination
    m[8:14] = np.concatenate([np.eye(3), -np.eye(3)])
    m[14] = [0.0, 0.0, 1.0]
    return (
        n.astype(np.float32),
        t.astype(np.float32),
        hand.astype(np.float32),
        m.astype(np.float32),
    )


def test_perturb_normal(ctx):
    n, t, hand, m = perturb_cases()
    gpu = run_fragment(
        ctx,
        [pack(n, hand), pack(t), pack(m)],
        "f_out = vec4(perturb_normal(in0.xyz, in1.xyz, in0.w, in2.xyz), 1.0);",
    )
    cpu = twin(shading.perturb_normal, n, t, hand, m)
    gpu = gpu.reshape(-1, 4)[:, :3]
    float32_close(gpu, cpu, "perturb_normal", tol=PERTURB_TOL)
    assert np.allclose(np.linalg.norm(gpu.astype(np.float64), axis=1), 1.0, atol=1e-6)


def test_perturb_normal_flat_texel_is_the_normal(ctx):
    """m = (0, 0, 1) gives normalize(n) for any tangent and handedness, on both sides."""
    n, t, hand, _ = perturb_cases()
    m = np.tile(np.float32([0.0, 0.0, 1.0]), (len(n), 1))
    gpu = run_fragment(
        ctx,
        [pack(n, hand), pack(t), pack(m)],
        "f_out = vec4(perturb_normal(in0.xyz, in1.xyz, in0.w, in2.xyz), 1.0);",
    )
    cpu = twin(shading.perturb_normal, n, t, hand, m)
    unit_n = n.astype(np.float64) / np.linalg.norm(n.astype(np.float64), axis=1, keepdims=True)
    assert np.allclose(cpu, unit_n, rtol=0, atol=1e-12)
    float32_close(gpu.reshape(-1, 4)[:, :3], cpu, "perturb_normal(m = +z)")


# ------------------------------------------------------------------------------------------
# texture sampling: texture() vs sample_nearest / sample_bilinear
# ------------------------------------------------------------------------------------------

TEX_W, TEX_H = 7, 5  # odd sizes


def sample_texture() -> np.ndarray:
    """(TEX_H, TEX_W, 3) uint8, row 0 = the bottom (v = 0), as gpu_ref uploads it."""
    return np.random.default_rng(7).integers(0, 256, (TEX_H, TEX_W, 3), dtype=np.uint8)


def gl_texture(ctx, image: np.ndarray, filt: str, wrap: str):
    """Uploaded as gpu_ref does: rows as given (bottom first), 3 components, alignment=1."""
    import moderngl

    h, w = image.shape[:2]
    tex = ctx.texture((w, h), 3, np.ascontiguousarray(image).tobytes(), alignment=1)
    f = moderngl.LINEAR if filt == "bilinear" else moderngl.NEAREST
    tex.filter = (f, f)
    tex.repeat_x = tex.repeat_y = wrap == "repeat"
    return tex


def sample_on_gpu(ctx, image, filt, wrap, uv: np.ndarray) -> np.ndarray:
    """texture() at (N, 2) float32 uv (N = SIDE * SIDE): (N, 3) float32."""
    tex = gl_texture(ctx, image, filt, wrap)
    try:
        out = run_fragment(
            ctx,
            [pack(uv)],
            "f_out = vec4(texture(u_tex, in0.xy).rgb, 1.0);",
            extra="uniform sampler2D u_tex;\n",
            textures={"u_tex": tex},
        )
    finally:
        tex.release()
    return out.reshape(-1, 4)[:, :3]


def sample_on_cpu(image, filt, wrap, uv: np.ndarray) -> np.ndarray:
    flat = np.ascontiguousarray(image.reshape(-1, 3))
    fn = shading.sample_bilinear if filt == "bilinear" else shading.sample_nearest
    code = int(member(Wrap, wrap))
    h, w = image.shape[:2]
    return np.array([fn(flat, 0, w, h, float(u), float(v), code) for u, v in uv], np.float64)


def random_uv(g: np.random.Generator, n: int) -> np.ndarray:
    """uv in -2.3 .. 3.1 (negative, inside, > 1), plus texel centers and the corners."""
    uv = g.uniform(-2.3, 3.1, (n, 2))
    cu = (np.arange(-TEX_W, 2 * TEX_W) + 0.5) / TEX_W
    cv = (np.arange(-TEX_H, 2 * TEX_H) + 0.5) / TEX_H
    centers = np.stack(np.meshgrid(cu, cv), -1).reshape(-1, 2)
    uv[: len(centers)] = centers
    return uv.astype(np.float32)


def distance_to_boundary(uv: np.ndarray, filt: str) -> np.ndarray:
    """Per case, the smaller distance (in texels) of u·w, v·h to where the sampled texels
    change: integers for nearest, half-integers for bilinear's indices."""
    shift = 0.5 if filt == "bilinear" else 0.0
    s = uv.astype(np.float64) * [TEX_W, TEX_H] - shift
    return np.min(np.abs(s - np.round(s)), axis=1)


@pytest.mark.parametrize("wrap", ["repeat", "clamp"])
def test_nearest_matches_sample_nearest(ctx, wrap):
    image = sample_texture()
    uv = random_uv(np.random.default_rng(11), SIDE * SIDE)
    away = distance_to_boundary(uv, "nearest") > 1e-3
    assert away.sum() > 0.95 * len(uv)
    uv[~away] = [0.5 / TEX_W, 0.5 / TEX_H]  # replaced by the first texel's center
    gpu = sample_on_gpu(ctx, image, "nearest", wrap, uv)
    cpu = sample_on_cpu(image, "nearest", wrap, uv)
    # the same texel exactly (8-bit values); the float value within unorm8 conversion
    assert np.array_equal(np.rint(gpu * 255.0), np.rint(cpu * 255.0))
    assert np.max(np.abs(gpu - cpu)) <= 1e-7


@pytest.mark.parametrize("filt", ["nearest", "bilinear"])
@pytest.mark.parametrize("wrap", ["repeat", "clamp"])
def test_sampling_on_texel_boundaries(ctx, filt, wrap):
    """uv exactly on texel boundaries k/w (bilinear: (k + 1/2)/w, where its indices change),
    rounded to float32. Nearest: either texel next to the boundary (float32 k/w may fall
    on either side, and the GPU's u·w may round differently from the twin's float64 one).
    Bilinear is continuous there: within BILINEAR_TOL of the twin (worst measured 0.94/255).
    Measured on llvmpipe: with CLAMP_TO_EDGE every boundary sample was the twin's texel;
    with REPEAT about 10% (419 of 4096) were the other one (it wraps before scaling)."""
    image = sample_texture()
    shift = 0.5 if filt == "bilinear" else 0.0
    ku = (np.arange(-TEX_W, 2 * TEX_W + 1) + shift) / TEX_W
    kv = (np.arange(-TEX_H, 2 * TEX_H + 1) + shift) / TEX_H
    g = np.random.default_rng(3)
    n = SIDE * SIDE
    uv = g.uniform(-1.0, 2.0, (n, 2))
    half = n // 2
    uv[:half, 0] = g.choice(ku, half)  # u on a boundary
    uv[half:, 1] = g.choice(kv, n - half)  # v on a boundary
    uv[: len(ku), 1] = 0.5 / TEX_H  # ... and one row of exact corners below
    uv = uv.astype(np.float32)
    gpu = sample_on_gpu(ctx, image, filt, wrap, uv)
    if filt == "bilinear":
        cpu = sample_on_cpu(image, filt, wrap, uv)
        assert np.max(np.abs(gpu - cpu)) <= BILINEAR_TOL
        return
    d = np.float64(1e-4)  # a tenth of a texel's thousandth either side
    lo = sample_on_cpu(image, filt, wrap, uv.astype(np.float64) - [d / TEX_W, d / TEX_H])
    hi = sample_on_cpu(image, filt, wrap, uv.astype(np.float64) + [d / TEX_W, d / TEX_H])
    mid = sample_on_cpu(image, filt, wrap, uv)
    g8 = np.rint(gpu * 255.0)
    ok = np.zeros(n, bool)
    # on a boundary of u only (or v only) the sample is one of the texels either side;
    # at corners (both on a boundary) any of the four: checked against lo, hi and mixes
    for cand in (lo, hi, mid):
        ok |= np.all(g8 == np.rint(cand * 255.0), axis=1)
    for du, dv in ((-d, d), (d, -d)):
        mixed = sample_on_cpu(image, filt, wrap, uv.astype(np.float64) + [du / TEX_W, dv / TEX_H])
        ok |= np.all(g8 == np.rint(mixed * 255.0), axis=1)
    assert ok.all(), f"{int((~ok).sum())} boundary samples match no neighbouring texel"


def checker() -> np.ndarray:
    """Full contrast (0 / 255) between every pair of neighbours: the worst case for 8-bit
    filter weights."""
    c = (np.add.outer(np.arange(TEX_H), np.arange(TEX_W)) % 2 * 255).astype(np.uint8)
    return np.repeat(c[..., None], 3, axis=2)


@pytest.mark.parametrize("which", ["random", "checker"])
@pytest.mark.parametrize("wrap", ["repeat", "clamp"])
def test_bilinear_matches_sample_bilinear(ctx, wrap, which):
    image = sample_texture() if which == "random" else checker()
    uv = random_uv(np.random.default_rng(12), SIDE * SIDE)
    gpu = sample_on_gpu(ctx, image, "bilinear", wrap, uv)
    cpu = sample_on_cpu(image, "bilinear", wrap, uv)
    worst = float(np.max(np.abs(gpu - cpu)))
    assert worst <= BILINEAR_TOL, f"worst bilinear difference {worst:.3g}"
    # at texel centers (u·w - 1/2 integral) the weights are 0 and 1: the texel itself
    s = uv.astype(np.float64) * [TEX_W, TEX_H] - 0.5
    centers = np.all(np.abs(s - np.round(s)) < 1e-5, axis=1)
    assert centers.sum() >= 100
    assert np.array_equal(np.rint(gpu[centers] * 255), np.rint(cpu[centers] * 255))
