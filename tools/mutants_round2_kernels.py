"""The independent mutants of round 2's kernels work (rasterlab.trace and ``rasterlab
trace``, the course kernels' shared helpers, the fragment bundles' has_* checks, the
written-out light sum, the varyings' planes, the shipped kernels and their source stamp):
written from docs/contract.md §4, §7, §13, §14, docs/course.md ("The numbers behind a
pixel"), docs/startup.md, docs/conventions.md and the code, without reading the tests.
Names start with "I2k-"; each ``tests`` names the test files a maintainer would expect to
kill it (files only: the tests were not opened)."""

from __future__ import annotations

from mutant_kinds import (
    COURSE_REF,
    EXACT,
    EXPLAIN,
    KERNEL_CACHE,
    LIGHTS,
    MAPS,
    ROW_LIGHTS,
    SHADING,
    SHADOWS,
    Mutant,
)

TRACE = "tests/unit/test_trace.py"
STARTUP = "tests/unit/test_startup.py"
NUMBA_CACHE = "tests/unit/test_numba_cache.py"
CLI = "tests/unit/test_cli.py"

MUTANTS_ROUND2_KERNELS: list[Mutant] = [
    # ............................................................ grading/trace.py: the pixel
    Mutant("I2k-trace-v-not-flipped", "rasterlab/grading/trace.py",
           "u, v = x, prep.height - 1 - y  # the labs'",
           "u, v = x, y  # the labs'",
           (TRACE,),
           "the lab pixel is (u, v) = (x, H-1-y) (§14, course.md): v not flipped traces the "
           "mirrored row (and its color is not the render's pixel at (x, y))"),
    Mutant("I2k-trace-check-pixel-off-by-one", "rasterlab/grading/trace.py",
           "if not (0 <= x < width and 0 <= y < height):",
           "if not (0 <= x <= width and 0 <= y <= height):",
           (TRACE,),
           "a pixel x = W or y = H is bad input (RasterlabError, CLI exit 2); accepted, it "
           "ends in an IndexError traceback"),
    Mutant("I2k-trace-zbuffer-tie-last-face", "rasterlab/grading/trace.py",
           "            if z < zbuf:\n                zbuf, win, win_l = z, f, lam",
           "            if z <= zbuf:\n                zbuf, win, win_l = z, f, lam",
           (TRACE,),
           "the z-buffer keeps the first face on a tie (z < zbuf, §7): the trace's own z test "
           "keeps the last one, and raises TraceMismatch on two coplanar faces"),
    Mutant("I2k-trace-inside-ignores-l2", "rasterlab/grading/trace.py",
           "inside = lam[0] >= 0.0 and lam[1] >= 0.0 and lam[2] >= 0.0",
           "inside = lam[0] >= 0.0 and lam[1] >= 0.0",
           (TRACE,),
           "edges inclusive l_i >= 0 for all three: faces whose box holds the pixel but not "
           "the face are counted as covering it (wrong rivals, wrong winner)"),
    Mutant("I2k-trace-rival-near-culled-swapped", "rasterlab/grading/trace.py",
           '"behind near" if near[f] else "culled"',
           '"culled" if near[f] else "behind near"',
           (TRACE,),
           "a back face covering the pixel is listed as 'behind near' and a face past the "
           "near plane as 'culled' (course.md: the rivals' reasons)"),
    Mutant("I2k-trace-corner-vertex-not-object-local", "rasterlab/grading/trace.py",
           "corners.append(Corner(p - int(first_v[o]), ",
           "corners.append(Corner(p, ",
           (TRACE,),
           "a corner's vertex is the 0-based index of its v line in the object's OBJ: for a "
           "second object the index into the concatenated vertices is printed"),
    Mutant("I2k-trace-texel-file-row-off-by-one", "rasterlab/grading/trace.py",
           "th - 1 - int(row),",
           "th - int(row),",
           (TRACE,),
           "the texel's row in the image file, from the top, is h - 1 - row: one row off"),
    Mutant("I2k-trace-render-check-dropped", "rasterlab/grading/trace.py",
           "    if rgb != base[\"color\"]:\n        raise TraceMismatch(f\"trace: {where} the "
           "traced color",
           "    if False:\n        raise TraceMismatch(f\"trace: {where} the traced color",
           (TRACE,),
           "the traced color is CHECKED against the render's pixel, a difference raises "
           "TraceMismatch (§14): dropped, a trace of a scene the render draws otherwise "
           "answers quietly"),
    Mutant("I2k-trace-differs-most-x-y-swapped", "rasterlab/grading/trace.py",
           "y, x = divmod(k, a.shape[1])",
           "x, y = divmod(k, a.shape[1])",
           (TRACE, EXPLAIN),
           "differs_most returns (x, y) column from the left, row from the top: swapped, "
           "explain traces the transposed pixel"),
    # ............................................................ trace_text.py, commands/trace.py
    Mutant("I2k-trace-text-f-line-zero-based", "rasterlab/grading/trace_text.py",
           "f line #{t.f_index + 1}",
           "f line #{t.f_index}",
           (TRACE,),
           "the f line is printed as its 1-based number among the file's faces (course.md): "
           "one less"),
    Mutant("I2k-trace-cli-pixel-y-x", "rasterlab/commands/trace.py",
           "return int(m.group(1)), int(m.group(2))",
           "return int(m.group(2)), int(m.group(1))",
           (TRACE, CLI),
           "--pixel X,Y is column X, row Y: read as Y,X the CLI traces another pixel than "
           "rasterlab.trace(scene, X, Y)"),
    Mutant("I2k-trace-cli-json-inverted", "rasterlab/commands/trace.py",
           "json.dumps(t.to_dict()) if args.json else t.format()",
           "json.dumps(t.to_dict()) if not args.json else t.format()",
           (TRACE, CLI),
           "--json prints one JSON object, without it the text lines: swapped"),
    # ............................................................ course.py: the labs' helpers
    Mutant("I2k-course-barycentric-l1-wrong-y", "cpu_raster/course.py",
           "l1 = ((x0 - x2) * (y - y2) - (x - x2) * (y0 - y2)) / den",
           "l1 = ((x0 - x2) * (y - y2) - (x - x2) * (y1 - y2)) / den",
           (COURSE_REF, TRACE),
           "the labs' l1 = ((x0-x2)(y-y2) - (x-x2)(y0-y2)) / den with y1 for y0: filled "
           "pixels, z and every interpolated attribute differ from the labs' picture"),
    Mutant("I2k-course-blend-weights-1-2-swapped", "cpu_raster/course.py",
           "return l0 * a0 + l1 * a1 + l2 * a2",
           "return l0 * a0 + l1 * a2 + l2 * a1",
           (COURSE_REF, TRACE),
           "l0 a0 + l1 a1 + l2 a2: corners 1 and 2 swapped in z, Gouraud's cos, Phong's "
           "normal and the uv"),
    Mutant("I2k-course-bundles-normalized-inverted", "cpu_raster/course.py",
           "not mistakes & UNNORMALIZED, corner_cos, face_cos)",
           "bool(mistakes & UNNORMALIZED), corner_cos, face_cos)",
           (COURSE_REF, TRACE),
           "cos(n, l) = n.l / (|n||l|): without a mistake the flat and Gouraud cosines are "
           "not normalized (the unnormalized-normals mistake is the right answer)"),
    Mutant("I2k-course-shade-at-l0-l1-swapped", "cpu_raster/course.py",
           "np.full((1, 1), f, np.int64), np.full((1, 1), l0), np.full((1, 1), l1),",
           "np.full((1, 1), f, np.int64), np.full((1, 1), l1), np.full((1, 1), l0),",
           (TRACE,),
           "shade_at is the shading kernel on one pixel at (l0, l1): swapped, the trace's "
           "check against the kernel fails (TraceMismatch) on Gouraud/Phong/texture"),
    # ............................................................ bundles.py: the has_* checks
    Mutant("I2k-bundles-has-texture-reads-offset", "cpu_raster/bundles.py",
           "return obj.tex[1] > 0",
           "return obj.tex[0] > 0",
           (MAPS, SHADING),
           "a texture is (offset, w, h), w = 0 none: the first textured object (offset 0) "
           "is drawn untextured"),
    Mutant("I2k-bundles-has-normal-map-always", "cpu_raster/bundles.py",
           "return obj.nm[1] > 0",
           "return obj.nm[1] >= 0",
           (MAPS, SHADING),
           "an object without a normal map reads the placeholder normal-map texels: its "
           "normals are perturbed"),
    Mutant("I2k-bundles-has-specular-map-reads-texture", "cpu_raster/bundles.py",
           "return obj.spec[1] > 0",
           "return obj.tex[1] > 0",
           ("tests/unit/test_light_reference.py", MAPS, SHADING),
           "has_specular_map copied from has_texture: a textured object without a map_Ks "
           "reads the specular texels; one with a map_Ks but no texture ignores it"),
    # ............................................................ lights.py: the light sum
    Mutant("I2k-lights-second-light-skipped", "cpu_raster/row_lights.py",
           "    for k in range(1, n_lights):\n",
           "    for k in range(1, n_lights - 1):\n",
           (LIGHTS, SHADING),
           "every light is summed (§8): with exactly two lights the second is dropped "
           "(retargeted at issue 26: the run loop's diffuse_sum)"),
    Mutant("I2k-lights-light1-takes-shadow0", "cpu_raster/row_lights.py",
           "        i = diffuse_term(lk, n, unit, p, vis[k])[2]\n",
           "        i = diffuse_term(lk, n, unit, p, vis[0 if k == 1 else k])[2]\n",
           ("tests/unit/test_light_reference.py", LIGHTS, SHADOWS, ROW_LIGHTS),
           "light 1 is darkened by light 0's shadow map (retargeted at issue 26: the run "
           "loop's diffuse_sum)"),
    Mutant("I2k-lights-diffuse-green-blue-swapped", "cpu_raster/row_lights.py",
           "0.0 + first[L_R] * i, 0.0 + first[L_G] * i, 0.0 + first[L_B] * i",
           "0.0 + first[L_R] * i, 0.0 + first[L_B] * i, 0.0 + first[L_G] * i",
           (LIGHTS, SHADING, ROW_LIGHTS),
           "the light's radiance columns G and B swapped in the diffuse sum: a colored light "
           "tints wrong"),
    Mutant("I2k-lights-attenuation-l-q-swapped", "cpu_raster/lights.py",
           "attenuation((lk[L_ATT_C], lk[L_ATT_L], lk[L_ATT_Q])",
           "attenuation((lk[L_ATT_C], lk[L_ATT_Q], lk[L_ATT_L])",
           (LIGHTS, SHADING),
           "1 / (c + l d + q d^2): the linear and quadratic columns of the light row swapped"),
    # ............................................................ interpolate.py: the planes
    Mutant("I2k-interp-flip-q-not-swapped", "cpu_raster/interpolate.py",
           "        q1, q2 = q2, q1\n",
           "        q1, q2 = q1, q2\n",
           (SHADING, EXACT),
           "setup swapped corners 1 and 2 of a clockwise triangle: the weights' offsets are "
           "not swapped back, so attributes of corners 1 and 2 are mixed up"),
    Mutant("I2k-interp-pixel-corner-not-center", "cpu_raster/interpolate.py",
           "half = SUBPIXEL // 2",
           "half = 0",
           (SHADING, EXACT),
           "attributes sampled at the pixel's corner, not its center (x + 0.5, §4): half a "
           "pixel off, unlike the GPU's"),
    # ............................................................ sources.py: the stamp
    Mutant("I2k-stamp-skips-subpackages", "rasterlab/sources.py",
           'for path in sorted((top / package).rglob("*.py")):',
           'for path in sorted((top / package).glob("*.py")):',
           (STARTUP, KERNEL_CACHE, NUMBA_CACHE),
           "the stamp covers every .py of the packages, sub-packages included: an edit of "
           "rasterlab/course/*.py (constants the kernels read) keeps stale shipped kernels"),
    # ............................................................ kernel_cache.py
    Mutant("I2k-cache-off-env-backwards", "rasterlab/kernel_cache.py",
           "    if _set(OFF_ENV):\n        return\n",
           "    if not _set(OFF_ENV):\n        return\n",
           (KERNEL_CACHE, STARTUP),
           "RASTERLAB_NO_SHIPPED_KERNELS=1 ignores the shipped folder: read backwards, set it "
           "uses them and unset never does"),
    Mutant("I2k-cache-shipped-ignores-stamp", "rasterlab/kernel_cache.py",
           "source_stamp=installed_stamp())",
           'source_stamp="rasterlab-shipped-kernels")',
           (KERNEL_CACHE, STARTUP),
           "the shipped entries carry the source stamp: a constant stamp loads kernels "
           "compiled from other sources (an edited checkout)"),
    Mutant("I2k-cache-generic-fallback-inverted", "rasterlab/kernel_cache.py",
           "key[1][1] != GENERIC_CPU:",
           "key[1][1] == GENERIC_CPU:",
           (KERNEL_CACHE, STARTUP),
           "the shipped generic kernel is the last fallback on any CPU: never loaded on a "
           "host CPU, so a wheel on another machine compiles (half a minute)"),
    # ............................................................ warmup.py
    Mutant("I2k-warmup-fresh-ignores-stamp-text", "cpu_raster/warmup.py",
           "return stamp.read_text().strip() == _stamp_text()",
           "return bool(stamp.read_text().strip())",
           (STARTUP, KERNEL_CACHE),
           "shipped_kernels_fresh compares the STAMP with these sources and this numba: any "
           "STAMP counts as fresh, so an old build's folders are not cleared"),
]
