"""tools/build_backend.py: what each PEP 517 hook asks pip for, and the compile an editable
install starts beside pip and a wheel's build waits for (docs/startup.md). The compile is
a stand-in warm-up here (a checkout of two small files), so that these tests take seconds;
the real one is what CI's install runs and tests/unit/test_startup.py checks."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from rasterlab import build_lock, kernel_cache

pytest.importorskip("setuptools.build_meta")  # the backend is setuptools' plus the compile

ROOT = Path(__file__).resolve().parents[2]

#: the stand-in warm-up: writes what it was run with, then sleeps, or fails when told to
FAKE_WARMUP = '''
import json, os, sys, time
out = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "ran.json")
with open(out, "w") as f:
    json.dump({"start": time.time(), "env": dict(os.environ), "cwd": os.getcwd(),
               "path": sys.path}, f)
if os.path.exists(os.path.join(os.path.dirname(out), "fail")):
    sys.exit("RuntimeError: the stand-in compile failed")
time.sleep(float(os.environ.get("FAKE_WARMUP_SECONDS", "0.3")))
'''


def load_backend(name: str = "rasterlab_build_backend_under_test"):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / "build_backend.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def backend():
    return load_backend()


@pytest.fixture
def checkout(tmp_path, backend, monkeypatch):
    """A stand-in checkout: rasterlab/build_lock.py (the real one) and a cpu_raster/warmup.py
    that records its run; the backend pointed at it."""
    root = tmp_path / "checkout"
    (root / "rasterlab").mkdir(parents=True)
    shutil.copy(ROOT / "rasterlab" / "build_lock.py", root / "rasterlab" / "build_lock.py")
    (root / "cpu_raster").mkdir()
    (root / "cpu_raster" / "__init__.py").write_text("")
    (root / "cpu_raster" / "warmup.py").write_text(FAKE_WARMUP)
    monkeypatch.setattr(backend, "ROOT", root)
    monkeypatch.delenv("RASTERLAB_NO_PREBUILD", raising=False)
    monkeypatch.setenv("RASTERLAB_NO_SHIPPED_KERNELS", "1")  # the build drops it
    monkeypatch.setenv("NUMBA_CPU_FEATURES", "+avx2")  # and this: generic means no features
    return root


def ran(root: Path) -> dict:
    return json.loads((root / "ran.json").read_text())


def wait_free(path: Path, seconds: float = 60) -> None:
    end = time.monotonic() + seconds
    while build_lock.held(path) and time.monotonic() < end:
        time.sleep(0.05)
    assert not build_lock.held(path), "the stand-in compile did not end"


def test_compile_requires_are_the_dependencies_but_the_gpus(backend):
    """The wheel's build environment gets what the warm-up imports: pyproject's run-time
    dependencies, moderngl (the GPU backend's) left out."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    deps = [d for d in project["project"]["dependencies"] if not d.startswith("moderngl")]
    norm = lambda reqs: sorted(r.replace(" ", "").replace("'", '"') for r in reqs)  # noqa: E731
    assert norm(backend.COMPILE_REQUIRES) == norm(deps)
    assert project["build-system"]["requires"] == ["setuptools>=77"]  # nothing compiled there


def test_a_wheel_asks_for_numba_and_an_editable_install_does_not(backend, monkeypatch):
    """(setuptools' own answers stubbed: the venv's setuptools may be older than the
    build's, which pip installs.)"""
    from types import SimpleNamespace

    monkeypatch.setattr(backend, "_setuptools", SimpleNamespace(
        get_requires_for_build_wheel=lambda settings=None: ["setuptools-own"],
        get_requires_for_build_editable=lambda settings=None: ["setuptools-own"]))
    monkeypatch.delenv("RASTERLAB_NO_PREBUILD", raising=False)
    wheel = backend.get_requires_for_build_wheel()
    editable = backend.get_requires_for_build_editable()
    for req in backend.COMPILE_REQUIRES:
        assert req in wheel
        assert req not in editable  # it compiles with the target environment's numba
    assert "setuptools-own" in wheel and "setuptools-own" in editable
    monkeypatch.setenv("RASTERLAB_NO_PREBUILD", "1")
    assert backend.get_requires_for_build_wheel() == ["setuptools-own"]


def test_an_editable_install_compiles_after_pip_beside_it(checkout, backend, tmp_path):
    """start_compile returns at once, holding the lock; the compile waits for the pip
    process (here a stand-in that ends after a second; numba and the rest were installed
    before it began, so it may replace them) and runs the warm-up with the build's
    settings; the lock file then says ok, and the scratch folder is gone."""
    lock = checkout / "rasterlab" / build_lock.LOCK_NAME
    pip = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(1.0)"])
    start = time.time()  # the stand-in warm-up's clock
    assert backend.start_compile(installer=pip.pid) is True
    assert time.time() - start < 5  # pip goes on at once
    assert build_lock.held(lock)
    assert backend.start_compile(installer=pip.pid) is False  # one compile at a time
    wait_free(lock)
    pip.wait()
    record = ran(checkout)
    assert record["start"] >= start + 0.9  # not before pip ended (they were there before)
    env = record["env"]
    assert env["RASTERLAB_BUILD_KERNELS"] == "1"
    assert env["NUMBA_CPU_NAME"] == "generic"
    assert "NUMBA_CPU_FEATURES" not in env and "RASTERLAB_NO_SHIPPED_KERNELS" not in env
    assert env["PYTHONPATH"].split(os.pathsep) == [str(checkout)]  # pip's build env dropped
    assert record["cwd"] == str(checkout)
    cache = Path(env["NUMBA_CACHE_DIR"])
    assert not cache.exists() and not cache.parent.exists()  # its own cache, removed after
    assert cache.parent.name.startswith("rasterlab-build-")
    assert build_lock.result(lock).startswith("ok ")


def test_an_editable_compile_that_fails_leaves_the_reason(checkout, backend):
    (checkout / "fail").write_text("")
    lock = checkout / "rasterlab" / build_lock.LOCK_NAME
    assert backend.start_compile(installer=0) is True
    wait_free(lock)
    assert build_lock.result(lock) == "failed: RuntimeError: the stand-in compile failed"


def test_no_prebuild_starts_nothing(checkout, backend, monkeypatch, capsys):
    monkeypatch.setenv("RASTERLAB_NO_PREBUILD", "1")
    assert backend.start_compile(installer=0) is False
    backend.compile_here()
    assert not (checkout / "ran.json").exists()
    assert not (checkout / "rasterlab" / build_lock.LOCK_NAME).exists()
    assert capsys.readouterr().err == ""


def test_a_wheel_compiles_before_packing_after_a_running_compile(checkout, backend, capfd,
                                                                  monkeypatch):
    """compile_here (build_wheel's) waits for an editable compile of the same checkout to
    end, then compiles in the hook's environment (its PYTHONPATH kept: pip's build
    environment holds numba there) and says how long it took."""
    lock = checkout / "rasterlab" / build_lock.LOCK_NAME
    fd = build_lock.take(lock)
    released = []

    def release():
        released.append(time.time())
        os.close(fd)

    timer = threading.Timer(0.5, release)
    timer.start()
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(["/pip-build-env/site", os.environ.get(
        "PYTHONPATH", "")]).rstrip(os.pathsep))
    try:
        backend.compile_here()
    finally:
        timer.join()
    record = ran(checkout)
    assert record["start"] >= released[0]  # after the other compile, never beside it
    path = record["env"]["PYTHONPATH"].split(os.pathsep)
    assert path[:2] == [str(checkout), "/pip-build-env/site"]
    assert record["env"]["NUMBA_CPU_NAME"] == "generic"
    assert build_lock.result(lock).startswith("ok ")
    assert not build_lock.held(lock)
    assert "rasterlab build: kernels compiled in" in capfd.readouterr().err


def test_a_compile_finishing_its_last_kernels_is_not_joined_by_another(checkout, backend):
    """While a compile holds only the whole compile's lock (it has let renders go on and
    compiles the clipper's kernels), a second editable install starts none, and a wheel's
    compile waits for it to end."""
    lock = checkout / "rasterlab" / build_lock.LOCK_NAME
    whole = build_lock.take(checkout / "rasterlab" / build_lock.WHOLE_NAME)
    released = []

    def release():
        released.append(time.time())
        os.close(whole)

    assert backend.start_compile(installer=0) is False
    assert not build_lock.held(lock)  # and it let go of the lock it took
    timer = threading.Timer(0.5, release)
    timer.start()
    try:
        backend.compile_here()
    finally:
        timer.join()
    assert ran(checkout)["start"] >= released[0]


def test_an_editable_compile_holds_the_whole_lock_to_its_end(checkout, backend,
                                                             monkeypatch):
    monkeypatch.setenv("FAKE_WARMUP_SECONDS", "1.0")
    whole = checkout / "rasterlab" / build_lock.WHOLE_NAME
    assert backend.start_compile(installer=0) is True
    end = time.monotonic() + 30
    while not (checkout / "ran.json").exists() and time.monotonic() < end:
        time.sleep(0.05)
    assert build_lock.held(whole)  # taken before the warm-up began
    wait_free(whole)
    assert build_lock.result(checkout / "rasterlab" / build_lock.LOCK_NAME).startswith("ok ")


def test_a_wheel_whose_compile_fails_still_builds_and_says_why(checkout, backend, capfd):
    (checkout / "fail").write_text("")
    backend.compile_here()
    err = capfd.readouterr().err
    assert ("rasterlab build: kernels not compiled (RuntimeError: the stand-in compile "
            "failed); they compile on first use") in err


def test_the_lock_lives_beside_the_kernel_cache(backend):
    """Where the build takes it and where a render looks (kernel_cache.wait_for_build): the
    same file, which git ignores."""
    assert backend.lock_path() == Path(kernel_cache.__file__).resolve().parent / \
        build_lock.LOCK_NAME
    ignored = subprocess.run(["git", "check-ignore", "-q", str(backend.lock_path())],
                             cwd=ROOT, capture_output=True)
    if ignored.returncode == 128:
        pytest.skip("not a git checkout")
    assert ignored.returncode == 0
