"""Start-up (docs/contract.md §13): what a render compiles, and the kernels shipped by the
build (rasterlab.kernel_cache).

- A second render of a scene in one process compiles nothing (numba's compile events).
- A fresh process with an empty ``NUMBA_CACHE_DIR`` and the build's kernels compiles
  nothing for the demo and the one-light sphere, on this CPU and on another one (the
  build's kernels are generic); a course scene and explain's distance compile their own
  kernels only. This needs the kernels of ``pip install`` (skipped in a checkout whose
  sources changed since, and a failure with ``RASTERLAB_REQUIRE_SHIPPED_KERNELS=1``, as
  CI sets).
- A scene loads (or compiles) only the kernels it needs: no clipper, shadow, Gouraud
  vertex stage, course or OBJ kernel for a one-light Phong quad built in memory.
- The shipped cache leans on numba internals; their shape is checked here.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba.core import event
from numba.core.caching import FunctionCache, IndexDataCacheFile
from numba.core.dispatcher import Dispatcher

from rasterlab import kernel_cache, shapes
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject

ROOT = Path(__file__).resolve().parents[2]


class Recorder(event.Listener):
    """numba's compile events: the kernel names of the outermost ones."""

    def __init__(self) -> None:
        self.depth = 0
        self.names: list[str] = []

    def on_start(self, ev) -> None:
        self.depth += 1

    def on_end(self, ev) -> None:
        self.depth -= 1
        if self.depth == 0:
            f = ev.data["dispatcher"].py_func
            self.names.append(f"{f.__module__}.{f.__qualname__}")


def compiled_by(fn) -> list[str]:
    rec = Recorder()
    event.register("numba:compile", rec)
    try:
        fn()
    finally:
        event.unregister("numba:compile", rec)
    return rec.names


def _sphere_scene(**light) -> Scene:
    obj = SceneObject(mesh=shapes.uv_sphere(12, 24), shading="gouraud")
    return Scene(Image(48, 36), Camera(eye=(0.0, 0.0, 3.0)), (Light(**light),), RenderSettings(),
                 (obj,))


@pytest.mark.parametrize("scene", [
    _sphere_scene(),
    _sphere_scene(direction=(0.3, -0.5, -1.0)),
], ids=["gouraud-sphere", "gouraud-sphere-other-light"])
def test_second_render_compiles_nothing(scene):
    from cpu_raster.render import render

    first = render(scene)
    names = compiled_by(lambda: render(scene))
    assert names == [], f"the second render compiled {names}"
    assert np.array_equal(render(scene).color, first.color)


def test_second_course_render_compiles_nothing():
    from cpu_raster.render import render

    obj = SceneObject(mesh=shapes.uv_sphere(8, 16), shading="gouraud",
                      translate=(0.0, 0.0, 3.0))
    scene = Scene(Image(32, 32), Camera(fx=30.0, fy=30.0, cx=16.0, cy=16.0), (Light(),),
                  RenderSettings(conventions="course", cull="none"), (obj,))
    render(scene)
    assert compiled_by(lambda: render(scene)) == []


FRESH = """
import json, sys
from numba.core import event
sys.path.insert(0, {tests!r})
from unit.test_startup import Recorder
rec = Recorder()
event.register("numba:compile", rec)
from rasterlab.cli import main
assert main(["render", "-o", "demo.png"]) == 0
assert main(["render", {sphere!r}, "-o", "sphere.png"]) == 0
rendered = list(rec.names)
assert main(["render", {course!r}, "-o", "course.png"]) == 0
from cpu_raster.warmup import compile_course
compile_course()  # explain's and grade's distances and the course kernels' other modes
from rasterlab import kernel_cache
print(json.dumps({{"render": rendered, "course": rec.names[len(rendered):],
                  "generic": len(kernel_cache.generic_loaded)}}))
"""


@pytest.mark.parametrize("cpu", [None, "nehalem"], ids=["this-cpu", "another-cpu"])
def test_fresh_process_compiles_nothing_with_shipped_kernels(tmp_path, cpu):
    """The demo and a one-light sphere in a fresh process with an empty numba cache: the
    build's kernels, nothing compiled, on this CPU and on another one (``NUMBA_CPU_NAME``:
    a wheel installed elsewhere, which loads the generic kernels). A course scene and
    explain's distances compile their own kernels only (the install leaves them out)."""
    from cpu_raster.warmup import shipped_kernels_fresh

    if not shipped_kernels_fresh():
        msg = ("no fresh kernels from the build here (run `pip install -e .` again after "
               "changing the sources)")
        if os.environ.get("RASTERLAB_REQUIRE_SHIPPED_KERNELS"):
            pytest.fail(msg)
        pytest.skip(msg)
    import shutil

    from rasterlab.bench.startup import sphere_scene
    from rasterlab.course.standins import write_standin

    sphere = sphere_scene(tmp_path)
    course = tmp_path / "lab4-gouraud-texture.toml"  # on the stand-in of the course model
    shutil.copy(ROOT / "examples" / "course" / course.name, course)
    write_standin(tmp_path)
    env = dict(os.environ)
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "empty-cache")
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("NUMBA_CPU_FEATURES", None)
    env.pop("NUMBA_CPU_NAME", None)
    if cpu is not None:
        env["NUMBA_CPU_NAME"] = cpu
    code = FRESH.format(tests=str(ROOT / "tests"), sphere=str(sphere), course=str(course))
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["render"] == [], f"compiled with the build's kernels present: {out['render']}"
    assert out["generic"] > 0  # the build's kernels are generic: any CPU runs them
    own = ("cpu_raster.course.", "cpu_raster.distance.")
    assert out["course"] and all(n.startswith(own) for n in out["course"]), out["course"]


USED = """
import json
from numba.core.dispatcher import Dispatcher
import cpu_raster.bundles, cpu_raster.clip, cpu_raster.course, cpu_raster.fragment
import cpu_raster.gouraud, cpu_raster.interpolate, cpu_raster.lights
import cpu_raster.raster, cpu_raster.shading, rasterlab.io.obj_fast
from cpu_raster.render import render
from rasterlab import shapes
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject
obj = SceneObject(mesh=shapes.uv_sphere(12, 24), shading="phong")
render(Scene(Image(48, 36), Camera(eye=(0.0, 0.0, 3.0)), (Light(),), RenderSettings(), (obj,)))
used = []
for m in (cpu_raster.bundles, cpu_raster.clip, cpu_raster.course, cpu_raster.fragment,
          cpu_raster.gouraud, cpu_raster.interpolate, cpu_raster.lights, cpu_raster.raster,
          cpu_raster.shading, rasterlab.io.obj_fast):
    for name, f in vars(m).items():
        if isinstance(f, Dispatcher) and f.py_func.__module__ == m.__name__ and f.overloads:
            used.append(m.__name__ + "." + name)
print(json.dumps(sorted(used)))
"""


def test_a_scene_loads_only_the_kernels_it_needs(tmp_path):
    """A one-light Phong sphere in memory, wholly in view: the setup, rasterization and
    shading kernels, nothing for clipping, shadow maps, Gouraud's corners, the course
    conventions or OBJ files (loaded from a cache or compiled: either costs start-up)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run([sys.executable, "-c", USED], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    used = set(json.loads(proc.stdout.strip().splitlines()[-1]))
    assert "cpu_raster.fragment.shade_part" in used  # the probe sees what ran
    # clip.point_plane_distance is the setup's own near-plane test (raster.py calls it): a
    # setup compiled here, not loaded, gives its callee an overload too
    unneeded = {u for u in used if u.startswith(("cpu_raster.clip.", "cpu_raster.course.",
                                                 "rasterlab.io.obj_fast."))
                and u != "cpu_raster.clip.point_plane_distance"}
    unneeded |= used & {"cpu_raster.gouraud._corner_terms_part"}
    assert unneeded == set()


def test_numba_internals_the_shipped_cache_uses():
    """rasterlab.kernel_cache replaces ``Dispatcher._cache`` and overrides two methods of
    ``FunctionCache``; a numba that renamed them would silently ship nothing."""
    from cpu_raster import fragment

    assert isinstance(fragment.shade_part, Dispatcher)
    cache = fragment.shade_part._cache
    if os.environ.get(kernel_cache.OFF_ENV):
        assert type(cache) is FunctionCache
    else:
        assert isinstance(cache, kernel_cache.ShippedFirstCache)
        assert cache._shipped_dir == Path(fragment.__file__).resolve().parent / "shipped-kernels"
    for name in ("_load_overload", "_save_overload", "_index_key"):
        assert callable(getattr(FunctionCache, name))
    assert callable(IndexDataCacheFile.load) and callable(IndexDataCacheFile.save)


@pytest.fixture()
def numba_config(monkeypatch):
    """``monkeypatch`` for numba's environment variables: when the test ends they are put
    back and numba's configuration (``config.CACHE_DIR``) is read from them again, so no
    later test compiles into this test's folder."""
    from numba.core import config

    yield monkeypatch
    monkeypatch.undo()
    config.reload_config()


def test_shipped_cache_round_trip(tmp_path, numba_config):
    """A kernel compiled while building is saved in the shipped folder and loaded from it
    by a new cache object, without numba's own cache (which stays empty)."""
    from numba import njit

    monkeypatch = numba_config

    src = tmp_path / "kern.py"
    src.write_text("def twice(x):\n    return 2 * x\n")
    namespace: dict = {"__name__": "kern", "__file__": str(src)}
    exec(compile(src.read_text(), str(src), "exec"), namespace)
    namespace["twice"] = njit(cache=True)(namespace["twice"])
    namespace["twice"].py_func.__module__ = "kern"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba-cache"))
    monkeypatch.delenv(kernel_cache.OFF_ENV, raising=False)
    monkeypatch.setenv(kernel_cache.BUILD_ENV, "1")
    kernel_cache.ship(namespace)
    assert isinstance(namespace["twice"]._cache, kernel_cache.ShippedFirstCache)
    assert namespace["twice"](21) == 42
    shipped = sorted(p.name for p in (tmp_path / "shipped-kernels").iterdir())
    assert len([p for p in shipped if p.endswith(".nbi")]) == 1
    assert len([p for p in shipped if p.endswith(".nbc")]) == 1
    monkeypatch.delenv(kernel_cache.BUILD_ENV)
    fresh = njit(cache=True)(namespace["twice"].py_func)
    namespace["twice"] = fresh
    kernel_cache.ship(namespace)
    recorded = compiled_by(lambda: fresh(4))
    assert fresh(4) == 8
    assert recorded == []  # loaded from the shipped folder, not compiled


def test_shipped_kernels_fresh_reads_the_stamp(tmp_path, monkeypatch):
    """STAMP must hold this installation's source stamp and numba's version."""
    from cpu_raster import fragment, warmup

    folder = tmp_path / "cpu_raster"
    (folder / "shipped-kernels").mkdir(parents=True)
    monkeypatch.setattr(fragment, "__file__", str(folder / "fragment.py"))
    monkeypatch.delenv(kernel_cache.OFF_ENV, raising=False)
    assert warmup.shipped_kernels_fresh() is False  # no STAMP
    (folder / "shipped-kernels" / "STAMP").write_text(warmup._stamp_text() + "\n")
    assert warmup.shipped_kernels_fresh() is True
    (folder / "shipped-kernels" / "STAMP").write_text("0" * 64 + " numba 0.0\n")
    assert warmup.shipped_kernels_fresh() is False
    (folder / "shipped-kernels" / "STAMP").write_text(warmup._stamp_text() + "\n")
    monkeypatch.setenv(kernel_cache.OFF_ENV, "1")
    assert warmup.shipped_kernels_fresh() is False


def test_shipped_kernels_fresh_waits_for_a_running_install_compile(tmp_path, monkeypatch):
    """During `pip install -e .` the compile writes STAMP last: the question waits for the
    compile (kernel_cache.wait_for_build) before it reads the file, so it is not answered
    "stale" by a compile about to finish."""
    from cpu_raster import fragment, warmup

    folder = tmp_path / "cpu_raster"
    (folder / "shipped-kernels").mkdir(parents=True)
    monkeypatch.setattr(fragment, "__file__", str(folder / "fragment.py"))
    monkeypatch.delenv(kernel_cache.OFF_ENV, raising=False)
    waits = []

    def compile_ends():  # the wait returns once the compile has written its STAMP
        (folder / "shipped-kernels" / "STAMP").write_text(warmup._stamp_text() + "\n")
        waits.append(1)
        return True

    monkeypatch.setattr(kernel_cache, "wait_for_build", compile_ends)
    assert warmup.shipped_kernels_fresh() is True
    assert waits == [1]
