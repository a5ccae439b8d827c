"""The GPU reference as one object (:class:`rasterlab.backend.Backend`)."""

from __future__ import annotations

from collections.abc import Sequence

from rasterlab.backend import Backend
from rasterlab.course.conventions import CoursePrepared
from rasterlab.frame import Frame
from rasterlab.prepare import Prepared
from rasterlab.scene import Camera, Scene

from .course import draw_course
from .render import GpuRenderer


class GpuBackend(Backend):
    """One GL context (:class:`~gpu_ref.render.GpuRenderer`, made on construction: a
    GpuUnavailableError where there is no EGL or GL 3.3) for both conventions: its
    programs, uploads and targets are kept until :meth:`close`. Nothing to warm up.
    ``renderer``: draw with this one instead (its owner releases it; :meth:`close` does
    not)."""

    name = "gpu"

    def __init__(self, renderer: GpuRenderer | None = None) -> None:
        self._owned = renderer is None
        self.renderer = GpuRenderer() if renderer is None else renderer

    @property
    def gl_renderer(self) -> str:
        """The GL_RENDERER string (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)")."""
        return self.renderer.renderer

    def draw(self, prep: Prepared, maps: bool = True) -> Frame:
        return self.renderer.draw(prep, maps)

    def draw_course(self, prep: CoursePrepared) -> Frame:
        with self.renderer.ctx:
            return draw_course(self.renderer.ctx, prep, self.renderer.shader_dir)

    def close(self) -> None:
        if self._owned:
            self.renderer.release()


def render(scene: Scene, maps: bool = True) -> Frame:
    """Render a scene with OpenGL (docs/contract.md §5), under its conventions (a course
    scene by :mod:`gpu_ref.course`, §7); ``maps``: also the Frame's object_id and normal
    (§11); raises GpuUnavailableError."""
    with GpuBackend() as backend:
        return backend.render(scene, maps)


def render_views(scene: Scene, cameras: Sequence[Camera], maps: bool = True) -> list[Frame]:
    """One Frame per camera (docs/contract.md §11), in one GL context: the geometry
    uploaded once, a draw per view (:meth:`rasterlab.backend.Backend.render_views`)."""
    with GpuBackend() as backend:
        return backend.render_views(scene, cameras, maps)
