"""``rasterlab explain STUDENT.png SCENE.toml``: which catalogued mistake made this
picture (docs/explain.md); the page, the JSON and Gradescope's results."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from rasterlab.commands.args import positive_int
from rasterlab.errors import RasterlabError
from rasterlab.grading import gradescope
from rasterlab.grading.explain import DEFAULT_TOP, check_size, explain, format_text
from rasterlab.grading.pages import write_html
from rasterlab.grading.student import load_student
from rasterlab.grading.variants import variants_for
from rasterlab.scene import load_scene

HELP = "tell which catalogued mistake made a student's picture of a course scene (docs/explain.md)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("student", metavar="STUDENT.png", help="the student's picture")
    p.add_argument("scene", metavar="SCENE.toml", help="the scene it should show")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="DIR", help="write DIR/explain.html and its images")
    p.add_argument("--top", type=positive_int, default=DEFAULT_TOP, metavar="N",
                   help=f"how many pictures the ranking shows (default {DEFAULT_TOP})")
    p.add_argument("--variants", metavar="VARIANTS.npz",
                   help="the catalogue rendered once by rasterlab variants")
    p.add_argument("--gradescope", metavar="FILE",
                   help="also write Gradescope's autograder results.json")


def run(args: argparse.Namespace) -> int:
    """``rasterlab explain``: exit 0 when the verdict is "correct", 1 otherwise (user
    errors raise RasterlabError, exit 2 in the CLI)."""
    if not str(args.scene).lower().endswith(".toml"):
        raise RasterlabError("explain needs a scene file (.toml)", file=args.scene)
    results = None
    if getattr(args, "gradescope", None):
        results = gradescope.check_output(args.gradescope)
    scene = load_scene(args.scene)
    try:
        student = load_student(args.student)
        check_size(student.pixels, scene, args.student)
    except RasterlabError as e:
        if results is not None:  # the student still gets a result (0 points) and why
            gradescope.write_error(results, Path(args.scene).stem, str(e), scene)
        raise
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise RasterlabError("--out: is not a directory", file=out)
    vs = variants_for(scene, getattr(args, "variants", None), "explain", args.scene,
                      announce=True)
    ex = explain(student, scene, variants=vs)
    if args.json:
        print(json.dumps(ex.to_dict()))
    else:
        print(format_text(ex, args.top))
    if out is not None:
        page = write_html(out, ex, student.pixels, np.asarray(vs.correct),
                          np.asarray(vs.image(ex.best.bits)), args.top, str(args.student),
                          str(args.scene), scene.image.background)
        print(f"explain: wrote {page}", file=sys.stderr, flush=True)
    if results is not None:
        gradescope.write_results(results, [(Path(args.scene).stem, ex)], scene)
        print(f"explain: wrote {results}", file=sys.stderr, flush=True)
    return 0 if ex.verdict == "correct" else 1
