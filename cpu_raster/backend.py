"""The CPU backend as one object (:class:`rasterlab.backend.Backend`)."""

from __future__ import annotations

from collections.abc import Callable

from rasterlab.backend import Backend
from rasterlab.course.conventions import CoursePrepared
from rasterlab.frame import Frame
from rasterlab.prepare import Prepared


class CpuBackend(Backend):
    """The numba rasterizer: :func:`cpu_raster.render.draw` and
    :func:`cpu_raster.course.draw_course`; warming up compiles the kernels that are not in
    numba's cache yet (:mod:`cpu_raster.warmup`)."""

    name = "cpu"

    def warm_up(self, course: bool = False, note: Callable[[], None] | None = None) -> None:
        from cpu_raster.warmup import compile_course, compile_kernels, kernels_cached

        if kernels_cached(course=course):
            return
        if note is not None:
            note()
        (compile_course if course else compile_kernels)()

    def draw(self, prep: Prepared, maps: bool = True) -> Frame:
        from cpu_raster.render import draw

        return draw(prep, maps=maps)

    def draw_course(self, prep: CoursePrepared) -> Frame:
        from cpu_raster.course import draw_course

        return draw_course(prep)
