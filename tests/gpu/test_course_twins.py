"""Each GLSL function of shaders/course.glsl against its numba twin of the same name in
cpu_raster/course.py, on one float32 case per pixel (the harness of test_twins.py).

Tolerances (llvmpipe, float32 GLSL against float64 twins on the same float32 inputs):
- course_cos: |gpu - cpu| <= 1e-6 + 4 eps32 |cpu| normalised; for the unnormalised dot
  product the same bound relative to |n| |l|.
- course_texel, course_quantize: exact away from integer boundaries (they truncate): the
  inputs are kept at least 1e-3 from an integer, where float32 cannot change int().
"""

from __future__ import annotations

import numpy as np

from cpu_raster import course
from gpu_ref.shaders import read_shader
from tests.gpu.test_twins import EPS32, SIDE, VERTEX, pack

N = SIDE * SIDE


def run(ctx, inputs, body: str) -> np.ndarray:
    import moderngl

    decls = "".join(f"uniform sampler2D u_in{k};\n" for k in range(len(inputs)))
    fetch = "".join(f"    vec4 in{k} = texelFetch(u_in{k}, ivec2(gl_FragCoord.xy), 0);\n"
                    for k in range(len(inputs)))
    fs = ("#version 330 core\n#line 1 1\n" + read_shader("course.glsl") + "\n#line 1 2\n"
          + decls + "out vec4 f_out;\nvoid main() {\n" + fetch + "    " + body + "\n}\n")
    prog = ctx.program(vertex_shader=VERTEX, fragment_shader=fs)
    texs = []
    for k, a in enumerate(inputs):
        t = ctx.texture((SIDE, SIDE), 4, np.ascontiguousarray(a, np.float32).tobytes(),
                        dtype="f4")
        t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        t.use(k)
        prog[f"u_in{k}"].value = k
        texs.append(t)
    out = ctx.texture((SIDE, SIDE), 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[out])
    vao = ctx.vertex_array(prog, [])
    previous = ctx.fbo or ctx.detect_framebuffer(0)
    try:
        fbo.use()
        ctx.viewport = (0, 0, SIDE, SIDE)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        fbo.clear(np.nan, np.nan, np.nan, np.nan)
        vao.render(moderngl.TRIANGLES, vertices=3)
        res = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)
    finally:
        previous.use()
        for r in [vao, fbo, out, prog, *texs]:
            r.release()
    assert ctx.error == "GL_NO_ERROR"
    return res.reshape(N, 4).astype(np.float64)


def test_course_cos(ctx):
    g = np.random.default_rng(7)
    n = (g.normal(size=(N, 3)) * g.uniform(0.1, 3.0, (N, 1))).astype(np.float32)
    lt = (g.normal(size=(N, 3)) * g.uniform(0.1, 3.0, (N, 1))).astype(np.float32)
    n[:8] = 0.0  # a degenerate triangle's zero normal: cos 0 on both (not NaN)
    got = run(ctx, [pack(n), pack(lt)],
              "f_out = vec4(course_cos(in0.xyz, in1.xyz, true), "
              "course_cos(in0.xyz, in1.xyz, false), 0.0, 0.0);")
    n64, l64 = n.astype(np.float64), lt.astype(np.float64)
    for col, normalized in ((0, True), (1, False)):
        want = np.array([course.course_cos(*a, *b, normalized)
                         for a, b in zip(n64, l64, strict=True)])
        scale = 1.0 if normalized else np.linalg.norm(n64, axis=1) * np.linalg.norm(l64, axis=1)
        bound = (1e-6 + 4 * EPS32 * np.abs(want)) * scale + 4 * EPS32 * scale
        assert np.all(np.abs(got[:, col] - want) <= bound), np.abs(got[:, col] - want).max()
    assert not got[:8, :2].any() and not np.isnan(got[:, :2]).any()


def test_course_texel(ctx):
    g = np.random.default_rng(8)
    n = g.integers(1, 300, N).astype(np.float32)
    s = g.uniform(-40.0, 340.0, N)
    s = np.where(np.abs(s - np.round(s)) < 1e-3, s + 0.01, s)
    s[:6] = [np.nan, -0.5, -1.5, 299.9, 1e9, -1e9]
    s = s.astype(np.float32)
    got = run(ctx, [pack(np.stack([s, n], 1))],
              "f_out = vec4(float(course_texel(in0.x, int(in0.y))), 0.0, 0.0, 0.0);")
    want = np.array([course.course_texel(float(a), int(b)) for a, b in zip(s, n, strict=True)])
    assert np.array_equal(got[:, 0], want)


def test_course_quantize(ctx):
    g = np.random.default_rng(9)
    v = g.uniform(-600.0, 900.0, (N, 3))
    v = np.where(np.abs(v - np.round(v)) < 1e-3, v + 0.01, v)
    v[0] = [np.nan, 255.5, -0.5]
    v = v.astype(np.float32)
    for clamp_it in (True, False):
        got = run(ctx, [pack(v)], f"f_out = vec4(course_quantize(in0.xyz, "
                                  f"{'true' if clamp_it else 'false'}), 0.0);")
        want = np.array([[course.course_quantize(float(x), clamp_it) for x in row]
                         for row in v])
        assert np.array_equal(got[:, :3], want), clamp_it
