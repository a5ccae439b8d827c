"""How far from an edge does the GPU backend misjudge pixel centers? The measurement behind
tests/property/test_properties.py's NEAR_EDGE.

Random single triangles with corners on the 1/256 grid in and around the 64 x 64 view of
the soup tests (every second one a sliver: its third corner within 3 sub-pixels of a point
of the line of the other two), drawn by gpu_ref under the pixel camera and compared, pixel
by pixel, with the exact answer (integer edge functions; centers exactly on an edge, where
the top-left rule decides, counted apart). Prints how many centers were misjudged and how
far from the nearest edge's line they lie, in sub-pixel units (1/256 px)::

    python tools/llvmpipe_edges.py [triangles] [seed]

llvmpipe (Mesa 22.3, LLVM 15), seeds 1 and 2, 20,000 + 60,000 triangles: 2,424 misjudged,
all within 0.45 sub-pixel units (< 0.1: 1,426; 0.1-0.2: 664; 0.2-0.3: 267; 0.3-0.45: 67).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gpu_ref import GpuRenderer  # noqa: E402
from rasterlab.prepare import prepare_scene  # noqa: E402
from tests.property.test_properties import H, W, gpu_draw, pixel_scene  # noqa: E402

BANDS = (0.0, 0.1, 0.2, 0.3, 0.5, 1.0, np.inf)


def main(argv: list[str]) -> int:
    n = int(argv[0]) if argv else 2000
    rng = np.random.default_rng(int(argv[1]) if len(argv) > 1 else 0)
    cols, rows = np.meshgrid(np.arange(W), np.arange(H))
    cx = cols.astype(np.int64) * 256 + 128
    cy = rows.astype(np.int64) * 256 + 128
    dist: list[float] = []
    ties = 0
    with GpuRenderer() as gpu:
        for it in range(n):
            q = rng.integers(-16 * 256, 80 * 256 + 1, size=(3, 2)).astype(np.int64)
            if it % 2:
                t = rng.random()
                q[2] = np.rint(q[0] + t * (q[1] - q[0])).astype(np.int64) + rng.integers(-3, 4, 2)
            (ax, ay), (bx, by), (cx2, cy2) = q
            area = (bx - ax) * (cy2 - ay) - (cx2 - ax) * (by - ay)
            if area == 0:
                continue
            e = np.stack([(q[(k + 1) % 3, 0] - q[k, 0]) * (cy - q[k, 1])
                          - (q[(k + 1) % 3, 1] - q[k, 1]) * (cx - q[k, 0]) for k in range(3)])
            length = np.array([np.hypot(*(q[(k + 1) % 3] - q[k])) for k in range(3)])
            tie = np.any(e == 0, axis=0)
            inside = np.all((e > 0) == (area > 0), axis=0) & ~tie
            prep = prepare_scene(pixel_scene(q / 256.0, np.array([[0, 1, 2]], np.int32), "none"))
            got = gpu_draw(gpu, prep).coverage
            ties += int((tie & (got != inside)).sum())
            near = np.min(np.abs(e) / length[:, None, None], axis=0)
            dist += near[(got != inside) & ~tie].tolist()
        renderer = gpu.renderer
    d = np.asarray(dist)
    print(f"{renderer}: {n} triangles, {len(d)} centers misjudged"
          f" (and {ties} on an edge decided otherwise than 'outside')")
    if len(d):
        print(f"farthest from an edge's line: {d.max():.4f} sub-pixel units")
        for lo, hi in zip(BANDS, BANDS[1:], strict=False):
            print(f"  [{lo}, {hi}): {int(((d >= lo) & (d < hi)).sum())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
