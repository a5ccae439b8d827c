"""``rasterlab bench [--json] [-k PATTERN] [--repeat N] [--no-cold]``: CPU against GPU.

Standard scenes are made on the fly (a textured, Phong-shaded UV sphere of 10k, 100k and
1M triangles at 1024², 2048² and 4096², the three shadings, and the spot and blub models
when ``../shared/models`` is there). Each is prepared once (the same arrays for both) and
rendered by ``cpu_raster.render.draw`` and by ``gpu_ref.GpuRenderer.draw`` in this process:
one render first (it pays compilation and the GPU's upload), then the median of
``--repeat`` warm renders, CPU and GPU taking turns. Both produce the same Frame (color,
depth, coverage read back into numpy). With cold runs on (the default) each scene is also
rendered once in a fresh process per backend, which gives the cold first render (with
numba's cache already on disk) and that process's peak memory.

The whole render, as a user meets it (``render(load_scene(file))``): each scene read from
an OBJ file (the spheres are written to a temporary folder first with
``rasterlab.shapes.write_obj``) and prepared with the cache off, then drawn, once per
backend (``e2e``); the same with the cache warm (``again``: what a second render of the
scene in a process costs); the OBJ reader alone in MB/s; and ``trimesh.load`` of the same
file in MB/s when trimesh is installed (``pip install -e ".[bench]"``), as the yardstick
of a Python mesh reader.
"""

from __future__ import annotations

import fnmatch
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from rasterlab.paths import assets_dir, models_dir
from rasterlab.scene import (
    Camera,
    Image,
    Light,
    RenderSettings,
    Scene,
    SceneObject,
    apply_overrides,
    load_scene,
)


@dataclass(frozen=True)
class BenchScene:
    name: str
    triangles: str  # nominal, for the table
    size: int
    build: Callable[[], Scene]
    from_file: Callable[[Path], Scene] | None = None  # the scene read from an OBJ file


def _sphere_file_scene(n_triangles: int, size: int, shading: str = "phong"):
    def build(folder: Path) -> Scene:
        from rasterlab.shapes import sphere_with_triangles, write_obj

        path = folder / f"sphere-{n_triangles}.obj"
        if not path.is_file():
            write_obj(path, sphere_with_triangles(n_triangles))
        scene = _sphere_scene(n_triangles, size, shading)()
        return replace(scene, objects=tuple(replace(o, mesh=path) for o in scene.objects))

    return build


def _sphere_scene(n_triangles: int, size: int, shading: str = "phong") -> Callable[[], Scene]:
    def build() -> Scene:
        from rasterlab.shapes import sphere_with_triangles

        mesh = sphere_with_triangles(n_triangles)
        return Scene(
            Image(size, size, (16, 18, 24)),
            Camera(eye=(0.0, 0.4, 3.0), fov=45.0, near=0.5, far=10.0),
            (Light(direction=(-0.4, -0.5, -0.75), ambient=0.1),),
            RenderSettings(),
            (SceneObject(mesh=mesh, shading=shading, normals="file",
                         texture=assets_dir() / "demo" / "sphere_albedo.png",
                         rotate=(0.0, 30.0, 0.0)),),
        )

    return build


def _model_scene(path: Path, size: int, **overrides) -> Callable[[], Scene]:
    def build() -> Scene:
        s = apply_overrides(load_scene(path), size=(size, size))  # re-frames a bare OBJ
        if overrides:
            s = replace(s, objects=tuple(replace(o, **overrides) for o in s.objects))
        return s

    return build


def standard_scenes() -> list[BenchScene]:
    """The benchmark's scenes, in table order."""
    def sphere(name, label, n, size, shading="phong"):
        return BenchScene(name, label, size, _sphere_scene(n, size, shading),
                          _sphere_file_scene(n, size, shading))

    out = [
        sphere("sphere-10k-1024", "10k", 10_000, 1024),
        sphere("sphere-100k-1024", "100k", 100_000, 1024),
        sphere("sphere-1M-1024", "1M", 1_000_000, 1024),
        sphere("sphere-100k-2048", "100k", 100_000, 2048),
        sphere("sphere-100k-4096", "100k", 100_000, 4096),
        sphere("sphere-1M-4096", "1M", 1_000_000, 4096),
        sphere("sphere-100k-1024-flat", "100k", 100_000, 1024, "flat"),
        sphere("sphere-100k-1024-gouraud", "100k", 100_000, 1024, "gouraud"),
    ]
    root = models_dir()
    if root is not None:
        for name, rel in (("spot", "spot/spot.obj"), ("blub", "blub/blub_triangulated.obj")):
            path = root / rel
            if path.is_file():
                kw = {}
                if name == "blub":
                    kw["texture"] = root / "blub" / "blub_texture.png"
                build = _model_scene(path, 1024, **kw)
                out.append(BenchScene(f"{name}-1024", "model", 1024, build,
                                      lambda _folder, b=build: b()))
    out += _light_scenes()
    return out


def _lit(build: Callable[[], Scene], lights: tuple = (), **obj) -> Callable[[], Scene]:
    """``build``'s scene with ``lights`` (if any; the first one carries the scene's ambient
    term) and object values ``obj``."""
    def lit() -> Scene:
        s = build()
        s = replace(s, objects=tuple(replace(o, **obj) for o in s.objects))
        if not lights:
            return s
        return replace(s, lights=(replace(lights[0], ambient=s.ambient),) + tuple(lights[1:]))

    return lit


def _light_scenes() -> list[BenchScene]:
    """The cost of highlights and of more lights on the 100k sphere at 1024² (appended)."""
    key = Light(direction=(-0.4, -0.5, -0.75))
    point = Light(type="point", position=(1.5, 1.5, 2.0), color=(255, 200, 150),
                  attenuation=(1.0, 0.1, 0.05))
    shiny = {"specular": (0.5, 0.5, 0.5), "shininess": 32.0}
    out = []
    for shading in ("phong", "gouraud", "flat"):
        base = _sphere_scene(100_000, 1024, shading)
        suffix = "" if shading == "phong" else f"-{shading}"
        out.append(BenchScene(f"sphere-100k-1024{suffix}-specular", "100k", 1024,
                              _lit(base, **shiny)))
    out.append(BenchScene("sphere-100k-1024-specular-2lights", "100k", 1024,
                          _lit(_sphere_scene(100_000, 1024), (key, point), **shiny)))
    # shadows: the map's pass (2048², every triangle) and a lookup per pixel
    shadowing = replace(key, shadows=True)
    for shading in ("phong", "gouraud", "flat"):
        suffix = "" if shading == "phong" else f"-{shading}"
        out.append(BenchScene(f"sphere-100k-1024{suffix}-shadows", "100k", 1024,
                              _lit(_sphere_scene(100_000, 1024, shading), (shadowing,))))
    return out


def _interleaved_medians_ms(fns: list[Callable[[], object]], repeat: int) -> list[float]:
    """Median wall time of each function over ``repeat`` rounds, the functions taking
    turns within each round, so that a machine whose speed drifts (a shared VM) slows
    them alike and their ratio holds."""
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, ts in zip(fns, times, strict=True):
            t = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t)
    return [statistics.median(ts) * 1000.0 for ts in times]


def _peak_mib() -> float:
    """This process's peak resident memory in MiB: VmHWM of /proc/self/status (getrusage's
    ru_maxrss would include the parent's peak, which Linux carries over a fork)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def cold_run(name: str, backend: str) -> dict:
    """In this (fresh) process: build and prepare one scene, render it once; the time of
    that first render and the peak memory of the process."""
    from rasterlab.prepare import prepare_scene

    scene = next(s for s in standard_scenes() if s.name == name).build()
    prep = prepare_scene(scene)
    from rasterlab.backends import open_backend

    t = time.perf_counter()
    with open_backend(backend) as b:
        b.draw(prep, maps=False)
    return {"seconds": time.perf_counter() - t, "peak_mib": _peak_mib()}


def _cold(name: str, backend: str) -> dict | None:
    cmd = [sys.executable, "-m", "rasterlab.bench.renders", "--cold-run", name, backend]
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])  # the folder that holds rasterlab/
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    if res.returncode != 0:
        return None
    return json.loads(res.stdout.strip().splitlines()[-1])


def _obj_file(scene: Scene) -> Path | None:
    paths = [o.mesh for o in scene.objects if isinstance(o.mesh, Path)]
    return paths[0] if len(paths) == 1 else None


def whole_render(scene: Scene, cpu_draw, gpu_draw) -> dict:
    """Times in ms of prepare + draw from the file on each backend, the cache off
    (``cpu_e2e_ms``, ``gpu_e2e_ms``) and warm (``cpu_again_ms``, ``gpu_again_ms``); the OBJ
    reader's speed (``parse_mb_s``) and ``trimesh.load``'s (``trimesh_mb_s``, None when
    trimesh is not installed)."""
    from rasterlab import cache
    from rasterlab.io.obj import load_obj
    from rasterlab.prepare import prepare_scene

    def timed(fn) -> float:
        t = time.perf_counter()
        fn()
        return (time.perf_counter() - t) * 1000.0

    row: dict = {}
    with cache.disabled():
        row["cpu_e2e_ms"] = timed(lambda: cpu_draw(prepare_scene(scene)))
        row["gpu_e2e_ms"] = timed(lambda: gpu_draw(prepare_scene(scene)))
        path = _obj_file(scene)
        if path is not None:
            mb = path.stat().st_size / 1e6
            row["parse_mb_s"] = mb / (timed(lambda: load_obj(path)) / 1000.0)
            try:
                import trimesh
            except ImportError:
                row["trimesh_mb_s"] = None
            else:
                row["trimesh_mb_s"] = mb / (timed(lambda: trimesh.load(path)) / 1000.0)
    cache.clear()
    prepare_scene(scene)  # fills the cache
    row["cpu_again_ms"] = timed(lambda: cpu_draw(prepare_scene(scene)))
    row["gpu_again_ms"] = timed(lambda: gpu_draw(prepare_scene(scene)))
    cache.clear()
    return row


def machine() -> dict:
    """What the numbers came from."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    from cpu_raster.threads import thread_count

    return {"cpu": cpu, "cores": os.cpu_count(), "threads": thread_count(),
            "python": platform.python_version(), "numba": numba.__version__,
            "platform": platform.platform()}


def run(pattern: str | None, repeat: int, cold: bool, progress=None,
        whole: bool = True, views: bool = True) -> dict:
    """The rows of the scenes matching ``pattern``; with ``views`` (and a pattern, if any,
    that "views" matches) also the views table (:mod:`rasterlab.bench.views`).
    The draws of the main table leave the maps out (``maps=False``: color, depth and
    coverage, as this table has always timed); the views table has them on."""
    import tempfile

    from rasterlab.backends import open_backend
    from rasterlab.prepare import prepare_scene

    rows = []
    scenes = [s for s in standard_scenes()
              if not pattern or pattern in s.name or fnmatch.fnmatch(s.name, pattern)]
    with (open_backend("cpu") as cpu, open_backend("gpu") as gpu,
          tempfile.TemporaryDirectory(prefix="rasterlab-bench-") as tmp):
        env = machine()
        env["gl_renderer"] = gpu.gl_renderer
        def draw(p):
            return cpu.draw(p, maps=False)

        def gpu_draw(p):
            return gpu.draw(p, maps=False)

        for s in scenes:
            prep = prepare_scene(s.build())
            n = int(len(prep.world))
            draw(prep)
            gpu_draw(prep)
            reps = max(1, repeat if s.size < 4096 else min(repeat, 3))
            cpu_ms, gpu_ms = _interleaved_medians_ms(
                [lambda p=prep: draw(p), lambda p=prep: gpu_draw(p)], reps)
            row = {"scene": s.name, "triangles": n, "pixels": s.size * s.size,
                   "cpu_ms": cpu_ms, "gpu_ms": gpu_ms, "ratio": cpu_ms / gpu_ms}
            if whole and s.from_file is not None:
                row.update(whole_render(s.from_file(Path(tmp)), draw, gpu_draw))
            if cold:
                for backend in ("cpu", "gpu"):
                    c = _cold(s.name, backend)
                    row[f"{backend}_cold_s"] = None if c is None else c["seconds"]
                    row[f"{backend}_peak_mib"] = None if c is None else c["peak_mib"]
            rows.append(row)
            if progress is not None:
                progress(row)
            del prep
        result = {"machine": env, "repeat": repeat, "rows": rows, "scaling": scaling(rows)}
        if views and (not pattern or pattern in "views" or fnmatch.fnmatch("views", pattern)):
            from rasterlab.bench import views as bench_views

            result["views"] = bench_views.run(cpu, gpu, Path(tmp))
    return result


def scaling(rows: list[dict]) -> dict:
    """Cost growth: 10x the triangles, 4x the pixels (CPU and GPU)."""
    by = {r["scene"]: r for r in rows}
    out = {}
    for label, a, b in (("triangles 10k->100k", "sphere-10k-1024", "sphere-100k-1024"),
                        ("triangles 100k->1M", "sphere-100k-1024", "sphere-1M-1024"),
                        ("pixels 1024->2048", "sphere-100k-1024", "sphere-100k-2048"),
                        ("pixels 2048->4096", "sphere-100k-2048", "sphere-100k-4096")):
        if a in by and b in by:
            out[label] = {k: by[b][f"{k}_ms"] / by[a][f"{k}_ms"] for k in ("cpu", "gpu")}
    return out


def format_table(result: dict) -> str:
    m = result["machine"]
    lines = [f"machine: {m['cpu']}, {m['cores']} cores ({m['threads']} CPU threads), "
             f"{m['platform']}; GPU backend: {m['gl_renderer']}",
             f"warm: median of {result['repeat']} renders (3 at 4096x4096) after a first one"]
    if result["rows"]:
        lines += ["", "| scene | triangles | pixels | CPU ms | llvmpipe ms | CPU/GPU "
                  "| CPU cold s | GPU cold s | CPU peak MiB | GPU peak MiB |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    whole_rows = [r for r in result["rows"] if "cpu_e2e_ms" in r]

    def f(x, fmt):
        return "-" if x is None else format(x, fmt)

    for r in result["rows"]:
        side = int(r["pixels"] ** 0.5)
        lines.append(
            f"| {r['scene']} | {r['triangles']:,} | {side}x{side} | {r['cpu_ms']:.1f} | "
            f"{r['gpu_ms']:.1f} | {r['ratio']:.2f} | {f(r.get('cpu_cold_s'), '.2f')} | "
            f"{f(r.get('gpu_cold_s'), '.2f')} | {f(r.get('cpu_peak_mib'), '.0f')} | "
            f"{f(r.get('gpu_peak_mib'), '.0f')} |")
    if whole_rows:
        lines += ["", "whole render from the OBJ file (prepare + draw; cache off, then warm):",
                  "", "| scene | CPU e2e ms | GPU e2e ms | CPU again ms | GPU again ms "
                  "| parse MB/s | trimesh MB/s |", "|---|---:|---:|---:|---:|---:|---:|"]
        for r in whole_rows:
            lines.append(
                f"| {r['scene']} | {r['cpu_e2e_ms']:.0f} | {r['gpu_e2e_ms']:.0f} | "
                f"{r['cpu_again_ms']:.0f} | {r['gpu_again_ms']:.0f} | "
                f"{f(r.get('parse_mb_s'), '.0f')} | {f(r.get('trimesh_mb_s'), '.0f')} |")
    if result["scaling"]:
        lines += ["", "| growth | CPU | llvmpipe |", "|---|---:|---:|"]
        for label, v in result["scaling"].items():
            lines.append(f"| {label} | {v['cpu']:.2f}x | {v['gpu']:.2f}x |")
    if result.get("views"):
        from rasterlab.bench import views as bench_views

        lines += ["", bench_views.format_table(result["views"])]
    return "\n".join(lines)


if __name__ == "__main__":  # the fresh process of one cold render (see _cold)
    print(json.dumps(cold_run(sys.argv[2], sys.argv[3])))
