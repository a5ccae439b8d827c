"""The build backend: setuptools', plus the kernels compiled at install time.

``pip install .`` and ``pip install -e .`` call :func:`build_wheel` / :func:`build_editable`.
Before setuptools packs the files, ``python -m cpu_raster.warmup`` runs on the checkout
with ``RASTERLAB_BUILD_KERNELS=1``: it draws small scenes that meet every numba kernel and
writes their machine code into ``cpu_raster/shipped-kernels`` and ``rasterlab/io/shipped-kernels``
(see rasterlab/kernel_cache.py), which the wheel ships as package data and an editable
install uses in place. They are compiled for numba's ``generic`` CPU (``NUMBA_CPU_NAME``),
so that they run on any CPU of the platform: a wheel built here starts as fast elsewhere,
and each machine compiles its own CPU's version later, after a render that used them. A
build that cannot compile (no numba in the build environment, a compiler error) still
installs: the kernels then compile on first use, as numba does.
``RASTERLAB_NO_PREBUILD=1`` skips the step.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F403 - the rest of PEP 517's hooks as they are

ROOT = Path(__file__).resolve().parent.parent


def compile_kernels() -> None:
    """Run the warm-up on the checkout, saving into the shipped folders (never raises)."""
    if os.environ.get("RASTERLAB_NO_PREBUILD", "") not in ("", "0"):
        return
    env = dict(os.environ)
    env["RASTERLAB_BUILD_KERNELS"] = "1"
    env.pop("RASTERLAB_NO_SHIPPED_KERNELS", None)
    env["NUMBA_CPU_NAME"] = "generic"  # kernels for any CPU (rasterlab.kernel_cache)
    env.pop("NUMBA_CPU_FEATURES", None)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"]
                                     if env.get("PYTHONPATH") else "")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as cache:
        env["NUMBA_CACHE_DIR"] = cache  # the build's own compiles: none reused from elsewhere
        try:
            proc = subprocess.run([sys.executable, "-m", "cpu_raster.warmup"], cwd=ROOT,
                                  env=env, capture_output=True, text=True)
        except OSError as e:
            print(f"rasterlab build: kernels not compiled ({e}); they compile on first use",
                  file=sys.stderr)
            return
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["(no output)"]
        print(f"rasterlab build: kernels not compiled ({tail[0]}); they compile on first use",
              file=sys.stderr)
        return
    print(f"rasterlab build: kernels compiled in {time.perf_counter() - start:.1f} s",
          file=sys.stderr)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    compile_kernels()
    return _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    compile_kernels()
    return _setuptools.build_editable(wheel_directory, config_settings, metadata_directory)
