"""Kernels compiled at install time: numba's own cache, made by the build and shipped.

numba compiles a kernel on its first call and, with ``cache=True``, keeps the machine code
in a cache keyed by the function's bytecode, its argument types, the CPU and numba's
version. That first call is what a fresh install paid: half a minute before the first
picture. So the build step (``tools/build_backend.py``, run by
``pip install``) draws small scenes that meet every kernel and argument-type combination
the render, course and OBJ paths use, with :data:`BUILD_ENV` set, and the compiled
kernels are written into a ``shipped-kernels`` folder beside each kernel module, which the
package ships (a wheel carries it; an editable install has it in the checkout).

At run time :func:`ship` makes each cached kernel of a module look there first, then in
numba's own cache (``NUMBA_CACHE_DIR``, ``__pycache__``, the user cache), where it
compiles and saves what the shipped folder lacks. The shipped entries carry a stamp of
every source file of the two packages (:mod:`rasterlab.sources`): a kernel compiled from
other sources (an edited checkout), by another numba or for another CPU does not match
and is compiled as before, so the JIT is always the fallback. ``RASTERLAB_NO_SHIPPED_KERNELS=1``
ignores the shipped folder (to measure or test the JIT path).

This leans on two internals of numba (``Dispatcher._cache`` and the ``FunctionCache``
methods ``_load_overload`` / ``_save_overload``), checked by tests/unit/test_startup.py.
"""

from __future__ import annotations

import os
from pathlib import Path

from numba.core.caching import FunctionCache, IndexDataCacheFile
from numba.core.dispatcher import Dispatcher

from rasterlab.sources import installed_stamp

KERNELS_DIR = "shipped-kernels"
BUILD_ENV = "RASTERLAB_BUILD_KERNELS"  # set by the build: save into the shipped folders
OFF_ENV = "RASTERLAB_NO_SHIPPED_KERNELS"  # set: use numba's own cache only


def building() -> bool:
    """Whether this process is the build step that writes the shipped kernels."""
    return os.environ.get(BUILD_ENV, "") not in ("", "0")


class ShippedFirstCache(FunctionCache):
    """numba's per-function cache, with the shipped folder ``shipped`` read first.

    While :func:`building`, kernels are loaded from and saved to the shipped folder only
    (so the build compiles what it lacks, whatever numba's own cache holds)."""

    def __init__(self, py_func, shipped: Path) -> None:
        super().__init__(py_func)
        self._shipped_dir = shipped
        self._shipped = IndexDataCacheFile(cache_path=str(shipped),
                                           filename_base=self._impl.filename_base,
                                           source_stamp=installed_stamp())

    def _load_overload(self, sig, target_context):
        if not self._enabled:
            return None
        key = self._index_key(sig, target_context.codegen())
        data = self._shipped.load(key)
        if data is None and not building():
            data = self._cache_file.load(key)
        return None if data is None else self._impl.rebuild(target_context, data)

    def _save_overload(self, sig, data):
        if not building():
            return super()._save_overload(sig, data)
        if not self._enabled or not self._impl.check_cachable(data):
            return None
        self._shipped_dir.mkdir(parents=True, exist_ok=True)
        key = self._index_key(sig, data.codegen)
        self._shipped.save(key, self._impl.reduce(data))
        return None


def ship(namespace: dict) -> None:
    """Point every cached numba kernel defined in a module (its ``globals()``) at the
    shipped folder beside the module first (see the module docstring). Called once at
    the end of each kernel module; a no-op where :data:`OFF_ENV` is set."""
    if os.environ.get(OFF_ENV, "") not in ("", "0"):
        return
    module = namespace["__name__"]
    shipped = Path(namespace["__file__"]).resolve().parent / KERNELS_DIR
    for obj in list(namespace.values()):
        if (isinstance(obj, Dispatcher) and obj.py_func.__module__ == module
                and isinstance(obj._cache, FunctionCache)
                and not isinstance(obj._cache, ShippedFirstCache)):
            obj._cache = ShippedFirstCache(obj.py_func, shipped)
