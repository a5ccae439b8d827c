"""explain's verdicts on the acceptance corpus, classified against the manifest's truth.

Each file is one of (docs/explain.md "Measured on a corpus no one tuned to"):

- ``right``: correct work called "correct", or a catalogue mistake named (among the
  variants of the verdict's picture, so a tie of this scene counts);
- ``unknown``: "unknown" (for a mistake or a defect outside the catalogue: the honest
  answer when nothing explains the file, or it is too lossy to tell);
- ``false-correct``: anything but correct work called "correct" (the worst error);
- ``wrong-name``: a mistake named that did not make the file;
- ``missed``: correct work not called correct.

    python -m tests.corpus.verdicts CORPUS_DIR     # the markdown table of docs/explain.md
"""

from __future__ import annotations

import json
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

KINDS = ("right", "unknown", "false-correct", "wrong-name", "missed")


def classify(row: dict[str, Any], ex) -> str:
    """The kind of one verdict ``ex`` (an Explanation) on the corpus file ``row``."""
    from rasterlab.course.catalogue import BIT

    same = {ex.best.bits} | {e.bits for e in ex.ranking if e.picture == 0}
    truth = row["truth"]
    if truth == "correct":
        return "right" if ex.verdict == "correct" else "missed"
    if ex.verdict == "correct":
        return "false-correct"
    if ex.verdict == "unknown":
        return "unknown"
    if truth == "catalogue" and sum(BIT[n] for n in row["names"]) in same:
        return "right"
    return "wrong-name"


def judge(rows: list[dict[str, Any]]) -> list[tuple[dict[str, Any], Any, str, float]]:
    """(row, Explanation, kind, seconds) for every corpus row; the catalogue of each
    scene is rendered once and its tie pixels shared, as grade does."""
    from rasterlab import load_scene
    from rasterlab.grading.explain import explain
    from rasterlab.grading.student import load_student
    from rasterlab.grading.variants import render_variants
    from rasterlab.grading.verdict import TiePixels

    scenes: dict[str, tuple] = {}
    out = []
    for row in rows:
        if row["scene"] not in scenes:
            scene = load_scene(row["scene"])
            scenes[row["scene"]] = (scene, render_variants(scene), TiePixels(scene))
        scene, vs, ties = scenes[row["scene"]]
        start = time.perf_counter()
        ex = explain(load_student(row["file"]), scene, variants=vs, ties=ties)
        out.append((row, ex, classify(row, ex), time.perf_counter() - start))
    return out


def judged_quality(row: dict[str, Any], ex) -> int:
    """The file's quality as explain judged it (100 for a lossless file)."""
    return ex.lossy.quality if ex.lossy is not None else 100


def table(results) -> str:
    """The markdown table: per format and truth, how many files of each kind."""
    counts: dict[tuple[str, str], Counter] = defaultdict(Counter)
    for row, _, kind, _ in results:
        counts[(row["format"], row["truth"])][kind] += 1
    lines = ["| format | truth | files | right | unknown | false correct | wrong name "
             "| correct missed |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    for (fmt, truth), c in sorted(counts.items()):
        lines.append(f"| {fmt} | {truth} | {sum(c.values())} | "
                     + " | ".join(str(c[k]) for k in KINDS) + " |")
    total = Counter()
    for c in counts.values():
        total.update(c)
    lines.append(f"| all | | {sum(total.values())} | "
                 + " | ".join(str(total[k]) for k in KINDS) + " |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    root = Path(argv[0])
    rows = json.loads((root / "manifest.json").read_text(encoding="utf-8"))
    for r in rows:
        r["file"], r["scene"] = str(root / r["file"]), str(root / r["scene"])
    start = time.perf_counter()
    results = judge(rows)
    print(table(results))
    seconds = sorted(s for *_, s in results)
    print(f"\n{len(results)} files in {time.perf_counter() - start:.0f} s; explain itself "
          f"per file: median {seconds[len(seconds) // 2]:.2f} s, max {seconds[-1]:.2f} s")
    for row, ex, kind, _ in results:
        if kind not in ("right", "unknown"):
            from rasterlab.grading.explain import verdict_line

            print(f"{kind}: {row['file']}: {verdict_line(ex)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
