"""The independent mutants of round 6's build work (checked against 5144f1f): the editable
install's compile that lets renders go on before its last kernels (rasterlab/build_lock.py:
``release_render``, ``run``'s two locks and its passing of LOCK_NAME's descriptor,
``_main``'s WHOLE_NAME path, ``take`` on a file it cannot make), the backend's respect of
the second lock (tools/build_backend.py: ``start_compile``, ``compile_here``), the warm-up's
order (cpu_raster/warmup.py: ``compile_kernels``, ``compile_all``) and the two kernels made
to compile one version each (cpu_raster/fragment.py ``_shade_row``: ``nd`` and
``any_point``; cpu_raster/gouraud.py ``corner_terms``: the read-only placeholder). Written
from ``git show 5144f1f -- rasterlab cpu_raster tools .gitignore``, the modules'
docstrings, docs/startup.md and the contract of the change (the runner holds
rasterlab/shipped-kernels.building, the lock a render waits for, and
shipped-kernels.compiling beside it until the warm-up ends; it passes the first one's
descriptor to the warm-up, by pass_fds and its number in RASTERLAB_BUILD_LOCK_FD;
``release_render`` pops the variable, unlocks and closes the descriptor, True only when it
released one; the result line is still written after the command; ``start_compile``
starts nothing while shipped-kernels.compiling is held, closing the lock it took;
``compile_here`` waits for both; ``compile_all`` writes the STAMP files, then releases,
then compiles the clipper's kernels; ``compile_kernels`` no longer compiles the clipper and
keeps the variable from its helper), without reading the tests. Names start with "I6b-";
each ``tests`` names the test files a maintainer would expect to kill it (files only: the
tests were not opened).

Left out as equivalent or unsound (a hang is a timeout, not a verdict on the tests):
``any_point``'s ``> 0.0`` as ``>= 0.0``, or ``any_point`` starting True (every row counts
as a point light, so every flat and Phong pixel takes the table's sums: row_lights makes
the run loop's sums to a few units in the last place and the pictures were byte for byte
the same when they moved there, 426 frames; only slower); its loop over
``range(n_lights)`` for ``range(MAX_LIGHTS)`` (R_POINT is 0.0 beyond the first n_lights:
the same answer); ``release_render`` without ``not fd or`` (an empty value fails
``int("")`` with ValueError, suppressed: False, the same answer); ``release_render``'s
unlock as ``LOCK_SH`` (held() probes shared, so renders go on just the same, and a second
compile's take fails as the WHOLE_NAME test would stop it anyway); ``run`` closing only
``whole`` (the lock ``fd`` is then held by a test that calls ``run`` in its own process
until it ends, and every later wait on it waits WAIT_SECONDS: a timeout); ``compile_here``
waiting for WHOLE_NAME before LOCK_NAME (differs only while a runner still waits for pip's
dists with WHOLE_NAME not yet taken: a window no test is likely to make);
``nd = np.int32(0)`` (numba unifies it with the int64 of
``nd += 1``: the same types as the original).

Kept with a caveat: I6b-start-whole-keeps-lock leaves LOCK_NAME held by the test process
itself (``os.close`` dropped), which reads as a timeout rather than a kill where a later
test of the same process waits on the same lock file; I6b-run-whole-not-closed likewise
keeps WHOLE_NAME held by a process that calls ``run`` itself; I6b-nd-literal-zero and
I6b-corners-writable change no picture, only how many versions of the kernels numba
compiles (a second signature each), which only a test that counts signatures sees;
I6b-kernels-fd-env-kept changes only the helper's environment (the helper never calls
``release_render``), which a test sees by looking at what Popen was given."""

from __future__ import annotations

from mutant_kinds import KERNEL_CACHE, LIGHT_REF, LIGHTS, ROW_LIGHTS, SHADING, Mutant
from mutants_round5_build import BACKEND, BUILD_BACKEND, BUILD_LOCK, LOCK, STARTUP

WARMUP = "tests/unit/test_warmup.py"
GOURAUD_CORNERS = "tests/unit/test_gouraud_corners.py"

WARMUP_PY = "cpu_raster/warmup.py"
FRAGMENT = "cpu_raster/fragment.py"
GOURAUD = "cpu_raster/gouraud.py"

_RUN_OUTCOME = ("    code, line = outcome(command, {**env, RENDER_FD_ENV: str(fd)}, cwd, "
                "pass_fds=(fd,))\n")
_RUN_TAKE_WHOLE = "    whole_fd = None if whole is None else take(whole)\n"

_ALL_RELEASE = ("    if build_lock.release_render():\n        with contextlib.suppress(OSError):\n"
                "            os.nice(RELEASED_NICENESS)\n")

MUTANTS_ROUND6_BUILD: list[Mutant] = [
    # ............................................................ build_lock.py: release_render
    Mutant("I6b-release-keeps-env", LOCK,
           'fd = os.environ.pop(RENDER_FD_ENV, "")',
           'fd = os.environ.get(RENDER_FD_ENV, "")',
           (BUILD_LOCK, WARMUP),
           "release_render POPS RASTERLAB_BUILD_LOCK_FD: read with get it stays in the "
           "environment, the warm-up's later processes inherit it, and a second call "
           "unlocks and closes whatever descriptor has that number by then"),
    Mutant("I6b-release-not-dropped", LOCK,
           "    if not fd or fcntl is None:\n",
           "    if fd or fcntl is None:\n",
           (BUILD_LOCK, WARMUP),
           "release_render returns False only WITHOUT the variable (or fcntl): with `not` "
           "dropped it returns False whenever the runner passed a descriptor, releasing "
           "nothing, so renders wait for the clipper's compile too"),
    Mutant("I6b-release-no-unlock", LOCK,
           "        fcntl.flock(int(fd), fcntl.LOCK_UN)\n        os.close(int(fd))\n",
           "        os.close(int(fd))\n",
           (BUILD_LOCK, WARMUP),
           "release_render UNLOCKS the descriptor (flock LOCK_UN) before closing it: the "
           "warm-up's copy shares the runner's open file, so closing it alone releases "
           "nothing and held() stays True until the whole compile ends"),
    Mutant("I6b-release-no-close", LOCK,
           "        fcntl.flock(int(fd), fcntl.LOCK_UN)\n        os.close(int(fd))\n",
           "        fcntl.flock(int(fd), fcntl.LOCK_UN)\n",
           (BUILD_LOCK,),
           "release_render unlocks AND closes the descriptor: without the close it stays "
           "open in the warm-up (a leaked descriptor, still valid after the call)"),
    Mutant("I6b-release-true-on-error", LOCK,
           "        os.close(int(fd))\n        return True\n    return False\n",
           "        os.close(int(fd))\n        return True\n    return True\n",
           (BUILD_LOCK,),
           "release_render is True only when it released a lock: a bad value (not a "
           "number, a closed descriptor) makes it False; with `return True` at the end it "
           "says it released what it did not"),
    # ............................................................ build_lock.py: run, _main, take
    Mutant("I6b-run-no-pass-fds", LOCK,
           "{**env, RENDER_FD_ENV: str(fd)}, cwd, pass_fds=(fd,))",
           "{**env, RENDER_FD_ENV: str(fd)}, cwd)",
           (BUILD_LOCK, BUILD_BACKEND),
           "run passes LOCK_NAME's descriptor to the warm-up (pass_fds): without it the "
           "child's descriptor of that number is closed at exec (or another file), so "
           "release_render releases nothing and renders wait for the whole compile"),
    Mutant("I6b-run-no-fd-env", LOCK,
           "outcome(command, {**env, RENDER_FD_ENV: str(fd)}, cwd,",
           "outcome(command, env, cwd,",
           (BUILD_LOCK, BUILD_BACKEND),
           "run tells the warm-up the descriptor's number in RASTERLAB_BUILD_LOCK_FD: "
           "without the variable release_render finds nothing to release (False) and "
           "renders wait for the clipper's compile too"),
    Mutant("I6b-run-no-whole", LOCK,
           _RUN_TAKE_WHOLE,
           "    whole_fd = None if whole is not None else take(whole)\n",
           (BUILD_LOCK, BUILD_BACKEND),
           "run takes WHOLE_NAME when given one: with the test inverted a given `whole` is "
           "never locked (a second compile starts while the clipper's compiles), and "
           "run without one calls take(None), a TypeError"),
    Mutant("I6b-run-whole-after-command", LOCK,
           _RUN_TAKE_WHOLE + _RUN_OUTCOME,
           _RUN_OUTCOME + _RUN_TAKE_WHOLE,
           (BUILD_LOCK, BUILD_BACKEND),
           "WHOLE_NAME is held from the start to the END of the warm-up: taken only after "
           "the command has ended, nothing holds it while the clipper's kernels compile, "
           "so start_compile and compile_here do not see the compile running"),
    Mutant("I6b-run-whole-not-closed", LOCK,
           "    for held_fd in (fd, whole_fd):\n",
           "    for held_fd in (fd,):\n",
           (BUILD_LOCK,),
           "run closes BOTH descriptors at the end: without whole's it stays open and "
           "locked in the runner's process after run returns (held() True)"),
    Mutant("I6b-main-whole-in-root", LOCK,
           'Path(cwd) / "rasterlab" / WHOLE_NAME',
           "Path(cwd) / WHOLE_NAME",
           (BUILD_LOCK, BUILD_BACKEND),
           "the runner's WHOLE_NAME is rasterlab/shipped-kernels.compiling, beside "
           "LOCK_NAME, where start_compile and compile_here look: at the checkout's root "
           "no one sees it held, and a stray file is left there"),
    Mutant("I6b-take-raises-missing-folder", LOCK,
           "    try:\n        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)\n"
           "    except OSError:\n        return None\n",
           "    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)\n",
           (BUILD_LOCK, BUILD_BACKEND),
           "take returns None where the file cannot be made (a missing folder): without "
           "the except it raises FileNotFoundError, and run given a whole path in a "
           "missing folder fails instead of running unlocked"),
    # ............................................................ build_backend.py
    Mutant("I6b-start-ignores-whole", BACKEND,
           "    if lock.held(lock_path().parent / lock.WHOLE_NAME):  # one compiling its "
           "last kernels\n        os.close(fd)\n        return False\n",
           "",
           (BUILD_BACKEND,),
           "start_compile starts nothing while WHOLE_NAME is held (a compile compiling "
           "the clipper's kernels after it released LOCK_NAME): without the test a second "
           "pip install -e . starts a second compile beside the first"),
    Mutant("I6b-start-whole-keeps-lock", BACKEND,
           "        os.close(fd)\n        return False\n    scratch",
           "        return False\n    scratch",
           (BUILD_BACKEND,),
           "start_compile closes the lock it took before returning False for a held "
           "WHOLE_NAME: without the close the hook's process keeps LOCK_NAME held, and "
           "renders wait for a compile that is not running"),
    Mutant("I6b-here-no-whole-wait", BACKEND,
           "    lock.wait(path.parent / lock.WHOLE_NAME)\n",
           "",
           (BUILD_BACKEND,),
           "compile_here waits for WHOLE_NAME too: LOCK_NAME is free once the editable "
           "compile's renders may go on, so without the second wait the wheel's compile "
           "runs beside the one compiling the clipper's kernels"),
    # ............................................................ warmup.py
    Mutant("I6b-kernels-fd-env-kept", WARMUP_PY,
           "    env.pop(RENDER_FD_ENV, None)  # the lock's descriptor is this process's, "
           "not the helper's\n",
           "",
           (WARMUP,),
           "compile_kernels removes RASTERLAB_BUILD_LOCK_FD from its shading helper's "
           "environment: kept, the helper is told of a descriptor it does not have (one "
           "of its own files may have that number)"),
    Mutant("I6b-kernels-compile-clipper", WARMUP_PY,
           "    compile_geometry()\n    compile_shading_extras()\n",
           "    compile_geometry()\n    compile_clipper()\n    compile_shading_extras()\n",
           (WARMUP, STARTUP),
           "compile_kernels no longer compiles the clipper (compile_all does, after "
           "release_render): compiled here too, the clipper's kernels compile before the "
           "lock is released, and renders wait for them again"),
    Mutant("I6b-all-release-before-stamp", WARMUP_PY,
           "    compile_kernels(reader=False)\n    if kernel_cache.building():\n",
           "    compile_kernels(reader=False)\n    build_lock.release_render()\n"
           "    if kernel_cache.building():\n",
           (WARMUP,),
           "compile_all releases the lock AFTER writing the STAMP files: released before, "
           "a render that was waiting reads no (or an old) STAMP, finds the shipped "
           "kernels not fresh and compiles its own"),
    Mutant("I6b-all-clipper-before-release", WARMUP_PY,
           _ALL_RELEASE + "    compile_reader()\n    _render_demo()\n    compile_clipper()\n",
           "    compile_reader()\n    _render_demo()\n    compile_clipper()\n" + _ALL_RELEASE,
           (WARMUP,),
           "the OBJ reader's and the clipper's kernels compile AFTER release_render (since "
           "a0e8723): compiled before it, the renders waiting for the compile "
           "wait for them too"),
    Mutant("I6b-all-no-release", WARMUP_PY,
           "    if build_lock.release_render():\n",
           "    if False:\n",
           (WARMUP,),
           "compile_all releases the lock renders wait for once their kernels and the "
           "STAMP files are written: without the call renders wait until the clipper's "
           "compile has ended"),
    # ............................................................ fragment.py: _shade_row
    Mutant("I6b-any-point-first-light", FRAGMENT,
           "    for c in range(MAX_LIGHTS):\n        any_point = any_point or",
           "    for c in range(1):\n        any_point = any_point or",
           (SHADING, LIGHTS, LIGHT_REF),
           "any_point looks at every light's R_POINT: looking at the first only, a point "
           "light after a directional one leaves any_point False, and a Phong object "
           "without highlights is lit with no world position (the wrong point-light "
           "directions and attenuation)"),
    Mutant("I6b-any-point-and", FRAGMENT,
           "any_point = any_point or radiance[c, R_POINT] > 0.0",
           "any_point = any_point and radiance[c, R_POINT] > 0.0",
           (SHADING, LIGHTS, LIGHT_REF),
           "any_point is whether ANY light is a point light (`or`): with `and` it stays "
           "False from its start, so a Phong object without highlights never gets its "
           "world position under a point light"),
    Mutant("I6b-nd-literal-zero", FRAGMENT,
           "    nd = np.int64(0)\n",
           "    nd = 0\n",
           (WARMUP, ROW_LIGHTS, KERNEL_CACHE),
           "nd starts as an int64 so the row_lights kernels compile one version: a literal "
           "0 compiles a second version of each (what the build ships and a render "
           "compiles or loads twice)"),
    # ............................................................ gouraud.py: corner_terms
    Mutant("I6b-corners-writable", GOURAUD,
           "        corners.flags.writeable = False\n",
           "",
           (GOURAUD_CORNERS, WARMUP),
           "the placeholder corners is read-only like Prepared's: writable, the corner "
           "stage's kernel compiles a second version for the path without corners (an "
           "array type of its own), compiled or loaded apart"),
]
