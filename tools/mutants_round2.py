"""The independent mutants of round 2 (rasterlab.explain / rasterlab.grade from Python, the
verdict card, grade's rows in a notebook, Frame's reprs, Mesh.from_trimesh(smooth=), the
lazy rasterlab.explain, the subcommand protocol, and the helpers they share): written from
docs/contract.md §5, §9-11, §14, docs/library.md, docs/explain.md and the code, without
reading the tests. Names start with "I2-"; each ``tests`` names the test files a
maintainer would expect to kill it (files only: the tests were not opened)."""

from __future__ import annotations

from mutant_kinds import API_CHECKS, CACHE, EXPLAIN, GRADE, VIEWS, Mutant

PYTHON_API = "tests/unit/test_python_api.py"
NOTEBOOK = "tests/unit/test_notebook.py"
ARRAYS = "tests/unit/test_arrays.py"
CLI = "tests/unit/test_cli.py"
STARTUP = "tests/unit/test_startup.py"
DETAILS = "tests/unit/test_api_details.py"  # written after the first measure, for the survivors

MUTANTS_ROUND2: list[Mutant] = [
    # ............................................................ grading/api.py: the input
    Mutant("I2-api-scene-suffix-unchecked", "rasterlab/grading/api.py",
           'if not str(scene).lower().endswith(".toml"):\n        raise RasterlabError(f"{who} '
           'needs a scene file (.toml)", file=scene)',
           'if False:\n        raise RasterlabError(f"{who} needs a scene file (.toml)", '
           'file=scene)',
           (PYTHON_API,),
           "rasterlab.explain(student, 'model.obj') reads a bare OBJ as a scene (opengl, no "
           "catalogue) instead of raising RasterlabError as the CLI's .toml check does (§14)"),
    Mutant("I2-api-array-dtype-unchecked", "rasterlab/grading/api.py",
           "if student.dtype != np.uint8 or student.ndim != 3 or student.shape[2] != 3:",
           "if student.ndim != 3 or student.shape[2] != 3:",
           (PYTHON_API,),
           "a float (H, W, 3) array (0..1, or 0..255 floats) is silently cast to uint8 and "
           "judged, instead of a RasterlabError saying an (H, W, 3) uint8 array is expected"),
    Mutant("I2-api-pil-jpeg-judged-lossless", "rasterlab/grading/api.py",
           'return student_from_array(pixels, "<PIL image>", lossy_of(student, source))',
           'return student_from_array(pixels, "<PIL image>", None)',
           (PYTHON_API,),
           "a JPEG opened with PIL is judged by the lossless rules (library.md: 'a JPEG one "
           "is judged as the lossy file it is'): a correct JPEG comes out unknown"),
    Mutant("I2-api-variants-path-ignored", "rasterlab/grading/api.py",
           "    if variants is not None:\n        return load_variants(variants, scene)\n",
           "",
           (DETAILS, PYTHON_API,),
           "variants='VARIANTS.npz' is ignored and the catalogue re-rendered: a stale file "
           "(made for another scene) is not the one-line RasterlabError --variants gives"),
    Mutant("I2-api-jobs-zero-accepted", "rasterlab/grading/api.py",
           "if not isinstance(jobs, int) or jobs < 1:",
           "if not isinstance(jobs, int) or jobs < 0:",
           (PYTHON_API,),
           "rasterlab.grade(..., jobs=0) is not refused with RasterlabError (--jobs takes "
           "an integer >= 1): it fails inside the process pool or grades on no process"),
    Mutant("I2-api-code-scene-many-jobs", "rasterlab/grading/api.py",
           "    if sc.source is None:\n        jobs = 1  # the workers read the scene from its "
           "file\n",
           "",
           (DETAILS, PYTHON_API,),
           "a Scene made in code graded with jobs=2: the workers read the scene from a file "
           "it does not have (grade's docstring: such a scene is graded on one process)"),
    Mutant("I2-api-gallery-not-written", "rasterlab/grading/api.py",
           'write_gallery(target, rows, str(sc.source or "the scene"))',
           "None",
           (GRADE, PYTHON_API),
           "rasterlab.grade(..., out=DIR) writes each submission's page but no DIR/index.html "
           "(library.md: 'out also writes the gallery there')"),
    Mutant("I2-api-graderows-repr-counts", "rasterlab/grading/api.py",
           "counts[r.verdict] = counts.get(r.verdict, 0) + 1",
           "counts[r.verdict] = 1",
           (DETAILS, NOTEBOOK, PYTHON_API),
           "GradeRows' one-line repr says '1 correct' for a class with several correct rows"),
    # ............................................................ rasterlab/__init__.py
    Mutant("I2-init-tools-eager", "rasterlab/__init__.py",
           '_TOOLS = ("explain", "grade", "trace")  # rasterlab.grading.api\'s, loaded on '
           'first use',
           '_TOOLS = ("explain", "grade", "trace")\n'
           'from rasterlab.grading import api as _api  # noqa',
           (PYTHON_API, STARTUP),
           "import rasterlab imports the grader (and with it the renderers and numba): "
           "§14 'import rasterlab still loads no numba'"),
    # ............................................................ the verdict card
    Mutant("I2-card-student-not-cropped", "rasterlab/grading/explain.py",
           "pictures = [(self.student[box], \"the student's picture\"),",
           "pictures = [(self.student, \"the student's picture\"),",
           (NOTEBOOK, PYTHON_API, EXPLAIN),
           "the card's student picture is the whole image, not cut to the drawn region "
           "(§14: 'cropped to the drawn region'), and no longer the size of the other two"),
    Mutant("I2-card-heat-is-best-picture", "rasterlab/grading/explain.py",
           '(heat[box], "their differences (heat map)")',
           '(self.best_picture[box], "their differences (heat map)")',
           (DETAILS, NOTEBOOK, PYTHON_API, EXPLAIN),
           "the data URI under 'their differences (heat map)' is the best variant's picture, "
           "not the heat map of the student's picture against the correct render"),
    Mutant("I2-card-crop-student-only", "rasterlab/grading/explain.py",
           "box = crop_box([drawn_mask(self.student, self.correct, self.background)],",
           "box = crop_box([drawn_mask(self.student, self.student, self.background)],",
           (DETAILS, NOTEBOOK, PYTHON_API, EXPLAIN),
           "the card is cut to the student's drawn pixels only, not either picture's: a "
           "picture that draws too little (a shifted or half-missing model) hides the part of "
           "the correct render it misses"),
    Mutant("I2-card-unknown-hint-dropped", "rasterlab/grading/explain.py",
           'notes = [self.feedback()] if self.verdict != "mistake" else []',
           "notes = []",
           (NOTEBOOK, PYTHON_API),
           "an unknown verdict's card shows no hint and no region where the file differs "
           "(nor the 'hand in a PNG' of a too lossy file): the card says nothing to mend"),
    Mutant("I2-card-mend-table-inverted", "rasterlab/grading/card.py",
           "<tbody>{rows}</tbody></table>\"\n             if mend else \"\")",
           "<tbody>{rows}</tbody></table>\"\n             if not mend else \"\")",
           (NOTEBOOK, PYTHON_API),
           "a mistake's card has no table of the line that mends it (§14: 'what to mend'); "
           "a correct one gets an empty table"),
    Mutant("I2-card-fix-unescaped", "rasterlab/grading/card.py",
           "<td><code>{e(d['fix'])}</code></td>",
           "<td><code>{d['fix']}</code></td>",
           (DETAILS, NOTEBOOK, PYTHON_API),
           "the mend line is put into the HTML raw: 'if cos(n, l) < 0: draw the face' "
           "opens a tag and the card's fix for cull-inverted / no-zbuffer is mangled"),
    Mutant("I2-card-repr-names-closest", "rasterlab/grading/explain.py",
           'names = f" {names_text(self.named)}" if self.named else ""',
           'names = f" {names_text(self.best.mistakes)}" if self.best.mistakes else ""',
           (DETAILS, NOTEBOOK, PYTHON_API, EXPLAIN),
           "an unknown explanation's repr names the closest variant's mistakes as though "
           "they were the verdict: Explanation(unknown no-final-flip (no-match), ...)"),
    # ............................................................ grading/pages.py
    Mutant("I2-pages-groups-alphabetical", "rasterlab/grading/pages.py",
           "    for verdict in VERDICTS:\n        group = [r for r in rows if r.verdict == "
           "verdict]",
           "    for verdict in sorted(VERDICTS):\n        group = [r for r in rows if "
           "r.verdict == verdict]",
           (NOTEBOOK, GRADE, PYTHON_API),
           "the gallery's tables come correct, error, mistake, unknown instead of correct, "
           "mistake, unknown, error (pages.py: 'one per verdict (correct, mistake, unknown, "
           "error)')"),
    Mutant("I2-pages-thumb-not-cropped", "rasterlab/grading/pages.py",
           "im = Image.fromarray(np.ascontiguousarray(image[box]))",
           "im = Image.fromarray(np.ascontiguousarray(image))",
           (GRADE,),
           "the gallery's thumbnails are the whole image, not the drawn region (§10: "
           "'thumbnails and heat maps show the drawn region')"),
    # ............................................................ rasterlab/frame.py
    Mutant("I2-frame-png-flipped", "rasterlab/frame.py",
           'Image.fromarray(np.ascontiguousarray(self.color), mode="RGB")',
           'Image.fromarray(np.ascontiguousarray(self.color[::-1]), mode="RGB")',
           (DETAILS, NOTEBOOK, PYTHON_API),
           "a Frame shows upside down in Jupyter (_repr_png_ is not frame.color, row 0 at "
           "the top)"),
    Mutant("I2-frame-repr-size-swapped", "rasterlab/frame.py",
           'return f"Frame({w}x{h}: color',
           'return f"Frame({h}x{w}: color',
           (NOTEBOOK, PYTHON_API),
           "a 640x480 Frame's repr says 480x640 (height first, not the WxH of every other "
           "line of rasterlab)"),
    # ............................................................ rasterlab/arrays.py
    Mutant("I2-trimesh-smooth-own-average", "rasterlab/arrays.py",
           "return mesh_fields(tm.vertices, tm.faces, uvs=uv, normals=_unit_rows(",
           "return mesh_fields(tm.vertices, tm.faces, uvs=uv, normals=None and _unit_rows(",
           (ARRAYS, VIEWS, PYTHON_API),
           "smooth=True ignores trimesh's vertex normals (the file's vn): rasterlab averages "
           "its own, as before this round (§14: 'trimesh's vertex normals (the file's where "
           "it has them)')"),
    Mutant("I2-trimesh-flat-vertex-index", "rasterlab/arrays.py",
           'fields["face_nrm"] = np.repeat(np.arange(m, dtype=np.int32)[:, None], 3, axis=1)',
           'fields["face_nrm"] = fields["face_pos"]',
           (ARRAYS, VIEWS, PYTHON_API),
           "smooth=False looks the face normals up with the vertex indices: the corners of "
           "face k take the normals of faces v0, v1, v2, not face k's own"),
    Mutant("I2-trimesh-zero-any-all", "rasterlab/arrays.py",
           "zero = ~np.any(out != 0.0, axis=1)\n    out[zero] = (0.0, 0.0, 1.0)",
           "zero = ~np.all(out != 0.0, axis=1)\n    out[zero] = (0.0, 0.0, 1.0)",
           (ARRAYS, VIEWS, PYTHON_API),
           "every normal with one zero component ((1, 0, 0): each side of a box) is replaced "
           "by +z, not only the zero vectors: a box's flat sides are all lit as its top"),
    # ............................................................ cli.py and commands/
    Mutant("I2-cli-traceback-without-debug", "rasterlab/cli.py",
           "        if debug and not isinstance(e, UsageError):\n            traceback.print_exc()",
           "        if not isinstance(e, UsageError):\n            traceback.print_exc()",
           (CLI,),
           "every RasterlabError (a bad scene file, a missing image) prints a traceback "
           "before the one line (§2: 'one line on stderr ... never a traceback')"),
    Mutant("I2-cli-gpu-exit-2", "rasterlab/cli.py",
           '"{PROG}: error: GPU backend unavailable: {e}")\n        return 3',
           '"{PROG}: error: GPU backend unavailable: {e}")\n        return 2',
           (CLI,),
           "the GPU backend unavailable is exit 2 (bad input), not 3 (§2)"),
    Mutant("I2-args-suffix-valueerror", "rasterlab/commands/args.py",
           'raise UsageError(f"{flag} {path}: the file name must end in {want}")',
           'raise ValueError(f"{flag} {path}: the file name must end in {want}")',
           (CLI, "tests/unit/test_cli_maps.py"),
           "'-o out.jpg' (or --depth x.txt) ends in a traceback, not the one-line exit 2"),
    Mutant("I2-cmd-explain-mistake-exit-0", "rasterlab/commands/explain.py",
           'return 0 if ex.verdict == "correct" else 1',
           'return 0 if ex.verdict != "unknown" else 1',
           (CLI, EXPLAIN, GRADE),
           "explain exits 0 for a mistake (§9: exit 0 only when the verdict is correct)"),
    # ............................................................ grading/variants.py
    Mutant("I2-variants-label-swapped", "rasterlab/grading/variants.py",
           'bar = ProgressBar(who if who == "variants" else f"{who}: variants",',
           'bar = ProgressBar(who if who != "variants" else f"{who}: variants",',
           (DETAILS, CLI, GRADE, EXPLAIN),
           "explain's and grade's progress bar on stderr says 'explain' / 'grade' and "
           "'rasterlab variants' says 'variants: variants'"),
    # ............................................................ scene/camera_checks.py
    Mutant("I2-camera-fov-180", "rasterlab/scene/camera_checks.py",
           "if not 0.0 < float(cam.fov) < 180.0:",
           "if not 0.0 < float(cam.fov) <= 180.0:",
           (DETAILS, API_CHECKS,),
           "a Camera(fov=180) made in code is accepted (the file's reader refuses it): "
           "tan(90 deg) makes a degenerate projection"),
    # ............................................................ cache.py _remember
    Mutant("I2-cache-reinsert-not-newest", "rasterlab/cache.py",
           "        table[key] = value\n        table.move_to_end(key)\n",
           "        table[key] = value\n",
           (DETAILS, CACHE,),
           "re-storing a changed file's entry keeps its old place: it is evicted as the "
           "oldest though just used (LRU broken)"),
]
