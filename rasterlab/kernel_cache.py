"""Kernels compiled at install time: numba's own cache, made by the build and shipped.

numba compiles a kernel on its first call and, with ``cache=True``, keeps the machine code
in a cache keyed by the function's bytecode, its argument types, the CPU and numba's
version. That first call is what a fresh install paid: half a minute before the first
picture. So the build step (``tools/build_backend.py``, run by ``pip install``) draws
small scenes that meet every kernel and argument-type combination the render and OBJ
paths use, with :data:`BUILD_ENV` set, and the compiled kernels are written into a
``shipped-kernels`` folder beside each kernel module, which the package ships (a wheel
carries it; an editable install has it in the checkout). The build compiles them for
numba's ``generic`` CPU (:data:`GENERIC_CPU`: any CPU of the platform), so that a wheel
starts as fast on a machine other than the one that built it.

At run time :func:`ship` makes each cached kernel of a module look, in order, for

1. this CPU's kernel in the shipped folder (a build with ``NUMBA_CPU_NAME`` unset),
2. this CPU's kernel in numba's own cache (``NUMBA_CACHE_DIR``, ``__pycache__``, the user
   cache), where numba saves what it compiles,
3. the shipped ``generic`` kernel, which runs on any CPU (5-15% slower than this CPU's
   code on the 100k-sphere scenes). A process that used one compiles this CPU's kernels
   for next time when it ends, in a process of its own at the lowest priority
   (:func:`compile_host`; :data:`NO_HOST_ENV` turns that off): never before the picture.

Only then does numba compile. Where ``pip install -e .`` is still compiling the shipped
kernels in the background (:mod:`rasterlab.build_lock`), the first look waits for it
(:func:`wait_for_build`). The shipped entries carry a stamp of every source file of
the two packages (:mod:`rasterlab.sources`): a kernel compiled from other sources (an
edited checkout) or by another numba does not match and is compiled as before, so the
JIT is always the fallback. ``RASTERLAB_NO_SHIPPED_KERNELS=1`` ignores the shipped folder
(to measure or test the JIT path).

This leans on internals of numba (``Dispatcher._cache``, the ``FunctionCache`` methods
``_load_overload`` / ``_save_overload`` / ``_index_key``, ``IndexDataCacheFile``), checked
by tests/unit/test_startup.py.
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import hashlib
import importlib
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from numba.core.caching import FunctionCache, IndexDataCacheFile
from numba.core.dispatcher import Dispatcher

from rasterlab import build_lock
from rasterlab.sources import installed_stamp

KERNELS_DIR = "shipped-kernels"
BUILD_ENV = "RASTERLAB_BUILD_KERNELS"  # set by the build: save into the shipped folders
OFF_ENV = "RASTERLAB_NO_SHIPPED_KERNELS"  # set: use numba's own cache only
NO_GENERIC_ENV = "RASTERLAB_NO_GENERIC_KERNELS"  # set: never load the generic kernels
NO_HOST_ENV = "RASTERLAB_NO_HOST_KERNELS"  # set: no compiling of this CPU's kernels at exit
GENERIC_CPU = "generic"  # numba's (LLVM's) CPU name for code that runs on any CPU
HOST_LOCK_SECONDS = 900.0  # a host compile's lock older than this is taken as dead

# the kernels this process loaded in their generic version: (module, name, signature)
generic_loaded: list[tuple[str, str, tuple]] = []


def _set(name: str) -> bool:
    return os.environ.get(name, "") not in ("", "0")


def building() -> bool:
    """Whether this process is the build step that writes the shipped kernels."""
    return _set(BUILD_ENV)


BUILD_WAIT_NOTE = ("rasterlab: waiting for the CPU kernels that `pip install` is compiling "
                   "(once, about 15 s)...")


@functools.cache
def wait_for_build(folder: Path | None = None) -> bool:
    """Wait, once per process, while the install's compile of the shipped kernels runs (its
    lock, :data:`rasterlab.build_lock.LOCK_NAME` in ``folder``, default this module's, is
    held), saying so on stderr (:data:`BUILD_WAIT_NOTE`). Whether it waited; never in the
    build itself."""
    if building():
        return False
    path = (Path(__file__).resolve().parent if folder is None else folder) / build_lock.LOCK_NAME
    return build_lock.wait(path, lambda: print(BUILD_WAIT_NOTE, file=sys.stderr, flush=True))


def generic_key(key: tuple) -> tuple:
    """numba's index ``key`` (signature, magic tuple, code hashes) of the same kernel
    compiled for :data:`GENERIC_CPU` (numba's magic tuple with ``NUMBA_CPU_NAME=generic``:
    the target triple, ``"generic"``, no features)."""
    sig, magic, hashes = key
    return (sig, (magic[0], GENERIC_CPU, ""), hashes)


class ShippedFirstCache(FunctionCache):
    """numba's per-function cache, with the shipped folder ``shipped`` read first and its
    generic kernels last (the module docstring's order).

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
        wait_for_build()
        key = self._index_key(sig, target_context.codegen())
        data = self._shipped.load(key)
        if data is None and not building():
            data = self._cache_file.load(key)
            if data is None and not _set(NO_GENERIC_ENV) and key[1][1] != GENERIC_CPU:
                data = self._shipped.load(generic_key(key))
                if data is not None:
                    _note_generic(self._py_func, sig)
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

    def holds(self, codegen, wait: bool = True) -> bool:
        """Whether a load would find this kernel (for some signature) without compiling:
        an entry of the shipped folder or of numba's cache that is fresh (each file's own
        stamp), for this bytecode and for this CPU, or in the shipped folder for the
        generic one. Read from the index files, never from file dates; ``wait``: first
        wait for a running install's compile (:func:`wait_for_build`), else what the
        index files hold now."""
        if wait:
            wait_for_build()
        key = self._index_key((), codegen)
        wanted = {key[1]}
        if not _set(NO_GENERIC_ENV):
            wanted.add(generic_key(key)[1])
        files = [(self._shipped, wanted)]
        if not building():
            files.append((self._cache_file, {key[1]}))
        for index, magics in files:
            for k in index._load_index():
                if k[1] in magics and k[2] == key[2]:
                    return True
        return False


def holds(dispatcher: Dispatcher, wait: bool = True) -> bool:
    """Whether ``dispatcher`` (a cached kernel) would be loaded, not compiled, by its
    first call in a new process (:meth:`ShippedFirstCache.holds`, which ``wait`` is
    handed to; numba's own cache alone where the shipped folders are off)."""
    cache = dispatcher._cache
    codegen = dispatcher.targetctx.codegen()
    if isinstance(cache, ShippedFirstCache):
        return cache.holds(codegen, wait)
    if not isinstance(cache, FunctionCache):
        return False
    key = cache._index_key((), codegen)
    return any(k[1] == key[1] and k[2] == key[2] for k in cache._cache_file._load_index())


def install_compiling(dispatcher: Dispatcher) -> bool:
    """Whether ``pip install`` is compiling the shipped kernels now (the runner's whole
    lock, :data:`rasterlab.build_lock.WHOLE_NAME` beside this module, is held) and has not
    yet written ``dispatcher``'s (:func:`holds`, without waiting): the build compiles some
    kernels after a render's (the OBJ reader's fast path, cpu_raster.warmup.compile_all),
    and a caller that can do without one (rasterlab.io.obj's "auto": the general parser,
    the same arrays) does so in that time instead of compiling its own copy beside the
    build's, and without waiting for the render's lock: a waiting render reads its files
    while the build compiles the kernels it waits for later. Never in the build itself."""
    if building():
        return False
    if not build_lock.held(Path(__file__).resolve().parent / build_lock.WHOLE_NAME):
        return False
    return not holds(dispatcher, wait=False)


def _note_generic(py_func, sig) -> None:
    if not generic_loaded and not _set(NO_HOST_ENV):
        atexit.register(start_host_compile)
    generic_loaded.append((py_func.__module__, py_func.__name__, tuple(sig)))


def start_host_compile() -> subprocess.Popen | None:
    """Compile this CPU's version of the kernels this process loaded generic, in a
    detached process at the lowest priority (:func:`compile_host`), into numba's cache;
    run at exit. None where there was nothing to do or it could not start."""
    if not generic_loaded or _set(NO_HOST_ENV):
        return None
    fd, path = tempfile.mkstemp(prefix="rasterlab-host-kernels-", suffix=".pickle")
    with os.fdopen(fd, "wb") as f:
        pickle.dump(generic_loaded, f)
    env = dict(os.environ)
    env[NO_GENERIC_ENV] = "1"
    env.pop(BUILD_ENV, None)
    root = str(Path(__file__).resolve().parent.parent)  # this rasterlab, wherever it is
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    try:
        return subprocess.Popen([sys.executable, "-m", "rasterlab.kernel_cache", path],
                                env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
    except OSError:
        with contextlib.suppress(OSError):
            os.unlink(path)
        return None


def _lock_path() -> Path:
    """The host compile's lock: one per installation, its folder and its sources' stamp
    (two checkouts of the same sources compile into caches of their own: neither waits)."""
    root = str(Path(__file__).resolve().parent.parent)
    key = hashlib.sha256(f"{root}\0{installed_stamp()}".encode()).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / f"rasterlab-host-kernels-{key}.lock"


def compile_host(pending: list[tuple[str, str, tuple]]) -> int:
    """Compile (or load from numba's cache) each ``(module, name, signature)`` of
    ``pending`` for this CPU; numba saves them in its cache. One at a time per
    installation (a lock file in the temporary folder); returns how many it did."""
    lock = _lock_path()
    with contextlib.suppress(OSError):
        if time.time() - lock.stat().st_mtime > HOST_LOCK_SECONDS:
            lock.unlink()
    try:
        os.close(os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return 0
    done = 0
    try:
        for module, name, sig in dict.fromkeys(pending):
            kernel = getattr(importlib.import_module(module), name)
            kernel.compile(sig)
            done += 1
    finally:
        with contextlib.suppress(OSError):
            lock.unlink()
    return done


def ship(namespace: dict) -> None:
    """Point every cached numba kernel defined in a module (its ``globals()``) at the
    shipped folder beside the module first (see the module docstring). Called once at
    the end of each kernel module; a no-op where :data:`OFF_ENV` is set."""
    if _set(OFF_ENV):
        return
    module = namespace["__name__"]
    shipped = Path(namespace["__file__"]).resolve().parent / KERNELS_DIR
    for obj in list(namespace.values()):
        if (isinstance(obj, Dispatcher) and obj.py_func.__module__ == module
                and isinstance(obj._cache, FunctionCache)
                and not isinstance(obj._cache, ShippedFirstCache)):
            obj._cache = ShippedFirstCache(obj.py_func, shipped)


def _main(argv: list[str]) -> int:
    """``python -m rasterlab.kernel_cache PENDING.pickle``: :func:`compile_host` of the
    list in the file (which it removes), at the lowest priority."""
    path = Path(argv[0])
    with open(path, "rb") as f:
        pending = pickle.load(f)
    path.unlink()
    with contextlib.suppress(OSError, AttributeError):
        os.nice(19)
    compile_host(pending)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
