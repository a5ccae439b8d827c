"""A turntable rendered on a dask cluster, checked against one process (docs/distributed.md).

    pip install 'rasterlab[dask]'
    python examples/dask_views.py OUT_DIR [--scene SCENE.toml] [--views 36] [--workers 2]

Starts a LocalCluster (``--workers`` processes, one thread each), renders a ``--views``
turntable of the scene (default: the demo) with
:func:`rasterlab.distributed.render_views_sharded`, checks that every frame equals
``cpu_raster.render_views`` in this process byte for byte (color, depth, coverage,
object_id, normal), prints the timings, and writes ``turntable.gif`` and a few PNG frames
into OUT_DIR. Exit status 1 if a frame differs.

Timings printed:

- one process: ``cpu_raster.render_views`` here, its kernels already loaded;
- the cluster's start (processes spawned, dask imported in each) and, measured in each
  fresh worker with ``client.run``, what the worker pays before its first frame: the
  import of cpu_raster and the first one-view render of the scene (which loads the
  kernels: the shipped ones, or a JIT compile when they are stale), against the same
  render once loaded;
- the sharded render on the warm workers.

A real cluster: replace the LocalCluster with ``Client("tcp://scheduler:8786")``; every
worker needs rasterlab installed (the same version) and the scene's files at the same
paths, or a scene of in-memory meshes.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

FIELDS = ("color", "depth", "coverage", "object_id", "normal")


def worker_start_up(scene_file: str | None) -> dict[str, float]:
    """Run in a fresh worker by ``client.run``: seconds to import cpu_raster and the scene
    loader, to render one small view of the scene the first time (the kernels loaded) and
    the second time (loaded)."""
    t0 = time.perf_counter()
    import cpu_raster
    from rasterlab import load_scene

    t1 = time.perf_counter()
    scene = load_scene(scene_file)
    scene = dataclasses.replace(scene, image=dataclasses.replace(scene.image, width=64,
                                                                 height=48))
    cpu_raster.render_views(scene, [scene.camera])
    t2 = time.perf_counter()
    cpu_raster.render_views(scene, [scene.camera])
    t3 = time.perf_counter()
    return {"import": t1 - t0, "first": t2 - t1, "again": t3 - t2}


def same_frames(got: list, want: list) -> list[str]:
    """The differences between two lists of frames ("view 3: depth"); empty if none."""
    if len(got) != len(want):
        return [f"{len(got)} frames, expected {len(want)}"]
    return [f"view {k}: {field}" for k, (a, b) in enumerate(zip(got, want, strict=True))
            for field in FIELDS
            if not np.array_equal(getattr(a, field), getattr(b, field))]


def write_frames(frames: list, out: Path, pngs: int = 4) -> None:
    """turntable.gif (every frame, 25 fps, looping) and ``pngs`` evenly spaced PNGs."""
    from PIL import Image

    out.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f.color) for f in frames]
    images[0].save(out / "turntable.gif", save_all=True, append_images=images[1:],
                   duration=40, loop=0)
    for k in range(0, len(frames), max(1, len(frames) // pngs)):
        images[k].save(out / f"view-{k:03d}.png")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", type=Path, help="folder for turntable.gif and a few PNG frames")
    p.add_argument("--scene", default=None, help="a scene file (default: the demo scene)")
    p.add_argument("--views", type=int, default=36, help="cameras of the turntable (36)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (2)")
    p.add_argument("--render-threads", type=int, default=1,
                   help="RASTERLAB_THREADS of each worker (1: one core per worker)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from distributed import Client, LocalCluster

    import cpu_raster
    from rasterlab import load_scene
    from rasterlab.distributed import render_views_sharded
    from rasterlab.views import turntable

    scene = load_scene(args.scene)
    cameras = turntable(scene.camera, args.views)
    w, h = scene.image.width, scene.image.height
    print(f"{len(cameras)} views of {args.scene or 'the demo scene'} at {w} x {h}")

    cpu_raster.render_views(scene, cameras[:1])  # this process's kernels loaded first
    t = time.perf_counter()
    want = cpu_raster.render_views(scene, cameras)
    one = time.perf_counter() - t
    print(f"one process:        {one:6.2f} s  ({one / len(cameras) * 1e3:.0f} ms a view)")

    t = time.perf_counter()
    env = {"RASTERLAB_THREADS": str(args.render_threads)}
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, env=env) as cluster, Client(cluster) as client:
        print(f"cluster start:      {time.perf_counter() - t:6.2f} s  "
              f"({args.workers} worker processes, 1 thread each)")
        for worker, s in sorted(client.run(worker_start_up, args.scene).items()):
            print(f"  worker {worker}: import {s['import']:.2f} s, first view "
                  f"{s['first']:.2f} s (kernels loaded), again {s['again']:.3f} s")
        t = time.perf_counter()
        got = render_views_sharded(client, scene, cameras)
        sharded = time.perf_counter() - t
    print(f"sharded, {args.workers} workers: {sharded:6.2f} s  ({one / sharded:.2f}x one process)")

    differ = same_frames(got, want)
    if differ:
        print(f"DIFFERENT from one process: {', '.join(differ[:10])}", file=sys.stderr)
        return 1
    print(f"identical to one process: {len(got)} frames, {', '.join(FIELDS)}")
    write_frames(got, args.out)
    print(f"wrote {args.out / 'turntable.gif'} and PNG frames")
    return 0


if __name__ == "__main__":
    sys.exit(main())
