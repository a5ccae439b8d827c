"""Hashes of every CPU frame a kernel change must leave byte-identical.

    python tools/frame_hashes.py > before.json          # on the old code
    python tools/frame_hashes.py --compare before.json  # on the new: exit 1 on a change

Draws on the CPU backend, each with the maps on and off (the color must not depend on
them): all conformance cases (and their coverage passes), the demo scene, and the
benchmark's standard scenes at 256x256 (the shadings, highlights, two lights, shadows; the
spot and blub models where ``../shared/models`` is there). Hashes each Frame's color,
depth, coverage, object_id and normal (sha256 of the bytes, with dtype and shape). ``-k
PATTERN`` keeps the frames whose name contains it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

FIELDS = ("color", "depth", "coverage", "object_id", "normal")


def frame_hashes(frame) -> dict[str, str]:
    """sha256 of each of a Frame's arrays (with its dtype and shape); absent ones left out."""
    out = {}
    for name in FIELDS:
        a = getattr(frame, name, None)
        if a is None:
            continue
        a = np.ascontiguousarray(a)
        h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
        out[name] = h.hexdigest()[:20]
    return out


def scenes(workdir: Path):
    """(name, scene) of every frame to hash."""
    from rasterlab.bench.renders import standard_scenes
    from rasterlab.conformance.cases import all_cases
    from rasterlab.paths import demo_scene_path
    from rasterlab.scene import load_scene

    for case in all_cases(workdir):
        yield f"case:{case.name}", case.scene
        for k, p in enumerate(case.passes):
            yield f"case:{case.name}:pass{k}", p
    yield "demo", load_scene(demo_scene_path())
    for b in standard_scenes():
        if "1M" in b.name or "-2048" in b.name or "-4096" in b.name:
            continue  # the same kernels as the 100k sphere's, at more cost
        s = b.build()
        yield f"bench:{b.name}", replace(s, image=replace(s.image, width=256, height=256))


def collect(pattern: str | None) -> dict[str, dict[str, str]]:
    from cpu_raster.render import render

    out = {}
    with tempfile.TemporaryDirectory(prefix="rasterlab-hashes-") as work:
        for name, scene in scenes(Path(work)):
            if pattern and pattern not in name:
                continue
            for maps in (True, False):
                out[f"{name}:maps={int(maps)}"] = frame_hashes(render(scene, maps=maps))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--compare", type=Path, help="a JSON of an earlier run: report changes")
    ap.add_argument("-k", dest="pattern", help="only frames whose name contains PATTERN")
    args = ap.parse_args(argv)
    now = collect(args.pattern)
    if args.compare is None:
        json.dump(now, sys.stdout, indent=1, sort_keys=True)
        print()
        return 0
    before = json.loads(args.compare.read_text())
    changed = [(k, f) for k, v in now.items() if k in before
               for f in v if before[k].get(f) != v[f]]
    missing = sorted(set(before) - set(now)) if not args.pattern else []
    arrays = sum(len(v) for v in now.values())
    for k, f in changed:
        print(f"CHANGED {k} {f}")
    for k in missing:
        print(f"MISSING {k}")
    print(f"{len(now)} frames, {arrays} arrays: {len(changed)} changed, "
          f"{len(missing)} missing")
    return 1 if changed or missing else 0


if __name__ == "__main__":
    sys.exit(main())
