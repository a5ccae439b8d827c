"""The first-run compilation of the course kernels (not compiled by the install): the CLI
says so once."""

from __future__ import annotations

from rasterlab import cli
from rasterlab.commands import render as render_command
from rasterlab.course.standins import write_standin


def test_course_render_says_it_compiles_only_when_not_cached(tmp_path, capsys, monkeypatch):
    from cpu_raster import warmup

    write_standin(tmp_path)
    scene = tmp_path / "lab.toml"
    scene.write_text(
        '[image]\nwidth = 24\nheight = 24\n'
        '[camera]\nfx = 20.0\nfy = 20.0\ncx = 12.0\ncy = 12.0\n'
        '[render]\nconventions = "course"\n'
        '[[object]]\nmesh = "model_1.obj"\nshading = "flat"\ntexture = "none"\n'
        'translate = [0.0, 0.0, 3.0]\n')
    compiled = []
    monkeypatch.setattr(warmup, "kernels_cached", lambda course=False: not course)
    monkeypatch.setattr(warmup, "compile_course", lambda: compiled.append(True))
    assert cli.main(["render", str(scene), "-o", str(tmp_path / "a.png")]) == 0
    assert capsys.readouterr().err.splitlines() == [render_command.COURSE_COMPILING_NOTE]
    assert compiled == [True]
    monkeypatch.setattr(warmup, "kernels_cached", lambda course=False: True)
    assert cli.main(["render", str(scene), "-o", str(tmp_path / "b.png")]) == 0
    assert capsys.readouterr().err == ""


def test_the_build_lets_renders_go_on_before_it_compiles_the_clipper(tmp_path, monkeypatch):
    """compile_all (the install's warm-up): the kernels of a render with nothing to clip
    and the STAMP files first, then the lock renders wait for is released, then the
    clipper's kernels; the warm-up's helper process never gets the lock's descriptor."""
    import os

    from cpu_raster import warmup
    from rasterlab import build_lock, kernel_cache

    steps = []
    folder = tmp_path / "shipped"
    monkeypatch.setenv(kernel_cache.BUILD_ENV, "1")
    monkeypatch.setattr(kernel_cache, "KERNELS_DIR", str(folder))  # absolute: both modules'
    monkeypatch.setattr(warmup, "shipped_kernels_fresh", lambda: True)
    monkeypatch.setattr(warmup, "_stamp_text", lambda: "stamp of the test")
    for name in ("compile_reader", "_render_demo", "compile_clipper", "_render_clipped"):
        monkeypatch.setattr(warmup, name, lambda name=name: steps.append(name))
    monkeypatch.setattr(warmup, "compile_kernels",
                        lambda reader=True: steps.append(("compile_kernels", reader)))

    def release():
        stamp = folder / "STAMP"
        steps.append(("release", stamp.read_text() if stamp.exists() else None))
        return True

    monkeypatch.setattr(build_lock, "release_render", release)
    monkeypatch.setattr(os, "nice", lambda n: steps.append(("nice", n)))
    warmup.compile_all()
    # the OBJ reader's fast path and the demo (which compiles nothing more) after it too,
    # at a lower priority: renders may be running beside them
    assert steps == [("compile_kernels", False), ("release", "stamp of the test\n"),
                     ("nice", warmup.RELEASED_NICENESS), "compile_reader", "_render_demo",
                     "compile_clipper", "_render_clipped"]
    steps.clear()
    monkeypatch.setattr(build_lock, "release_render", lambda: False)  # no render could wait
    warmup.compile_all()
    assert ("nice", warmup.RELEASED_NICENESS) not in steps and len(steps) == 5


def test_compile_kernels_leaves_the_clipper_and_the_locks_descriptor_out(monkeypatch):
    import subprocess

    from cpu_raster import warmup
    from rasterlab import build_lock

    envs = []

    class Helper:
        def __init__(self, cmd, env=None, **kwargs):
            envs.append(env)

        def wait(self):
            return 0

    monkeypatch.setenv(build_lock.RENDER_FD_ENV, "7")
    monkeypatch.setattr(subprocess, "Popen", Helper)
    calls = []
    for name in ("compile_fragment_helpers", "compile_geometry", "compile_shading_extras",
                 "compile_reader", "compile_shading", "compile_clipper"):
        monkeypatch.setattr(warmup, name, lambda name=name: calls.append(name))
    import os

    monkeypatch.setattr(os, "nice", lambda n: calls.append(("nice", n)))
    warmup.compile_kernels()  # a render's (the backend's warm-up): its priority unchanged
    assert len(envs) == 1 and build_lock.RENDER_FD_ENV not in envs[0]
    # a render with nothing to clip: the clipper's kernels are not among them; the
    # fragment kernel (compile_shading) in the helper process, loaded here last
    assert calls == ["compile_geometry", "compile_shading_extras", "compile_reader",
                     "compile_shading"]
    calls.clear()
    warmup.compile_kernels(reader=False)  # the build's first phase: the reader left out,
    assert len(envs) == 2 and build_lock.RENDER_FD_ENV not in envs[1]
    # and the fragment kernel's helpers compiled here first, for the helper to load, the
    # rest at a lower priority than the helper's compile
    assert calls == ["compile_fragment_helpers", ("nice", warmup.HELPED_NICENESS),
                     "compile_geometry", "compile_shading_extras", "compile_shading"]


def test_one_compiled_version_of_each_kernel_a_render_meets(tmp_path):
    """The fragment kernel calls the row_lights kernels with one set of argument types (a
    literal 0 for the table's count compiled a second version of each), and Gouraud's
    corner stage gets read-only corners both ways (a writable placeholder for the short
    terms compiled a second version): about 4 CPU s of the install's compile. And after
    compile_fragment_helpers (the build's other process), the fragment kernel's compile
    loads every kernel it calls: it compiles only its own two. Compiled afresh in fresh
    processes (an empty numba cache, the shipped kernels ignored), so that every version
    compiled is counted and no other test's calls are."""
    import os
    import subprocess
    import sys

    code = """
from dataclasses import replace
import numpy as np
from numba.core import event
from cpu_raster import gouraud, warmup
from cpu_raster.raster import empty_setup
from cpu_raster.render import bundles
compiled = []
class Listener(event.Listener):
    def on_start(self, ev):
        f = ev.data["dispatcher"].py_func
        if f.__module__.startswith(("cpu_raster", "rasterlab")):
            compiled.append(f.__module__ + "." + f.__name__)
    def on_end(self, ev):
        pass
event.register("numba:compile", Listener())
warmup.compile_shading()
print(sorted(set(compiled)))
warmup.compile_shading_extras()  # a Gouraud quad without highlights: the short terms
prep = warmup._tiny_prepared()   # and with: Prepared's corners
prep = replace(prep, objects=tuple(replace(o, specular=(0.5, 0.5, 0.5)) for o in prep.objects))
shape = (prep.height, prep.width)
bundles(prep, empty_setup(), np.full(shape, -1, np.int32), np.ones(shape, np.float32))
print(len(gouraud._corner_terms_part.signatures))
"""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "RASTERLAB_NO_SHIPPED_KERNELS": "1",
           "RASTERLAB_NO_HOST_KERNELS": "1"}
    helpers = subprocess.run([sys.executable, "-c", "from cpu_raster import warmup; "
                              "warmup.compile_fragment_helpers()"],
                             capture_output=True, text=True, env=env, timeout=900)
    assert helpers.returncode == 0, helpers.stderr
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=900)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split("\n")
    assert lines[-3] == "['cpu_raster.fragment._shade_row', 'cpu_raster.fragment.shade_part']"
    # the row_lights kernels were loaded, none compiled (a second version would be): the
    # line above; Gouraud's corner stage compiled once for both its calls
    assert lines[-2] == "1"


def test_compile_reader_runs_the_fast_paths_kernels(monkeypatch):
    """compile_reader reads a file the fast path takes (a vertex and a face), so that its
    kernels run (and compile, where they are not cached)."""
    from cpu_raster import warmup
    from rasterlab.io import obj_fast

    scans = []
    scan = obj_fast.scan_bytes
    monkeypatch.setattr(obj_fast, "scan_bytes", lambda data, *a: scans.append(scan(data, *a)))
    warmup.compile_reader()
    assert len(scans) == 1 and scans[0] is not None
    assert len(scans[0].face_pos) == 1 and len(scans[0].positions) == 1
