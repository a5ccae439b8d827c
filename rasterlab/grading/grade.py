"""``rasterlab grade SUBMISSIONS SCENE.toml``: a class's pictures, one row each.

(docs/contract.md §10, docs/explain.md "Grading a class".) SUBMISSIONS is a folder: each
image file directly in it is one submission (named by its file name), and so is each
sub-folder holding exactly one image (named by the sub-folder: an LMS export). A file is
an image when Pillow knows its extension; other files (a README, a CSV) are not
submissions. A sub-folder with no image or several is an "error" row, as is a file that
cannot be read or has another size than the scene; the batch goes on.

The catalogue is rendered once for the batch (or read from ``--variants``) and each
submission is explained against it (:func:`rasterlab.grading.explain.explain`) on
``--jobs`` processes (forked, so the pictures are shared, not copied; where fork is not
available they read a temporary VARIANTS.npz, memory-mapped). Memory is the catalogue's
plus one submission per process, whatever the class size.

Scores: the scene's optional ``[grade]`` table, ``points`` (default 10) and ``deduct =
{ NAME = P }`` (default points / 2 per named mistake): correct ``points``, mistake
``max(0, points - sum of its deductions)``, unknown and error 0.
"""

from __future__ import annotations

import csv
import io
import math
import multiprocessing
import os
import re
import tempfile
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from rasterlab.course.catalogue import DESCRIPTION, FIX, MISTAKES
from rasterlab.errors import RasterlabError
from rasterlab.grading.pages import VERDICTS, write_submission_page

COLUMNS = ("name", "verdict", "mistakes", "description", "fix", "hint", "agreement",
           "score", "max_score", "message")


# ------------------------------------------------------------------------- [grade]


@dataclass(frozen=True)
class GradeTable:
    """The scene's ``[grade]`` table."""

    points: float = 10.0
    deduct: dict[str, float] = field(default_factory=dict)

    def deduction(self, name: str) -> float:
        return self.deduct.get(name, self.points / 2.0)


def _number(value: Any, where: str, path) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and value >= 0):
        raise RasterlabError(f"{where}: expected a number >= 0, got {value!r}", file=path)
    return float(value)


def grade_table(scene) -> GradeTable:
    """``[grade]`` of the scene's file (defaults when there is none); a RasterlabError
    naming the key for a bad value or an unknown mistake."""
    path = getattr(scene, "source", None)
    if path is None or Path(path).suffix.lower() != ".toml":
        return GradeTable()
    with open(path, "rb") as f:
        data = tomllib.load(f).get("grade")
    if data is None:
        return GradeTable()
    if not isinstance(data, dict):
        raise RasterlabError("[grade] must be a table", file=path)
    for key in data:
        if key not in ("points", "deduct"):
            raise RasterlabError(f"[grade]: unknown key '{key}' (known: points, deduct)",
                                 file=path)
    points = _number(data.get("points", 10.0), "[grade] points", path)
    deduct_raw = data.get("deduct", {})
    if not isinstance(deduct_raw, dict):
        raise RasterlabError("[grade] deduct: expected a table { NAME = P, ... }", file=path)
    deduct = {}
    for name, value in deduct_raw.items():
        if name not in MISTAKES:
            raise RasterlabError(f"[grade] deduct: unknown mistake '{name}' (known: "
                                 f"{', '.join(MISTAKES)})", file=path)
        deduct[name] = _number(value, f"[grade] deduct.{name}", path)
    return GradeTable(points, deduct)


def score(verdict: str, named: Sequence[str], table: GradeTable) -> float:
    """The points of one verdict (docs/contract.md §10)."""
    if verdict == "correct":
        return table.points
    if verdict == "mistake":
        return max(0.0, table.points - sum(table.deduction(m) for m in named))
    return 0.0


# ------------------------------------------------------------------------- submissions


def _is_image(path: Path) -> bool:
    from PIL import Image

    return path.is_file() and not path.name.startswith(".") and (
        path.suffix.lower() in Image.registered_extensions())


@dataclass(frozen=True)
class Submission:
    name: str
    path: Path | None
    message: str | None = None  # why it cannot be graded (no image, several)


def find_submissions(folder: str | os.PathLike) -> list[Submission]:
    """The submissions of ``folder`` in name order (see the module docstring)."""
    root = Path(folder)
    if not root.is_dir():
        raise RasterlabError("SUBMISSIONS must be a folder (of images, or of sub-folders "
                             "holding one image each)", file=root)
    found = []
    for entry in sorted(root.iterdir(), key=lambda p: p.name):
        if entry.name.startswith("."):
            continue
        if entry.is_symlink() and not entry.exists():
            found.append(Submission(entry.name, None, "a dangling link (to "
                                    f"{os.readlink(entry)}): the file it names is missing"))
            continue
        if entry.is_dir():
            try:
                inside = list(entry.iterdir())
            except OSError as e:
                found.append(Submission(entry.name, None, "cannot read the folder: "
                                        f"{e.strerror or e}"))
                continue
            images = sorted(p for p in inside if _is_image(p))
            if len(images) == 1:
                found.append(Submission(entry.name, images[0]))
            else:
                what = "no image file" if not images else (
                    f"{len(images)} image files ({', '.join(p.name for p in images[:3])}"
                    f"{', ...' if len(images) > 3 else ''})")
                found.append(Submission(entry.name, None, f"the folder holds {what}, "
                                        "not exactly one"))
        elif _is_image(entry):
            found.append(Submission(entry.name, entry))
    return found


# ------------------------------------------------------------------------- one row


@dataclass
class Row:
    name: str
    verdict: str
    mistakes: list[str]
    description: str
    fix: str
    hint: str | None
    agreement: float | None
    score: float
    max_score: float
    message: str | None
    page: str | None = None  # the explain page in the gallery, relative to --out

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("page")
        return d


def agreement(student: np.ndarray, correct: np.ndarray, background,
              max_diff: int = 2) -> float:
    """The fraction of the pixels drawn in either image (off the background by more than
    ``max_diff``) that are within ``max_diff`` of the correct render; 1.0 when neither
    draws anything (one compiled pass, :func:`cpu_raster.distance.agreement_counts`)."""
    from cpu_raster.distance import agreement_counts

    drawn, close = agreement_counts(student, np.asarray(correct), background, max_diff)
    return close / drawn if drawn else 1.0


_STATE: dict[str, Any] = {}


def _init_worker(scene_path: str, variants_path: str | None) -> None:
    """A worker that was not forked with the state: read the scene and the variants."""
    if "scene" in _STATE:
        return
    from rasterlab.grading.variants import read_variants
    from rasterlab.scene import load_scene

    scene = load_scene(scene_path)
    from rasterlab.grading.verdict import TiePixels

    _STATE.update(scene=scene, variants=read_variants(variants_path),
                  table=grade_table(scene), out=None, ties=TiePixels(scene))


def _safe(name: str, index: int) -> str:
    """A folder name for submission number ``index`` (0-based, in name order): the
    number first, so that names that differ only in characters the file system or a
    URL would mangle ("a b.png", "a_b.png") never share a folder."""
    tail = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "submission"
    return f"{index + 1:04d}-{tail}"


def grade_one(sub: Submission, out: str | None = None, index: int = 0) -> Row:
    """Explain one submission against the state's catalogue; an "error" row when it
    cannot be read or has another size."""
    from rasterlab.grading.explain import MAX_DIFF, explain
    from rasterlab.grading.student import load_student

    scene, vs, table = _STATE["scene"], _STATE["variants"], _STATE["table"]
    if sub.path is None:
        return Row(sub.name, "error", [], "", "", None, None, 0.0, table.points, sub.message)
    try:
        student = load_student(sub.path)
        ex = explain(student, scene, variants=vs, full=False, ties=_STATE.get("ties"))
    except RasterlabError as e:
        return Row(sub.name, "error", [], "", "", None, None, 0.0, table.points, str(e))
    correct = np.asarray(vs.correct)
    reference = ex.lossy.apply(correct) if ex.lossy is not None else correct
    named = list(ex.named)
    row = Row(sub.name, ex.verdict, named, " ".join(DESCRIPTION[m] for m in named),
              " ".join(FIX[m] for m in named), ex.hint,
              round(agreement(student.pixels, reference, vs.background, MAX_DIFF), 6),
              score(ex.verdict, named, table), table.points, ex.note)
    if out is not None:
        folder = Path(out) / "submissions" / _safe(sub.name, index)
        page = write_submission_page(folder, ex, student.pixels, vs, reference, sub.name,
                                     str(_STATE["scene"].source))
        row.page = page.relative_to(out).as_posix()
    return row


def _grade_indexed(args: tuple[int, Submission, str | None]) -> tuple[int, Row]:
    k, sub, out = args
    return k, grade_one(sub, out, k)


# ------------------------------------------------------------------------- the batch


def grade(submissions: list[Submission], scene, variants, jobs: int = 1,
          out: str | None = None, progress=None) -> list[Row]:
    """One row per submission, in their order."""
    from rasterlab.grading.verdict import TiePixels

    _STATE.update(scene=scene, variants=variants, table=grade_table(scene),
                  ties=TiePixels(scene))
    rows: list[Row | None] = [None] * len(submissions)
    tasks = [(k, s, out) for k, s in enumerate(submissions)]
    jobs = max(1, min(jobs, len(submissions)))
    done = 0
    if jobs == 1:
        for task in tasks:
            k, row = _grade_indexed(task)
            rows[k] = row
            done += 1
            if progress is not None:
                progress(done, len(tasks))
        return rows  # type: ignore[return-value]
    from rasterlab.grading.explain import distance

    distance(np.zeros((1, 1, 3), np.uint8), np.zeros((1, 1, 3), np.uint8), (0, 0, 0))
    methods = multiprocessing.get_all_start_methods()  # (the kernel loaded before a fork)
    tmp = None
    if "fork" in methods:
        ctx = multiprocessing.get_context("fork")
        init: tuple = (str(scene.source), None)
    else:  # the workers read the catalogue from a file, memory-mapped
        from rasterlab.grading.variants import save_variants

        ctx = multiprocessing.get_context()
        tmp = tempfile.TemporaryDirectory(prefix="rasterlab-grade-")
        path = variants.source or save_variants(variants, Path(tmp.name) / "variants.npz")
        init = (str(scene.source), str(path))
    try:
        with ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_init_worker,
                                 initargs=init) as pool:
            for k, row in pool.map(_grade_indexed, tasks, chunksize=1):
                rows[k] = row
                done += 1
                if progress is not None:
                    progress(done, len(tasks))
    finally:
        if tmp is not None:
            tmp.cleanup()
    return rows  # type: ignore[return-value]


# ------------------------------------------------------------------------- output


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, list):
        return " + ".join(value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def format_table(rows: list[Row]) -> str:
    """The rows as a text table: name, verdict, score, agreement, and what was found."""
    head = ("name", "verdict", "score", "agreement", "mistakes / hint / message")
    body = []
    for r in rows:
        what = " + ".join(r.mistakes) or r.hint or (r.message if r.verdict == "error"
                                                     else "") or ""
        agree = "" if r.agreement is None else f"{100 * r.agreement:.1f}%"
        body.append((r.name, r.verdict, f"{r.score:g}/{r.max_score:g}", agree, what))
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(4)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(line[:4], widths, strict=True))
             + "  " + line[4] for line in [head, *body]]
    counts = {v: sum(r.verdict == v for r in rows) for v in VERDICTS}
    lines.append(f"{len(rows)} submissions: " + ", ".join(f"{n} {v}" for v, n in
                                                          counts.items()))
    return "\n".join(line.rstrip() for line in lines)


def write_csv(path: Path, rows: list[Row]) -> None:
    from rasterlab.atomic import write_atomic

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(COLUMNS)
    for r in rows:
        d = r.to_dict()
        w.writerow([_cell(d[c]) for c in COLUMNS])
    data = buf.getvalue().encode("utf-8")
    write_atomic(path, lambda f: f.write(data), "CSV")


# ------------------------------------------------------------------------- command


