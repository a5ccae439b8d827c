"""explain and grade from Python (docs/contract.md §14): what ``rasterlab.explain`` and
``rasterlab.grade`` are (and ``rasterlab.trace``, :func:`rasterlab.grading.trace.trace`).
The command line's checks apply, and bad input raises
:class:`~rasterlab.errors.RasterlabError` with the reason, as ``rasterlab explain`` and
``rasterlab grade`` exit 2 with it.

>>> import rasterlab
>>> ex = rasterlab.explain("my_render.png", "lab4-gouraud-texture.toml")
>>> ex.verdict, ex.named          # ("mistake", ("texture-not-flipped",)), say
>>> ex                            # in a notebook: the verdict card
>>> rows = rasterlab.grade("submissions/", "lab4-gouraud-texture.toml")
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image as PILImage

from rasterlab.errors import RasterlabError
from rasterlab.grading.explain import Explanation, check_size
from rasterlab.grading.explain import explain as judge_picture
from rasterlab.grading.grade import Row, find_submissions, grade_table
from rasterlab.grading.grade import grade as grade_submissions
from rasterlab.grading.pages import rows_html
from rasterlab.grading.student import Student, load_student, lossy_of, student_from_array
from rasterlab.grading.trace import trace
from rasterlab.grading.variants import (
    VariantSet,
    load_variants,
    render_variants,
    say_if_compiling,
)
from rasterlab.scene import Scene, load_scene

ScenePath = str | os.PathLike
__all__ = ["explain", "grade", "trace"]


def scene_of(scene: Scene | ScenePath, who: str) -> Scene:
    """``scene`` as a Scene: a Scene as it is, a path read as a scene file (.toml)."""
    if isinstance(scene, Scene):
        return scene
    if not isinstance(scene, (str, os.PathLike)):
        raise RasterlabError(f"{who}: scene must be a Scene or the path of a scene file "
                             f"(.toml), got {type(scene).__name__}")
    if not str(scene).lower().endswith(".toml"):
        raise RasterlabError(f"{who} needs a scene file (.toml)", file=scene)
    return load_scene(scene)


def student_of(student: Any) -> Student:
    """A student's picture: a path (any file Pillow reads), a PIL image (a JPEG one is
    judged as the lossy file it is) or an (H, W, 3) uint8 array, row 0 at the top."""
    if isinstance(student, (str, os.PathLike)):
        return load_student(student)
    if isinstance(student, PILImage.Image):
        pixels = np.asarray(student.convert("RGB"), dtype=np.uint8)
        source = getattr(student, "filename", "") or "<PIL image>"  # a WebP is read again
        return student_from_array(pixels, "<PIL image>", lossy_of(student, source))
    if isinstance(student, np.ndarray):
        if student.dtype != np.uint8 or student.ndim != 3 or student.shape[2] != 3:
            raise RasterlabError("student: expected an (H, W, 3) uint8 array (RGB, row 0 at "
                                 f"the top), got {student.dtype} {student.shape}")
        return student_from_array(student)
    raise RasterlabError("student: expected a file path, a PIL image or an (H, W, 3) uint8 "
                         f"array, got {type(student).__name__}")


def variants_of(variants: VariantSet | ScenePath | None, scene: Scene,
                who: str) -> VariantSet:
    """The catalogue's pictures: given, read from a VARIANTS.npz made for ``scene``
    (checked as ``--variants`` is), or rendered now (a line first when the course kernels
    compile)."""
    if isinstance(variants, VariantSet):
        return variants
    if variants is not None:
        return load_variants(variants, scene)
    say_if_compiling(scene, who)
    return render_variants(scene)


def explain(student: Any, scene: Scene | ScenePath,
            variants: VariantSet | ScenePath | None = None) -> Explanation:
    """Which catalogued mistake made ``student``'s picture of ``scene``
    (docs/explain.md): the :class:`~rasterlab.grading.explain.Explanation`, whose
    ``verdict`` is "correct", "mistake" (``named`` the mistakes) or "unknown", with
    ``feedback()`` for the student; a notebook shows its verdict card. ``student``: a
    path, a PIL image or an (H, W, 3) uint8 array; ``scene``: a Scene or a scene file;
    ``variants``: the catalogue rendered once (a VariantSet or ``rasterlab variants``'
    file), else rendered here."""
    sc = scene_of(scene, "explain")
    st = student_of(student)
    check_size(st.pixels, sc, None if st.path.startswith("<") else st.path)
    return judge_picture(st, sc, variants=variants_of(variants, sc, "explain"))


class GradeRows(list):
    """grade's rows (:class:`~rasterlab.grading.grade.Row`), one per submission in name
    order; a notebook shows them as the gallery's table."""

    def __repr__(self) -> str:
        counts: dict[str, int] = {}
        for r in self:
            counts[r.verdict] = counts.get(r.verdict, 0) + 1
        return (f"GradeRows({len(self)} submissions: "
                + ", ".join(f"{n} {v}" for v, n in counts.items()) + ")")

    def _repr_html_(self) -> str:
        return rows_html(self)


def grade(folder: ScenePath, scene: Scene | ScenePath,
          variants: VariantSet | ScenePath | None = None, *, jobs: int = 1,
          out: ScenePath | None = None) -> GradeRows:
    """Every submission in ``folder`` (images, or sub-folders holding one image each)
    judged as :func:`explain` judges one: a list of Rows (name, verdict, mistakes,
    feedback, score, ...). ``jobs``: processes (a scene made in code is graded on one);
    ``out``: also write the gallery there (index.html and each submission's page)."""
    sc = scene_of(scene, "grade")
    if not isinstance(jobs, int) or jobs < 1:
        raise RasterlabError(f"grade: jobs must be an integer >= 1, got {jobs!r}")
    subs = find_submissions(folder)
    grade_table(sc)  # a bad [grade] table before any work
    vs = variants_of(variants, sc, "grade")
    if sc.source is None:
        jobs = 1  # the workers read the scene from its file
    target = None
    if out is not None:
        target = Path(out)
        if target.exists() and not target.is_dir():
            raise RasterlabError("out: is not a directory", file=target)
        target.mkdir(parents=True, exist_ok=True)
    rows: list[Row] = grade_submissions(subs, sc, vs, jobs,
                                        str(target) if target is not None else None)
    if target is not None:
        from rasterlab.grading.pages import write_gallery

        write_gallery(target, rows, str(sc.source or "the scene"))
    return GradeRows(rows)
