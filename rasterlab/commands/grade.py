"""``rasterlab grade SUBMISSIONS SCENE.toml``: every picture of a class judged as explain
judges one; the table, CSV, JSON and the gallery."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from rasterlab.commands.args import positive_int
from rasterlab.errors import RasterlabError
from rasterlab.grading.grade import find_submissions, format_table, grade, grade_table, write_csv
from rasterlab.grading.pages import write_gallery
from rasterlab.grading.variants import variants_for
from rasterlab.progress import ProgressBar
from rasterlab.scene import load_scene

HELP = "grade a folder of students' pictures of a scene"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("submissions", metavar="SUBMISSIONS",
                   help="a folder of images, or of sub-folders holding one image each")
    p.add_argument("scene", metavar="SCENE.toml", help="the scene they should show")
    p.add_argument("--variants", metavar="VARIANTS.npz",
                   help="the catalogue rendered once by rasterlab variants")
    p.add_argument("--csv", metavar="FILE", help="also write the rows as CSV")
    p.add_argument("--json", action="store_true", help="print the rows as one JSON list")
    p.add_argument("--out", metavar="DIR", help="write a gallery DIR/index.html and each "
                   "submission's explain page")
    p.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1, metavar="N",
                   help="compare on N processes (default: the machine's CPUs)")


def run(args: argparse.Namespace) -> int:
    """``rasterlab grade``: exit 0 when every submission was graded (whatever the
    verdicts), 2 on bad usage (a RasterlabError)."""

    if not str(args.scene).lower().endswith(".toml"):
        raise RasterlabError("grade needs a scene file (.toml)", file=args.scene)
    subs = find_submissions(args.submissions)
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise RasterlabError("--out: is not a directory", file=out)
    csv_path = Path(args.csv) if args.csv else None
    if csv_path is not None and not csv_path.parent.is_dir():
        raise RasterlabError(f"--csv: no such directory {str(csv_path.parent)!r}",
                             file=csv_path)
    scene = load_scene(args.scene)
    grade_table(scene)  # a bad [grade] table before any work
    start = time.perf_counter()
    vs = variants_for(scene, args.variants, "grade", args.scene)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    bar = ProgressBar("grade: submissions", len(subs))
    begin = time.perf_counter()
    rows = grade(subs, scene, vs, args.jobs, str(out) if out is not None else None, bar)
    bar.done()
    seconds = time.perf_counter() - begin
    if args.json:
        print(json.dumps([r.to_dict() for r in rows]))
    else:
        print(format_table(rows))
    if csv_path is not None:
        write_csv(csv_path, rows)
    if out is not None:
        write_gallery(out, rows, str(args.scene))
    per = seconds / len(rows) if rows else 0.0
    print(f"grade: {len(rows)} submissions in {seconds:.2f} s ({per:.2f} s each, "
          f"{args.jobs} jobs; {time.perf_counter() - start:.1f} s in all)",
          file=sys.stderr, flush=True)
    return 0
