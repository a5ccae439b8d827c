"""The independent mutants of round 3's kernels work (the speed work of branch t26speed on
1704445, checked against 2978686): the depth-only rasterization of the shadow maps written
bottom-up straight into the map (``rasterize_depth`` and ``_raster_band``'s ``bottom_up``
and depth-only mode in cpu_raster/raster.py, its use in cpu_raster/shadow.py), the run's
face normal and face center fetched only where read (flat; the shadows' bias, still made
per pixel from ``pl.face_normal``), and Gouraud's vector to the eye only with highlights
(cpu_raster/gouraud.py). The per-run shadow biases of dcfa457 / a7fcb36
(``shadow_biases``, ``sbias``) were reverted at 91238ad, so they have no mutants here.
Written from ``git diff 1704445 t26speed -- cpu_raster``, docs/contract.md §4 and §8
(coverage, depth LESS, the shadow maps' rows from the bottom, the slope-scaled bias from
the receiving face's normal in every shading mode), docs/conventions.md,
docs/performance.md, shaders/mesh.frag, shaders/lighting.glsl, shaders/shadow.vert /
shadow.frag (the GLSL twins) and the modules' docstrings, without reading the tests. Names
start with "I3k-"; each ``tests`` names the test files a maintainer would expect to kill it
(files only: the tests were not opened).

Left out as equivalent or unsound: the depth test's tie rule in the depth-only pass
(``<`` vs ``<=``: a tie writes the same value, no winner is kept); ``ids[jp, i]`` for
``ids[j, i]`` (j == jp whenever ids are kept); ``width, height`` swapped in
``rasterize_depth`` (shadow maps are square); the power-of-two rounding of the bands
dropped there (equivalent wherever the thread count is a power of two); the face normal
fetched for Phong too (Phong never reads it but for the bias); a flip missing in only one
of the clear loop and the drawing loop (a race between bands: flaky); a flip off by one
(``height - jp``: an out-of-bounds write, no bounds checks); the map made with np.ones
or float64 (the same numbers)."""

from __future__ import annotations

from mutant_kinds import (
    COVERAGE,
    EXACT,
    LIGHT_REF,
    LIGHT_REF_GPU,
    LIGHTS,
    SHADING,
    SHADOWS,
    SHADOWS_GPU,
    TWINS,
    TWINS_LIGHTS,
    Mutant,
)

PARALLEL = "tests/unit/test_parallel.py"

MUTANTS_ROUND3_KERNELS: list[Mutant] = [
    # ............................................................ raster.py: depth only, bottom-up
    Mutant("I3k-raster-depth-map-top-down", "cpu_raster/raster.py",
           "_run_bands(setup, None, out, np.empty((0, 0), np.int32), True, workers)",
           "_run_bands(setup, None, out, np.empty((0, 0), np.int32), False, workers)",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS),
           "a shadow map's rows run from the BOTTOM (§8: map[floor y][floor x], rows from the "
           "map's bottom; rasterize_depth = rasterize(...)[1][::-1]): written top-down, every "
           "lookup reads the mirrored row, shadows land in the wrong places"),
    Mutant("I3k-raster-main-bottom-up", "cpu_raster/raster.py",
           "_run_bands(setup, nbands, depth, ids, False, workers)",
           "_run_bands(setup, nbands, depth, ids, True, workers)",
           (COVERAGE, EXACT, SHADING, TWINS),
           "the picture's rows run from the top (§4: pixel (i, j), row j from the top): the "
           "rendering pass given the shadow map's bottom-up flag draws every frame upside "
           "down (ids and depth both mirrored)"),
    Mutant("I3k-raster-depth-only-not-cleared", "cpu_raster/raster.py",
           "            depth[j, :] = 1.0\n            if keep_ids:\n"
           "                ids[j, :] = -1\n",
           "            if keep_ids:\n                depth[j, :] = 1.0\n"
           "                ids[j, :] = -1\n",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS),
           "a map is 1.0 where nothing is drawn (§8) and the depth test needs the clear: the "
           "depth-only pass (no ids) skips the clear of its np.empty map, so texels hold "
           "whatever memory held (zeros: nothing passes LESS and every receiver is shadowed)"),
    Mutant("I3k-raster-ids-clear-inverted", "cpu_raster/raster.py",
           "            if keep_ids:\n                ids[j, :] = -1\n",
           "            if not keep_ids:\n                ids[j, :] = -1\n",
           (COVERAGE, EXACT, SHADING),
           "the visibility buffer is -1 where nothing was drawn (the background): with the "
           "keep_ids test inverted the rendering pass's ids are never cleared (np.empty), so "
           "background pixels name a stale or garbage winner"),
    Mutant("I3k-raster-depth-edges-at-stored-row", "cpu_raster/raster.py",
           "                        py = np.int64(jp) * SUBPIXEL + half\n"
           "                        j = height - 1 - jp if bottom_up else jp"
           "  # the row of depth and ids\n",
           "                        j = height - 1 - jp if bottom_up else jp"
           "  # the row of depth and ids\n"
           "                        py = np.int64(j) * SUBPIXEL + half\n",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS),
           "the edge functions and depth are evaluated at the picture row's center (jp + 1/2, "
           "§4) and only the STORE is flipped: evaluated at the stored row, the map holds "
           "each triangle's coverage of the mirrored row clipped to its own rows (mostly empty)"),
    Mutant("I3k-raster-tile-last-row-skipped", "cpu_raster/raster.py",
           "for jp in range(jr0, jr1 + 1):  # the picture's rows, top-down",
           "for jp in range(jr0, jr1):  # the picture's rows, top-down",
           (COVERAGE, EXACT, SHADOWS, PARALLEL),
           "a pixel is covered when its center is inside (§4): the last row of a triangle "
           "inside each band tile (and its bottom row) is never drawn, in the picture and in "
           "the shadow maps"),
    Mutant("I3k-raster-clear-last-row-skipped", "cpu_raster/raster.py",
           "for jp in range(tile * BAND_ROWS, min(tile * BAND_ROWS + BAND_ROWS, height)):",
           "for jp in range(tile * BAND_ROWS, min(tile * BAND_ROWS + BAND_ROWS, height - 1)):",
           (COVERAGE, EXACT, SHADOWS, SHADOWS_GPU),
           "every pixel and texel starts cleared (depth 1.0, ids -1; a map is 1.0 where "
           "nothing is drawn, §8): the picture's last row is never cleared, which is the "
           "BOTTOM row (row 0) of a shadow map written bottom-up: np.empty's leftovers there"),
    # ............................................................ shadow.py
    Mutant("I3k-shadow-maps-reversed", "cpu_raster/shadow.py",
           "rasterize_depth(setup, out[k], workers=workers)",
           "rasterize_depth(setup, out[n - 1 - k], workers=workers)",
           (SHADOWS, LIGHTS, SHADOWS_GPU, TWINS_LIGHTS),
           "map k is drawn with light k's matrix (shadow_view_proj[k]) into out[k]: with two "
           "or more shadowing lights each map holds another light's view, so the lookups of "
           "§8 compare depths of another projection"),
    Mutant("I3k-shadow-map-drawn-into-copy", "cpu_raster/shadow.py",
           "rasterize_depth(setup, out[k], workers=workers)",
           "rasterize_depth(setup, out[k].copy(), workers=workers)",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS),
           "the map is drawn IN PLACE into out[k] (rasterize_depth returns nothing): drawn "
           "into a copy, the returned maps are the np.empty buffer's leftovers, not 1.0 where "
           "nothing is drawn nor the casters' depths (§8)"),
    # ............................................................ fragment.py: the run's face
    Mutant("I3k-frag-face-normal-flat-only", "cpu_raster/fragment.py",
           "face_n = row3(face_normals, o) if mode == Shading.FLAT or n_shadows > 0 else BLACK",
           "face_n = row3(face_normals, o) if mode == Shading.FLAT else BLACK",
           (SHADOWS, LIGHT_REF, SHADOWS_GPU, TWINS_LIGHTS, LIGHT_REF_GPU),
           "the bias is slope-scaled from the receiving triangle's face normal in EVERY shading "
           "mode (§8, mesh.frag's v_face_normal): Phong and Gouraud receivers get a zero normal, "
           "cos = 0, the maximum bias 11 t_d (only texels within 11 t_d of the receiver "
           "change: contact shadows, grazing faces), unlike the GPU's"),
    Mutant("I3k-frag-face-normal-gouraud-shadows", "cpu_raster/fragment.py",
           "face_n = row3(face_normals, o) if mode == Shading.FLAT or n_shadows > 0 else BLACK",
           "face_n = row3(face_normals, o) if mode == Shading.FLAT or (n_shadows > 0 and "
           "mode == Shading.PHONG) else BLACK",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS),
           "Gouraud receivers need the face normal too (the shadow bias, §8 'in every shading "
           "mode'; Gouraud's own lighting never reads it): only Gouraud's shadowed pixels "
           "get the zero-normal (maximum) bias"),
    Mutant("I3k-frag-face-normal-flat-unshadowed-missing", "cpu_raster/fragment.py",
           "face_n = row3(face_normals, o) if mode == Shading.FLAT or n_shadows > 0 else BLACK",
           "face_n = row3(face_normals, o) if n_shadows > 0 else BLACK",
           (SHADING, EXACT, TWINS),
           "flat: n is the triangle's normal (§4): without shadows a flat object is lit with "
           "a zero normal (diffuse 0: ambient only)"),
    Mutant("I3k-frag-face-center-point-lights-only", "cpu_raster/fragment.py",
           "face_c = face_center(world, o) if mode == Shading.FLAT else BLACK",
           "face_c = face_center(world, o) if mode == Shading.FLAT and any_point else BLACK",
           (LIGHTS, LIGHT_REF, SHADING, TWINS_LIGHTS, LIGHT_REF_GPU),
           "a flat face is lit at its center (mesh.frag's v_face_center), which the highlights' "
           "eye vector e = normalize(eye - p) reads as well as point lights: with directional "
           "lights only, flat highlights are computed from the world origin"),
    Mutant("I3k-frag-face-center-flat-unshadowed-only", "cpu_raster/fragment.py",
           "face_c = face_center(world, o) if mode == Shading.FLAT else BLACK",
           "face_c = face_center(world, o) if mode == Shading.FLAT and n_shadows == 0 "
           "else BLACK",
           (SHADOWS, LIGHTS, SHADOWS_GPU, TWINS_LIGHTS),
           "a flat face is lit at its center with or without shadows (mesh.frag's "
           "light_sum(v_face_normal, true, v_face_center, vis, ...)); with shadows the flat "
           "run's shortcut is off and light_sum runs per pixel: lit at the world origin, "
           "flat + shadows gets its highlights and point lights from the wrong point"),
    # ............................................................ gouraud.py: the eye vector
    Mutant("I3k-gouraud-eye-guard-inverted", "cpu_raster/gouraud.py",
           "if highlights:  # the vector to the eye",
           "if not highlights:  # the vector to the eye",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS),
           "spec_k at the corners uses the unit vector to the eye (§8): with highlights e is "
           "zero (Blinn's h = normalize(-l), Phong's r·e = 0), so Gouraud highlights are wrong "
           "or gone"),
    Mutant("I3k-gouraud-eye-not-normalized", "cpu_raster/gouraud.py",
           "                e = normalize3((eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]))",
           "                e = (eye[0] - p[0], eye[1] - p[1], eye[2] - p[2])",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS),
           "e is the UNIT vector to the eye (§8): unnormalized, Blinn's h = normalize(e - l) "
           "leans to the eye and Phong's r·e scales with the distance, at every corner"),
    Mutant("I3k-gouraud-eye-of-first-corner", "cpu_raster/gouraud.py",
           "                e = normalize3((eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]))",
           "                e = normalize3((eye[0] - world[t, 0, 0], eye[1] - world[t, 0, 1],\n"
           "                                eye[2] - world[t, 0, 2]))",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, EXACT),
           "spec_k is computed at EACH corner with that corner's vector to the eye (§8, "
           "mesh.vert): hoisted to the triangle's first corner, corners 1 and 2 use corner "
           "0's e and the interpolated highlights shift"),
]
