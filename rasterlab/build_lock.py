"""The lock of the kernels an install is compiling, and the process that holds it.

``pip install -e .`` starts the kernels' compile (tools/build_backend.py) as soon as its
build environment has numba, and lets it run on beside pip's own install of the
dependencies, which keeps one core busy: the compile no longer waits for pip, nor pip for
the compile. While it runs, the compile holds an exclusive ``flock`` on the file
:data:`LOCK_NAME` beside :mod:`rasterlab.kernel_cache` (in the checkout), and a render that
needs the shipped kernels waits for it (:func:`wait`): it takes the lock shared, and a
build that died has released it. The warm-up releases it once a render's kernels are
written (:func:`release_render`) and compiles the clipper's after, holding
:data:`WHOLE_NAME` until it ends, which only another compile waits for. When done, the
file holds one line: ``ok SECONDS`` or ``failed: REASON``.

Standard library only, no import of :mod:`rasterlab` (the build backend loads this file
by its path, in pip's build environment). Where ``fcntl`` is missing (Windows) nothing is
locked, and the build compiles before pip goes on, as it did before.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: no flock; the build waits for its compile instead
    fcntl = None

LOCK_NAME = "shipped-kernels.building"  # beside rasterlab/kernel_cache.py
#: held by the compile from its start to its end: its last kernels (the clipper's) compile
#: after it has released LOCK_NAME, the lock a render waits for (:func:`release_render`)
WHOLE_NAME = "shipped-kernels.compiling"
#: the variable that tells the warm-up which of its file descriptors is LOCK_NAME's
RENDER_FD_ENV = "RASTERLAB_BUILD_LOCK_FD"
WAIT_SECONDS = 900.0  # a compile still holding the lock after this is not waited for
POLL_SECONDS = 0.1


def can_lock() -> bool:
    """Whether this platform has ``flock`` (the compile can run on in the background)."""
    return fcntl is not None


def take(path: Path) -> int | None:
    """Open ``path`` (made if missing) and lock it exclusively without blocking: the file
    descriptor, or None where another process holds it (a compile is running), this
    platform cannot lock or the file cannot be made."""
    if fcntl is None:
        return None
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    os.ftruncate(fd, 0)
    return fd


def held(path: Path) -> bool:
    """Whether a process holds ``path`` locked (a compile is running now)."""
    if fcntl is None:
        return False
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)
    return False


def wait(path: Path, note: Callable[[], None] | None = None,
         timeout: float = WAIT_SECONDS) -> bool:
    """Block while a process holds ``path`` locked, calling ``note()`` once first if it
    does; give up after ``timeout`` seconds. Whether it waited."""
    if not held(path):
        return False
    if note is not None:
        note()
    end = time.monotonic() + timeout
    while held(path) and time.monotonic() < end:
        time.sleep(POLL_SECONDS)
    return True


def release_render() -> bool:
    """In the warm-up: release the lock renders wait for (:data:`LOCK_NAME`, the file
    descriptor the compile's runner passed in :data:`RENDER_FD_ENV`) once the kernels a
    render needs are written, while the rest compiles on. Whether it held one."""
    fd = os.environ.pop(RENDER_FD_ENV, "")
    if not fd or fcntl is None:
        return False
    with contextlib.suppress(OSError, ValueError):
        fcntl.flock(int(fd), fcntl.LOCK_UN)
        os.close(int(fd))
        return True
    return False


def result(path: Path) -> str:
    """What the last compile wrote into ``path`` (``ok SECONDS``, ``failed: REASON``), or
    ``""`` where none finished (the file missing or empty)."""
    try:
        return path.read_text().strip()
    except OSError:
        return ""


def _write(fd: int, text: str) -> None:
    os.ftruncate(fd, 0)
    os.pwrite(fd, (text + "\n").encode(), 0)


def _records(site_dirs: list[str], names: tuple[str, ...]) -> dict[str, float]:
    """The mtime of each of ``names``' ``*.dist-info/RECORD`` (pip writes it last) found in
    ``site_dirs``, by distribution name (lower case, ``_`` as ``-``)."""
    found: dict[str, float] = {}
    for site in site_dirs:
        try:
            entries = os.listdir(site)
        except OSError:
            continue
        for entry in entries:
            if not entry.endswith(".dist-info"):
                continue
            name = entry[:-len(".dist-info")].rsplit("-", 1)[0].lower().replace("_", "-")
            if name in names and name not in found:
                with contextlib.suppress(OSError):
                    found[name] = os.stat(os.path.join(site, entry, "RECORD")).st_mtime
    return found


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (an ended one its parent has not reaped yet does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # someone else's process: it exists
        pass
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except (OSError, IndexError):  # no /proc (macOS): kill's answer
        return True


def wait_for_dists(names: tuple[str, ...], site_dirs: list[str], installer: int,
                   since: float) -> str:
    """Wait until the distributions ``names`` are installed in ``site_dirs`` by the
    ``pip`` process ``installer``, which is installing them now: each ``RECORD`` written
    after ``since``. Those installed before (they may be replaced by this pip) are waited
    for until pip has ended. ``""`` when they are there, else why not."""
    while True:
        found = _records(site_dirs, names)
        if len(found) == len(names) and min(found.values()) >= since:
            return ""
        if installer <= 0 or not _alive(installer):
            found = _records(site_dirs, names)
            missing = sorted(set(names) - set(found))
            return f"not installed: {', '.join(missing)}" if missing else ""
        time.sleep(POLL_SECONDS)


def outcome(command: list[str], env: dict[str, str], cwd: str,
            pass_fds: tuple[int, ...] = ()) -> tuple[int, str]:
    """Run ``command`` and wait: its status (1 where it could not start) and the line a
    compile leaves in the lock file, ``ok SECONDS`` or ``failed: REASON`` (the last line of
    its stderr, else of its stdout). ``pass_fds``: file descriptors it inherits."""
    start = time.perf_counter()
    try:
        proc = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True,
                              stdin=subprocess.DEVNULL, pass_fds=pass_fds)
    except OSError as e:
        return 1, f"failed: {e}"
    if proc.returncode == 0:
        return 0, f"ok {time.perf_counter() - start:.1f}"
    tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["(no output)"]
    return proc.returncode, f"failed: {tail[0]}"


def run(fd: int, command: list[str], env: dict[str, str], cwd: str,
        cleanup: list[str], whole: Path | None = None) -> int:
    """Run ``command`` holding the lock ``fd`` (:data:`LOCK_NAME`, which it may release
    early: :func:`release_render`) and the lock ``whole`` (:data:`WHOLE_NAME` beside it;
    None: none), write how it went into the lock file (:func:`outcome`), remove the folders
    of ``cleanup``, and release both locks (by ending). 0, or the command's status."""
    import shutil

    whole_fd = None if whole is None else take(whole)
    code, line = outcome(command, {**env, RENDER_FD_ENV: str(fd)}, cwd, pass_fds=(fd,))
    _write(fd, line)
    for folder in cleanup:
        shutil.rmtree(folder, ignore_errors=True)
    for held_fd in (fd, whole_fd):
        if held_fd is not None:
            with contextlib.suppress(OSError):
                os.close(held_fd)
    return code


def _main(argv: list[str]) -> int:
    """``python build_lock.py FD CWD CLEANUP INSTALLER SINCE DISTS -- COMMAND...``: wait for
    the distributions DISTS (comma-separated, maybe empty) that the process INSTALLER (0:
    none) installs into this interpreter's site folders (:func:`wait_for_dists`), then
    :func:`run` COMMAND in this process's environment. CLEANUP: folders to remove after,
    ``os.pathsep``-separated, maybe empty."""
    import site

    sep = argv.index("--")
    fd, cwd = int(argv[0]), argv[1]
    cleanup = [c for c in argv[2].split(os.pathsep) if c]
    installer, since = int(argv[3]), float(argv[4])
    names = tuple(n for n in argv[5].split(",") if n)
    if names:
        dirs = site.getsitepackages() + [site.getusersitepackages()]
        missing = wait_for_dists(names, dirs, installer, since)
        if missing:
            _write(fd, f"failed: {missing}")
            os.close(fd)
            return 1
    return run(fd, argv[sep + 1:], dict(os.environ), cwd, cleanup,
               Path(cwd) / "rasterlab" / WHOLE_NAME)


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
