"""How far student_lab's renders are from ``rasterlab render`` of the same scene.

Only the command line is used (``python -m rasterlab render SCENE -o PNG``), never the
grader's code. A harmless render may differ from rasterlab's by ±1 anywhere (rounding)
and by more only at tie pixels: single pixels along the edges of triangles (a pixel
exactly on an edge, which another arithmetic gives to the other triangle or to none).
``is_ties_and_pm1`` is that rule: the pixels that differ by more than 1 are few and form
no 2 x 2 block (a line one pixel wide never fills one; any region does).

    python -m tests.corpus.agreement OUT_DIR   # scenes of an existing corpus: a table
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from tests.corpus.student_lab import drawn_mask, read_scene, render

# a tie pixel is rare: at most this share of the drawn pixels may differ by more than 1
MAX_TIE_FRACTION = 0.001


def rasterlab_render(scene: Path, out_png: Path) -> np.ndarray:
    """``rasterlab render SCENE -o PNG`` (the CLI of the interpreter running this)."""
    subprocess.run([sys.executable, "-m", "rasterlab", "render", str(scene), "-o",
                    str(out_png)], check=True, capture_output=True)
    with Image.open(out_png) as im:
        return np.array(im.convert("RGB"))


def difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The largest channel difference of each pixel."""
    return np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2)


def has_block(mask: np.ndarray) -> bool:
    """Whether the mask holds a full 2 x 2 block."""
    return bool((mask[:-1, :-1] & mask[1:, :-1] & mask[:-1, 1:] & mask[1:, 1:]).any())


def summary(mine: np.ndarray, theirs: np.ndarray, drawn: int) -> dict[str, Any]:
    d = difference(mine, theirs)
    big = d > 1
    return {
        "differing": int((d > 0).sum()),
        "pm1": int((d == 1).sum()),
        "ties": int(big.sum()),
        "max_diff": int(d.max()),
        "tie_block": has_block(big),
        "drawn": drawn,
    }


def is_ties_and_pm1(s: dict[str, Any]) -> bool:
    """The differences are ±1 and a few tie pixels that form no region."""
    return not s["tie_block"] and s["ties"] <= MAX_TIE_FRACTION * max(s["drawn"], 1)


def compare_scene(scene: Path, variants: dict[str, dict[str, Any]],
                  work: Path | None = None) -> dict[str, dict[str, Any]]:
    """summary() of each named student_lab option set against rasterlab's render."""
    with tempfile.TemporaryDirectory() as tmp:
        theirs = rasterlab_render(scene, Path(work or tmp) / f"rasterlab-{scene.stem}.png")
    drawn = int(drawn_mask(theirs, read_scene(scene).background).sum())
    return {name: summary(render(scene, **opts), theirs, drawn)
            for name, opts in variants.items()}


def main(argv: list[str] | None = None) -> int:
    from tests.corpus.make_corpus import HARMLESS

    argv = sys.argv[1:] if argv is None else argv
    out_dir = Path(argv[0])
    variants = {"correct": {}} | {v.name: v.options for v in HARMLESS}
    table = {}
    for scene in sorted(out_dir.glob("*.toml")):
        table[scene.stem] = compare_scene(scene, variants)
        for name, s in table[scene.stem].items():
            print(f"{scene.stem:24} {name:16} differing {s['differing']:7} "
                  f"(±1 {s['pm1']:7}, more: {s['ties']:4}, max {s['max_diff']:3}, "
                  f"2x2 block {s['tie_block']}) of {s['drawn']} drawn: "
                  f"{'ok' if is_ties_and_pm1(s) else 'NOT ties and ±1'}")
    (out_dir / "agreement.json").write_text(json.dumps(table, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
