"""The build backend: setuptools', plus the kernels compiled at install time.

The warm-up (``python -m cpu_raster.warmup`` on the checkout, with
``RASTERLAB_BUILD_KERNELS=1``) draws small scenes that meet every numba kernel and writes
their machine code into ``cpu_raster/shipped-kernels`` and ``rasterlab/io/shipped-kernels``
(see rasterlab/kernel_cache.py). They are compiled for numba's ``generic`` CPU
(``NUMBA_CPU_NAME``), so that they run on any CPU of the platform: a wheel built here starts
as fast elsewhere, and each machine compiles its own CPU's version later, after a render
that used them.

- ``pip install .``, ``pip wheel .``, ``python -m build``: the wheel ships the kernels as
  package data. :func:`get_requires_for_build_wheel` asks for numba (and numpy, pillow) in
  the build environment, and :func:`build_wheel` compiles before setuptools packs.
- ``pip install -e .``: the checkout is the installed copy. The build environment holds
  setuptools only (a second numpy and numba in it cost the install about 10 s), and
  :func:`build_editable` starts the warm-up in a process of its own and returns: that
  process waits until pip has installed numba, numpy, llvmlite and pillow into the target
  environment, then compiles with them while pip installs the other dependencies, holding
  the lock of :mod:`rasterlab.build_lock`; a render that needs the kernels before it is
  done waits for it (rasterlab.kernel_cache).

A build that cannot compile (no numba, a compiler error) still installs: the kernels then
compile on first use, as numba does. ``RASTERLAB_NO_PREBUILD=1`` skips the compile.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F403 - the rest of PEP 517's hooks as they are

ROOT = Path(__file__).resolve().parent.parent

#: what the warm-up imports: pyproject's run-time dependencies but moderngl (the GPU's)
COMPILE_REQUIRES = ["numpy>=1.24", "numba>=0.58", "pillow>=10",
                    'tomli>=1.1; python_version < "3.11"']
#: the distributions an editable install's compile waits for in the target environment
COMPILE_DISTS = ("numpy", "llvmlite", "numba", "pillow") + (
    ("tomli",) if sys.version_info < (3, 11) else ())


def _skipped() -> bool:
    return os.environ.get("RASTERLAB_NO_PREBUILD", "") not in ("", "0")


@functools.cache
def _build_lock():
    """rasterlab/build_lock.py, loaded by its path, once (no import of the package, whose
    ``__init__`` needs numpy)."""
    spec = importlib.util.spec_from_file_location("rasterlab_build_lock",
                                                  ROOT / "rasterlab" / "build_lock.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def lock_path() -> Path:
    """The lock the compile holds while it runs (rasterlab/build_lock.py)."""
    return ROOT / "rasterlab" / _build_lock().LOCK_NAME


def _compile_env(cache: str, pythonpath: list[str]) -> dict[str, str]:
    env = dict(os.environ)
    env["RASTERLAB_BUILD_KERNELS"] = "1"
    env.pop("RASTERLAB_NO_SHIPPED_KERNELS", None)
    env["NUMBA_CPU_NAME"] = "generic"  # kernels for any CPU (rasterlab.kernel_cache)
    env.pop("NUMBA_CPU_FEATURES", None)
    env["NUMBA_CACHE_DIR"] = cache  # the build's own compiles: none reused from elsewhere
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + pythonpath)
    return env


def start_compile(installer: int | None = None) -> bool:
    """Start the warm-up of an editable install in a detached process that holds the lock
    (:func:`lock_path`), waits for pip (``installer``, default this hook's parent) to install
    :data:`COMPILE_DISTS` into the target environment, compiles, and ends; return at once.
    The process sees the target environment, not pip's build environment (pip's
    ``PYTHONPATH`` is dropped). False where nothing was started: ``RASTERLAB_NO_PREBUILD``,
    a compile already running, no ``flock`` (Windows). Never raises."""
    if _skipped():
        return False
    lock = _build_lock()
    fd = lock.take(lock_path())
    if fd is None:
        return False
    if lock.held(lock_path().parent / lock.WHOLE_NAME):  # one compiling its last kernels
        os.close(fd)
        return False
    scratch = tempfile.mkdtemp(prefix="rasterlab-build-")
    env = _compile_env(str(Path(scratch) / "numba-cache"), [])
    env.pop("PYTHONNOUSERSITE", None)  # pip's build environment's, not the user's
    pip = os.getppid() if installer is None else installer
    # -I: the runner (standard library only) without rasterlab/ first on its sys.path
    # (the script's folder: rasterlab/io would be "io") and without PYTHON* variables;
    # the warm-up it runs gets env as it is
    command = [sys.executable, "-I", str(ROOT / "rasterlab" / "build_lock.py"), str(fd),
               str(ROOT), scratch, str(pip), repr(time.time()), ",".join(COMPILE_DISTS),
               "--", sys.executable, "-m", "cpu_raster.warmup"]
    try:
        subprocess.Popen(command, cwd=ROOT, env=env, pass_fds=(fd,), start_new_session=True,
                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    except OSError as e:
        lock._write(fd, f"failed: {e}")
        os.rmdir(scratch)
        return False
    finally:
        os.close(fd)
    return True


def compile_here() -> None:
    """The warm-up run in this hook's environment (pip's build environment, with
    :data:`COMPILE_REQUIRES`) and waited for, under the lock where there is one (after
    any editable install's compile of the same checkout); says how it went on stderr,
    never raises."""
    if _skipped():
        return
    lock = _build_lock()
    path = lock_path()
    lock.wait(path)
    lock.wait(path.parent / lock.WHOLE_NAME)
    fd = lock.take(path)
    with tempfile.TemporaryDirectory() as cache:
        keep = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
        _, done = lock.outcome([sys.executable, "-m", "cpu_raster.warmup"],
                               _compile_env(cache, keep), str(ROOT))
    if fd is not None:
        lock._write(fd, done)
        os.close(fd)
    if done.startswith("ok "):
        print(f"rasterlab build: kernels compiled in {done[3:]} s", file=sys.stderr)
    else:
        print(f"rasterlab build: kernels not compiled ({done.removeprefix('failed: ')}); "
              "they compile on first use", file=sys.stderr)


def get_requires_for_build_wheel(config_settings=None):
    reqs = _setuptools.get_requires_for_build_wheel(config_settings)
    return reqs if _skipped() else reqs + COMPILE_REQUIRES


def get_requires_for_build_editable(config_settings=None):
    reqs = _setuptools.get_requires_for_build_editable(config_settings)
    if _skipped() or _build_lock().can_lock():
        return reqs  # the compile uses the target environment's numba
    return reqs + COMPILE_REQUIRES  # no flock: compiled in the hook (compile_here)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    compile_here()  # the wheel carries the kernels
    return _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    if not start_compile() and not _build_lock().can_lock():
        compile_here()  # no flock: no render could wait for a compile in the background
    return _setuptools.build_editable(wheel_directory, config_settings, metadata_directory)
