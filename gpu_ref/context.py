"""The one place an OpenGL context is made: a headless ModernGL context on EGL.

On a machine without a GPU this is Mesa's llvmpipe; on a GPU machine the GPU's driver.
Also the float32 depth framebuffer (moderngl's own depth textures are 24-bit), made with
raw GL calls through the context's own GL library and wrapped with ``detect_framebuffer``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from dataclasses import dataclass

from rasterlab.errors import GpuUnavailableError

HOW_TO_GET_EGL = (
    "install Mesa's EGL and GL drivers (Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri)"
)


def create_context():
    """A standalone ModernGL context on EGL with OpenGL >= 3.3 core.

    Raises GpuUnavailableError saying what is missing and how to get it.
    """
    try:
        import moderngl
    except ImportError as e:  # pragma: no cover - moderngl is a dependency
        raise GpuUnavailableError(f"moderngl is not installed ({e})") from None
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as e:  # noqa: BLE001 - glcontext raises plain Exception types
        raise GpuUnavailableError(
            f"cannot create an EGL OpenGL 3.3 context ({str(e).strip() or type(e).__name__}); "
            f"{HOW_TO_GET_EGL}"
        ) from None
    if ctx.version_code < 330:
        version = ctx.version_code
        ctx.release()
        raise GpuUnavailableError(f"OpenGL {version // 100}.{version % 100 // 10} < 3.3")
    return ctx


def renderer_name(ctx) -> str:
    """e.g. 'llvmpipe (LLVM 15.0.6, 256 bits)' or 'NVIDIA H100 ...'."""
    return str(ctx.info.get("GL_RENDERER", "unknown"))


_GL_FRAMEBUFFER = 0x8D40
_GL_RENDERBUFFER = 0x8D41
_GL_COLOR_ATTACHMENT0 = 0x8CE0
_GL_DEPTH_ATTACHMENT = 0x8D00
_GL_RGBA8 = 0x8058
_GL_R32I = 0x8235
_GL_RGBA32F = 0x8814
_GL_DEPTH_COMPONENT32F = 0x8CAC
_GL_FRAMEBUFFER_COMPLETE = 0x8CD5
_GL_TEXTURE_2D = 0x0DE1


@dataclass
class Target:
    """An offscreen framebuffer: RGBA8 color, float32 depth (24-bit where 32F failed); with
    maps, also an R32I object-id attachment (1) and an RGBA32F normal attachment (2)."""

    fbo: object
    size: tuple[int, int]
    depth_bits: str
    _release: object

    def release(self) -> None:
        self._release()


def _libgl():
    for name in ("libOpenGL.so.0", "libGL.so.1", ctypes.util.find_library("GL")):
        if name:
            try:
                return ctypes.CDLL(name)
            except OSError:
                continue
    return None


def create_target(ctx, width: int, height: int, maps: bool = False) -> Target:
    """A single-sample framebuffer of (width, height) with a 32-bit float depth buffer;
    ``maps``: with the id and normal attachments drawn too (see :class:`Target`)."""
    gl = _libgl()
    formats = [_GL_RGBA8] + ([_GL_R32I, _GL_RGBA32F] if maps else [])
    if gl is not None:
        n = len(formats) + 1
        ids = (ctypes.c_uint * n)()
        fb = ctypes.c_uint()
        gl.glGenRenderbuffers(n, ids)
        for k, fmt in enumerate([*formats, _GL_DEPTH_COMPONENT32F]):
            gl.glBindRenderbuffer(_GL_RENDERBUFFER, ids[k])
            gl.glRenderbufferStorage(_GL_RENDERBUFFER, fmt, width, height)
        gl.glGenFramebuffers(1, ctypes.byref(fb))
        gl.glBindFramebuffer(_GL_FRAMEBUFFER, fb)
        for k in range(len(formats)):
            gl.glFramebufferRenderbuffer(_GL_FRAMEBUFFER, _GL_COLOR_ATTACHMENT0 + k,
                                         _GL_RENDERBUFFER, ids[k])
        gl.glFramebufferRenderbuffer(_GL_FRAMEBUFFER, _GL_DEPTH_ATTACHMENT, _GL_RENDERBUFFER,
                                     ids[n - 1])
        buffers = (ctypes.c_uint * len(formats))(
            *(_GL_COLOR_ATTACHMENT0 + k for k in range(len(formats))))
        gl.glDrawBuffers(len(formats), buffers)
        ok = gl.glCheckFramebufferStatus(_GL_FRAMEBUFFER) == _GL_FRAMEBUFFER_COMPLETE
        if ok and ctx.error == "GL_NO_ERROR":
            fbo = ctx.detect_framebuffer(fb.value)

            def release() -> None:
                gl.glDeleteFramebuffers(1, ctypes.byref(fb))
                gl.glDeleteRenderbuffers(n, ids)

            return Target(fbo, (width, height), "32f", release)
        gl.glDeleteFramebuffers(1, ctypes.byref(fb))
        gl.glDeleteRenderbuffers(n, ids)
    color = [ctx.renderbuffer((width, height), components=4)]
    if maps:
        color += [ctx.renderbuffer((width, height), components=1, dtype="i4"),
                  ctx.renderbuffer((width, height), components=4, dtype="f4")]
    depth = ctx.depth_renderbuffer((width, height))
    fbo = ctx.framebuffer(color_attachments=color, depth_attachment=depth)

    def release_mgl() -> None:
        fbo.release()
        for c in color:
            c.release()
        depth.release()

    return Target(fbo, (width, height), "24", release_mgl)


@dataclass
class DepthTarget:
    """A shadow maps' framebuffer: ``texture`` (w, h) one float32 channel (the stored window
    depths, sampled by mesh.frag), depth-tested in a float32 depth buffer (24-bit where 32F
    failed)."""

    fbo: object
    texture: object
    depth_bits: str
    _release: object

    def release(self) -> None:
        self._release()


def create_depth_target(ctx, width: int, height: int) -> DepthTarget:
    """A framebuffer of (width, height): an R32F color texture (nearest filtering) and a
    float32 depth buffer, for the shadow maps."""
    import moderngl

    tex = ctx.texture((width, height), 1, dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    tex.repeat_x = tex.repeat_y = False
    gl = _libgl()
    if gl is not None:
        rb = ctypes.c_uint()
        fb = ctypes.c_uint()
        gl.glGenRenderbuffers(1, ctypes.byref(rb))
        gl.glBindRenderbuffer(_GL_RENDERBUFFER, rb)
        gl.glRenderbufferStorage(_GL_RENDERBUFFER, _GL_DEPTH_COMPONENT32F, width, height)
        gl.glGenFramebuffers(1, ctypes.byref(fb))
        gl.glBindFramebuffer(_GL_FRAMEBUFFER, fb)
        gl.glFramebufferTexture2D(_GL_FRAMEBUFFER, _GL_COLOR_ATTACHMENT0, _GL_TEXTURE_2D,
                                  tex.glo, 0)
        gl.glFramebufferRenderbuffer(_GL_FRAMEBUFFER, _GL_DEPTH_ATTACHMENT, _GL_RENDERBUFFER,
                                     rb)
        ok = gl.glCheckFramebufferStatus(_GL_FRAMEBUFFER) == _GL_FRAMEBUFFER_COMPLETE
        if ok and ctx.error == "GL_NO_ERROR":
            fbo = ctx.detect_framebuffer(fb.value)

            def release() -> None:
                gl.glDeleteFramebuffers(1, ctypes.byref(fb))
                gl.glDeleteRenderbuffers(1, ctypes.byref(rb))
                tex.release()

            return DepthTarget(fbo, tex, "32f", release)
        gl.glDeleteFramebuffers(1, ctypes.byref(fb))
        gl.glDeleteRenderbuffers(1, ctypes.byref(rb))
    depth = ctx.depth_renderbuffer((width, height))
    fbo = ctx.framebuffer(color_attachments=[tex], depth_attachment=depth)

    def release_mgl() -> None:
        fbo.release()
        depth.release()
        tex.release()

    return DepthTarget(fbo, tex, "24", release_mgl)
