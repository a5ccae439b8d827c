"""``rasterlab explain STUDENT.png SCENE.toml``: which mistake made this picture?

(docs/contract.md §9; the catalogue is :data:`rasterlab.course.MISTAKES`, each name
described in docs/explain.md.) The scene is rendered correctly, with each mistake of the
catalogue and with each pair of them (1 + 17 + 136 variants), and the variants are ranked
by their distance to the student's image: the fraction of pixels off by more than
``MAX_DIFF`` in some channel, then the mean absolute difference.

Work is shared between variants: the stages of the course pipeline (prepare, fill,
shade, output) are each run once per distinct switch setting of the mistakes that change
them, in an order that keeps one fill result alive at a time; every variant is compared
as soon as it is made and only its metrics and a hash of its picture are kept.

Choices where the contract is silent (docs/explain.md says the same):

- Variants that give the very same picture (the same bytes) are one "picture": the
  ranking marks them with one ``picture`` number, and the verdict names all of them
  (``best`` is the one with the fewest mistakes, in catalogue order; ``same_picture``
  lists the others). The correct render wins a tie, so a scene where a mistake changes
  nothing calls the image correct.
- The verdict is "correct" when the best picture is the correct render's and at most
  ``MATCH_BAD_FRACTION`` of the pixels differ by more than ``MAX_DIFF``; "mistake" when
  the best picture is a mistake's and within the same bound; "unknown" otherwise (the
  closest variants are still listed).
- A scene with conventions "opengl" has no catalogue: it is compared with its correct
  render alone (verdict "correct" or "unknown").
"""

from __future__ import annotations

import argparse
import hashlib
import html
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rasterlab.course import (
    BIT,
    MISTAKES,
    OUTPUT_MISTAKES,
    PREPARE_MISTAKES,
    RASTER_MISTAKES,
    SHADE_MISTAKES,
    mistake_names,
    stage_bits,
)
from rasterlab.errors import RasterlabError

MAX_DIFF = 2  # a channel difference above this makes a pixel "bad" (as rasterlab diff)
#: at most this fraction of bad pixels for a match: a student's correct solution can
#: differ from ours on a few pixels (a JPEG decoded by another library, barycentrics
#: computed in another algebraic order on edge pixels)
MATCH_BAD_FRACTION = 0.005
DEFAULT_TOP = 5

#: One line per mistake (docs/explain.md has a paragraph on each, with its lab formula).
SUMMARY: dict[str, str] = {
    "no-final-flip": "the image is not flipped vertically at the end (upside down)",
    "texture-not-flipped": "the texture is not flipped before tex[int(h v), int(w u)]",
    "uv-swapped": "texel read at tex[int(w u), int(h v)] instead of tex[int(h v), int(w u)]",
    "transposed": "pixels written to img[x, y] instead of img[y, x]",
    "cull-inverted": "back-face test reversed: drawn where cos(n, l) > 0",
    "no-culling": "no back-face culling",
    "no-zbuffer": "no z-buffer: every fragment overwrites, in file order",
    "zbuffer-reversed": "z-buffer test reversed: the farthest fragment wins",
    "light-sign": "I = +cos instead of -cos",
    "no-clamp": "no np.clip before astype(np.uint8): values wrap around",
    "unnormalized-normals": "cos(n, l) without dividing by |n| |l|",
    "flat-instead-of-gouraud": "the face normal used where Gouraud (or Phong) was asked",
    "vertex-index-for-uv": "vt looked up with the v index of the face",
    "one-based-indices": "OBJ indices used without the -1",
    "rotation-transposed": "the usual rotation matrices instead of the labs' ones",
    "pixel-centers": "pixels sampled at (x + 0.5, y + 0.5)",
    "perspective-correct": "attributes interpolated perspective-correctly, not in screen "
                           "space",
}
assert tuple(SUMMARY) == MISTAKES


def variant_list() -> list[int]:
    """The bit sets explain renders: none, each mistake, each pair (catalogue order)."""
    bits = [BIT[m] for m in MISTAKES]
    pairs = [a | b for i, a in enumerate(bits) for b in bits[i + 1:]]
    return [0] + bits + pairs


@dataclass
class Entry:
    """One variant: its mistakes, its distance to the student's image, its picture."""

    bits: int
    bad_fraction: float
    mean_abs: float
    coverage_mismatch: int | None
    digest: bytes
    picture: int = -1  # index of its distinct picture in rank order, set by rank()

    @property
    def mistakes(self) -> tuple[str, ...]:
        return mistake_names(self.bits)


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

    def to_dict(self) -> dict[str, Any]:
        return {
            "verdict": self.verdict,
            "best": list(self.best.mistakes),
            "same_picture": [list(e.mistakes) for e in self.same_picture],
            "ranking": [
                {"mistakes": list(e.mistakes), "bad_fraction": e.bad_fraction,
                 "mean_abs": e.mean_abs, "coverage_mismatch": e.coverage_mismatch,
                 "picture": e.picture}
                for e in self.ranking
            ],
            "max_diff": MAX_DIFF,
            "match_bad_fraction": MATCH_BAD_FRACTION,
            "seconds": round(self.seconds, 3),
        }


# ------------------------------------------------------------------------- rendering


class CourseVariants:
    """Renders the variants of one course scene, sharing the stages between them.

    ``image(bits)`` gives one variant's picture (H, W, 3) uint8, row 0 at the top;
    ``each(bit_sets)`` yields (bits, picture) for many, ordered so that one fill result is
    alive at a time."""

    def __init__(self, scene) -> None:
        from rasterlab.course import load_course_inputs

        self.scene = scene
        self.inputs = load_course_inputs(scene)
        self._prep: dict[int, Any] = {}
        self._fnorm: dict[int, np.ndarray] = {}

    def prepared(self, bits: int):
        from rasterlab.course import face_normals, prepare_course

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


# ------------------------------------------------------------------------- ranking


def _distance(student: np.ndarray, image: np.ndarray, bits: int, background) -> Entry:
    """The variant's Entry: rasterlab.check.compare's bad fraction (threshold MAX_DIFF),
    mean absolute difference and coverage mismatch (by the background color), made in
    one compiled pass, and a hash of its picture."""
    from cpu_raster.course import image_distance

    bg = np.asarray(background, np.uint8)
    bad, total, cov = image_distance(np.ascontiguousarray(image), student, bg, MAX_DIFF)
    n = image.shape[0] * image.shape[1]
    digest = hashlib.blake2b(image.tobytes(), digest_size=16).digest()
    return Entry(bits, bad / n if n else 0.0, total / (3 * n) if n else 0.0, int(cov),
                 digest)


def rank(entries: list[Entry]) -> list[Entry]:
    """Best first: by bad fraction, mean difference, then fewer mistakes and catalogue
    order; variants with one picture get one ``picture`` number (in rank order)."""
    def order(e: Entry):
        names = e.mistakes
        return (e.bad_fraction, e.mean_abs, len(names), [MISTAKES.index(n) for n in names])

    ranked = sorted(entries, key=order)
    pictures: dict[bytes, int] = {}
    for e in ranked:
        e.picture = pictures.setdefault(e.digest, len(pictures))
    # keep each picture's variants together, in the order of their best member
    ranked.sort(key=lambda e: (e.picture, order(e)))
    return ranked


def check_size(student: np.ndarray, scene, file=None) -> None:
    """A RasterlabError (naming ``file``) unless ``student`` has the scene's size."""
    w, h = scene.image.width, scene.image.height
    if student.shape[:2] != (h, w):
        raise RasterlabError(
            f"the student's image is {student.shape[1]}x{student.shape[0]} but the scene "
            f"renders {w}x{h} ([image] width, height): give the image of this scene",
            file=file)


def explain(student: np.ndarray, scene, *, progress: Callable[[str], None] | None = None,
            renderer: CourseVariants | None = None) -> Explanation:
    """Rank every variant of ``scene`` by its distance to ``student`` (H, W, 3) uint8
    (row 0 at the top, the scene's size; else a RasterlabError)."""
    start = time.perf_counter()
    w, h = scene.image.width, scene.image.height
    check_size(student, scene)
    bg = scene.image.background
    student = np.ascontiguousarray(student, np.uint8)
    entries: list[Entry] = []
    if scene.render.conventions != "course":
        from cpu_raster import render

        entries.append(_distance(student, render(scene).color, 0, bg))
    else:
        renderer = renderer or CourseVariants(scene)
        bit_sets = variant_list()
        n = len(bit_sets)
        for k, (bits, image) in enumerate(renderer.each(bit_sets), start=1):
            entries.append(_distance(student, image, bits, bg))
            if progress is not None and (k % 22 == 0 or k == n):
                progress(f"explain: {k}/{n} variants rendered and compared "
                         f"({time.perf_counter() - start:.1f} s)")
    ranked = rank(entries)
    best = ranked[0]
    same = [e for e in ranked[1:] if e.picture == best.picture]
    if best.bad_fraction > MATCH_BAD_FRACTION:
        verdict = "unknown"
    else:
        verdict = "correct" if best.bits == 0 else "mistake"
    return Explanation(verdict, ranked, best, same, w, h, time.perf_counter() - start)


# ------------------------------------------------------------------------- output


def _names(bits_names: tuple[str, ...]) -> str:
    return " + ".join(bits_names) if bits_names else "correct"


def pictures(ex: Explanation) -> list[list[Entry]]:
    """The ranking as distinct pictures, best first, each the list of its variants."""
    groups: list[list[Entry]] = []
    for e in ex.ranking:
        if groups and groups[-1][0].picture == e.picture:
            groups[-1].append(e)
        else:
            groups.append([e])
    return groups


def format_text(ex: Explanation, top: int = DEFAULT_TOP) -> str:
    """The verdict line and the ranking of the ``top`` closest pictures."""
    b = ex.best
    pct = f"{100.0 * b.bad_fraction:.3g}% of the pixels differ by more than {MAX_DIFF}"
    also = ""
    if ex.same_picture:
        also = (" (the same picture as: "
                + "; ".join(_names(e.mistakes) for e in ex.same_picture) + ")")
    if ex.verdict == "correct":
        line = f"verdict: correct: the image is the correct render ({pct}){also}"
    elif ex.verdict == "mistake":
        what = "; ".join(SUMMARY[m] for m in b.mistakes)
        line = f"verdict: mistake: {_names(b.mistakes)}: {what} ({pct}){also}"
    else:
        line = (f"verdict: unknown: no variant matches; the closest is {_names(b.mistakes)} "
                f"({pct}){also}")
    lines = [line, f"ranking (closest {top} pictures of {ex.ranking[-1].picture + 1}, "
                   f"{len(ex.ranking)} variants):"]
    for k, group in enumerate(pictures(ex)[:top], start=1):
        e = group[0]
        cov = "" if e.coverage_mismatch is None else f", coverage {e.coverage_mismatch} px"
        lines.append(f"{k:3d}. {_names(e.mistakes):45s} bad {100 * e.bad_fraction:7.3f}%"
                     f", mean {e.mean_abs:7.3f}{cov}")
        lines += [f"     = {_names(x.mistakes)}" for x in group[1:]]
    return "\n".join(lines)


def write_html(out_dir: Path, ex: Explanation, student: np.ndarray, correct: np.ndarray,
               best: np.ndarray, top: int, student_name: str, scene_name: str,
               background=None) -> Path:
    """``out_dir/explain.html`` with the student's image, the correct render, the best
    variant and the heat maps of the student's image against both (PNGs beside it)."""
    from rasterlab.atomic import write_atomic
    from rasterlab.check.compare import heatmap, save_png
    from rasterlab.check.report import _CSS

    out_dir.mkdir(parents=True, exist_ok=True)
    files = {"student.png": student, "correct.png": correct, "best.png": best,
             "heat-correct.png": heatmap(student, correct, max_diff=MAX_DIFF,
                                         background=background),
             "heat-best.png": heatmap(student, best, max_diff=MAX_DIFF, background=background)}
    for name, image in files.items():
        save_png(out_dir / name, image)
    e = html.escape

    def fig(name: str, caption: str) -> str:
        return (f'<figure><a href="{name}"><img src="{name}" width="300" alt="{e(caption)}">'
                f"</a><figcaption>{e(caption)}</figcaption></figure>")

    verdict = format_text(ex, top).splitlines()[0].removeprefix("verdict: ")
    verdict = verdict.removeprefix(f"{ex.verdict}: ")
    cls = "pass" if ex.verdict == "correct" else "fail"
    rows = []
    for k, group in enumerate(pictures(ex)[:top], start=1):
        first = group[0]
        desc = "; ".join(SUMMARY[m] for m in first.mistakes) or "the labs' formulas, no mistake"
        also = "".join(f"<br>= {e(_names(x.mistakes))}" for x in group[1:])
        rows.append(f"<tr><td>{k}</td><td class=\"name\">{e(_names(first.mistakes))}{also}"
                    f"</td><td>{e(desc)}</td><td>{100 * first.bad_fraction:.3f}%</td>"
                    f"<td>{first.mean_abs:.3f}</td><td>{first.coverage_mismatch}</td></tr>")
    best_caption = f"best: {_names(ex.best.mistakes)}"
    page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>rasterlab explain: {e(student_name)}</title>
<style>{_CSS}</style>
</head>
<body>
<h1>rasterlab explain</h1>
<p class="env"><code>{e(student_name)}</code> against <code>{e(scene_name)}</code>,
{ex.width}x{ex.height}, {len(ex.ranking)} variants in {ex.seconds:.1f} s</p>
<p class="summary"><span class="status {cls}">{e(ex.verdict)}</span> {e(verdict)}</p>
<p class="thumbs">{fig("student.png", "the student's image")}{fig("correct.png", "correct render")}
{fig("best.png", best_caption)}</p>
<p class="thumbs">{fig("heat-correct.png", "student vs correct")}
{fig("heat-best.png", "student vs " + _names(ex.best.mistakes))}</p>
<p class="desc">Heat maps: black where equal, gray-blue within {MAX_DIFF}, yellow to red
above it, magenta where only one of the two drew (background {tuple(background or ())}).
The mistakes are described in docs/explain.md.</p>
<table>
<thead><tr><th>#</th><th>variant</th><th>what it does</th><th>bad pixels (&gt; {MAX_DIFF})</th>
<th>mean abs</th><th>coverage mismatch (px)</th></tr></thead>
<tbody>
{chr(10).join(rows)}
</tbody>
</table>
</body>
</html>
"""
    path = out_dir / "explain.html"
    write_atomic(path, lambda f: f.write(page.encode("utf-8")), "HTML")
    return path


# ------------------------------------------------------------------------- command


def _top(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return n


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("student", metavar="STUDENT.png", help="the student's picture")
    p.add_argument("scene", metavar="SCENE.toml", help="the scene it should show")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="DIR", help="write DIR/explain.html and its images")
    p.add_argument("--top", type=_top, default=DEFAULT_TOP, metavar="N",
                   help=f"how many pictures the ranking shows (default {DEFAULT_TOP})")


def run(args: argparse.Namespace) -> int:
    """``rasterlab explain``: exit 0 when the verdict is "correct", 1 otherwise (user
    errors raise RasterlabError, exit 2 in the CLI)."""
    from rasterlab.check.compare import load_rgb
    from rasterlab.scene import load_scene

    def say(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    if not str(args.scene).lower().endswith(".toml"):
        raise RasterlabError("explain needs a scene file (.toml)", file=args.scene)
    student = load_rgb(args.student)
    scene = load_scene(args.scene)
    check_size(student, scene, args.student)
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise RasterlabError("--out: is not a directory", file=out)
    renderer = CourseVariants(scene) if scene.render.conventions == "course" else None
    if renderer is not None:
        say(f"explain: rendering {len(variant_list())} variants of {args.scene} "
            "(the first run on a machine also compiles the course kernels, about 15 s)")
    ex = explain(student, scene, progress=say, renderer=renderer)
    if args.json:
        print(json.dumps(ex.to_dict()))
    else:
        print(format_text(ex, args.top))
    if out is not None:
        if renderer is not None:
            correct, best = renderer.image(0), renderer.image(ex.best.bits)
        else:
            from cpu_raster import render

            correct = best = render(scene).color
        page = write_html(out, ex, student, correct, best, args.top, str(args.student),
                          str(args.scene), scene.image.background)
        say(f"explain: wrote {page}")
    return 0 if ex.verdict == "correct" else 1
