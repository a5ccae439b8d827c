"""``rasterlab variants SCENE.toml -o VARIANTS.npz``: a course scene's catalogue of
mistakes rendered once, for explain and grade ``--variants``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from rasterlab.errors import RasterlabError
from rasterlab.grading.variants import save_variants, variants_for
from rasterlab.scene import load_scene

HELP = "render a course scene's catalogue of mistakes once (for explain and grade --variants)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", metavar="SCENE.toml", help="the scene")
    p.add_argument("-o", "--output", required=True, metavar="VARIANTS.npz",
                   help="the file to write (.npz)")


def run(args: argparse.Namespace) -> int:
    """``rasterlab variants``: render the catalogue once, write VARIANTS.npz."""

    if not str(args.scene).lower().endswith(".toml"):
        raise RasterlabError("variants needs a scene file (.toml)", file=args.scene)
    out = Path(args.output)
    if out.suffix.lower() != ".npz":
        raise RasterlabError("the variants file's name must end in .npz", file=out)
    if not out.parent.is_dir():
        raise RasterlabError(f"cannot write: no such directory {str(out.parent)!r}", file=out)
    scene = load_scene(args.scene)
    start = time.perf_counter()
    vs = variants_for(scene, None, "variants")
    save_variants(vs, out)
    print(f"wrote {out} ({len(vs.bits)} variants, {len(vs.pictures)} distinct pictures, "
          f"{vs.width}x{vs.height}, {time.perf_counter() - start:.1f} s)")
    sys.stdout.flush()
    return 0
