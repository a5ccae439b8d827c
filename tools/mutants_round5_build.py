"""The independent mutants of round 5's build work (checked against 1b6d9b7): the lock an
editable install's kernel compile holds while it runs in the background beside pip
(rasterlab/build_lock.py: ``take``, ``held``, ``wait``, ``_records``, ``_alive``,
``wait_for_dists``, ``run``, ``_main``), the PEP 517 backend that starts it or compiles in
the hook (tools/build_backend.py: ``COMPILE_REQUIRES``, ``_compile_env``,
``start_compile``, ``compile_here``, ``get_requires_for_build_wheel``,
``get_requires_for_build_editable``), and the run-time wait for it
(rasterlab/kernel_cache.py ``wait_for_build`` and its calls in
``ShippedFirstCache._load_overload`` and ``holds``; cpu_raster/warmup.py
``shipped_kernels_fresh``). Written from ``git diff 1b6d9b7 -- rasterlab cpu_raster tools
pyproject.toml .gitignore``, the modules' docstrings and the contract of the change (an
exclusive flock on rasterlab/shipped-kernels.building while a compile runs; the detached
process waits for pip to install numpy, llvmlite, numba, pillow: each RECORD written after
SINCE, old ones waited for until pip has ended, ``failed: not installed: a, b`` in sorted
order where pip ended without them; the warm-up with RASTERLAB_BUILD_KERNELS=1,
NUMBA_CPU_NAME=generic, a scratch NUMBA_CACHE_DIR removed after, PYTHONPATH the checkout
only for the editable compile and the checkout before the hook's for ``compile_here``;
``ok SECONDS`` or ``failed: <last line of stderr, else stdout>``; RASTERLAB_NO_PREBUILD
skips everything), without reading the tests. Names start with "I5b-"; each ``tests``
names the test files a maintainer would expect to kill it (files only: the tests were not
opened).

Left out as equivalent or unsound (a hang is a timeout, not a verdict on the tests):
``take`` without ``LOCK_NB`` (blocking: a second take while a test holds the lock in its
own process deadlocks); ``wait``'s timeout ignored (``and time.monotonic() < end``
dropped, or the end from WAIT_SECONDS): a holder that never lets go, such as the test
itself checking the timeout, is waited for forever or for 900 s; ``held`` True for a
missing file (every process of a checkout without the file waits the whole WAIT_SECONDS);
``held`` probing with ``LOCK_EX`` (differs from ``LOCK_SH`` only while another waiter's
shared probe is in flight: a window of microseconds); ``_write`` without its
``ftruncate`` (every ``_write`` is one write on a file ``take`` has just truncated: the
same bytes); ``_records`` with ``split("-", 1)`` for ``rsplit`` (a dist-info's name part
has ``_`` for ``-`` and a version has no ``-``: the same split); ``wait_for_dists``'s
second ``_records`` after pip ended dropped (differs only where pip writes the last
RECORD between two polls: a race); ``installer <= 0 or`` dropped (``os.kill(0, 0)``
signals the process group and succeeds and /proc/0 is missing, so "no installer" becomes
an installer alive forever: a hang); ``_alive``'s zombie test inverted (it would also
call every live pip dead, but where a test waits on an unreaped installer with dists
missing it loops forever just as the test dropped does, which is kept: one such mutant is
enough); ``start_compile`` waiting for its child (``subprocess.run`` for ``Popen``: the
child waits for pip, the hook's parent, which waits for the hook: a deadlock); the hook's
own ``os.close(fd)`` dropped in ``start_compile`` (the test process then holds the lock
until it ends, and every later ``wait`` or ``compile_here`` in it waits WAIT_SECONDS: a
timeout); ``start_new_session`` False (differs only in which signals pip's terminal sends
the compile: no test sees it); ``env.pop("PYTHONNOUSERSITE")`` dropped (differs only with
a user site holding the dependencies, never in a venv); CLEANUP split by ``,``
(start_compile passes one folder: the same list); ``@functools.cache`` dropped from
``wait_for_build`` (a second call waits again: where a test holds the lock itself to
check the "once", 900 s, a timeout).

Kept with a caveat: I5b-alive-zombie-dropped and I5b-kc-wait-in-build may read as
timeouts rather than kills where a test waits on an unreaped installer with dists missing,
or holds the lock in its own process with RASTERLAB_BUILD_KERNELS set; I5b-dists-gt-since
differs only for a RECORD whose mtime equals SINCE exactly (a test that sets it with
``os.utime``)."""

from __future__ import annotations

from mutant_kinds import KERNEL_CACHE, Mutant

BUILD_LOCK = "tests/unit/test_build_lock.py"
BUILD_BACKEND = "tests/unit/test_build_backend.py"
STARTUP = "tests/unit/test_startup.py"

LOCK = "rasterlab/build_lock.py"
BACKEND = "tools/build_backend.py"

MUTANTS_ROUND5_BUILD: list[Mutant] = [
    # ............................................................ build_lock.py: the lock
    Mutant("I5b-take-shared", LOCK,
           "fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)",
           "fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)",
           (BUILD_LOCK, BUILD_BACKEND),
           "the compile holds an EXCLUSIVE flock: taken shared, a second take (a second "
           "start_compile) succeeds while a compile runs, and held()'s shared probe "
           "succeeds too, so nothing ever sees the lock held and no render waits"),
    Mutant("I5b-take-no-truncate", LOCK,
           "    os.ftruncate(fd, 0)\n    return fd\n",
           "    return fd\n",
           (BUILD_LOCK, BUILD_BACKEND),
           "take truncates the lock file (no stale result while a compile runs): without "
           "it result() reads the last compile's `ok SECONDS` or `failed: ...` while the "
           "new one is still running"),
    Mutant("I5b-held-never", LOCK,
           "    except OSError:\n        return True\n    finally:\n",
           "    except OSError:\n        return False\n    finally:\n",
           (BUILD_LOCK, BUILD_BACKEND, KERNEL_CACHE),
           "held() is True while another process holds the lock (its shared probe fails): "
           "always False, wait() returns False at once during a compile, so renders and "
           "compile_here never wait for the running compile"),
    Mutant("I5b-wait-note-every-poll", LOCK,
           "    if note is not None:\n        note()\n    end = time.monotonic() + timeout\n"
           "    while held(path) and time.monotonic() < end:\n"
           "        time.sleep(POLL_SECONDS)\n",
           "    end = time.monotonic() + timeout\n"
           "    while held(path) and time.monotonic() < end:\n"
           "        if note is not None:\n            note()\n"
           "        time.sleep(POLL_SECONDS)\n",
           (BUILD_LOCK, KERNEL_CACHE),
           "wait calls note ONCE when the lock is held (BUILD_WAIT_NOTE printed once): "
           "called in the poll loop it runs every POLL_SECONDS, the note repeated ten times "
           "a second on stderr"),
    Mutant("I5b-wait-note-when-free", LOCK,
           "    if not held(path):\n        return False\n"
           "    if note is not None:\n        note()\n",
           "    if note is not None:\n        note()\n"
           "    if not held(path):\n        return False\n",
           (BUILD_LOCK, KERNEL_CACHE),
           "wait returns False at once WITHOUT calling note when no one holds the lock or "
           "the file is missing: with note called first, every process prints "
           "BUILD_WAIT_NOTE though nothing is compiling"),
    # ............................................................ build_lock.py: _records
    Mutant("I5b-records-no-lower", LOCK,
           '.rsplit("-", 1)[0].lower().replace("_", "-")',
           '.rsplit("-", 1)[0].replace("_", "-")',
           (BUILD_LOCK,),
           "_records finds a dist by its LOWER-CASED name: without .lower() a "
           "`Pillow-10.0.dist-info` (or any capitalised dist-info) is not found as "
           "`pillow`, so the compile waits until pip ends and then reports it not installed"),
    Mutant("I5b-records-no-underscore", LOCK,
           '.rsplit("-", 1)[0].lower().replace("_", "-")',
           '.rsplit("-", 1)[0].lower()',
           (BUILD_LOCK,),
           "_records reads a dist-info's `_` as `-` (dist-info names are normalised with "
           "`_`): without the replace a name with a dash (`foo-bar` as `foo_bar-1.0"
           ".dist-info`) is never found"),
    Mutant("I5b-records-last-wins", LOCK,
           "if name in names and name not in found:",
           "if name in names:",
           (BUILD_LOCK,),
           "the FIRST site folder holding a dist wins (the one Python imports): without "
           "`not in found` a later folder's copy (the user site, an older install) "
           "overwrites its RECORD time"),
    Mutant("I5b-records-without-record", LOCK,
           'os.stat(os.path.join(site, entry, "RECORD")).st_mtime',
           "os.stat(os.path.join(site, entry)).st_mtime",
           (BUILD_LOCK,),
           "a dist is installed when its RECORD is written (pip writes it last) and a "
           "dist-info without RECORD does not count: timed by the dist-info folder "
           "itself, a half-installed dist (no RECORD yet) counts as there"),
    # ............................................................ build_lock.py: _alive
    Mutant("I5b-alive-zombie-dropped", LOCK,
           '    try:\n        with open(f"/proc/{pid}/stat", "rb") as f:\n'
           '            return f.read().rsplit(b")", 1)[1].split()[0] != b"Z"\n'
           "    except (OSError, IndexError):  # no /proc (macOS): kill's answer\n"
           "        return True\n",
           "    return True\n",
           (BUILD_LOCK,),
           "_alive says an ended-but-unreaped (zombie) process is NOT alive: with only "
           "kill's answer a pip that has ended but is not reaped yet counts as running, "
           "and the compile goes on waiting for it"),
    # ............................................................ build_lock.py: wait_for_dists
    Mutant("I5b-dists-gt-since", LOCK,
           "min(found.values()) >= since",
           "min(found.values()) > since",
           (BUILD_LOCK,),
           "a RECORD counts as this pip's from SINCE on (`>=`): with `>` a RECORD stamped "
           "exactly at SINCE is taken as an old one, waited for until pip ends"),
    Mutant("I5b-dists-old-dropped", LOCK,
           "if len(found) == len(names) and min(found.values()) >= since:",
           "if len(found) == len(names):",
           (BUILD_LOCK, BUILD_BACKEND),
           "dists installed before SINCE are waited for until pip has ended (pip may be "
           "replacing them): without the time test the compile starts at once against "
           "the old numba while pip is still replacing it"),
    Mutant("I5b-dists-missing-unsorted", LOCK,
           "missing = sorted(set(names) - set(found))",
           "missing = [n for n in names if n not in found]",
           (BUILD_LOCK,),
           "the lock file says `failed: not installed: a, b` with the names SORTED: in "
           "COMPILE_DISTS' order (numpy, llvmlite, numba, pillow) the line differs "
           "wherever two or more are missing"),
    # ............................................................ build_lock.py: run, _main
    Mutant("I5b-run-stdout-first", LOCK,
           "tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:]",
           "tail = (proc.stdout or proc.stderr).strip().splitlines()[-1:]",
           (BUILD_LOCK,),
           "a failed warm-up's line is the last line of its STDERR, or of stdout where "
           "stderr is empty: stdout first, a warm-up that printed anything reports its "
           "last print instead of the traceback's error"),
    Mutant("I5b-run-first-line", LOCK,
           "tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:]",
           "tail = (proc.stderr or proc.stdout).strip().splitlines()[:1]",
           (BUILD_LOCK,),
           "the failed line is the LAST line of the warm-up's stderr (a traceback's "
           "error): the first line is `Traceback (most recent call last):`"),
    Mutant("I5b-run-no-cleanup", LOCK,
           "    for folder in cleanup:\n        shutil.rmtree(folder, ignore_errors=True)\n",
           "",
           (BUILD_LOCK, BUILD_BACKEND),
           "the compile's scratch folder (its NUMBA_CACHE_DIR) is removed after: without "
           "the rmtree every editable install leaves a rasterlab-build-* folder in the "
           "temp directory"),
    Mutant("I5b-run-unlock-early", LOCK,  # retargeted: the run moved into outcome()
           "    code, line = outcome(command, {**env, RENDER_FD_ENV: str(fd)}, cwd, "
           "pass_fds=(fd,))\n",
           "    fcntl.flock(fd, fcntl.LOCK_UN)\n"
           "    code, line = outcome(command, {**env, RENDER_FD_ENV: str(fd)}, cwd, "
           "pass_fds=(fd,))\n",
           (BUILD_LOCK, BUILD_BACKEND, KERNEL_CACHE),
           "the lock is held until the command has ended and its result is written: "
           "released before the command, held() is False while the warm-up compiles, so "
           "a render loads the half-written shipped kernels (or compiles its own) "
           "instead of waiting"),
    Mutant("I5b-main-compiles-anyway", LOCK,
           '            _write(fd, f"failed: {missing}")\n'
           "            os.close(fd)\n            return 1\n",
           '            _write(fd, f"failed: {missing}")\n',
           (BUILD_LOCK,),
           "a pip that ended without installing the dists makes the lock file say "
           "`failed: not installed: ...` and NOTHING is compiled: without the return the "
           "command runs anyway and its own ok/failed line overwrites the reason"),
    # ............................................................ build_backend.py: requires
    Mutant("I5b-requires-no-pillow", BACKEND,
           'COMPILE_REQUIRES = ["numpy>=1.24", "numba>=0.58", "pillow>=10",',
           'COMPILE_REQUIRES = ["numpy>=1.24", "numba>=0.58",',
           (BUILD_BACKEND,),
           "COMPILE_REQUIRES is pyproject's run-time dependencies except moderngl: without "
           "pillow the wheel's build environment lacks what the warm-up imports "
           "(rasterlab's images), and the kernels are not compiled"),
    Mutant("I5b-wheel-requires-ignore-skip", BACKEND,
           "return reqs if _skipped() else reqs + COMPILE_REQUIRES",
           "return reqs + COMPILE_REQUIRES",
           (BUILD_BACKEND,),
           "with RASTERLAB_NO_PREBUILD get_requires_for_build_wheel returns setuptools' "
           "requirements only: ignoring it, a build that compiles nothing still installs "
           "numba and numpy into its build environment"),
    Mutant("I5b-editable-requires-added", BACKEND,
           "if _skipped() or _build_lock().can_lock():",
           "if _skipped():",
           (BUILD_BACKEND,),
           "where flock exists the editable build environment holds setuptools only (the "
           "compile uses the target environment's numba): asking for COMPILE_REQUIRES "
           "installs a second numpy and numba into it (about 10 s)"),
    # ............................................................ build_backend.py: the env
    Mutant("I5b-env-cpu-host", BACKEND,
           'env["NUMBA_CPU_NAME"] = "generic"',
           'env["NUMBA_CPU_NAME"] = "host"',
           (BUILD_BACKEND,),
           "the shipped kernels are compiled for numba's GENERIC CPU so that they run on "
           "any CPU of the platform: for the host CPU a wheel built here carries kernels "
           "that may use instructions other machines lack, and whose index keys never "
           "match kernel_cache's generic ones"),
    Mutant("I5b-start-keeps-pip-pythonpath", BACKEND,
           'env = _compile_env(str(Path(scratch) / "numba-cache"), [])',
           'env = _compile_env(str(Path(scratch) / "numba-cache"),\n'
           '                       [p for p in os.environ.get("PYTHONPATH", "")'
           ".split(os.pathsep) if p])",
           (BUILD_BACKEND,),
           "the editable compile's PYTHONPATH is the checkout ONLY (pip's build-env "
           "entries dropped): keeping them, the detached process imports from pip's "
           "temporary build environment, which pip deletes while the compile runs"),
    Mutant("I5b-here-drops-pythonpath", BACKEND,  # retargeted: outcome() takes env by position
           "_compile_env(cache, keep), str(ROOT)",
           "_compile_env(cache, []), str(ROOT)",
           (BUILD_BACKEND,),
           "compile_here keeps the hook's PYTHONPATH after the checkout (pip's build env "
           "holds numba there): dropped, the wheel's warm-up cannot import numba and the "
           "kernels are not compiled"),
    # ............................................................ build_backend.py: start, here
    Mutant("I5b-start-no-pass-fds", BACKEND,
           "pass_fds=(fd,), start_new_session=True",
           "start_new_session=True",
           (BUILD_BACKEND,),
           "the detached process KEEPS the lock: without pass_fds its fd is closed at "
           "exec, the lock is released as soon as the hook closes its copy (start_compile "
           "returns with nothing held), and the child's ok/failed write fails"),
    Mutant("I5b-here-no-wait", BACKEND,
           "    lock.wait(path)\n    lock.wait(path.parent / lock.WHOLE_NAME)\n",
           "    lock.wait(path.parent / lock.WHOLE_NAME)\n",
           (BUILD_BACKEND,),
           "compile_here first waits for a running compile of the same checkout: without "
           "the wait its take fails (fd None) and it compiles beside the editable "
           "install's compile, both writing the shipped kernels, its result unrecorded"),
    # ............................................................ kernel_cache.py, warmup.py
    Mutant("I5b-kc-holds-no-wait", "rasterlab/kernel_cache.py",
           "        wait_for_build()\n        key = self._index_key((), codegen)\n",
           "        key = self._index_key((), codegen)\n",
           (KERNEL_CACHE, STARTUP),
           "holds() waits for the install's compile (wait_for_build) before it reads the "
           "index: without it a process started during `pip install -e .` finds no "
           "shipped kernel and compiles its own instead of waiting"),
    Mutant("I5b-kc-load-no-wait", "rasterlab/kernel_cache.py",
           "        wait_for_build()\n"
           "        key = self._index_key(sig, target_context.codegen())\n",
           "        key = self._index_key(sig, target_context.codegen())\n",
           (KERNEL_CACHE, STARTUP),
           "_load_overload waits for the install's compile before it looks in the shipped "
           "folder: without it a render during the compile misses the kernels being "
           "written and JIT-compiles each one itself"),
    Mutant("I5b-kc-wait-in-build", "rasterlab/kernel_cache.py",
           "    if building():\n        return False\n"
           "    path = (Path(__file__).resolve().parent",
           "    path = (Path(__file__).resolve().parent",
           (KERNEL_CACHE,),
           "wait_for_build never waits inside the build itself (RASTERLAB_BUILD_KERNELS "
           "set): without the test the warm-up, run under the lock its own parent holds, "
           "waits for itself the whole WAIT_SECONDS and prints BUILD_WAIT_NOTE"),
    Mutant("I5b-warmup-no-wait", "cpu_raster/warmup.py",
           "    kernel_cache.wait_for_build()\n",
           "",
           (STARTUP, KERNEL_CACHE),
           "shipped_kernels_fresh waits for a running install compile before it reads the "
           "STAMP: without it, during `pip install -e .`, it reads no or a stale STAMP and "
           "says the shipped kernels are not fresh"),
]
