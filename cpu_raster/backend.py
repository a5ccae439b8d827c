"""The CPU backend as one object (:class:`rasterlab.backend.Backend`)."""

from __future__ import annotations

from collections.abc import Callable

from cpu_raster import warmup
from cpu_raster.render import CpuDrawing


class CpuBackend(CpuDrawing):
    """The numba rasterizer: :func:`cpu_raster.render.draw` and
    :func:`cpu_raster.course.draw_course` (:class:`~cpu_raster.render.CpuDrawing`);
    warming up compiles the kernels that are not in numba's cache yet
    (:mod:`cpu_raster.warmup`)."""

    def warm_up(self, course: bool = False, note: Callable[[], None] | None = None) -> None:
        if warmup.kernels_cached(course=course):
            return
        if note is not None:
            note()
        (warmup.compile_course if course else warmup.compile_kernels)()
