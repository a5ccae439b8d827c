"""The bench's views table (``rasterlab bench``, docs/performance.md): N views of a model
drawn by ``render_views`` (the scene prepared once, a draw per view) against N whole
renders of the scene with each camera (each prepared again), on each backend, maps on
(Frame.object_id and Frame.normal, as a dataset renderer wants them).

The model is spot (../shared/models beside the checkout, or ``RASTERLAB_MODELS``) at
512x512; without it, the 100k-triangle sphere written to an OBJ file. The cameras are a
turntable (:func:`rasterlab.views.turntable`) of the scene's own camera.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from rasterlab.paths import models_dir
from rasterlab.scene import Scene, apply_overrides, load_scene

VIEWS = 36
SIZE = 512


def views_scene(folder: Path) -> tuple[str, Scene]:
    """(label, scene) of the table: spot from the shared models, else the 100k sphere
    written into ``folder``."""
    root = models_dir()
    spot = None if root is None else root / "spot" / "spot.obj"
    if spot is not None and spot.is_file():
        return "spot", apply_overrides(load_scene(spot), size=(SIZE, SIZE))
    from rasterlab.shapes import sphere_with_triangles, write_obj

    path = folder / "sphere-100k.obj"
    write_obj(path, sphere_with_triangles(100_000))
    return "sphere-100k", apply_overrides(load_scene(path), size=(SIZE, SIZE))


def time_views(backend, scene: Scene, views: int = VIEWS) -> dict:
    """On one backend (a :class:`rasterlab.backend.Backend`, warmed by a first render of
    ``scene``): seconds for ``render_views`` of ``views`` turntable cameras
    (``views_s``) and for as many ``render`` calls, one per camera (``renders_s``), the
    prepared-scene cache off for both so that every render reads and prepares the file as
    a first render of it would."""
    from rasterlab import cache
    from rasterlab.views import turntable

    cams = turntable(scene.camera, views)
    backend.render(scene)  # compiled, uploaded once: neither side pays it below
    with cache.disabled():
        t = time.perf_counter()
        backend.render_views(scene, cams)
        views_s = time.perf_counter() - t
        t = time.perf_counter()
        for cam in cams:
            backend.render(dataclasses.replace(scene, camera=cam))
        renders_s = time.perf_counter() - t
    cache.clear()
    return {"views_s": views_s, "renders_s": renders_s}


def run(cpu, gpu, folder: Path, views: int = VIEWS) -> dict:
    """The table's rows: the scene, its triangle count, and :func:`time_views` on each
    backend."""
    from rasterlab.prepare import prepare_scene

    label, scene = views_scene(folder)
    triangles = int(len(prepare_scene(scene).world))
    rows = {name: time_views(b, scene, views) for name, b in (("cpu", cpu), ("gpu", gpu))}
    return {"scene": label, "triangles": triangles, "size": SIZE, "views": views, **rows}


def format_table(result: dict) -> str:
    """The markdown table of :func:`run`'s result."""
    n = result["views"]
    lines = [f"{n} views of {result['scene']} ({result['triangles']:,} triangles, "
             f"{result['size']}x{result['size']}, maps on): render_views against {n} renders",
             "", f"| backend | render_views s | {n} renders s | per view ms | speed-up |",
             "|---|---:|---:|---:|---:|"]
    for name, label in (("cpu", "CPU"), ("gpu", "llvmpipe")):
        r = result[name]
        lines.append(f"| {label} | {r['views_s']:.2f} | {r['renders_s']:.2f} | "
                     f"{r['views_s'] / n * 1000.0:.1f} | "
                     f"{r['renders_s'] / r['views_s']:.2f}x |")
    return "\n".join(lines)
