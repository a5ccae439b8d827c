"""The independent mutants of round 7's build work (checked against the change since
fc5300f): the fragment kernel's helpers compiled first, with the fragment kernel's own
argument types, beside its compile in the second process (cpu_raster/warmup.py:
``compile_fragment_helpers``), the build's first phase without the OBJ reader and at a
lower priority (``compile_kernels(reader=...)``, ``HELPED_NICENESS``), the reader and the
demo render after the render lock's release (``compile_reader``, ``compile_all``,
``RELEASED_NICENESS`` only when ``release_render`` released one), the OBJ reader's
general parser while the install compiles the fast path (rasterlab/io/obj_fast.py:
``compiling``, since moved to rasterlab/kernel_cache.py as ``install_compiling(dispatcher)``
(obj_fast.py was past 700 lines) and the I7b-compiling-* mutants with it;
rasterlab/io/obj.py: ``parse_obj_bytes`` with "auto" and "fast") and
``holds`` without waiting (rasterlab/kernel_cache.py: ``wait``). Written from
``git diff fc5300f -- cpu_raster rasterlab``, the modules' docstrings and the contract of
the change (``compiling()`` is True only outside the build, with
rasterlab/shipped-kernels.compiling held and ``_parse_chunk`` not yet held, read with
``wait=False``; "auto" skips ``scan_bytes`` while it is True, "fast" never does;
``compile_kernels(reader=False)`` compiles the helpers first, then ``os.nice``, then the
geometry and Gouraud's vertex stage; ``reader=True`` the geometry, the vertex stage and
the reader, no helpers, no nice; ``compile_all`` releases, nices only when that released
a lock, then compiles the reader, renders the demo, compiles the clipper), without
reading the tests. Names start with "I7b-"; each ``tests`` names the test files a
maintainer would expect to kill it (files only: the tests were not opened).

Left out as equivalent or unsound (a hang is a timeout, not a verdict on the tests):
``specular_term`` warmed with ``model`` 0 only (``for model in (0,)``: numba types both
callees, ``blinn`` and ``phong_specular``, when it compiles ``specular_term``, and the
signature, an int64 model, is the same: the same kernels cached); ``compile_reader()`` and
``_render_demo()`` swapped in ``compile_all``, or ``compile_reader()`` dropped there (the
demo reads its OBJ files with the fast path in the build, where ``compiling()`` is False,
so the reader compiles just the same, after the release either way); ``compiling()``
calling ``holds(_parse_chunk)`` with the default ``wait=True``, ``ShippedFirstCache.holds``
with ``if wait:`` dropped or inverted, or the module's ``holds`` not handing ``wait`` on
(the difference shows only while the render lock is held, and there a wrong wait lasts
``build_lock.WAIT_SECONDS``, 900 s, unless something releases it: a timeout);
``ShippedFirstCache.holds``' default ``wait=True`` as False (its one caller, the module's
``holds``, always passes ``wait``); either ``os.nice`` without its
``contextlib.suppress(OSError)`` (raising the niceness never fails on Linux, where it is
clamped at 19: the same run); the helpers compiled after ``compile_geometry()`` and
``compile_shading_extras()`` (still before the fragment kernel's compile in the other
process reaches them, most of the time: a race, seen in timings only); ``row_colors``'
count as ``np.int32(0)`` (the same kind of bug as I7b-helpers-lane-ints-int32, kept); the
niceness constants' values (a tuning, not a behaviour: only a test that repeats the
number sees them).

Kept with a caveat: the I7b-helpers-* mutants change no picture, only which signatures the
warm-up compiles and so what the fragment kernel's compile in the other process finds in
the cache (it compiles its own version of a helper whose types differ: a second signature),
which only a test that counts what that compile compiles, or the signatures, sees;
I7b-kernels-nice-before-helpers and I7b-kernels-nice-with-reader change only the process's
priority (seen by a test that records ``os.nice`` and the order of the calls);
I7b-parse-compiling-not-negated and I7b-parse-fast-skips-too change which parser reads a
file, never the mesh (seen by a test that watches ``scan_bytes``).

The "I7k-" mutants target 7ac42d6 (``git show 7ac42d6 -- cpu_raster``): Gouraud's corner
terms made only for the triangles the setup has rows of (cpu_raster/raster.py:
``drawn_triangles``, the rows of each part's run, a cut triangle's stand-in row
included; cpu_raster/gouraud.py: ``corner_terms(..., view, n_shadows, live=...)``, the
kernel's ``which = (live, corners, n_vertices)`` and its skip test; cpu_raster/render.py:
``bundles`` passing ``live=drawn_triangles(setup, len(prep.world))``), written from the
diff and its contract without reading the tests. Left out as equivalent: ``n`` as
``setup.n_main``, ``len(prep.tri_object)`` or ``len(prep.corner_index)`` (all F) or
``len(setup.tri)`` (F plus the sub-triangles: at least F, and the kernel reads only the
first F); ``strict=True`` dropped (run_start and run_count are always of one length, P);
the ``.tolist()`` calls dropped (numpy's int64 scalars slice the same rows); the
``np.ascontiguousarray(live, np.bool_)`` as ``np.asarray`` (drawn_triangles' array is
already contiguous bool). Left out as seen by no behaviour of the package:
``live = live.view()`` dropped (only a caller's own array is then made read-only, and
the render's is a fresh one it drops). Left out as redundant: the skip's ``not live[t]``
inverted (every Gouraud picture changes, as with I7k-drawn-first-run-only); rows past a
run read (``start + count + 1``: what the extra row holds is uninitialised memory, so the
verdict would depend on the allocator). Kept with a caveat: I7k-skip-and-gouraud,
I7k-live-ignored and I7k-render-no-live change no picture (the fragment stage reads only
the drawn triangles' corners, and those of Gouraud objects), only the terms of undrawn or
non-Gouraud triangles, seen by a test that wants them 0; I7k-live-writable changes only
how many versions of the corner kernel numba compiles (a read-only live from a caller, or
the build's shipped signature, is a second one), seen by a signature count."""

from __future__ import annotations

from mutant_kinds import CLIPPING, EXACT, KERNEL_CACHE, LIGHT_REF, OBJ, SHADING, Mutant
from mutants_round5_build import STARTUP
from mutants_round6_build import GOURAUD, GOURAUD_CORNERS, WARMUP, WARMUP_PY

OBJ_PY = "rasterlab/io/obj.py"
OBJ_FAST = "rasterlab/io/obj_fast.py"
CACHE_PY = "rasterlab/kernel_cache.py"

_HELPED_NICE = ("        # the rest here has time to spare and the helper has none: where pip is "
                "still\n        # installing beside them (an editable install), the helper gets "
                "the processor first\n        with contextlib.suppress(OSError):\n"
                "            os.nice(HELPED_NICENESS)\n")
_HELPED_NICE_FIRST = ("        with contextlib.suppress(OSError):\n"
                      "            os.nice(HELPED_NICENESS)\n")
_PARSE_FAST = ('        compiling = parser == "auto" and '
               'kernel_cache.install_compiling(obj_fast._parse_chunk)\n')
# kernel_cache.install_compiling (obj_fast.compiling until 69ff81b; moved: obj_fast's length)
_WHOLE_HELD = ("    if not build_lock.held(Path(__file__).resolve().parent / "
               "build_lock.WHOLE_NAME):\n")

RASTER_PY = "cpu_raster/raster.py"
RENDER_PY = "cpu_raster/render.py"

_DRAWN_LOOP = ("    for start, count in zip(setup.run_start.tolist(), setup.run_count.tolist(), "
               "strict=True):\n")
_DRAWN_ROWS = "        live[setup.tri[start:start + count]] = True\n"
_SKIP = "        if not live[t] or shading[k] != Shading.GOURAUD:\n            continue\n"
_SHARE = ("        for v in range(3):\n            if shared:\n"
          "                c = seen[corners[t, v]]\n"
          "                if c >= 0 and (normals[c // 3, c % 3, 0] == normals[t, v, 0]\n"
          "                               and normals[c // 3, c % 3, 1] == normals[t, v, 1]\n"
          "                               and normals[c // 3, c % 3, 2] == normals[t, v, 2]):\n"
          "                    for j in range(out.shape[2]):\n"
          "                        out[t, v, j] = out[c // 3, c % 3, j]\n"
          "                    continue\n"
          "                seen[corners[t, v]] = 3 * t + v\n")

MUTANTS_ROUND7_BUILD: list[Mutant] = [
    # ............................................................ warmup.py: the helpers' types
    Mutant("I7b-helpers-ambient-writable", WARMUP_PY,
           "    ambient.flags.writeable = False  # Materials' arrays are read-only "
           "(render.read_only)\n",
           "",
           (WARMUP,),
           "the ambient handed to row_colors is read-only like Materials' (the fragment "
           "kernel's): writable, the warm-up compiles row_colors for another array type, "
           "and the fragment kernel's compile in the other process compiles its own"),
    Mutant("I7b-helpers-texels-writable", WARMUP_PY,
           "    texels.flags.writeable = False\n",
           "",
           (WARMUP,),
           "the texels handed to sample_bilinear are read-only like the fragment kernel's: "
           "writable, sample_bilinear (and its blend, wrap_index, ifloor) is cached for "
           "another type and the fragment kernel's compile compiles the sampler itself"),
    Mutant("I7b-helpers-lane-ints-int32", WARMUP_PY,
           "lane_i = np.zeros((row_lights.ROW_CHUNK, row_lights.ENTRY_INTS), np.int64)",
           "lane_i = np.zeros((row_lights.ROW_CHUNK, row_lights.ENTRY_INTS), np.int32)",
           (WARMUP,),
           "the table's integer lane is int64 in the fragment kernel: an int32 one compiles "
           "row_light_sums, add_light and row_colors for a type the fragment kernel never "
           "passes, so its compile compiles all three again"),
    Mutant("I7b-helpers-shadow-stored-float64", WARMUP_PY,
           "    shading.shadow_visible(0.0, 0.0, np.float32(1.0))\n",
           "    shading.shadow_visible(0.0, 0.0, 1.0)\n",
           (WARMUP,),
           "shadow_visible's stored depth is a float32 (a shadow map's texel): a float64 "
           "compiles another signature, and the fragment kernel's compile compiles the "
           "float32 one itself"),
    Mutant("I7b-helpers-window-z-float64", WARMUP_PY,
           "    fragment.window_to_distance(np.float32(0.5), 0.0, 1.0)\n",
           "    fragment.window_to_distance(0.5, 0.0, 1.0)\n",
           (WARMUP,),
           "window_to_distance gets the float32 depth buffer's value: called with a float64 "
           "the warm-up caches a version the fragment kernel does not use"),
    Mutant("I7b-helpers-int-vectors", WARMUP_PY,
           "    v = (0.0, 0.0, 1.0)\n",
           "    v = (0, 0, 1)\n",
           (WARMUP,),
           "the helpers' vectors are tuples of three floats as the fragment kernel passes: "
           "integer tuples compile every shading helper for UniTuple(int64), none of which "
           "the fragment kernel's compile can load"),
    Mutant("I7b-helpers-no-row-sums", WARMUP_PY,
           "    row_lights.row_light_sums(lane, lane_i, 0, rows, 0, 0, v, 0)\n",
           "",
           (WARMUP,),
           "compile_fragment_helpers compiles row_light_sums, the table's light loop: "
           "without the call the fragment kernel's compile compiles it itself (add_light is "
           "still cached, row_light_sums is not)"),
    # ............................................................ warmup.py: compile_kernels
    Mutant("I7b-kernels-no-helpers", WARMUP_PY,
           "        compile_fragment_helpers()\n",
           "",
           (WARMUP,),
           "the build's first phase compiles the fragment kernel's helpers first: without "
           "them the fragment kernel's compile in the other process compiles every helper "
           "itself (about a quarter more of its time)"),
    Mutant("I7b-kernels-nice-before-helpers", WARMUP_PY,
           "        compile_fragment_helpers()\n" + _HELPED_NICE,
           _HELPED_NICE_FIRST + "        compile_fragment_helpers()\n",
           (WARMUP,),
           "the priority is lowered AFTER the helpers: lowered first, the helpers the "
           "fragment kernel's compile is waiting to load compile at the lower priority, "
           "behind pip and that compile, and are late"),
    Mutant("I7b-kernels-nice-with-reader", WARMUP_PY,
           _HELPED_NICE_FIRST + "    compile_geometry()\n",
           "    with contextlib.suppress(OSError):\n        os.nice(HELPED_NICENESS)\n"
           "    compile_geometry()\n",
           (WARMUP,),
           "only the build's first phase (reader=False) lowers its priority: with the nice "
           "outside the `if`, compile_kernels() from a render (the backend's first render) "
           "lowers the render's own process for good"),
    Mutant("I7b-kernels-reader-in-build", WARMUP_PY,
           "    if reader:\n        compile_reader()\n",
           "    compile_reader()\n",
           (WARMUP,),
           "the build's first phase (reader=False) leaves the OBJ reader for after the "
           "release: compiled here too, it compiles before release_render and renders wait "
           "for it"),
    Mutant("I7b-kernels-default-no-reader", WARMUP_PY,
           "def compile_kernels(reader: bool = True) -> None:",
           "def compile_kernels(reader: bool = False) -> None:",
           (WARMUP, STARTUP),
           "compile_kernels() (a render's warm-up, cpu_raster/backend.py) compiles the OBJ "
           "reader and neither the helpers nor a nice: with the default False a render "
           "never compiles the reader there and lowers its own priority"),
    # ............................................................ warmup.py: compile_all
    Mutant("I7b-all-kernels-with-reader", WARMUP_PY,
           "    compile_kernels(reader=False)\n",
           "    compile_kernels()\n",
           (WARMUP,),
           "compile_all's first phase is compile_kernels(reader=False): with the default it "
           "compiles the OBJ reader before the release (renders wait for it), and no "
           "helpers and no nice (the fragment kernel's compile compiles them all)"),
    Mutant("I7b-all-nice-unconditional", WARMUP_PY,
           "    if build_lock.release_render():\n        with contextlib.suppress(OSError):\n"
           "            os.nice(RELEASED_NICENESS)\n",
           "    build_lock.release_render()\n    with contextlib.suppress(OSError):\n"
           "        os.nice(RELEASED_NICENESS)\n",
           (WARMUP,),
           "compile_all lowers its priority only when release_render released a lock (a "
           "render may be running beside it): unconditional, a wheel's build or a "
           "`python -m cpu_raster.warmup` with no render waiting compiles the clipper "
           "slowly too"),
    Mutant("I7b-all-demo-before-release", WARMUP_PY,
           "    compile_kernels(reader=False)\n    if kernel_cache.building():\n",
           "    compile_kernels(reader=False)\n    _render_demo()\n"
           "    if kernel_cache.building():\n",
           (WARMUP,),
           "the demo render comes after the release: rendered before it too, the demo's OBJ "
           "files compile the OBJ reader's fast path before release_render, and renders "
           "wait for it again"),
    # ............................................................ warmup.py: compile_reader
    Mutant("I7b-reader-empty-bytes", WARMUP_PY,
           '    scan_bytes(b"v 0 0 0\\nf 1 1 1\\n")\n',
           '    scan_bytes(b"")\n',
           (WARMUP, OBJ),
           "compile_reader reads a tiny file with a face: empty bytes return None before "
           "any kernel runs, so the reader's kernels are not compiled (nor shipped by "
           "compile_kernels(), nor _parse_chunk held by the caches)"),
    # ............................................ kernel_cache.py: install_compiling
    Mutant("I7b-compiling-in-build", CACHE_PY,
           "    if building():\n        return False\n" + _WHOLE_HELD,
           _WHOLE_HELD,
           (OBJ, WARMUP),
           "compiling() is never True in the build itself: without the test the build's "
           "own warm-up (whose runner holds the whole lock) reads the demo's OBJ files with "
           "the general parser while _parse_chunk is not yet shipped"),
    Mutant("I7b-compiling-whole-inverted", CACHE_PY,
           _WHOLE_HELD,
           _WHOLE_HELD.replace("if not build_lock", "if build_lock"),
           (OBJ,),
           "compiling() needs the install's whole lock held: inverted, it is True whenever "
           "no install runs and the fast path is not cached, so \"auto\" never uses (or "
           "compiles) the fast path, and False during the install's compile"),
    Mutant("I7b-compiling-render-lock", CACHE_PY,
           _WHOLE_HELD,
           _WHOLE_HELD.replace("WHOLE_NAME", "LOCK_NAME"),
           (OBJ,),
           "compiling() looks at the WHOLE lock (shipped-kernels.compiling): the render lock "
           "(shipped-kernels.building) is released before the reader compiles, so in that "
           "window a render compiles its own copy of the fast path beside the build's"),
    Mutant("I7b-compiling-io-folder", CACHE_PY,
           _WHOLE_HELD,
           _WHOLE_HELD.replace("Path(__file__).resolve().parent", "Path.cwd()"),
           (OBJ,),
           "the whole lock lies beside rasterlab/kernel_cache.py: looked for beside "
           "obj_fast.py (rasterlab/io) it is never found held, and compiling() is always "
           "False"),
    Mutant("I7b-compiling-held-not-negated", CACHE_PY,
           "    return not holds(dispatcher, wait=False)\n",
           "    return holds(dispatcher, wait=False)\n",
           (OBJ,),
           "compiling() is True while the caches do NOT yet hold _parse_chunk: without the "
           "`not` a render compiles the fast path while the install does, and takes the "
           "general parser once the shipped kernel is there"),
    # ............................................................ obj.py: parse_obj_bytes
    Mutant("I7b-parse-fast-skips-too", OBJ_PY,
           _PARSE_FAST,
           _PARSE_FAST.replace('parser == "auto" and ', ""),
           (OBJ,),
           "parser=\"fast\" always tries scan_bytes: with the parser test dropped it too "
           "reads with the general parser while the install compiles"),
    Mutant("I7b-parse-auto-ignores-compiling", OBJ_PY,
           _PARSE_FAST,
           "        compiling = False\n",
           (OBJ,),
           "\"auto\" skips scan_bytes while obj_fast.compiling(): calling it regardless, a "
           "render during the install compiles its own copy of the fast path"),
    Mutant("I7b-parse-compiling-not-negated", OBJ_PY,
           "        fast = None if compiling else obj_fast.scan_bytes(data)\n",
           "        fast = obj_fast.scan_bytes(data) if compiling else None\n",
           (OBJ,),
           "\"auto\" uses the fast path unless the install is compiling it: without the "
           "`not` it uses it only then (compiling it beside the build) and the general "
           "parser for every large file otherwise"),
    # ............................................................ kernel_cache.py: holds
    Mutant("I7b-holds-default-no-wait", CACHE_PY,
           "def holds(dispatcher: Dispatcher, wait: bool = True) -> bool:",
           "def holds(dispatcher: Dispatcher, wait: bool = False) -> bool:",
           (KERNEL_CACHE, WARMUP),
           "holds() waits for a running install's compile by default: without it "
           "kernels_cached() reads the index files before the build has written them, "
           "says the kernels are missing, and the render compiles its own beside the build"),
    # ............................................................ raster.py: drawn_triangles
    Mutant("I7k-drawn-first-run-only", RASTER_PY,
           _DRAWN_LOOP,
           "    for start, count in zip(setup.run_start[:1].tolist(), "
           "setup.run_count[:1].tolist(), strict=True):\n",
           (GOURAUD_CORNERS, SHADING, EXACT),
           "every part's run has rows (the setup runs in several parts even on one thread): "
           "with the first run only, the triangles of the other parts are not live, their "
           "corner terms stay 0 and every Gouraud object past the first part is drawn "
           "without its diffuse light"),
    Mutant("I7k-drawn-rows-from-zero", RASTER_PY,
           _DRAWN_ROWS,
           "        live[setup.tri[:count]] = True\n",
           (GOURAUD_CORNERS, SHADING, EXACT),
           "part p's rows start at run_start[p]: read from row 0 each run marks part 0's "
           "triangles (and rows past part 0's run, never written) instead of its own, so "
           "the later parts' drawn triangles get no corner terms"),
    Mutant("I7k-drawn-run-short", RASTER_PY,
           _DRAWN_ROWS,
           "        live[setup.tri[start:start + count - 1]] = True\n",
           (GOURAUD_CORNERS, SHADING, EXACT),
           "a run is run_count[p] rows: one short, the last drawn triangle of every part is "
           "not live, and where it wins pixels they are shaded with corner terms of 0"),
    Mutant("I7k-drawn-cut-excluded", RASTER_PY,
           _DRAWN_ROWS,
           "        live[setup.tri[start:start + count][setup.area[start:start + count] > 0]] "
           "= True\n",
           (GOURAUD_CORNERS, CLIPPING, SHADING),
           "a triangle cut by a clip plane has a row of area 0 standing for its "
           "sub-triangles, which read its corner terms: taken as not drawn, a Gouraud "
           "triangle cut by the near plane is shaded with terms of 0"),
    # ............................................................ gouraud.py: corner_terms
    Mutant("I7k-live-default-none", GOURAUD,
           "    live = np.ones(f, np.bool_) if live is None",
           "    live = np.zeros(f, np.bool_) if live is None",
           (GOURAUD_CORNERS, LIGHT_REF),
           "live=None means every triangle: all False, corner_terms without live (a direct "
           "caller's) returns only zeros (the render passes live and draws the same)"),
    Mutant("I7k-skip-and-gouraud", GOURAUD,
           "        if not live[t] or shading[k] != Shading.GOURAUD:\n",
           "        if not live[t] and shading[k] != Shading.GOURAUD:\n",
           (GOURAUD_CORNERS,),
           "a triangle is skipped when it is not live OR not Gouraud: with `and` the undrawn "
           "Gouraud triangles and the live triangles of Phong and flat objects get terms, "
           "where theirs must stay 0"),
    Mutant("I7k-live-ignored", GOURAUD,
           "        if not live[t] or shading[k] != Shading.GOURAUD:\n",
           "        if shading[k] != Shading.GOURAUD:\n",
           (GOURAUD_CORNERS,),
           "the kernel skips the triangles not live: ignoring live it makes every Gouraud "
           "triangle's terms (the old cost), and the undrawn ones' are not 0"),
    Mutant("I7k-live-writable", GOURAUD,
           "    live.flags.writeable = False  # one compiled version for both\n",
           "",
           (GOURAUD_CORNERS, WARMUP),
           "live is passed read-only so that the kernel has one compiled version: writable, "
           "a caller's read-only live (or the build's shipped signature) makes a second "
           "version of _corner_terms_part, compiled or loaded apart"),
    Mutant("I7k-seen-before-skip", GOURAUD,
           _SKIP + _SHARE,
           "        if shading[k] != Shading.GOURAUD:\n            continue\n" + _SHARE
           + "            if not live[t]:\n                continue\n",
           (GOURAUD_CORNERS, SHADING, LIGHT_REF, EXACT),
           "a triangle not live is skipped before its corners enter `seen`: skipped after, "
           "an undrawn (culled) triangle registers its vertices with terms of 0, a later "
           "drawn corner of the same vertex and normal copies those zeros (dark corners "
           "along a silhouette with highlights or a point light), and an undrawn corner "
           "copies a drawn one's terms"),
    # ............................................................ render.py: bundles
    Mutant("I7k-render-no-live", RENDER_PY,
           "                                    live=drawn_triangles(setup, len(prep.world)),\n",
           "",
           (GOURAUD_CORNERS, SHADING),
           "bundles makes corner terms only for the triangles the setup has rows of: "
           "without live every Gouraud triangle's are made (the same pictures, twice the "
           "corner stage's time), and the bundles' corner_light of undrawn triangles is "
           "not 0"),
]
