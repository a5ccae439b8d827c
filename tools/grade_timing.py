"""Print how long explain --variants and grade take (docs/explain.md, "Measured").

    python tools/grade_timing.py [--size N]

Writes the generated stand-in and the lab-4 example (examples/course, resized to N x N,
default 1000) into a temporary folder, runs ``rasterlab variants`` once, then times
``rasterlab explain --variants`` on a PNG and a JPEG of the correct render (the whole
command, and explain's own ``seconds``) and ``rasterlab grade --variants`` on a class of
11 submissions (PNGs, JPEGs, a BGR picture, a broken file, one of another size, LMS
sub-folders) with --jobs 1 and 2. Prints the load average with each number: the
project's machine is shared.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str) -> tuple[float, str, str]:
    start = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "rasterlab", *args], capture_output=True,
                       text=True, cwd=ROOT)
    return time.perf_counter() - start, p.stdout, p.stderr


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load {one:.2f} {five:.2f} {fifteen:.2f}"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=int, default=1000)
    args = p.parse_args()
    sys.path.insert(0, str(ROOT))  # this checkout's rasterlab, not an installed one
    from rasterlab.course.catalogue import BIT
    from rasterlab.course.standins import write_standin
    from rasterlab.grading.variants import read_variants

    with tempfile.TemporaryDirectory(prefix="rasterlab-timing-") as tmp:
        folder = Path(tmp)
        write_standin(folder)
        text = (ROOT / "examples" / "course" / "lab4-gouraud-texture.toml").read_text()
        k = args.size / 1000.0
        for key, value in (("width", 1000), ("height", 1000), ("fx", 1200.0),
                           ("fy", 1200.0), ("cx", 500.0), ("cy", 500.0)):
            text = text.replace(f"{key} = {value}", f"{key} = {value * k!r}"
                                if isinstance(value, float) else f"{key} = {args.size}")
        scene = folder / "lab4.toml"
        scene.write_text(text, encoding="utf-8")
        npz = folder / "lab4.npz"
        s, out, _ = _run("variants", str(scene), "-o", str(npz))
        print(f"variants: {s:.1f} s ({out.strip()}) [{_load()}]")
        vs = read_variants(npz)
        c = np.asarray(vs.correct)
        Image.fromarray(c).save(folder / "correct.png")
        Image.fromarray(c).save(folder / "correct.jpg", quality=90)
        for name in ("correct.png", "correct.jpg"):
            s, out, _ = _run("explain", str(folder / name), str(scene), "--variants", str(npz),
                             "--json")
            inner = json.loads(out)["seconds"]
            print(f"explain {name}: {s:.2f} s the command, {inner:.2f} s explain itself "
                  f"[{_load()}]")
        klass = folder / "class"
        klass.mkdir()
        pictures = {"a.png": c, "b.jpg": c, "c.png": vs.image(BIT["light-sign"]),
                    "d.jpg": vs.image(BIT["no-final-flip"]),
                    "e.png": vs.image(BIT["no-final-flip"] | BIT["light-sign"]),
                    "f.png": c[..., ::-1], "h.png": c[: args.size // 2],
                    "i/x.png": vs.image(BIT["texture-not-flipped"]), "j/1.png": c,
                    "j/2.png": c, "k/y.jpg": vs.image(BIT["uv-swapped"])}
        for name, image in pictures.items():
            path = klass / name
            path.parent.mkdir(exist_ok=True)
            Image.fromarray(np.ascontiguousarray(image)).save(
                path, **({"quality": 85} if name.endswith(".jpg") else {}))
        (klass / "g.png").write_bytes(b"\x89PNG\r\n\x1a\n broken")
        for jobs in ("1", "2"):
            s, out, err = _run("grade", str(klass), str(scene), "--variants", str(npz),
                               "--jobs", jobs)
            print(f"grade --jobs {jobs}: {err.strip().splitlines()[-1]} [{_load()}]")
        shutil.rmtree(klass)
    return 0


if __name__ == "__main__":
    sys.exit(main())
