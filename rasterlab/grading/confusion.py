"""The confusion table of explain (docs/explain.md, "What explain tells apart").

``python -m rasterlab.grading.confusion [SCENE.toml ...] [--quality Q] [--markdown]``
renders each scene's 154 variants once, feeds every one of them back to explain as a
lossless PNG and as a JPEG of quality Q (default 85, Pillow's encoder), and prints, per
scene: how many variants were named (the variant is among those of the verdict's
picture; for a picture equal to the correct render, "correct"), which variants share one
picture (explain names them together; names that cannot show in the scene are left
out), and every variant whose JPEG got another verdict. Without SCENE, the lab 2 and
lab 4 scenes of examples/course on the generated stand-in (1000 x 1000).
"""

from __future__ import annotations

import argparse
import io
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

from rasterlab.course.catalogue import BIT, mistake_names, names_text


def _jpeg(image: np.ndarray, quality: int):
    from rasterlab.grading.student import load_student

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, "JPEG", quality=quality)
    with tempfile.NamedTemporaryFile(suffix=".jpg", delete=False) as f:
        f.write(buf.getvalue())
    try:
        return load_student(f.name)
    finally:
        Path(f.name).unlink()


def measure(scene_path: Path, quality: int) -> dict:
    """Feed every variant of the scene back; the counts, the groups and the misses."""
    from rasterlab.grading.explain import explain
    from rasterlab.grading.variants import render_variants
    from rasterlab.scene import load_scene

    scene = load_scene(scene_path)
    start = time.perf_counter()
    vs = render_variants(scene)
    render_s = time.perf_counter() - start
    pc = vs.picture_index(0)
    result = {"scene": str(scene_path), "variants": len(vs.bits),
              "pictures": len(vs.pictures), "render_s": render_s, "png_named": 0,
              "jpeg_named": 0, "jpeg_correct_within_noise": 0, "jpeg_unknown": 0,
              "jpeg_named_part": 0, "misses": [],
              "png_s": 0.0, "jpeg_s": 0.0}
    indist = None
    for bits in vs.bits.tolist():
        image = np.asarray(vs.image(bits))
        want = "correct" if vs.picture_index(bits) == pc else "mistake"
        for kind in ("png", "jpeg"):
            t = time.perf_counter()
            student = image if kind == "png" else _jpeg(image, quality)
            ex = explain(student, scene, variants=vs)
            result[f"{kind}_s"] += time.perf_counter() - t
            indist = ex.indistinguishable
            group = {e.bits for e in ex.ranking if e.picture == 0}
            ok = ex.verdict == want and (want == "correct" or bits in group)
            if ok:
                result[f"{kind}_named"] += 1
            elif (kind == "jpeg" and ex.verdict == "mistake" and ex.best.bits & bits
                  == ex.best.bits and set(mistake_names(bits & ~ex.best.bits))
                  <= set(ex.hidden)):  # what it names, it made; the rest cannot show
                result["jpeg_named_part"] += 1
                result["misses"].append((f"jpeg {names_text(mistake_names(bits))}",
                                         f"named {names_text(ex.best.mistakes)}, the file "
                                         "cannot show: " + ", ".join(ex.hidden)))
            elif kind == "jpeg" and ex.verdict == "correct":
                result["jpeg_correct_within_noise"] += 1
                result["misses"].append((names_text(mistake_names(bits)),
                                         "correct, the file cannot show: "
                                         + ", ".join(ex.hidden)))
            elif kind == "jpeg" and ex.verdict == "unknown":
                result["jpeg_unknown"] += 1
                result["misses"].append((f"jpeg {names_text(mistake_names(bits))}",
                                         f"unknown ({ex.reason})"))
            else:
                got = f"{ex.verdict}: {names_text(ex.best.mistakes)}"
                result["misses"].append((f"{kind} {names_text(mistake_names(bits))}", got))
    hidden = sum(BIT[m] for m in indist or ())
    groups = []
    for members in vs.members():
        shown = [b for b in members if not b & hidden]
        if len(shown) > 1:
            groups.append(" = ".join(names_text(mistake_names(b)) for b in shown))
    result["indistinguishable"] = list(indist or ())
    result["groups"] = sorted(groups)
    return result


def format_result(r: dict, quality: int, markdown: bool) -> str:
    n = r["variants"]
    other = n - sum(r[k] for k in ("jpeg_named", "jpeg_named_part",
                                   "jpeg_correct_within_noise", "jpeg_unknown"))
    lines = [f"{'### ' if markdown else ''}{r['scene']}", "",
             f"- {n} variants, {r['pictures']} distinct pictures (rendered in "
             f"{r['render_s']:.1f} s)",
             f"- fed back as PNG: {r['png_named']}/{n} named "
             f"({r['png_s'] / n:.2f} s each)",
             f"- fed back as JPEG quality {quality}: {r['jpeg_named']}/{n} named, "
             f"{r['jpeg_named_part']} named but for a mistake the file cannot show, "
             f"{r['jpeg_correct_within_noise']} called correct (the file too lossy to show "
             f"the mistake), {r['jpeg_unknown']} unknown (too lossy to tell), "
             f"{other} other ({r['jpeg_s'] / n:.2f} s each)",
             "- cannot change this scene's picture (reported apart): "
             + (", ".join(r["indistinguishable"]) or "none"),
             f"- variants sharing one picture (named together), {len(r['groups'])} groups:"]
    lines += [f"  - {g}" for g in r["groups"]]
    if r["misses"]:
        lines.append("- other verdicts:")
        lines += [f"  - {what} -> {got}" for what, got in r["misses"]]
    return "\n".join(lines)


def _example_scenes(folder: Path) -> list[Path]:
    import shutil

    from rasterlab.course.standins import write_standin

    examples = Path(__file__).resolve().parents[2] / "examples" / "course"
    write_standin(folder)
    out = []
    for name in ("lab2-flat.toml", "lab4-gouraud-texture.toml"):
        shutil.copy(examples / name, folder / name)
        out.append(folder / name)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rasterlab.grading.confusion",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("scenes", nargs="*", metavar="SCENE.toml")
    p.add_argument("--quality", type=int, default=85)
    p.add_argument("--markdown", action="store_true")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="rasterlab-confusion-") as tmp:
        scenes = [Path(s) for s in args.scenes] or _example_scenes(Path(tmp))
        for scene in scenes:
            print(format_result(measure(scene, args.quality), args.quality, args.markdown))
            print()
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
