"""The course mode on OpenGL (docs/contract.md §7): the labs' pictures from the very arrays
the CPU draws (:func:`rasterlab.course.conventions.prepare_course`).

- fill: the camera-space corners of the faces the labs draw (near and culling decided in
  numpy by the same per-face sign, :func:`rasterlab.course.conventions.drawn_faces`; GL culling is
  off) through a projection made in numpy that is the labs' u = fx x/z + cx,
  v = fy y/z + cy shifted by half a pixel, so GL's pixel centers are the labs' integer
  pixels and GL's bottom-up rows are the labs' v; ``noperspective`` attributes; the
  camera z interpolated in screen space as the depth (``gl_FragDepth``, mapped linearly
  from the drawn z range into [0, 1], test LESS); the labs' truncation to 8 bits.
- wireframe / points: GL lines and points between the labs' integer end points
  (int(u), int(v)), in file order, no depth test.

What it cannot do exactly is the tolerance of its conformance cases
(:mod:`rasterlab.conformance.cases`): GL's top-left rule and 1/256-pixel snapping instead of
inclusive edges at exact positions, float32 instead of float64, GL's diamond-exit lines
instead of Bresenham.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rasterlab.course.conventions import CoursePrepared, drawn_faces, face_normals, project
from rasterlab.enums import Mode, glsl_defines
from rasterlab.frame import Frame

from .shaders import ShaderError, explain, read_shader

LIBRARY = "course.glsl"
DEPTH_MARGIN = 1.0 / 16.0  # the drawn z range maps into [1/16, 15/16] of the depth range
MAX_PAD = 4096  # px of viewport beyond each side of the image (see viewport_pad)


def course_projection(prep: CoursePrepared, pad: int = 0) -> np.ndarray:
    """(4, 4) float64: camera space -> clip space with window x = u + 1/2, y = v + 1/2
    (GL's window y counts from the bottom, like the labs' v) for the viewport
    (-pad, -pad, width + 2 pad, height + 2 pad); clip z = 0 (the depth is written by the
    fragment shader), w = z (perspective) or 1 ("scale")."""
    w, h = prep.width + 2 * pad, prep.height + 2 * pad
    ax, bx = 2.0 * prep.fx / w, 2.0 * (prep.cx + 0.5 + pad) / w - 1.0
    ay, by = 2.0 * prep.fy / h, 2.0 * (prep.cy + 0.5 + pad) / h - 1.0
    if prep.perspective:
        return np.array([[ax, 0, bx, 0], [0, ay, by, 0], [0, 0, 0, 0], [0, 0, 1, 0]], float)
    return np.array([[ax, 0, 0, bx], [0, ay, 0, by], [0, 0, 0, 0], [0, 0, 0, 1]], float)


def pixel_to_ndc(width: int, height: int, pad: int = 0) -> np.ndarray:
    """(4, 4) float64: the integer pixel (x, y) (y from the bottom) -> NDC of its center,
    for the viewport of :func:`course_projection`."""
    w, h = width + 2 * pad, height + 2 * pad
    return np.array([[2.0 / w, 0, 0, (2.0 * pad + 1.0) / w - 1.0],
                     [0, 2.0 / h, 0, (2.0 * pad + 1.0) / h - 1.0],
                     [0, 0, 1, 0], [0, 0, 0, 1]], float)


def viewport_pad(ctx, width: int, height: int) -> int:
    """How far the viewport reaches beyond the image on each side (pixels): GL then clips
    only triangles that reach beyond it, and llvmpipe's clipper, which loses the
    ``noperspective`` varyings of the triangles it cuts (docs/conformance.md), leaves
    the others alone."""
    try:
        most = int(min(ctx.info["GL_MAX_VIEWPORT_DIMS"]))
    except (KeyError, TypeError, ValueError):
        most = max(width, height)
    return max(0, min(MAX_PAD, (most - max(width, height)) // 2))


def _program(ctx, vert: str, frag: str, folder: Path | None, library: bool):
    import moderngl

    defines = [f"#define {k} {v}" for k, v in glsl_defines().items()]  # SHADING_FLAT, ...
    parts_v = ["#version 330 core", *defines]
    parts_f = ["#version 330 core", *defines]
    files: list[Path] = []
    from rasterlab.paths import shaders_dir

    folder = folder or shaders_dir()
    if library:
        files.append(folder / LIBRARY)
        lib = read_shader(LIBRARY, folder)
        parts_v += ["#line 1 1", lib]
        parts_f += ["#line 1 1", lib]
    n = len(files) + 1
    vs = "\n".join(parts_v + [f"#line 1 {n}", read_shader(vert, folder)]) + "\n"
    fs = "\n".join(parts_f + [f"#line 1 {n}", read_shader(frag, folder)]) + "\n"
    try:
        return ctx.program(vertex_shader=vs, fragment_shader=fs)
    except moderngl.Error as e:
        log = str(e)
        stage = next((ln.strip() for ln in log.splitlines()
                      if ln.strip() in ("vertex_shader", "fragment_shader")), "")
        path, line, message = explain(log, files + [folder / (frag if stage ==
                                                              "fragment_shader" else vert)])
        raise ShaderError(f"shader does not compile: {message}", path, line) from None


def _set(prog, name: str, value) -> None:
    if name in prog:
        if isinstance(value, bytes):
            prog[name].write(value)
        else:
            prog[name].value = value


def _matrix(m: np.ndarray) -> bytes:
    return np.ascontiguousarray(m.T, np.float32).tobytes()  # GL is column-major


def _textures(ctx, prep: CoursePrepared) -> list:
    out = []
    made: dict[int, object] = {}
    for off, w, h in prep.tex_rows:
        if w == 0:
            out.append(None)
            continue
        if int(off) not in made:
            data = prep.texels[off: off + w * h]
            tex = ctx.texture((int(w), int(h)), 3, np.ascontiguousarray(data).tobytes(),
                              alignment=1)
            made[int(off)] = tex
        out.append(made[int(off)])
    return out


def draw_course(ctx, prep: CoursePrepared, shader_dir: Path | None = None) -> Frame:
    """Draw a course scene with ``ctx`` (a moderngl context, made current by the caller)
    and read back the Frame (row 0 at the top, the labs' final flip). Depth: the camera
    z of the pixel's triangle (0 where none, and in the line and point modes)."""
    import moderngl

    from .context import create_target

    w, h = prep.width, prep.height
    target = create_target(ctx, w, h)
    fbo = target.fbo
    release: list = []
    try:
        fbo.use()
        pad = viewport_pad(ctx, w, h)
        ctx.viewport = (-pad, -pad, w + 2 * pad, h + 2 * pad)
        ctx.disable(moderngl.BLEND)
        ctx.disable(moderngl.CULL_FACE)
        bg = prep.background.astype(np.float64) / 255.0
        fbo.clear(red=bg[0], green=bg[1], blue=bg[2], alpha=0.0, depth=1.0)
        z_lo = z_scale = 0.0
        if prep.mode == Mode.FILL:
            keep = drawn_faces(prep)
            faces = prep.faces[keep]
            corners = prep.vertices[faces]  # (K, 3, 3)
            z_lo, z_hi = (float(corners[..., 2].min()), float(corners[..., 2].max())) \
                if len(faces) else (0.0, 1.0)
            span = max(z_hi - z_lo, 1e-30)
            z_scale = (1.0 - 2.0 * DEPTH_MARGIN) / span
            z_lo -= DEPTH_MARGIN / z_scale
            fn = np.broadcast_to(face_normals(prep)[keep][:, None, :], corners.shape)
            data = np.concatenate([corners, prep.normals[keep], prep.uvs[keep], fn], axis=2)
            vbo = ctx.buffer(np.ascontiguousarray(data, np.float32).tobytes())
            prog = _program(ctx, "course.vert", "course.frag", shader_dir, True)
            vao = ctx.vertex_array(prog, [(vbo, "3f 3f 2f 3f", "a_pos", "a_normal", "a_uv",
                                           "a_face_normal")], skip_errors=True)
            release += [vao, vbo, prog]
            textures = _textures(ctx, prep)
            release += [t for t in {id(t): t for t in textures if t is not None}.values()]
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.depth_func = "<"
            _set(prog, "u_proj", _matrix(course_projection(prep, pad)))
            _set(prog, "u_light", tuple(float(x) for x in prep.light))
            _set(prog, "u_depth", (z_lo, z_scale))
            _set(prog, "u_texture", 0)
            counts = np.bincount(prep.tri_object[keep], minlength=len(prep.shading))
            first = 0
            for o, count in enumerate(counts):
                if count:
                    _set(prog, "u_shading", int(prep.shading[o]))
                    _set(prog, "u_color", tuple(float(c) for c in prep.color[o]))
                    _set(prog, "u_has_texture", textures[o] is not None)
                    if textures[o] is not None:
                        textures[o].use(0)
                    vao.render(moderngl.TRIANGLES, vertices=3 * int(count), first=3 * first)
                first += int(count)
        else:
            ctx.disable(moderngl.DEPTH_TEST)
            u, v = project(prep)
            lim = 1e5 + max(w, h)
            ok = (np.abs(u) <= lim) & (np.abs(v) <= lim)
            pix = np.stack([np.trunc(np.where(ok, u, 0)), np.trunc(np.where(ok, v, 0))], 1)
            if prep.mode == Mode.WIREFRAME:
                keep = np.ones(len(prep.faces), bool)
                if prep.perspective:
                    keep = np.all(prep.vertices[prep.faces, 2] > prep.near, axis=1)
                edges = prep.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 3, 2)  # (F, 3, 2)
                good = keep[:, None] & ok[edges].all(axis=2)
                owner = np.repeat(prep.tri_object, 3).reshape(-1, 3)
                idx, own = edges[good], owner[good]
                prim = moderngl.LINES
            else:
                good = ok & ((prep.vertices[:, 2] > prep.near) if prep.perspective else True)
                idx, own = np.nonzero(good)[0][:, None], prep.vertex_object[good]
                prim = moderngl.POINTS
            data = pix[idx].reshape(-1, 2)
            prog = _program(ctx, "course_lines.vert", "course_lines.frag", shader_dir, False)
            release.append(prog)
            _set(prog, "u_pixel_to_ndc", _matrix(pixel_to_ndc(w, h, pad)))
            if len(data):
                vbo = ctx.buffer(np.ascontiguousarray(data, np.float32).tobytes())
                vao = ctx.vertex_array(prog, [(vbo, "2f", "a_pixel")])
                release += [vao, vbo]
                per = idx.shape[1]
                # one draw per run of one object's primitives, in file order
                change = np.flatnonzero(np.diff(own)) + 1
                starts = np.r_[0, change]
                ends = np.r_[change, len(own)]
                for s, e in zip(starts, ends, strict=True):
                    _set(prog, "u_color", tuple(float(c) for c in prep.color[own[s]]))
                    vao.render(prim, vertices=per * int(e - s), first=per * int(s))
        rgba = np.frombuffer(fbo.read(components=4, alignment=1), np.uint8)
        rgba = rgba.reshape(h, w, 4)[::-1]  # bottom-up rows (the labs' v) -> the final flip
        drawn = np.ascontiguousarray(rgba[..., 3] > 0)
        depth = np.zeros((h, w), np.float32)
        if prep.mode == Mode.FILL:
            raw = fbo.read(components=1, attachment=-1, dtype="f4", alignment=1)
            win = np.frombuffer(raw, np.float32).reshape(h, w)[::-1].astype(np.float64)
            depth = np.where(drawn, win / z_scale + z_lo, 0.0).astype(np.float32)
        err = ctx.error
        if err != "GL_NO_ERROR":
            raise RuntimeError(f"OpenGL error after drawing the course scene: {err}")
        return Frame(color=np.ascontiguousarray(rgba[..., :3]), depth=depth, coverage=drawn)
    finally:
        for r in release:
            r.release()
        target.release()
