"""The test session's numba cache folder (tests/conftest.py): keyed by the sources, so an
edited callee never runs as its old compiled self from a warm cache."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from tests.conftest import HASHED_PACKAGES, ROOT, source_hash


def test_cache_dir_is_keyed_by_the_source_hash():
    folder = Path(os.environ["NUMBA_CACHE_DIR"])
    assert folder.name == f"src-{source_hash()}"
    from numba.core import config

    assert Path(config.CACHE_DIR) == folder


def test_kernels_cached_looks_in_the_keyed_folder():
    """warmup.kernels_cached reads the shading kernel's own cache (kernel_cache.holds),
    which numba keeps in the keyed folder."""
    from cpu_raster import fragment

    cache = Path(fragment.shade_part._cache._cache_file._cache_path)
    assert cache.parent == Path(os.environ["NUMBA_CACHE_DIR"])


def test_an_edit_of_any_compiled_module_changes_the_hash(tmp_path):
    for package in HASHED_PACKAGES:
        shutil.copytree(ROOT / package, tmp_path / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    before = source_hash(tmp_path)
    assert before == source_hash()
    shading = tmp_path / "cpu_raster" / "shading.py"  # a callee of fragment.py's kernels
    shading.write_text(shading.read_text() + "\n# edited\n")
    assert source_hash(tmp_path) != before


def test_subprocesses_inherit_the_folder():
    out = subprocess.run([sys.executable, "-c",
                          "import numba.core.config as c; print(c.CACHE_DIR)"],
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == os.environ["NUMBA_CACHE_DIR"]
