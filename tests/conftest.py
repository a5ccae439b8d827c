"""The test session's numba cache: one folder per version of the compiled sources.

numba's ``cache=True`` checks only the timestamp of the file that defines a kernel, not of
the functions it calls from other modules, so after an edit of, say, ``shading.py`` a warm
cache can hand a test the kernel of ``fragment.py`` built with the OLD callee. Here
``NUMBA_CACHE_DIR`` is pointed, before anything imports numba, at
``<base>/src-<hash>``, the hash taken over the contents of every ``.py`` file of the
packages numba compiles (``cpu_raster``) and those they import (``rasterlab``): any edit
gives a fresh folder, so every kernel recompiles, and an unchanged tree reuses its cache.
``<base>`` is ``$NUMBA_CACHE_DIR`` if set (``tools/mutants.py`` sets a fresh one), else
``.numba-cache/`` in the checkout (ignored by git; only the newest few folders are kept).
Subprocesses that the tests start inherit the variable, and so does
``cpu_raster.warmup.kernels_cached``, which looks in the same folder.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HASHED_PACKAGES = ("cpu_raster", "rasterlab")  # rasterlab.sources.PACKAGES
KEEP_CACHES = 3  # folders of older source versions kept under .numba-cache/


def source_hash(root: Path = ROOT) -> str:
    """The first 16 hex digits of :func:`rasterlab.sources.stamp` of the tree at ``root``
    (every .py file of ``HASHED_PACKAGES``)."""
    from rasterlab.sources import stamp

    return stamp(root)[:16]


def _prune(base: Path, keep: Path) -> None:
    """Remove all but the KEEP_CACHES newest ``src-*`` folders of ``base`` (never ``keep``)."""
    old = sorted((p for p in base.glob("src-*") if p.is_dir() and p != keep),
                 key=lambda p: p.stat().st_mtime, reverse=True)
    for path in old[KEEP_CACHES - 1:]:
        shutil.rmtree(path, ignore_errors=True)


def _point_numba_cache() -> None:
    user_base = os.environ.get("NUMBA_CACHE_DIR")
    base = Path(user_base) if user_base else ROOT / ".numba-cache"
    if base.name.startswith("src-"):  # already keyed (a pytest run inside a test)
        return
    folder = base / f"src-{source_hash()}"
    folder.mkdir(parents=True, exist_ok=True)
    os.utime(folder)
    if not user_base:
        _prune(base, folder)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    if "numba" in sys.modules:  # imported by a plugin before us: make it read the variable
        from numba.core import config

        config.reload_config()


_point_numba_cache()
# no test process compiles this CPU's kernels in the background when it ends
# (rasterlab.kernel_cache.NO_HOST_ENV); tests/unit/test_kernel_cache.py starts it itself
os.environ.setdefault("RASTERLAB_NO_HOST_KERNELS", "1")
