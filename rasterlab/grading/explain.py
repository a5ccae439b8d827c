"""``rasterlab explain STUDENT.png SCENE.toml``: which mistake made this picture?

(docs/contract.md §9, docs/explain.md; the catalogue is :mod:`rasterlab.course.catalogue`.)
The scene is rendered correctly, with each mistake of the catalogue and with each pair of
them (1 + 17 + 136 variants; :mod:`rasterlab.grading.variants`, or a VARIANTS.npz made once),
and the variants' distinct pictures are ranked by their distance to the student's
picture: the fraction of pixels off by more than ``MAX_DIFF`` (a lossy file:
``LOSSY_MAX_DIFF``) in some channel, then the mean absolute difference.

The verdict is :mod:`rasterlab.grading.verdict`'s, by the rules of
:mod:`rasterlab.grading.judge` (docs/explain.md "The verdict"): "correct" when the correct
render explains the file (no difference that the file's format or a harmless
implementation choice cannot explain, on the drawn region), "mistake" when a mistake's
picture does, "unknown" otherwise (with a checked ``hint``, and where the file differs),
or when a lossy file cannot tell two pictures apart. Names whose single variant is the
correct picture cannot change this scene's picture: they are reported apart
(``indistinguishable``), and variants that differ from the verdict's only by such names
are not listed as "the same picture". A scene with conventions "opengl" has no
catalogue: it is compared with its correct render alone (verdict "correct" or
"unknown").
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rasterlab.course.catalogue import (
    BIT,
    DESCRIPTION,
    FIX,
    MISTAKES,
    SUMMARY,
    mistake_names,
    names_text,
    variant_list,
)
from rasterlab.diff.compare import heatmap
from rasterlab.errors import RasterlabError
from rasterlab.grading.card import card_html
from rasterlab.grading.judge import (
    LOSSY_MAX_DIFF,
    MAX_DIFF,
    MIN_CORRECT_QUALITY,
    Fit,
    Region,
    crop_box,
    drawn_mask,
)
from rasterlab.grading.renderer import CourseVariants
from rasterlab.grading.student import Lossy, Student, resolve_lossy, student_from_array
from rasterlab.grading.trace import differs_most, trace
from rasterlab.grading.trace_text import trace_html
from rasterlab.grading.variants import VariantSet, render_variants
from rasterlab.grading.verdict import TiePixels, decide_lossless, decide_lossy

__all__ = ["MISTAKES", "SUMMARY", "Entry", "Explanation", "explain",
           "variant_list"]

DEFAULT_TOP = 5


@dataclass
class Entry:
    """One variant: its mistakes, its distance to the student's image, its picture
    (numbered in rank order), and whether it was compared through the file's
    quantisation."""

    bits: int
    bad_fraction: float
    mean_abs: float
    coverage_mismatch: int | None
    picture: int = -1
    lossy_compare: bool = False

    @property
    def mistakes(self) -> tuple[str, ...]:
        return mistake_names(self.bits)


def details(names) -> list[dict[str, str]]:
    """For each catalogue name: its summary, description (the lab formula it breaks) and
    fix (the line that mends it)."""
    return [{"name": m, "summary": SUMMARY[m], "description": DESCRIPTION[m], "fix": FIX[m]}
            for m in names]


@dataclass
class Explanation:
    """The result: ``ranking`` best first, the verdict, the best picture's variants."""

    verdict: str
    ranking: list[Entry]
    best: Entry
    same_picture: list[Entry]
    width: int
    height: int
    seconds: float
    file: str | None = None
    lossy: Lossy | None = None
    indistinguishable: tuple[str, ...] = ()
    hint: str | None = None
    max_diff: int = MAX_DIFF
    reason: str | None = None  # unknown: "no-match", "too-lossy", "low-quality"
    rival: Entry | None = None  # "too-lossy": the picture that explains the file as well
    region: Region | None = None  # where the file differs from the correct render
    fit: Fit | None = None  # how the verdict's picture (or the nearest) fits the file
    #: lossy: names this file cannot show (pictures that add them explain it as well)
    hidden: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)
    #: the pictures judged, for the card: the student's, the correct render, the best
    #: picture (H, W, 3) uint8 each, and the background
    student: np.ndarray | None = field(default=None, repr=False, compare=False)
    correct: np.ndarray | None = field(default=None, repr=False, compare=False)
    best_picture: np.ndarray | None = field(default=None, repr=False, compare=False)
    background: tuple[int, ...] = ()
    scene: Any = field(default=None, repr=False, compare=False)  # for the trace
    _trace: Any = field(default=None, repr=False, compare=False)

    def traced(self):
        """The :func:`~rasterlab.grading.trace.trace` of the correct render at the pixel
        where the student's picture differs most from it (``(x, y)``, the trace), made on
        first use; None for a correct picture, or where nothing differs."""
        if self.verdict == "correct" or self.scene is None or self.student is None:
            return None
        if self._trace is None:
            xy = differs_most(self.student, self.correct, self.background)
            self._trace = (None,) if xy is None else (xy, trace(self.scene, *xy))
        return None if self._trace[0] is None else self._trace

    def __repr__(self) -> str:
        names = f" {names_text(self.named)}" if self.named else ""
        why = f" ({self.reason})" if self.verdict == "unknown" and self.reason else ""
        return (f"Explanation({self.verdict}{names}{why}, {self.width}x{self.height}, "
                f"{len(self.ranking)} variants ranked)")

    def _repr_html_(self) -> str:
        """The verdict card (:func:`rasterlab.grading.card.card_html`): what a notebook
        shows for an explanation."""
        pictures = []
        if self.student is not None and self.correct is not None:
            box = crop_box([drawn_mask(self.student, self.correct, self.background)],
                           margin=8)
            heat = heatmap(self.student, self.correct, max_diff=self.max_diff,
                           background=self.background or None)
            pictures = [(self.student[box], "the student's picture"),
                        (self.correct[box], "the correct render"),
                        (heat[box], "their differences (heat map)")]
            if self.verdict == "mistake" and self.best_picture is not None:
                pictures.append((self.best_picture[box], names_text(self.named)))
        notes = [self.feedback()] if self.verdict != "mistake" else []
        if self.note:
            notes.append(f"Note: {self.note}.")
        line = verdict_line(self).removeprefix("verdict: ").removeprefix(f"{self.verdict}: ")
        card = card_html(self.verdict, line, pictures, details(self.named), notes)
        return card + trace_section(self)


    @property
    def note(self) -> str | None:
        if self.lossy is None:
            return None
        if not self.hidden:
            return self.lossy.note()
        return (f"{self.lossy.note()}; too lossy to show {', '.join(self.hidden)} (a "
                "picture with it explains the file as well): a PNG would")

    @property
    def named(self) -> tuple[str, ...]:
        """The mistakes the verdict names (none for correct or unknown)."""
        return self.best.mistakes if self.verdict == "mistake" else ()

    def feedback(self) -> str:
        """One paragraph for the student: the verdict, what to mend, the hint."""
        if self.verdict == "correct":
            return "The picture is the correct render."
        if self.verdict == "mistake":
            return " ".join(f"{m}: {DESCRIPTION[m]} Fix: {FIX[m]}." for m in self.named)
        if self.reason == "too-lossy":
            return (f"The file is too lossy to tell {names_text(self.best.mistakes)} from "
                    f"{names_text(self.rival.mistakes)}: hand in a PNG.")
        if self.reason == "low-quality":
            return (f"The file is too lossy to be called correct (quality about "
                    f"{self.lossy.quality}, below {MIN_CORRECT_QUALITY}): hand in a PNG.")
        closest = names_text(self.best.mistakes)
        text = f"No catalogued mistake makes this picture (the closest is {closest})."
        if self.region is not None:
            text += f" It {self.region.text()}."
        return text + (f" Hint: {self.hint}." if self.hint else "")

    def to_dict(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "verdict": self.verdict,
            "best": list(self.best.mistakes),
            "same_picture": [list(e.mistakes) for e in self.same_picture],
            "indistinguishable": list(self.indistinguishable),
            "hint": self.hint,
            "lossy": self.lossy.to_dict() if self.lossy is not None else None,
            "note": self.note,
            "details": details(self.named),
            "ranking": [
                {"mistakes": list(e.mistakes), "bad_fraction": e.bad_fraction,
                 "mean_abs": e.mean_abs, "coverage_mismatch": e.coverage_mismatch,
                 "picture": e.picture, "lossy_compare": e.lossy_compare}
                for e in self.ranking
            ],
            "max_diff": self.max_diff,
            "reason": self.reason,
            "too_lossy_to_tell": ([list(self.best.mistakes), list(self.rival.mistakes)]
                                  if self.rival is not None else None),
            "region": self.region.to_dict() if self.region is not None else None,
            "fit": self.fit.to_dict() if self.fit is not None else None,
            "cannot_show_in_file": list(self.hidden),
            "seconds": round(self.seconds, 3),
        }


# ------------------------------------------------------------------------- rendering


# ------------------------------------------------------------------------- ranking


def trace_section(ex: Explanation) -> str:
    """The HTML of :meth:`Explanation.traced`: what the correct render computes at the
    pixel where the picture differs most ("" when there is none)."""
    found = ex.traced()
    if found is None:
        return ""
    (x, y), t = found
    return (f"<p>Where the picture differs most, at pixel ({x}, {y}) (column, row from the "
            "top), the correct render computes (compare your program's numbers there):</p>"
            + trace_html(t))



def distance(student: np.ndarray, image: np.ndarray, background,
             max_diff: int = MAX_DIFF) -> tuple[float, float, int]:
    """(bad fraction, mean absolute difference, coverage mismatch in pixels) of two
    (H, W, 3) uint8 images: rasterlab.diff.compare's definitions (threshold
    ``max_diff``, coverage by the background color), made in one compiled pass."""
    from cpu_raster.distance import image_distance

    bg = np.asarray(background, np.uint8)
    bad, total, cov = image_distance(np.ascontiguousarray(np.asarray(image)),
                                     np.ascontiguousarray(student), bg, max_diff)
    n = image.shape[0] * image.shape[1]
    return (bad / n if n else 0.0, total / (3 * n) if n else 0.0, int(cov))


def check_size(student: np.ndarray, scene, file=None) -> None:
    """A RasterlabError (naming ``file``) unless ``student`` has the scene's size."""
    w, h = scene.image.width, scene.image.height
    if student.shape[:2] != (h, w):
        raise RasterlabError(
            f"the student's image is {student.shape[1]}x{student.shape[0]} but the scene "
            f"renders {w}x{h} ([image] width, height): give the image of this scene",
            file=file)


def indistinguishable(vs: VariantSet) -> tuple[str, ...]:
    """The names whose single variant is the correct picture (catalogue order)."""
    if vs.conventions != "course":
        return ()
    pc = vs.picture_index(0)
    return tuple(m for m in MISTAKES if vs.picture_index(BIT[m]) == pc)


def _order(bits: int) -> tuple:
    names = mistake_names(bits)
    return (len(names), [MISTAKES.index(n) for n in names])


def explain(student: np.ndarray | Student, scene, *, progress=None,
            renderer: CourseVariants | None = None,
            variants: VariantSet | None = None, full: bool = True,
            ties: TiePixels | None = None) -> Explanation:
    """Judge ``student`` (a Student, or (H, W, 3) uint8 pixels of a lossless file; row 0
    at the top, the scene's size, else a RasterlabError) against every variant of
    ``scene`` and rank the variants by their distance to it. ``variants``: the catalogue
    already rendered (or read from VARIANTS.npz); else it is rendered here (with
    ``renderer`` when given). ``ties``: the scene's tie pixels, shared by a batch.
    ``full=False`` (grade): the same verdict, the ranking cut to the pictures tried."""
    start = time.perf_counter()
    if not isinstance(student, Student):
        student = student_from_array(student)
    pixels = student.pixels
    check_size(pixels, scene, None if student.path == "<array>" else student.path)
    if variants is None:
        variants = render_variants(scene, progress, renderer)
    vs = variants
    bg = vs.background
    lossy = resolve_lossy(student.lossy, pixels, np.asarray(vs.correct))
    md = MAX_DIFF if lossy is None else LOSSY_MAX_DIFF
    n = len(vs.pictures)
    metrics = [distance(pixels, p, bg, md) for p in vs.pictures]
    members = vs.members()
    for m in members:
        m.sort(key=_order)
    through = [False] * n
    ties = ties or TiePixels(scene)
    if lossy is None:
        dec = decide_lossless(pixels, vs, metrics, members, ties)
    else:
        dec, copies = decide_lossy(pixels, lossy, vs, metrics, members, ties)
        for k, copy in copies.items():
            metrics[k] = distance(pixels, copy, bg, md)
            through[k] = True
    order = sorted(range(n), key=lambda k: (not through[k], metrics[k][0], metrics[k][1],
                                            _order(members[k][0])))
    order.remove(dec.picture)
    order.insert(0, dec.picture)
    if not full:
        order = [k for k in order if k in dec.fits or k == dec.picture]
    indist = indistinguishable(vs)
    hidden = sum(BIT[m] for m in indist)
    ranking: list[Entry] = []
    first_of: dict[int, Entry] = {}
    for rank, k in enumerate(order):
        bad, mean, cov = metrics[k]
        entries = [Entry(b, bad, mean, cov, rank, through[k]) for b in members[k]]
        first_of[k] = entries[0]
        ranking += entries
    best = ranking[0]
    same = [e for e in ranking[1:] if e.picture == 0 and not e.bits & hidden]
    hint = None
    if dec.verdict == "unknown" and dec.reason == "no-match":
        from rasterlab.grading.hints import hint as find_hint
        from rasterlab.grading.hints import matcher

        hint = find_hint(pixels, np.asarray(vs.correct), bg,
                         matcher(pixels, lossy, bg, ties.mask(0)), lossy is not None,
                         ties.scaled)
    rival = first_of.get(dec.rival) if dec.rival is not None else None
    return Explanation(dec.verdict, ranking, best, same, vs.width, vs.height,
                       time.perf_counter() - start,
                       None if student.path == "<array>" else student.path, lossy, indist,
                       hint, md, dec.reason, rival, dec.region, dec.fits.get(dec.picture),
                       dec.hidden, student=pixels, correct=np.asarray(vs.correct),
                       best_picture=np.asarray(vs.image(best.bits)), background=tuple(bg),
                       scene=scene)


# ------------------------------------------------------------------------- output


def pictures(ex: Explanation) -> list[list[Entry]]:
    """The ranking as distinct pictures, best first, each the list of its variants."""
    groups: list[list[Entry]] = []
    for e in ex.ranking:
        if groups and groups[-1][0].picture == e.picture:
            groups[-1].append(e)
        else:
            groups.append([e])
    return groups


def verdict_line(ex: Explanation) -> str:
    """The first line of the text output."""
    b = ex.best
    pct = f"{100.0 * b.bad_fraction:.3g}% of the pixels differ by more than {ex.max_diff}"
    also = ""
    if ex.same_picture:
        also = (" (the same picture as: "
                + "; ".join(names_text(e.mistakes) for e in ex.same_picture) + ")")
    if ex.verdict == "correct":
        return f"verdict: correct: the image is the correct render ({pct}){also}"
    if ex.verdict == "mistake":
        what = "; ".join(SUMMARY[m] for m in b.mistakes)
        return f"verdict: mistake: {names_text(b.mistakes)}: {what} ({pct}){also}"
    fmt = f"a {ex.lossy.format} of quality about {ex.lossy.quality}" if ex.lossy else ""
    if ex.reason == "too-lossy":
        return (f"verdict: unknown: too lossy to tell {names_text(b.mistakes)} from "
                f"{names_text(ex.rival.mistakes)} ({fmt}): hand in a PNG")
    if ex.reason == "low-quality":
        return (f"verdict: unknown: too lossy to be called correct ({fmt}, below "
                f"{MIN_CORRECT_QUALITY}: a defect of a few pixels can drown in its noise); "
                f"the nearest is {names_text(b.mistakes)}: hand in a PNG")
    where = f"; it {ex.region.text()}" if ex.region is not None else ""
    return (f"verdict: unknown: no variant matches; the closest is {names_text(b.mistakes)} "
            f"({pct}){also}{where}")


def format_text(ex: Explanation, top: int = DEFAULT_TOP) -> str:
    """The verdict line, its explanation, and the ranking of the ``top`` closest
    pictures."""
    lines = [verdict_line(ex)]
    if ex.file:
        lines.append(f"file: {ex.file}")
    if ex.note:
        lines.append(f"note: {ex.note}")
    for d in details(ex.named):
        lines += [f"  {d['name']}: {d['description']}", f"    fix: {d['fix']}"]
    if ex.verdict == "unknown":
        lines.append(f"hint: {ex.hint}" if ex.hint else
                     "hint: none (the picture is not the correct one swapped, gray, "
                     "mirrored, shifted or scaled)")
    if ex.indistinguishable:
        lines.append("cannot change this scene's picture (not told apart): "
                     + ", ".join(ex.indistinguishable))
    lines.append(f"ranking (closest {top} pictures of {ex.ranking[-1].picture + 1}, "
                 f"{len(ex.ranking)} variants):")
    hidden = sum(BIT[m] for m in ex.indistinguishable)
    for k, group in enumerate(pictures(ex)[:top], start=1):
        e = group[0]
        cov = "" if e.coverage_mismatch is None else f", coverage {e.coverage_mismatch} px"
        how = " (saved as the file)" if e.lossy_compare and ex.lossy is not None else ""
        lines.append(f"{k:3d}. {names_text(e.mistakes):45s} bad {100 * e.bad_fraction:7.3f}%"
                     f", mean {e.mean_abs:7.3f}{cov}{how}")
        lines += [f"     = {names_text(x.mistakes)}" for x in group[1:] if not x.bits & hidden]
    return "\n".join(lines)


# ------------------------------------------------------------------------- command


