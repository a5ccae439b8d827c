"""The conformance cases: scenes both backends draw, each with its tolerance and reason.

A :class:`Case` builds a Scene (or several, for coverage counting) and states how close the
two backends must be. Analytic cases also carry an exact reference image that each backend
is held to. ``all_cases(workdir)`` lists them, one module per family: :mod:`.geometry`,
:mod:`.course`, :mod:`.lights` (lights, materials, shadows), :mod:`.cameras` (OpenCV
cameras); what a case is, is :mod:`.base`. The runner is :mod:`rasterlab.conformance.runner`.
"""

from __future__ import annotations

from pathlib import Path

from rasterlab.conformance.cases.base import (
    DEFAULT,
    EXACT_COVERAGE,
    NORMAL_MAP_NEAREST,
    Case,
    CaseFilter,
    Reference,
    Skipped,
    Tolerance,
    pixel_camera,
)
from rasterlab.conformance.cases.cameras import opencv_cases
from rasterlab.conformance.cases.course import (
    COURSE_FILL,
    COURSE_LINES,
    COURSE_POINTS,
    COURSE_TIES,
    course_cases,
)
from rasterlab.conformance.cases.geometry import (
    analytic_cases,
    mode_cases,
    model_cases,
    structure_cases,
)
from rasterlab.conformance.cases.lights import light_cases, shadow_cases
from rasterlab.paths import assets_dir
from rasterlab.scene import load_scene

__all__ = ["COURSE_FILL", "COURSE_LINES", "COURSE_POINTS", "COURSE_TIES", "DEFAULT",
           "EXACT_COVERAGE", "NORMAL_MAP_NEAREST", "Case", "CaseFilter", "Reference", "Skipped",
           "Tolerance", "all_cases", "pixel_camera"]


def all_cases(workdir: Path, skipped: list[Skipped] | None = None) -> list[Case]:
    """Every conformance case that can be built here. ``workdir`` receives generated inputs
    (textures); each case left out (a shared model missing) is added to ``skipped``, with
    the reason, when that list is given."""
    demo = assets_dir() / "demo"
    tex = demo / "sphere_albedo.png"
    nmap = demo / "sphere_normal.png"
    cases = mode_cases(tex, nmap) + structure_cases(tex) + analytic_cases(workdir)
    cases += model_cases(skipped)
    cases.append(Case("demo-scene", "the built-in demo scene", load_scene(None)))
    cases += course_cases(workdir, skipped)
    cases += light_cases()
    cases += shadow_cases(skipped)
    cases += opencv_cases()
    return cases
