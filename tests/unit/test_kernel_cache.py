"""The shipped kernels as a user meets them (rasterlab.kernel_cache), on a copy of the two
packages and one small real kernel (``cpu_raster.fragment.window_to_distance``):

- a build's kernels are loaded, not compiled, by a fresh process with an empty numba cache;
- an edit of any source file, one in a sub-package included, makes them unused (the
  kernel compiles again: nothing stale runs);
- ``RASTERLAB_BUILD_KERNELS=0`` is not a build: kernels go to numba's cache, not the
  shipped folder;
- kernels built for the generic CPU run, uncompiled, on this CPU and on another
  (``NUMBA_CPU_NAME``), and this CPU's version compiled afterwards is used next time;
- whether a kernel is cached is read from the caches' index files, not from file dates;
- while an editable install's compile runs (its lock, rasterlab.build_lock), a kernel's
  first call and ``holds`` wait for it, once, saying so, and load what it wrote; the build
  itself never waits.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rasterlab import build_lock, kernel_cache
from tests.helpers import release_later

ROOT = Path(__file__).resolve().parents[2]
KERNEL = "cpu_raster.fragment.window_to_distance"

CALL = """
import json, os, sys
from numba.core import event

class Recorder(event.Listener):
    def __init__(self):
        self.depth, self.names = 0, []
    def on_start(self, ev):
        self.depth += 1
    def on_end(self, ev):
        self.depth -= 1
        if self.depth == 0:
            f = ev.data["dispatcher"].py_func
            self.names.append(f.__module__ + "." + f.__qualname__)

rec = Recorder()
event.register("numba:compile", rec)
from cpu_raster import fragment
from cpu_raster.warmup import kernels_cached
from rasterlab import kernel_cache
held = kernel_cache.holds(fragment.window_to_distance)
assert fragment.__file__.startswith(os.getcwd()), fragment.__file__  # the copy's
assert fragment.window_to_distance(0.75, 1.0, 3.0) == 2.0
host = None
if "--host" in sys.argv:
    os.environ.pop(kernel_cache.NO_HOST_ENV)
    host = kernel_cache.start_host_compile()
    host = None if host is None else host.wait()
print(json.dumps({"compiled": rec.names, "generic": [g[:2] for g in kernel_cache.generic_loaded],
                  "held": held, "host": host}))
"""


@pytest.fixture()
def packages(tmp_path) -> Path:
    """A copy of rasterlab/ and cpu_raster/ without compiled or shipped kernels."""
    for package in ("rasterlab", "cpu_raster"):
        shutil.copytree(ROOT / package, tmp_path / package,
                        ignore=shutil.ignore_patterns("__pycache__", kernel_cache.KERNELS_DIR))
    return tmp_path


def call(root: Path, cache: str, *args: str, **env_vars: str | None) -> dict:
    """Run :data:`CALL` on the copy at ``root`` in a fresh process with numba's cache in
    ``root / cache``; ``env_vars`` set (None: unset) on top of this environment."""
    env = dict(os.environ)
    for name in (kernel_cache.BUILD_ENV, kernel_cache.OFF_ENV, kernel_cache.NO_GENERIC_ENV,
                 "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES"):
        env.pop(name, None)
    env[kernel_cache.NO_HOST_ENV] = "1"
    env["NUMBA_CACHE_DIR"] = str(root / cache)
    env["PYTHONPATH"] = str(root)
    for name, value in env_vars.items():
        if value is None:
            env.pop(name, None)
        else:
            env[name] = value
    proc = subprocess.run([sys.executable, "-c", CALL, *args], cwd=root, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def shipped(root: Path) -> list[str]:
    folder = root / "cpu_raster" / kernel_cache.KERNELS_DIR
    return sorted(p.name for p in folder.glob("*.nbi")) if folder.is_dir() else []


def test_an_edited_sub_package_makes_the_shipped_kernels_unused(packages):
    built = call(packages, "c-build", RASTERLAB_BUILD_KERNELS="1")
    assert built["compiled"] == [KERNEL]
    assert shipped(packages) == [n for n in shipped(packages) if "window_to_distance" in n] != []
    fresh = call(packages, "c-fresh")
    assert fresh["compiled"] == [] and fresh["held"] is True  # the shipped kernel, loaded
    model = packages / "rasterlab" / "scene" / "model.py"  # a sub-package of the core
    model.write_text(model.read_text() + "\n# edited\n")
    edited = call(packages, "c-edited")
    assert edited["held"] is False
    assert edited["compiled"] == [KERNEL]  # compiled from the sources, the shipped unused


def test_build_kernels_0_is_not_a_build(packages):
    out = call(packages, "c-zero", RASTERLAB_BUILD_KERNELS="0")
    assert out["compiled"] == [KERNEL]
    assert shipped(packages) == []  # nothing written into the shipped folder
    assert list((packages / "c-zero").rglob("fragment.window_to_distance-*.nbi"))
    again = call(packages, "c-zero", RASTERLAB_BUILD_KERNELS="0")
    assert again["compiled"] == []  # numba's own cache, as without the variable


def test_generic_kernels_run_on_any_cpu_and_this_cpus_follow(packages):
    built = call(packages, "c-build", RASTERLAB_BUILD_KERNELS="1", NUMBA_CPU_NAME="generic")
    assert built["compiled"] == [KERNEL]
    foreign = call(packages, "c-foreign", NUMBA_CPU_NAME="nehalem")  # another CPU
    assert foreign["compiled"] == [] and foreign["held"] is True
    assert foreign["generic"] == [["cpu_raster.fragment", "window_to_distance"]]
    off = call(packages, "c-off", RASTERLAB_NO_GENERIC_KERNELS="1")
    assert off["compiled"] == [KERNEL] and off["generic"] == [] and off["held"] is False
    here = call(packages, "c-here", "--host")  # this CPU: the generic kernel, then its own
    assert here["compiled"] == [] and here["generic"] != [] and here["host"] == 0
    assert list((packages / "c-here").rglob("fragment.window_to_distance-*.nbi"))
    later = call(packages, "c-here")
    assert later["compiled"] == [] and later["generic"] == []  # this CPU's, from the cache


def test_another_installations_host_compile_does_not_block_this_one(packages):
    """The host compile's lock is per installation: while this checkout's is held (as
    after a fresh clone's first render, whose lowest-priority compile of this CPU's
    kernels may run for minutes), a copy of the same sources still compiles its own."""
    lock = kernel_cache._lock_path()  # this checkout's, as its own host compile takes it
    made = not lock.exists()
    lock.touch()
    try:
        call(packages, "c-build", RASTERLAB_BUILD_KERNELS="1", NUMBA_CPU_NAME="generic")
        here = call(packages, "c-here", "--host")
    finally:
        if made:
            lock.unlink(missing_ok=True)
    assert here["generic"] != [] and here["host"] == 0
    assert list((packages / "c-here").rglob("fragment.window_to_distance-*.nbi"))


def test_cached_is_read_from_the_index_not_from_dates(packages):
    """A checkout that only touches a source file (same bytes, a newer date than every
    cache file) leaves the kernels in use, the shipped ones and numba's own (which this
    numba keys by the source's contents), and the CLI's compiling note
    (warmup.kernels_cached) follows what is held; an edit is not held."""
    call(packages, "c-build", RASTERLAB_BUILD_KERNELS="1")
    own = call(packages, "c-own", RASTERLAB_NO_SHIPPED_KERNELS="1")  # numba's own cache
    assert own["held"] is False and own["compiled"] == [KERNEL]
    source = packages / "cpu_raster" / "fragment.py"
    st = source.stat()
    os.utime(source, (st.st_atime + 3600, st.st_mtime + 3600))
    touched = call(packages, "c-touched")
    assert touched["held"] is True and touched["compiled"] == []
    own = call(packages, "c-own", RASTERLAB_NO_SHIPPED_KERNELS="1")
    assert own["held"] is True and own["compiled"] == []
    source.write_text(source.read_text() + "\n# edited\n")
    edited = call(packages, "c-own", RASTERLAB_NO_SHIPPED_KERNELS="1")
    assert edited["held"] is False and edited["compiled"] == [KERNEL]


def test_kernels_cached_is_what_the_shading_kernel_holds():
    from cpu_raster import course, fragment, warmup

    assert warmup.kernels_cached() is kernel_cache.holds(fragment.shade_part)
    assert warmup.kernels_cached(course=True) is kernel_cache.holds(course.shade_course)


# --- the wait for an editable install's compile (rasterlab.build_lock) -----------------

needs_flock = pytest.mark.skipif(not build_lock.can_lock(), reason="no flock here")


FIRST_CALL = """
import json, sys, time
from numba.core import event
names = []
class Recorder(event.Listener):
    def on_start(self, ev):
        pass
    def on_end(self, ev):
        names.append(ev.data["dispatcher"].py_func.__name__)
event.register("numba:compile", Recorder())
from cpu_raster import fragment
from rasterlab import kernel_cache
held = kernel_cache.holds(fragment.window_to_distance) if "--holds" in sys.argv else None
asked = time.time()
assert fragment.window_to_distance(0.75, 1.0, 3.0) == 2.0  # without --holds: the call first
print(json.dumps({"asked": asked, "held": held, "end": time.time(), "compiled": names}))
"""


def first_call_during_a_compile(packages: Path, *args: str) -> tuple[dict, str, float]:
    """FIRST_CALL in a fresh process on the copy's build kernels while the copy's install
    lock is held, released 1.5 s after the start: its JSON, its stderr, the release time."""
    built = call(packages, "c-build", RASTERLAB_BUILD_KERNELS="1")
    assert built["compiled"] == [KERNEL]
    fd = build_lock.take(packages / "rasterlab" / build_lock.LOCK_NAME)
    released = time.time() + 1.5
    timer = release_later(fd, 1.5)
    env = dict(os.environ)
    for name in (kernel_cache.BUILD_ENV, kernel_cache.OFF_ENV, "NUMBA_CPU_NAME",
                 "NUMBA_CPU_FEATURES"):
        env.pop(name, None)
    env.update(NUMBA_CACHE_DIR=str(packages / "c-wait"), PYTHONPATH=str(packages))
    env[kernel_cache.NO_HOST_ENV] = "1"
    proc = subprocess.run([sys.executable, "-c", FIRST_CALL, *args], cwd=packages, env=env,
                          capture_output=True, text=True, timeout=300)
    timer.join()
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr, released


@needs_flock
def test_a_kernels_first_call_waits_for_the_install_compile(packages):
    """A first call (the Python API: no CLI warm-up asked ``holds`` before) while the
    install's compile holds the lock waits for it, says so once, and loads the kernel the
    compile wrote instead of compiling it."""
    out, err, released = first_call_during_a_compile(packages)
    assert out["end"] >= released - 0.05  # it waited for the compile's end
    assert err.count(kernel_cache.BUILD_WAIT_NOTE) == 1
    assert out["compiled"] == []  # and loaded what the compile shipped


@needs_flock
def test_holds_waits_for_the_install_compile(packages):
    """The CLI's warm-up asks ``holds`` before any call: it waits too (else it would find
    the kernels not yet written and compile them itself), once: the call after it does
    not say so again."""
    out, err, released = first_call_during_a_compile(packages, "--holds")
    assert out["held"] is True
    assert out["asked"] >= released - 0.05
    assert err.count(kernel_cache.BUILD_WAIT_NOTE) == 1
    assert out["compiled"] == []


@needs_flock
def test_a_render_waits_for_a_running_compile_and_says_so(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv(kernel_cache.BUILD_ENV, raising=False)
    fd = build_lock.take(tmp_path / build_lock.LOCK_NAME)
    timer = release_later(fd, 0.4)
    start = time.monotonic()
    assert kernel_cache.wait_for_build.__wrapped__(tmp_path) is True
    waited = time.monotonic() - start
    timer.join()
    assert waited >= 0.35
    err = capsys.readouterr().err
    assert err.count(kernel_cache.BUILD_WAIT_NOTE) == 1


def test_a_render_does_not_wait_without_a_compile(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv(kernel_cache.BUILD_ENV, raising=False)
    (tmp_path / build_lock.LOCK_NAME).write_text("ok 20.0\n")
    assert kernel_cache.wait_for_build.__wrapped__(tmp_path) is False
    assert capsys.readouterr().err == ""


@needs_flock
def test_the_build_itself_never_waits_for_its_own_lock(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(kernel_cache.BUILD_ENV, "1")
    fd = build_lock.take(tmp_path / build_lock.LOCK_NAME)
    timer = release_later(fd, 2.0)  # a wrong wait ends here, not after WAIT_SECONDS
    start = time.monotonic()
    assert kernel_cache.wait_for_build.__wrapped__(tmp_path) is False
    assert time.monotonic() - start < 1.5
    timer.join()
    assert capsys.readouterr().err == ""

