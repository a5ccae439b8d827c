"""The variants of one course scene drawn by the CPU's course kernels, the stages shared
between them (one fill per prepare/raster mistake set, one shading per shade set): what
:func:`rasterlab.grading.variants.render_variants` draws the catalogue with."""

from __future__ import annotations

from typing import Any

import numpy as np

from rasterlab.course.catalogue import (
    OUTPUT_MISTAKES,
    PREPARE_MISTAKES,
    RASTER_MISTAKES,
    SHADE_MISTAKES,
    stage_bits,
)


class CourseVariants:
    """Renders the variants of one course scene, sharing the stages between them.

    ``image(bits)`` gives one variant's picture (H, W, 3) uint8, row 0 at the top;
    ``each(bit_sets)`` yields (bits, picture) for many, ordered so that one fill result is
    alive at a time."""

    def __init__(self, scene) -> None:
        from rasterlab.course.conventions import load_course_inputs

        self.scene = scene
        self.inputs = load_course_inputs(scene)
        self._prep: dict[int, Any] = {}
        self._fnorm: dict[int, np.ndarray] = {}

    def prepared(self, bits: int):
        from rasterlab.course.conventions import face_normals, prepare_course

        key = stage_bits(bits, PREPARE_MISTAKES)
        if key not in self._prep:
            self._prep[key] = prepare_course(self.inputs, key)
            self._fnorm[key] = face_normals(self._prep[key])
        return self._prep[key], self._fnorm[key]

    def each(self, bit_sets: list[int]):
        from cpu_raster import course as kernels

        def fill_key(b: int) -> tuple[int, int]:
            return stage_bits(b, PREPARE_MISTAKES), stage_bits(b, RASTER_MISTAKES)

        groups: dict[tuple[int, int], list[int]] = {}
        for b in bit_sets:
            groups.setdefault(fill_key(b), []).append(b)
        for (pkey, rkey), members in groups.items():
            prep, fnorm = self.prepared(pkey)
            bg = prep.background
            if prep.mode == 0:
                vis = kernels.rasterize(prep, rkey)
                shaded: dict[int, np.ndarray] = {}
                for b in members:
                    skey = stage_bits(b, SHADE_MISTAKES)
                    if skey not in shaded:
                        shaded[skey] = kernels.shade(prep, vis, skey, fnorm)
                    yield b, kernels.finish(shaded[skey], stage_bits(b, OUTPUT_MISTAKES), bg)
                del vis, shaded
            else:
                buf = kernels.draw_lines(prep) if prep.mode == 1 else kernels.draw_points(prep)
                for b in members:
                    yield b, kernels.finish(buf, stage_bits(b, OUTPUT_MISTAKES), bg)

    def image(self, bits: int) -> np.ndarray:
        return next(iter(self.each([bits])))[1]
