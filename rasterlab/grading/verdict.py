"""explain's verdict: which picture of the catalogue explains the student's file, by the
rules of :mod:`rasterlab.grading.judge` (docs/explain.md "The verdict").

- Lossless files: the pictures with the fewest bad pixels are tried with the lossless
  rule (each with its own tie pixels); the first that explains the file is the verdict's.
- Lossy files: every picture that could be the one the file was saved from (its plain
  mean difference within twice the file's own loss of the nearest one; at most
  ``LOSSY_CANDIDATES``, the correct render always) is saved like the file and tried
  with the lossy rule. The nearest that explains the file is the verdict's only when it
  is told apart from every other picture tried (one that misses the rule by a block
  but cannot be told from it explains the file as well); else the one whose mistakes all
  the tied pictures have, or "unknown: too lossy to tell A from B". A lossy file below
  ``MIN_CORRECT_QUALITY`` is never called correct.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rasterlab.course.catalogue import (
    BIT,
    PREPARE_MISTAKES,
    SHADE_MISTAKES,
    mistake_bits,
    mistake_names,
    stage_bits,
)
from rasterlab.grading import judge

LOSSLESS_CANDIDATES = 8  # pictures tried with the lossless rule, fewest bad pixels first
LOSSY_CANDIDATES = 12  # pictures saved like a lossy file and tried
WEBP_CANDIDATES = 8  # the same for a WebP (its encoder is four times slower)


@dataclass
class Decision:
    """verdict: "correct" | "mistake" | "unknown"; picture: the picture the verdict names,
    or the nearest one for "unknown"; reason (unknown only): "no-match", "too-lossy"
    (``rival`` explains it as well) or "low-quality"; region: where the file differs from
    the correct render (None when it is explained); fits: picture -> Fit of the pictures
    tried."""

    verdict: str
    picture: int
    reason: str | None = None
    rival: int | None = None
    region: judge.Region | None = None
    fits: dict[int, judge.Fit] = field(default_factory=dict)
    hidden: tuple[str, ...] = ()  # names this lossy file cannot show (the pictures
    # that add them explain it as well)


class TiePixels:
    """The tie pixels of each variant of a course scene (:func:`judge.edge_mask`), made
    when first asked; None for a scene under "opengl" (no catalogue, no edge rule)."""

    def __init__(self, scene) -> None:
        self.scene = scene
        self._inputs: Any = None
        self._preps: dict[int, Any] = {}
        self._masks: dict[int, np.ndarray] = {}

    def mask(self, bits: int) -> np.ndarray | None:
        if self.scene is None or self.scene.render.conventions != "course":
            return None
        from rasterlab.course.conventions import load_course_inputs, prepare_course

        if self._inputs is None:
            self._inputs = load_course_inputs(self.scene)
        key = stage_bits(bits, PREPARE_MISTAKES)
        if key not in self._preps:
            self._preps[key] = prepare_course(self._inputs, key)
        # the edges depend on the geometry, the faces filled, the sampling and the
        # output: not on the shading or the depth test
        shape = bits & ~(mistake_bits(SHADE_MISTAKES) | BIT["no-zbuffer"]
                         | BIT["zbuffer-reversed"])
        if shape not in self._masks:
            self._masks[shape] = judge.edge_mask(self._preps[key], shape)
        return self._masks[shape]

    def scaled(self, estimate: float) -> Iterator[tuple[float, np.ndarray, np.ndarray]]:
        """The correct render with fx, fy (the labs' ax, ay) scaled about the principal
        point by the factors near ``estimate`` a student's constants give (``estimate``
        to 2 and 3 digits, and fx times it rounded to 1, 10 and 100): (factor, picture
        (H, W, 3) uint8, its tie pixels (H, W) bool) each. None under "opengl" or for
        a wireframe or points scene."""
        if self.mask(0) is None or self._preps[0].mode != 0:
            return
        from dataclasses import replace

        from cpu_raster import course as kernels
        from rasterlab.course.conventions import face_normals

        base = self._preps[0]
        factors = [round(estimate, 2), round(estimate, 3)]
        factors += [round(base.fx * estimate, -k) / base.fx for k in (0, 1, 2)]
        for factor in dict.fromkeys(f for f in factors if f > 0):
            prep = replace(base, fx=base.fx * factor, fy=base.fy * factor)
            vis = kernels.rasterize(prep, 0)
            image = kernels.finish(kernels.shade(prep, vis, 0, face_normals(prep)), 0,
                                   prep.background)
            yield factor, image, judge.edge_mask(prep, 0)


def _first_bits(members: list[list[int]], k: int) -> int:
    return min(members[k], key=lambda b: (len(mistake_names(b)), b))


def decide_lossless(pixels: np.ndarray, vs, metrics: list, members: list[list[int]],
                    ties: TiePixels) -> Decision:
    """The lossless verdict (module docstring). ``metrics[k]``: (bad fraction, mean abs,
    coverage) of picture k against the file (bad above judge.MAX_DIFF)."""
    pc = vs.picture_index(0)
    order = sorted(range(len(vs.pictures)),
                   key=lambda k: (metrics[k][0], metrics[k][1], k != pc))
    n = pixels.shape[0] * pixels.shape[1]
    correct = np.asarray(vs.pictures[pc])
    # everything the student or the correct render draws: a candidate whose bad pixels
    # all lie in it is judged there (lossless_fit_in checks, else the whole image)
    box = judge.crop_box([judge.drawn(pixels, vs.background),
                          judge.drawn(correct, vs.background)], margin=2)
    fits: dict[int, judge.Fit] = {}
    for k in order[:LOSSLESS_CANDIDATES]:
        fit, _ = judge.lossless_fit_in(pixels, np.asarray(vs.pictures[k]), vs.background,
                                       ties.mask(_first_bits(members, k)), box,
                                       int(round(metrics[k][0] * n)))
        fits[k] = fit
        if fit.explains:
            return Decision("correct" if k == pc else "mistake", k, fits=fits)
    _, unexplained = judge.lossless_fit_in(pixels, correct, vs.background, ties.mask(0), box,
                                           int(round(metrics[pc][0] * n)))
    return Decision("unknown", order[0], "no-match", None, judge.largest_region(unexplained),
                    fits)


#: a tie pixel is taken from a lossy file only where the file is this far from the picture
#: there (a crack of background, another face's color); the copy with them is used only
#: when it is nearer the file than the plain one (:class:`_Copies`)
TIE_FROM_FILE = 32


def _with_ties(picture: np.ndarray, pixels: np.ndarray, edges: np.ndarray | None
               ) -> np.ndarray:
    """``picture`` with its tie pixels taken from the student's file where the file
    differs there by more than TIE_FROM_FILE: a tie pixel may be anything (the lossless
    rule), so the copy saved like the file carries the student's choice there."""
    if edges is None or not edges.any():
        return picture
    far = edges & (judge.channel_diff(picture, pixels) > TIE_FROM_FILE)
    if not far.any():
        return picture
    out = np.array(picture)
    out[far] = pixels[far]
    return out


class _Copies:
    """The pictures saved like the file, on crops: a picture's copy is made on the box
    around what it and the student draw (aligned to the JPEG's 16 x 16 blocks, so the
    blocks are the file's; outside it both are the background, which the format keeps
    exactly), with its tie pixels taken from the file. Coefficients are cached by box."""

    def __init__(self, pixels, lossy, vs, members, ties) -> None:
        self.pixels, self.lossy, self.vs, self.members = pixels, lossy, vs, members
        self.ties = ties if lossy.format == "JPEG" else TiePixels(None)  # WebP chooses
        # its modes per macroblock: a changed pixel changes more than its own block
        self.tables = lossy.tables()
        self.sub = lossy.chroma_subsampling()
        self.bg = np.asarray(vs.background, np.uint8).reshape(1, 1, 3)
        self.student_drawn = judge.channel_diff(
            pixels, np.broadcast_to(self.bg, pixels.shape)) > judge.LOSSY_MAX_DIFF
        self._copy: dict[tuple, np.ndarray] = {}
        self._coefs: dict[tuple, list[np.ndarray]] = {}

    def box(self, *ks: int) -> tuple[slice, slice]:
        if self.lossy.format != "JPEG":  # WebP adapts its quantiser to the whole image
            return slice(0, self.pixels.shape[0]), slice(0, self.pixels.shape[1])
        return judge.crop_box([self.student_drawn] + [
            judge.sparse_drawn(np.asarray(self.vs.pictures[k]), self.bg) for k in ks])

    def copy(self, k: int, box) -> np.ndarray:
        """Picture k saved like the file on ``box``: as it is, or with its tie pixels
        taken from the file (:func:`_with_ties`), whichever is nearer the file."""
        key = (k, box[0].start, box[0].stop, box[1].start, box[1].stop)
        if key not in self._copy:
            plain = np.ascontiguousarray(np.asarray(self.vs.pictures[k])[box])
            copies = [self.lossy.apply(plain)]
            edges = self.ties.mask(_first_bits(self.members, k))
            tied = _with_ties(plain, self.pixels[box], None if edges is None else edges[box])
            if tied is not plain:
                copies.append(self.lossy.apply(tied))
            mine = self.coefs(None, box)
            fits = [judge.coefficients(c, self.tables, self.sub) for c in copies]
            energy = [sum(float(np.square(a - b, dtype=np.float64).sum())
                          for a, b in zip(mine, f, strict=True)) for f in fits]
            best = int(np.argmin(energy))
            self._copy[key] = copies[best]
            self._coefs[key] = fits[best]
        return self._copy[key]

    def coefs(self, k: int | None, box) -> list[np.ndarray]:
        """The coefficients of picture k's copy on ``box`` (k None: the student's)."""
        key = (k, box[0].start, box[0].stop, box[1].start, box[1].stop)
        if key not in self._coefs:
            if k is not None:
                self.copy(k, box)
            else:
                self._coefs[key] = judge.coefficients(
                    np.ascontiguousarray(self.pixels[box]), self.tables, self.sub)
        return self._coefs[key]

    def full(self, k: int) -> np.ndarray:
        """Picture k's copy at the image's size (the background outside its box)."""
        box = self.box(k)
        out = np.empty_like(self.pixels)
        out[:] = self.bg
        out[box] = self.copy(k, box)
        return out


def decide_lossy(pixels: np.ndarray, lossy, vs, metrics: list, members: list[list[int]],
                 ties: TiePixels) -> tuple[Decision, dict]:
    """The lossy verdict (module docstring). -> (Decision, picture -> its copy saved like
    the file, for the pictures tried). Each picture is saved with its tie pixels taken
    from the file (:func:`_with_ties`), on a crop (:class:`_Copies`)."""
    pc = vs.picture_index(0)
    correct = np.asarray(vs.pictures[pc])
    saved = _Copies(pixels, lossy, vs, members, ties)
    box_c = saved.box(pc)
    own_loss = float(np.abs(saved.copy(pc, box_c).astype(np.int16)
                            - correct[box_c].astype(np.int16)).mean())
    own_loss *= (box_c[0].stop - box_c[0].start) * (box_c[1].stop - box_c[1].start) / (
        pixels.shape[0] * pixels.shape[1])  # the mean over the whole image
    nearest = min(m[1] for m in metrics)
    near = sorted((k for k in range(len(vs.pictures))
                   if metrics[k][1] <= nearest + 2.0 * own_loss + 0.5),
                  key=lambda k: metrics[k][1])[:LOSSY_CANDIDATES if lossy.format == "JPEG"
                                                else WEBP_CANDIDATES]
    candidates = list(dict.fromkeys([pc, *near]))
    blocks = judge.drawn_block_count(judge.drawn_mask(pixels, correct, vs.background))
    fits = {}
    for k in candidates:
        box = saved.box(k)
        fits[k] = judge.lossy_fit(saved.coefs(None, box), saved.coefs(k, box), blocks)
    copies = {k: saved.full(k) for k in candidates}
    explaining = sorted((k for k in candidates if fits[k].explains),
                        key=lambda k: (fits[k].energy, k != pc))
    if not explaining:
        best = min(candidates, key=lambda k: fits[k].energy)
        off = judge.channel_diff(pixels, copies[pc]) > judge.LOSSY_MAX_DIFF
        return Decision("unknown", best, "no-match", None, judge.largest_region(off),
                        fits), copies
    best = explaining[0]
    tied = [best]
    # every other picture tried, explaining or not: one that misses the rule by a block
    # but cannot be told from the best is as good an explanation
    for o in sorted((k for k in candidates if k != best), key=lambda k: fits[k].energy):
        box = saved.box(best, o)
        if not judge.told_apart(saved.coefs(None, box), saved.coefs(best, box),
                                saved.coefs(o, box)):
            tied.append(o)
    common = _common(tied, members)
    if common is None:
        return Decision("unknown", best, "too-lossy", tied[1], None, fits), copies
    hidden = sorted({n for k in tied if k != common for n in
                     set(mistake_names(_first_bits(members, k)))
                     - set(mistake_names(_first_bits(members, common)))})
    if common == pc:
        if lossy.quality < judge.MIN_CORRECT_QUALITY:
            return Decision("unknown", common, "low-quality", None, None, fits,
                            tuple(hidden)), copies
        return Decision("correct", common, fits=fits, hidden=tuple(hidden)), copies
    return Decision("mistake", common, fits=fits, hidden=tuple(hidden)), copies


def _common(tied: list[int], members: list[list[int]]) -> int | None:
    """Of pictures that a lossy file cannot tell apart, the one whose mistakes every
    other one also has (the correct render has none): what they all agree on. None when
    there is no such picture (then the file is too lossy to tell them apart)."""
    for k in sorted(tied, key=lambda k: len(mistake_names(_first_bits(members, k)))):
        mine = _first_bits(members, k)
        if all(any(b & mine == mine for b in members[o]) for o in tied):
            return k
    return None
