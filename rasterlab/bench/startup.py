"""Start-up, measured as a user meets it (docs/contract.md §13): whole ``rasterlab render``
processes, each timed from its start to its exit.

- ``cold``: the CPU backend with ``NUMBA_CACHE_DIR`` pointing at a new, empty folder (what
  a fresh install and every fresh CI runner see). The kernels the build compiled
  (rasterlab.kernel_cache) are used, as an installed copy uses them.
- ``warm``: the same command again, numba's cache now filled by the cold run.
- ``GPU``: ``--backend gpu`` on the same scene, a fresh process.
- ``JIT``: cold with the shipped kernels ignored (``RASTERLAB_NO_SHIPPED_KERNELS=1``):
  what the first render costs where the build could not compile (another CPU, another
  numba, an edited checkout).

:func:`compile_table` lists numba's compile events of one JIT-cold render per scene
(kernels called from Python, with their callees, inclusive seconds).

    python -m rasterlab.bench.startup            # the table, in Markdown
    python -m rasterlab.bench.startup --compile  # and the compile events per scene
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rasterlab.paths import assets_dir

SPHERE_TOML = """\
# one directional light, Gouraud, untextured: the smallest common scene
[image]
width = 800
height = 600

[camera]
eye = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]
fov = 45.0

[[light]]
direction = [-0.3, -0.5, -1.0]

[[object]]
mesh = "sphere.obj"
shading = "gouraud"
"""


def sphere_scene(folder: Path) -> Path:
    """Write the one-light Gouraud sphere scene (a 64 x 128 UV sphere, 16k triangles, as
    an OBJ file) into ``folder``; its scene file."""
    from rasterlab import shapes

    shapes.write_obj(folder / "sphere.obj", shapes.uv_sphere(64, 128))
    path = folder / "sphere.toml"
    path.write_text(SPHERE_TOML)
    return path


def scenes(folder: Path) -> list[tuple[str, Path | None]]:
    """(name, scene file; None for the built-in demo) of the start-up table."""
    return [("the demo", None), ("one-light Gouraud sphere, untextured, 800x600",
                                 sphere_scene(folder)),
            ("assets/scenes/lecture.toml", assets_dir() / "scenes" / "lecture.toml")]


def _process_seconds(cmd: list[str], env: dict[str, str], cwd: Path) -> float:
    t = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    seconds = time.perf_counter() - t
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {proc.stderr.strip()[-300:]}")
    return seconds


def measure(scene: Path | None, folder: Path, jit: bool = True) -> dict[str, float]:
    """Seconds of the whole processes ``cold``, ``warm``, ``gpu`` (and ``jit``) for one
    scene (None: the demo), written into ``folder``."""
    render = [sys.executable, "-m", "rasterlab", "render"]
    if scene is not None:
        render.append(str(scene))
    env = dict(os.environ)
    env.pop("RASTERLAB_NO_SHIPPED_KERNELS", None)
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as cache:
        env["NUMBA_CACHE_DIR"] = cache
        out["cold"] = _process_seconds(render + ["-o", str(folder / "cold.png")], env, folder)
        out["warm"] = _process_seconds(render + ["-o", str(folder / "warm.png")], env, folder)
    out["gpu"] = _process_seconds(render + ["--backend", "gpu", "-o", str(folder / "gpu.png")],
                                  env, folder)
    if jit:
        with tempfile.TemporaryDirectory() as cache:
            env["NUMBA_CACHE_DIR"] = cache
            env["RASTERLAB_NO_SHIPPED_KERNELS"] = "1"
            out["jit"] = _process_seconds(render + ["-o", str(folder / "jit.png")], env,
                                          folder)
    return out


def compile_events(work) -> list[dict]:
    """In this process: call ``work()`` (a ``rasterlab render``, see :func:`compile_table`)
    and return numba's compile events of
    kernels called from Python (outermost ones): name, wall seconds (inclusive of the
    callees they compiled; CPU seconds of this process, which compiles on one thread, so
    that other work on the machine counts less). Meant for a fresh process with an empty
    cache."""
    from numba.core import event

    class Recorder(event.Listener):
        def __init__(self) -> None:
            self.open: list[float] = []
            self.rows: list[dict] = []

        def on_start(self, ev) -> None:
            self.open.append(time.process_time())

        def on_end(self, ev) -> None:
            start = self.open.pop()
            if not self.open:
                func = ev.data["dispatcher"].py_func
                self.rows.append({"kernel": f"{func.__module__}.{func.__qualname__}",
                                  "seconds": time.process_time() - start})

    rec = Recorder()
    event.register("numba:compile", rec)
    try:
        work()
    finally:
        event.unregister("numba:compile", rec)
    return rec.rows


def compile_table(scene: Path | None, folder: Path) -> list[dict]:
    """The compile events of one JIT-cold render of ``scene`` (None: the demo), in a fresh
    process with an empty cache and the shipped kernels ignored. The render's shading
    kernel compiles in a helper process (cpu_raster.warmup) whose events are not seen
    here, so the shading kernels are compiled here first, in this process."""
    argv = ([] if scene is None else [str(scene)]) + ["-o", str(folder / "compile.png")]
    code = ("import json, sys\n"
            "from rasterlab.bench.startup import compile_events\n"
            "from rasterlab.cli import main\n"
            "from cpu_raster import warmup\n"
            "import time\n"
            "t = time.process_time(); warmup.compile_shading()\n"
            "rows = [{'kernel': 'cpu_raster.warmup.compile_shading (all shading kernels)',"
            " 'seconds': time.process_time() - t}]\n"
            f"rows += compile_events(lambda: main(['render', *{argv!r}]))\n"
            "print(json.dumps(rows))\n")
    env = dict(os.environ)
    env["RASTERLAB_NO_SHIPPED_KERNELS"] = "1"
    with tempfile.TemporaryDirectory() as cache:
        env["NUMBA_CACHE_DIR"] = cache
        proc = subprocess.run([sys.executable, "-c", code], env=env, cwd=folder,
                              capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr.strip()[-300:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def table(rows: list[dict]) -> str:
    """The Markdown table of :func:`measure`'s rows (``name`` added)."""
    lines = ["| scene | cold CPU s | warm CPU s | GPU process s | cold / GPU | warm / GPU "
             "| JIT cold s |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        jit = f"{r['jit']:.2f}" if "jit" in r else "-"
        lines.append(f"| {r['name']} | {r['cold']:.2f} | {r['warm']:.2f} | {r['gpu']:.2f} | "
                     f"{r['cold'] / r['gpu']:.2f} | {r['warm'] / r['gpu']:.2f} | {jit} |")
    return "\n".join(lines)


def run(jit: bool = True, compile_events_too: bool = False) -> dict:
    """The start-up rows of every scene of :func:`scenes` (and, with
    ``compile_events_too``, each scene's compile events), with the load average."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rows = []
        events = {}
        for name, scene in scenes(folder):
            rows.append({"name": name, **measure(scene, folder, jit=jit)})
            if compile_events_too:
                events[name] = compile_table(scene, folder)
    return {"rows": rows, "compile": events, "load": os.getloadavg()[0]}


def format_table(result: dict) -> str:
    """:func:`run`'s result in Markdown."""
    out = [f"start-up, whole `rasterlab render` processes (load average "
           f"{result['load']:.2f} at the end):", table(result["rows"])]
    for name, evs in result["compile"].items():
        out += ["", f"compile events, JIT cold, {name} (CPU s):", "| kernel | s |",
                "|---|---:|"]
        out += [f"| {e['kernel']} | {e['seconds']:.2f} |"
                for e in sorted(evs, key=lambda e: -e["seconds"]) if e["seconds"] >= 0.05]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--compile", action="store_true",
                        help="also list numba's compile events of a JIT-cold render")
    parser.add_argument("--no-jit", action="store_true", help="skip the JIT-cold column")
    parser.add_argument("--json", action="store_true", help="print JSON instead of Markdown")
    args = parser.parse_args(argv)
    result = run(jit=not args.no_jit, compile_events_too=args.compile)
    print(json.dumps(result, indent=1) if args.json else format_table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
