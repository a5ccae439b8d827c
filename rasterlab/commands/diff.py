"""``rasterlab diff A.png B.png``: the metrics of docs/contract.md §6, pass or fail, and a
heat map."""

from __future__ import annotations

import argparse
import json
import sys

from rasterlab.commands.args import check_output, fraction, non_negative_int, rgb, say
from rasterlab.errors import RasterlabError

HELP = "compare two images"
DEFAULT_MAX_DIFF = 2


DEFAULT_MAX_BAD_FRACTION = 0.001


EPILOG = f"""\
A pixel is bad when its largest channel difference exceeds --max-diff (default
{DEFAULT_MAX_DIFF}). Exit 0 when the fraction of bad pixels is at most --max-bad-fraction
(default {DEFAULT_MAX_BAD_FRACTION:g}), 1 otherwise, 2 for bad input.
"""


def run(args: argparse.Namespace) -> int:
    """``rasterlab diff``: exit 0 when the images are within the tolerance, 1 otherwise."""
    from rasterlab.diff.compare import compare_images, heatmap
    from rasterlab.io.images import load_rgb, save_png

    heat_path = check_output(args.heatmap, "--heatmap", (".png",)) if args.heatmap else None
    a = load_rgb(args.a)
    b = load_rgb(args.b)
    if a.shape != b.shape:
        raise RasterlabError(
            f"{args.a} is {a.shape[1]}x{a.shape[0]} but {args.b} is {b.shape[1]}x{b.shape[0]}"
        )
    metrics = compare_images(a, b, max_diff=args.max_diff, background=args.background)
    passed = metrics.within(max_bad_fraction=args.max_bad_fraction)
    if heat_path is not None:
        save_png(heat_path, heatmap(a, b, max_diff=args.max_diff, background=args.background))
    if args.json:
        record = metrics.to_dict()
        record.update(passed=passed, max_bad_fraction=args.max_bad_fraction, a=args.a, b=args.b)
        say(sys.stdout, json.dumps(record))
    else:
        verdict = "PASS" if passed else "FAIL"
        say(sys.stdout, metrics.format())
        say(sys.stdout, f"{verdict}: bad pixel fraction {metrics.bad_fraction:.6g} "
                         f"{'<=' if passed else '>'} {args.max_bad_fraction:g}")
    return 0 if passed else 1


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("a", metavar="A.png", help="the image under test")
    p.add_argument("b", metavar="B.png", help="the reference image")
    p.add_argument("--heatmap", metavar="OUT.png", help="write a heat map of the differences")
    p.add_argument("--max-diff", type=non_negative_int, default=DEFAULT_MAX_DIFF, metavar="N",
                   help=f"per-channel threshold of a bad pixel (default {DEFAULT_MAX_DIFF})")
    p.add_argument("--max-bad-fraction", type=fraction, default=DEFAULT_MAX_BAD_FRACTION,
                   metavar="F",
                   help=f"allowed fraction of bad pixels (default {DEFAULT_MAX_BAD_FRACTION:g})")
    p.add_argument("--background", type=rgb, metavar="R,G,B",
                   help="background color: also report the coverage mismatch")
    p.add_argument("--json", action="store_true", help="print one JSON object")

