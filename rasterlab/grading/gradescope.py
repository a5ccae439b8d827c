"""``rasterlab explain ... --gradescope results.json``: Gradescope's autograder output.

The file is the one Gradescope reads from ``/autograder/results/results.json``: a
top-level ``score`` (the sum of the tests' scores), ``output`` (the verdict line and the
feedback), ``visibility`` and ``tests``, one per scene, each with ``name``, ``score``,
``max_score``, ``output`` and ``status`` ("passed" for a correct picture, else "failed").
A student's file that cannot be read, or has another size, still gets a results.json
(0 points and the reason) before explain exits 2.
Points come from the scene's ``[grade]`` table (:mod:`rasterlab.grading.grade`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from rasterlab.errors import RasterlabError


def check_output(path: str | os.PathLike) -> Path:
    """The results file can be written (its folder exists); RasterlabError else."""
    p = Path(path)
    if p.is_dir():
        raise RasterlabError("--gradescope: is a directory, not a file to write", file=p)
    if not p.parent.is_dir():
        raise RasterlabError(f"--gradescope: no such directory {str(p.parent)!r}", file=p)
    return p


def results(tests: list[tuple[str, object]], scene) -> dict:
    """The results.json object for (test name, Explanation) pairs of one scene."""
    from rasterlab.grading.explain import verdict_line
    from rasterlab.grading.grade import grade_table, score

    table = grade_table(scene)
    out_tests, lines, total = [], [], 0.0
    for name, ex in tests:
        points = score(ex.verdict, ex.named, table)
        total += points
        text = "\n".join(x for x in (verdict_line(ex), ex.note and f"note: {ex.note}",
                                     ex.feedback()) if x)
        lines.append(text)
        out_tests.append({"name": name, "score": points, "max_score": table.points,
                          "output": text, "visibility": "visible",
                          "status": "passed" if ex.verdict == "correct" else "failed"})
    return {"score": total, "output": "\n\n".join(lines), "visibility": "visible",
            "stdout_visibility": "hidden", "tests": out_tests}


def write_results(path: str | os.PathLike, tests: list[tuple[str, object]], scene) -> Path:
    from rasterlab.atomic import write_atomic

    data = json.dumps(results(tests, scene), indent=1).encode("utf-8")
    return write_atomic(path, lambda f: f.write(data), "Gradescope results")


def write_error(path: str | os.PathLike, name: str, message: str, scene) -> Path:
    """results.json for a submission that could not be explained (unreadable, another
    size): 0 points and the reason, so the student sees it."""
    from rasterlab.atomic import write_atomic
    from rasterlab.grading.grade import grade_table

    table = grade_table(scene)
    text = f"error: {message}"
    data = {"score": 0.0, "output": text, "visibility": "visible",
            "stdout_visibility": "hidden",
            "tests": [{"name": name, "score": 0.0, "max_score": table.points,
                       "output": text, "visibility": "visible", "status": "failed"}]}
    raw = json.dumps(data, indent=1).encode("utf-8")
    return write_atomic(path, lambda f: f.write(raw), "Gradescope results")
