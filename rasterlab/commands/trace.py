"""``rasterlab trace SCENE --pixel X,Y``: the numbers behind one pixel (docs/course.md
"The numbers behind a pixel")."""

from __future__ import annotations

import argparse
import json
import re
import sys

from rasterlab.commands.args import say
from rasterlab.errors import RasterlabError

HELP = "what the pipeline computes at one pixel of a scene's picture (the lab's numbers)"

EPILOG = """\
X is the column from the left, Y the row from the top of the PNG; the labs' (u, v) is
(X, H - 1 - Y) (v from the bottom; the labs flip the image at the end). --json prints the
numbers as one JSON object.
"""

_PIXEL = re.compile(r"\s*(-?\d+)\s*,\s*(-?\d+)\s*")


def pixel(text: str) -> tuple[int, int]:
    """X,Y as two integers (argparse type)."""
    m = _PIXEL.fullmatch(text)
    if m is None:
        raise argparse.ArgumentTypeError(f"expected X,Y (two integers), got {text!r}")
    return int(m.group(1)), int(m.group(2))


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", metavar="SCENE.toml", help="the scene")
    p.add_argument("--pixel", type=pixel, required=True, metavar="X,Y",
                   help="the pixel: column X from the left, row Y from the top")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    """``rasterlab trace``: exit 0 (user errors raise RasterlabError, exit 2)."""
    from rasterlab.grading.trace import trace

    if not str(args.scene).lower().endswith(".toml"):
        raise RasterlabError("trace needs a scene file (.toml)", file=args.scene)
    t = trace(args.scene, *args.pixel)
    say(sys.stdout, json.dumps(t.to_dict()) if args.json else t.format())
    return 0
