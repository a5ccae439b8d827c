"""The stamp of the compiled sources: one hash of every ``*.py`` file of the packages numba
compiles (``cpu_raster``, and the core's kernels) and those they import (``rasterlab``).

numba's own cache checks only the file that defines a kernel, yet a kernel's machine code
holds its callees and the constants it read from other modules. So the kernels shipped by
the build (:mod:`rasterlab.kernel_cache`) and the test session's numba cache folder
(tests/conftest.py) are keyed by this stamp instead: any edit of either package is a new
stamp. No numba here: the tests call it before numba is imported.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

PACKAGES = ("cpu_raster", "rasterlab")


def stamp(root: Path | None = None) -> str:
    """sha256 (hex) over the relative paths and bytes of every ``*.py`` file of
    :data:`PACKAGES` under ``root`` (default: the folder these packages are installed or
    checked out in), in sorted order."""
    top = Path(__file__).resolve().parent.parent if root is None else Path(root)
    h = hashlib.sha256()
    for package in PACKAGES:
        for path in sorted((top / package).rglob("*.py")):
            h.update(path.relative_to(top).as_posix().encode())
            h.update(b"\0")
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


@functools.cache
def installed_stamp() -> str:
    """:func:`stamp` of this installation, computed once per process."""
    return stamp()
