"""The OpenGL passes (:class:`GpuRenderer`) behind ``gpu_ref.render(scene) -> Frame`` (in
:mod:`gpu_ref.backend`): the same prepared arrays as the CPU backend.

The scene is prepared once in numpy by :func:`rasterlab.prepare.prepare_scene` (the very
arrays the CPU rasterizer draws); this module only uploads them, sets the GL state that
docs/contract.md §4 asks for, draws every object in order into one z-buffer, and reads back.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rasterlab.enums import Cull, Filter, Interpolation, Shading, Wrap
from rasterlab.frame import Frame, frame_from_buffers
from rasterlab.prepare import Prepared, face_centers

from .context import create_context, create_target, renderer_name
from .shaders import compile_program, variant_defines
from .shadow import draw_shadow_maps, read_shadow_maps, shadow_target


def vertex_data(prep: Prepared) -> np.ndarray:
    """Interleaved corners (F * 3, 18) float32: world xyz, normal xyz, uv, tangent xyzw,
    face normal xyz and face center xyz (the same for a triangle's three corners)."""
    f = len(prep.world)
    face = np.broadcast_to(prep.face_normals[:, None, :], (f, 3, 3))
    center = np.broadcast_to(face_centers(prep.world)[:, None, :], (f, 3, 3))
    return np.ascontiguousarray(
        np.concatenate([prep.world, prep.normals, prep.uvs, prep.tangents, face, center],
                       axis=2),
        dtype=np.float32,
    ).reshape(-1, 18)


@dataclass
class Uploaded:
    """A Prepared on this GPU: the GL objects its draws use.

    vaos:        per (shading mode in the scene, maps): (program, vertex array) over the
                 one buffer, made when first drawn (:meth:`GpuRenderer._vao`)
    textures:    per object: (texture, normal map, specular map) (a white 1x1 for none)
    shadow_vao:  the shadow pass's vertex array (world xyz only), None without shadows
    n_indices:   3 * F, the corners drawn
    owned:       every GL object made for it, released with it
    """

    vaos: dict[tuple[Shading, bool], tuple[object, object]]
    textures: list[tuple[object, object, object]]
    shadow_vao: object | None
    n_indices: int
    vbo: object
    ibo: object
    owned: list = field(default_factory=list)

    def release(self) -> None:
        for r in self.owned:
            r.release()
        self.owned.clear()


class GpuRenderer:
    """A GL context with its compiled programs and uploaded scenes.

    ``draw(prepared)`` uploads a Prepared the first time it sees it (kept until
    :meth:`release`), so repeated draws of one scene pay only for drawing and readback.
    Use as a context manager, or call :meth:`release`.
    """

    def __init__(self, shader_dir: Path | None = None) -> None:
        self.ctx = create_context()
        self.shader_dir = shader_dir
        self.max_texture_size = int(self.ctx.info["GL_MAX_TEXTURE_SIZE"])
        self._programs: dict[str, object] = {}
        self._uploaded: dict[tuple[int, int, int], tuple[Prepared, Uploaded]] = {}
        self._targets: dict[tuple[int, int], object] = {}
        self._shadow_targets: dict[tuple[int, int], object] = {}
        self._no_shadow = None  # a 1x1 float texture bound where a scene has no shadows

    @property
    def renderer(self) -> str:
        return renderer_name(self.ctx)

    def __enter__(self) -> GpuRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def release(self) -> None:
        with self.ctx:
            self._release_resources()
        self.ctx.release()

    def _release_resources(self) -> None:
        for _, res in self._uploaded.values():
            res.release()
        for t in (*self._targets.values(), *self._shadow_targets.values()):
            t.release()
        if self._no_shadow is not None:
            self._no_shadow.release()
            self._no_shadow = None
        for p in self._programs.values():
            p.release()
        self._uploaded.clear()
        self._targets.clear()
        self._shadow_targets.clear()
        self._programs.clear()

    def program(self, interpolation: Interpolation, shading: Shading = Shading.PHONG,
                n_lights: int = 1, n_shadows: int = 0, maps: bool = False):
        """mesh.vert + mesh.frag compiled for one variant: the interpolation, the shading
        mode of the objects it draws, the scene's number of lights and of shadow maps
        (constants of the shaders, see mesh.vert), and whether it writes the maps."""
        key = (Interpolation(interpolation), Shading(shading), int(n_lights), int(n_shadows),
               bool(maps))
        if key not in self._programs:
            self._programs[key] = compile_program(
                self.ctx, variant_defines(*key), self.shader_dir)
        return self._programs[key]

    def shadow_program(self):
        """shadow.vert + shadow.frag (the shadow maps' pass)."""
        if "shadow" not in self._programs:
            self._programs["shadow"] = compile_program(self.ctx, {}, self.shader_dir,
                                                       ("shadow.vert", "shadow.frag"))
        return self._programs["shadow"]

    def _texture(self, image: np.ndarray | None, filt: Filter, wrap: Wrap, what: str):
        import moderngl

        if image is None:
            image = np.full((1, 1, 3), 255, np.uint8)
        h, w = image.shape[:2]
        if max(w, h) > self.max_texture_size:
            from PIL import Image as PILImage

            s = self.max_texture_size / max(w, h)
            size = (max(1, int(w * s)), max(1, int(h * s)))
            warnings.warn(
                f"{what} of {w}x{h} exceeds GL_MAX_TEXTURE_SIZE {self.max_texture_size}; "
                f"downscaled to {size[0]}x{size[1]} on the GPU backend",
                stacklevel=3,
            )
            image = np.asarray(PILImage.fromarray(image).resize(size, PILImage.BILINEAR))
            h, w = image.shape[:2]
        # rows are already bottom-up (row 0 = v 0), which is GL's texture row order
        tex = self.ctx.texture((w, h), 3, np.ascontiguousarray(image).tobytes(), alignment=1)
        f = moderngl.LINEAR if filt == Filter.BILINEAR else moderngl.NEAREST
        tex.filter = (f, f)
        tex.repeat_x = tex.repeat_y = wrap == Wrap.REPEAT
        return tex

    def _upload(self, prep: Prepared) -> Uploaded:
        """``prep``'s geometry and textures on this GPU, uploaded the first time they are
        seen: kept by the arrays themselves (the corners, normals and objects), so the
        views of one prepared scene (:func:`rasterlab.views.view_prepared`, which shares
        them) upload once."""
        key = (id(prep.world), id(prep.normals), id(prep.objects))
        if key in self._uploaded:
            held, res = self._uploaded[key]
            if held.world is prep.world and held.normals is prep.normals \
                    and held.objects is prep.objects:
                return res
        vbo = self.ctx.buffer(vertex_data(prep).tobytes())
        # indexed draws of the corners in order: llvmpipe (Mesa 22.3) dropped a whole
        # non-indexed draw of three triangles whose last one had zero area
        # (tests/data/obj/empty_fields.obj, with the variant programs); drawn through an
        # index buffer the same corners give the same pixels as everywhere else. (An empty
        # buffer cannot be made: one index, never drawn.)
        n_indices = 3 * len(prep.world)
        ibo = self.ctx.buffer(np.arange(max(n_indices, 1), dtype=np.int32).tobytes())
        uploaded: dict[int, object] = {}  # one GL texture per image array (None: white)

        def texture(image: np.ndarray | None, what: str):
            if id(image) not in uploaded:
                uploaded[id(image)] = self._texture(image, prep.filter, prep.wrap, what)
            return uploaded[id(image)]

        textures = [(texture(o.texture, "texture"), texture(o.normal_map, "normal map"),
                     texture(o.specular_map, "specular map")) for o in prep.objects]
        release = [vbo, ibo, *uploaded.values()]
        shadow_vao = None
        if prep.shadow_view_proj is not None and len(prep.shadow_view_proj):
            # the same buffer, world xyz only (the other 15 floats of a corner skipped)
            shadow_vao = self.ctx.vertex_array(self.shadow_program(),
                                               [(vbo, "3f 60x", "a_world")],
                                               index_buffer=ibo, index_element_size=4)
            release.append(shadow_vao)
        res = Uploaded({}, textures, shadow_vao, n_indices, vbo, ibo, release)
        if key in self._uploaded:  # the ids of arrays that are gone, reused
            self._uploaded.pop(key)[1].release()
        self._uploaded[key] = (prep, res)
        return res

    def _vao(self, prep: Prepared, res: Uploaded, shading: Shading, maps: bool):
        """(program, vertex array) of the variant that draws ``prep``'s objects of one
        shading mode, with or without the maps, over its uploaded buffer."""
        key = (Shading(shading), bool(maps))
        if key not in res.vaos:
            n_shadows = 0 if prep.shadow_view_proj is None else len(prep.shadow_view_proj)
            prog = self.program(prep.interpolation, shading, len(prep.lights), n_shadows, maps)
            vao = self.ctx.vertex_array(
                prog,
                [(res.vbo, "3f 3f 2f 4f 3f 3f", "a_world", "a_normal", "a_uv", "a_tangent",
                  "a_face_normal", "a_face_center")],
                index_buffer=res.ibo, index_element_size=4, skip_errors=True,
            )
            res.owned.insert(0, vao)  # released before the buffers
            res.vaos[key] = (prog, vao)
        return res.vaos[key]

    def _target(self, w: int, h: int, maps: bool = False):
        if (w, h, maps) not in self._targets:
            self._targets[(w, h, maps)] = create_target(self.ctx, w, h, maps)
        return self._targets[(w, h, maps)]

    def _shadow_pass(self, prep: Prepared, res: Uploaded):
        """The shadow pass: draw ``prep``'s shadow maps into their target, returned (None
        without shadows, when the 1x1 stand-in texture is bound instead)."""
        target = None
        n = 0 if prep.shadow_view_proj is None else len(prep.shadow_view_proj)
        if n:
            key = (int(prep.shadow_map_size), n)
            if key not in self._shadow_targets:
                self._shadow_targets[key] = shadow_target(self.ctx, prep, self.max_texture_size)
            target = self._shadow_targets[key]
            draw_shadow_maps(self.ctx, self.shadow_program(), res.shadow_vao, prep, target,
                             res.n_indices)
            return target
        if self._no_shadow is None:
            self._no_shadow = self.ctx.texture((1, 1), 1, np.ones(1, np.float32).tobytes(),
                                               dtype="f4")
        return None

    def shadow_maps(self, prep: Prepared) -> np.ndarray:
        """(N, S, S) float32 ``prep``'s shadow maps as this GPU draws them, rows from the
        bottom (as :func:`cpu_raster.shadow.shadow_maps`)."""
        with self.ctx:
            target = self._shadow_pass(prep, self._upload(prep))
            n = 0 if target is None else len(prep.shadow_view_proj)
            size = int(prep.shadow_map_size)
            if target is None:
                return np.empty((0, size, size), np.float32)
            return read_shadow_maps(target, n, size)

    def draw(self, prep: Prepared, maps: bool = True) -> Frame:
        """Draw prepared arrays and read back a Frame (row 0 at the top): the passes of
        :meth:`_upload` (once per geometry), :meth:`_shadow_pass`, :meth:`_forward_pass`
        and :meth:`_readback`; ``maps``: the object id and normal too (extra render
        targets, docs/contract.md §11)."""
        with self.ctx:  # this renderer's context, whichever another renderer made current
            res = self._upload(prep)
            shadows = self._shadow_pass(prep, res)
            fbo = self._forward_pass(prep, res, shadows, maps)
            return self._readback(prep, fbo, maps)

    def _forward_pass(self, prep: Prepared, res: Uploaded, shadows, maps: bool = False
                      ) -> object:
        """The forward pass: every object, in order, into one z-buffer, with the GL state
        docs/contract.md §4 asks for; returns the framebuffer drawn into."""
        import moderngl

        ctx = self.ctx
        fbo = self._target(prep.width, prep.height, maps).fbo
        fbo.use()
        ctx.viewport = (0, 0, prep.width, prep.height)
        ctx.disable(moderngl.BLEND)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        ctx.front_face = "ccw"  # a mirrored object's corners come reordered (prepare)
        if prep.cull == Cull.BACK:
            ctx.enable(moderngl.CULL_FACE)
            ctx.cull_face = "back"  # moderngl starts with "front_and_back"
        else:
            ctx.disable(moderngl.CULL_FACE)
        bg = np.asarray(prep.background, np.float64) / 255.0
        fbo.clear(red=bg[0], green=bg[1], blue=bg[2], alpha=0.0, depth=1.0)
        (self._no_shadow if shadows is None else shadows.texture).use(3)
        programs = {s: self._vao(prep, res, s, maps)
                    for s in dict.fromkeys(Shading(o.shading) for o in prep.objects)}
        for prog, _ in programs.values():  # the scene's uniforms, in each program
            _set_scene_uniforms(prog, prep)
        for k, (obj, (tex, nmap, smap)) in enumerate(zip(prep.objects, res.textures,
                                                         strict=True)):
            if obj.count == 0:
                continue
            prog, vao = programs[Shading(obj.shading)]
            _set_object_uniforms(prog, prep, obj)
            _set(prog, "u_object", k)
            tex.use(0)
            nmap.use(1)
            smap.use(2)
            vao.render(moderngl.TRIANGLES, vertices=3 * obj.count, first=3 * obj.first)
        return fbo

    def _readback(self, prep: Prepared, fbo, maps: bool = False) -> Frame:
        """The readback: color and depth of ``fbo`` (and its maps) as a Frame (row 0 at
        the top)."""
        rgba = np.frombuffer(fbo.read(components=4, alignment=1), np.uint8)
        rgba = rgba.reshape(prep.height, prep.width, 4)[::-1]
        raw = fbo.read(components=1, attachment=-1, dtype="f4", alignment=1)
        zbuf = np.frombuffer(raw, np.float32)
        zbuf = zbuf.reshape(prep.height, prep.width)[::-1]
        err = self.ctx.error
        if err != "GL_NO_ERROR":
            raise RuntimeError(f"OpenGL error after drawing: {err}")
        drawn = np.ascontiguousarray(rgba[..., 3] > 0)
        object_id = normal = None
        if maps:
            object_id, normal = _read_maps(fbo, prep.width, prep.height, drawn)
        return frame_from_buffers(np.ascontiguousarray(rgba[..., :3]),
                                  np.ascontiguousarray(zbuf), drawn, prep.proj,
                                  object_id, normal)


def _read_maps(fbo, width: int, height: int, drawn: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """The id (attachment 1) and normal (attachment 2) of a maps target: (H, W) int32 and
    (H, W, 3) float32, row 0 at the top, -1 and 0 where nothing was drawn (``drawn``
    (H, W) bool: the clear does not reach an integer attachment as -1, moderngl clears
    with floats)."""
    ids = np.frombuffer(fbo.read(components=1, attachment=1, dtype="i4", alignment=1),
                        np.int32).reshape(height, width)[::-1]
    raw = np.frombuffer(fbo.read(components=3, attachment=2, dtype="f4", alignment=1),
                        np.float32).reshape(height, width, 3)[::-1]
    object_id = np.where(drawn, ids, np.int32(-1)).astype(np.int32)
    normal = np.where(drawn[..., None], raw, np.float32(0.0)).astype(np.float32)
    return object_id, normal


def _set_scene_uniforms(prog, prep: Prepared) -> None:
    """The uniforms every object of ``prep`` shares: matrices, lights, samplers, shadows."""
    _set(prog, "u_view_proj", np.ascontiguousarray(prep.view_proj.T, np.float32).tobytes())
    _set_lights(prog, prep)
    _set(prog, "u_texture", 0)
    _set(prog, "u_normal_map", 1)
    _set(prog, "u_specular_map", 2)
    _set(prog, "u_shadow_maps", 3)
    _set_shadows(prog, prep)


def _set_object_uniforms(prog, prep: Prepared, obj) -> None:
    """One object's material: color, which maps it has, ks, Ns and its ambient term."""
    _set(prog, "u_color", tuple(float(x) for x in obj.color))
    _set(prog, "u_has_texture", obj.texture is not None)
    _set(prog, "u_has_normal_map", obj.normal_map is not None)
    _set(prog, "u_has_specular_map", obj.specular_map is not None)
    _set(prog, "u_ks", tuple(float(x) for x in obj.specular))
    _set(prog, "u_ns", float(obj.shininess))
    _set(prog, "u_highlights", bool(np.any(obj.specular > 0.0)))
    _set(prog, "u_ambient", tuple(float(np.float64(x) * prep.ambient)
                                  for x in obj.ambient_color))


def _set_lights(prog, prep: Prepared) -> None:
    """The light rows of a Prepared as the uniform arrays of mesh.vert / mesh.frag."""
    from rasterlab.prepare import (
        LIGHT_ATTENUATION,
        LIGHT_DIRECTION,
        LIGHT_POSITION,
        LIGHT_RADIANCE,
        LIGHT_TYPE,
    )

    rows = prep.lights
    _set_array(prog, "u_light_type", rows[:, LIGHT_TYPE].astype(np.int32))
    for name, cols in (("u_light_direction", LIGHT_DIRECTION),
                       ("u_light_position", LIGHT_POSITION),
                       ("u_light_radiance", LIGHT_RADIANCE),
                       ("u_light_attenuation", LIGHT_ATTENUATION)):
        _set_array(prog, name, rows[:, cols].astype(np.float32))
    _set(prog, "u_eye", tuple(float(x) for x in prep.eye))
    _set(prog, "u_specular_model", int(prep.specular_model))


def _set_shadows(prog, prep: Prepared) -> None:
    """The shadow maps' uniforms of mesh.vert / mesh.frag (docs/contract.md §8)."""
    from rasterlab.prepare import LIGHT_SHADOW, shadow_owners
    from rasterlab.shadow import texel_depth

    rows = prep.lights
    index = rows[:, LIGHT_SHADOW].astype(np.int32)
    mats = prep.shadow_view_proj
    n = 0 if mats is None else len(mats)
    _set_array(prog, "u_light_shadow", index)
    _set_array(prog, "u_shadow_light", shadow_owners(rows).astype(np.int32))
    if n:
        _set_array(prog, "u_shadow_matrix",
                   np.ascontiguousarray(np.transpose(np.asarray(mats, np.float32), (0, 2, 1))))
    _set(prog, "u_shadow_size", float(prep.shadow_map_size))
    _set(prog, "u_texel_depth", float(texel_depth(int(prep.shadow_map_size))))


def _set_array(prog, name: str, values: np.ndarray) -> None:
    """Set a uniform array (padded with zeros to its declared length) if the compiler kept
    it; values (n, ...) int32 or float32."""
    if name not in prog:
        return
    u = prog[name]
    n = max(1, int(u.array_length))
    out = np.zeros((n,) + values.shape[1:], values.dtype)
    out[: min(n, len(values))] = values[:n]
    u.write(np.ascontiguousarray(out).tobytes())


def _set(prog, name: str, value) -> None:
    """Set a uniform if the compiler kept it (unused uniforms are optimised away)."""
    if name in prog:
        u = prog[name]
        if isinstance(value, bytes):
            u.write(value)
        else:
            u.value = value
