"""The independent mutants of round 4's kernels work (b96f7e9, checked against its parent
7933eb9): the fragment stage's light sums made a table of pixels at a time
(cpu_raster/row_lights.py: ``put_entry``, ``row_light_sums``, ``add_light``,
``row_colors``, ``lit_color``, and ``diffuse_sum`` for directional diffuse light in the run
loop), ``_shade_row``'s routing in cpu_raster/fragment.py (``long_sums``, the chunk flush
at ROW_CHUNK, ``first``, the source of a flat entry) and ``fragment`` returning (base, ks,
n, unit, p, sums), cpu_raster/lights.py's ``diffuse_term``, ``highlight_vectors`` and
``light_sum`` (the loop twin of mesh.frag's), and cpu_raster/shading.py's
``specular_power`` (c^Ns by squaring for a whole Ns up to SQUARED_POWERS, else libm's pow;
the bound was 4096 at b96f7e9). Written from ``git show b96f7e9 -- cpu_raster shaders
docs``, shared/SPEC.md §4 and §8 (the light sum c = clamp(b · ambient + sum_k s_k L_k (b
max(0, -n·l_k) + ks spec_k), 0, 1), Phong's renormalised normal, flat lit once at the
face), docs/conventions.md, shaders/mesh.frag, shaders/lighting.glsl (the GLSL twins) and
the modules' docstrings, without reading the tests. Names start with "I4k-"; each
``tests`` names the test files a maintainer would expect to kill it (files only: the
tests were not opened).

Left out as equivalent or unsound: the ``continue`` of the entries that are not their own
source dropped in ``row_light_sums`` or ``add_light`` (their sums are made but never read:
row_colors reads the source's); a flat entry always its own source (``nd``: every pixel
makes the face's sums again, the same numbers); ``long_sums = mode != Shading.GOURAUD``
(every flat and Phong pixel in the table) or ``long_sums = obj.highlights and ...`` (point
lights without highlights in the run loop): diffuse_sum and add_light make the same
diffuse terms in the same order and the specular sum is zero without highlights (the same
numbers, to the few ulps where fused multiply-adds fall differently: invisible in 8 bits
but at rounding ties); ``long_sums = needs_p`` for Gouraud too, or ``mode ==
Shading.GOURAUD or`` dropped from the colour-now test (the diffuse_sum test excludes
Gouraud by its mode, and long_sums is never set for Gouraud); the flush at ``ROW_CHUNK -
1`` or ``>= ROW_CHUNK`` (smaller tables, the same sums) and ``first = 0`` at the flush (nd
is 0 there: the next entry is entry 0 either way); the flush off by one upwards (``nd >
ROW_CHUNK``) or missing: an entry written past the 64-entry table (no bounds checks), heap
damage or a crash rather than a verdict on the tests; row_colors' ambient from the
source's object (``lane_i[s, I_OBJECT]``: a source is an entry of the same face, so of the
same object); E_HIGHLIGHTS always 1.0 (an object without highlights has ks = 0, so ks ·
specular is 0); E_UNIT always 0.0, ``unit = False`` at fragment's start, or
highlight_vectors normalising a unit normal again (a unit vector renormalised moves by an
ulp); put_entry's ``if n_shadows > 0`` dropped (vis is all 1.0 without maps, and add_light
reads E_VIS only with maps); specular_power's ``k & 1 == 1`` (Python's precedence: k & (1
== 1) is k & 1), its SQUARED_POWERS bound moved or dropped (squaring is within Ns/2 ulps of
pow for any Ns up to MAX_SHININESS, far below a byte's 1/255) and ``k < 0`` dropped (Ns is
0..MAX_SHININESS wherever it enters: scene, --specular, MTL); diffuse_term's upper clamp
at 1 dropped (-n·l of unit vectors is 1 at most, an ulp over at worst).

Appended, "I4k-gouraud-": c352500's sharing in Gouraud's vertex stage
(cpu_raster/gouraud.py ``_corner_terms_part``: with highlights or a point light a
vertex's corner terms are made once per part and copied to its later corners of the same
normal through ``seen``, vertex -> its last corner made; ``corner_terms``'s ``long_terms``
and ``n_vertices``; render.py passing ``corners=prep.corner_index``), written from ``git
show c352500 -- cpu_raster``, SPEC §4 and §8 (Gouraud lights at each corner from its own
normal and position, interpolates per pixel), docs/conventions.md, shaders/mesh.vert and
the docstrings, without reading the tests. Left out as equivalent or unsound: every
mutant that only copies LESS (a copied corner's terms are the same numbers its own
making gives: the same vertex, so the same world point and object, and the same normal):
the normal test made stricter or compared with a component or corner that seldom agrees,
``c >= 0`` as ``c > 0``, ``seen`` never updated or updated only when copying (nothing is
ever copied), ``shared = False``, ``long_terms`` False or ``= highlights`` (point lights
without highlights not shared) or True (short terms shared: the same numbers, only a
different speed), render.py passing ``corners=None``, ``n_vertices`` too large; every
mutant that only copies the same numbers again: ``seen`` updated on the copy too (a chain
of copies of one corner), only on a vertex's first sight (a crease's later corners
compare with the first normal and make their own), the ``continue`` after the copy
dropped (the corner makes its own terms over the copy), ``=`` as ``+=`` in the copy
(``out`` starts at zero); unsound: ``n_vertices`` one short (``seen`` written past its
end at the last vertex), ``c // 3`` and ``c % 3`` swapped or the corner encoded as ``3 *
t + v + 1`` (triangles past F read), the copy loop as ``range(n_lights + 3)`` (past a
corner's columns without highlights), ``shared`` always true (``corners`` (0, 3) read
at t), ``seen`` starting at 0 (corner (0, 0) read from parts other threads are still
writing: a race, not a verdict)."""

from __future__ import annotations

from mutant_kinds import (
    EXACT,
    LIGHT_REF,
    LIGHT_REF_GPU,
    LIGHTS,
    ROW_LIGHTS,
    SHADING,
    SHADOWS,
    SHADOWS_GPU,
    TWINS,
    TWINS_LIGHTS,
    Mutant,
)

GOURAUD_CORNERS = "tests/unit/test_gouraud_corners.py"

MUTANTS_ROUND4_KERNELS: list[Mutant] = [
    # ............................................................ row_lights.py: put_entry
    Mutant("I4k-rowl-entry-position-in-nn-columns", "cpu_raster/row_lights.py",
           "    lane[d, E_P], lane[d, E_P + 1], lane[d, E_P + 2] = p\n",
           "    lane[d, E_NN], lane[d, E_NN + 1], lane[d, E_NN + 2] = p\n",
           (LIGHTS, LIGHT_REF, SHADING, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "a table pixel is lit at its world point p (§8: point lights' l_k and a_k, the eye "
           "vector e = normalize(eye - p); flat: the face center): p written into the "
           "highlights' normal columns leaves E_P as the table's leftovers, so point lights "
           "and highlights of flat and Phong pixels come from a stale point"),
    Mutant("I4k-rowl-entry-unit-always", "cpu_raster/row_lights.py",
           "    lane[d, E_UNIT] = 1.0 if unit else 0.0",
           "    lane[d, E_UNIT] = 1.0",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "Phong: the interpolated normal is normalised, then lit (§4; mesh.frag's "
           "light_sum(v_normal, false, ...)): marked unit, a Phong pixel with highlights or "
           "a point light is lit with the shortened interpolated normal (diffuse darker "
           "between the corners, (n·h)^Ns off at once)"),
    Mutant("I4k-rowl-entry-highlights-unset", "cpu_raster/row_lights.py",
           "    lane[d, E_HIGHLIGHTS] = 1.0 if obj.highlights else 0.0",
           "    lane[d, E_HIGHLIGHTS] = 0.0",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "ks · spec_k is in every pixel's sum (§8): with the entry's highlights flag never "
           "set, flat and Phong objects with ks > 0 lose their highlights (Gouraud keeps "
           "its, made at the corners)"),
    Mutant("I4k-rowl-entry-vis-first-n-shadows", "cpu_raster/row_lights.py",
           "        for k in range(n_lights):\n            lane[d, E_VIS + k] = vis[k]\n",
           "        for k in range(n_shadows):\n            lane[d, E_VIS + k] = vis[k]\n",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS, ROW_LIGHTS),
           "s_k is the factor of LIGHT k (vis is indexed by light, map j shadows light "
           "shadow_light[j], §8): copying only the first n_shadows factors leaves every light "
           "k >= n_shadows (a light without a map, or a shadowing light after the first "
           "ones) with the table's leftovers instead of its factor, for table pixels "
           "(highlights, point lights) of scenes with shadows and two or more lights"),
    # ............................................................ row_lights.py: the sums
    Mutant("I4k-rowl-eye-read-from-normal-columns", "cpu_raster/row_lights.py",
           "            e = (lane[d, E_EYE], lane[d, E_EYE + 1], lane[d, E_EYE + 2])",
           "            e = (lane[d, E_NN], lane[d, E_NN + 1], lane[d, E_NN + 2])",
           (LIGHTS, LIGHT_REF, SHADING, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "spec_k uses the unit vector to the eye e (§8: h = normalize(e - l), or r·e): read "
           "from the unit normal's columns, Blinn's h becomes normalize(n - l) and Phong's "
           "r·n, so flat and Phong highlights move or vanish (the view no longer counts)"),
    Mutant("I4k-rowl-specular-unshadowed", "cpu_raster/row_lights.py",
           "            h = specular_term(model, nn, l_dir, e, lane[d, E_NS]) * a * vis\n",
           "            h = specular_term(model, nn, l_dir, e, lane[d, E_NS]) * a\n",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS, ROW_LIGHTS),
           "s_k multiplies the highlight as well as the diffuse term (§8: s_k · L_k · (b "
           "max(0, -n·l_k) + ks spec_k); mesh.frag's spec * a * vis[k]): flat and Phong "
           "highlights of a shadowing light stay on in its shadow"),
    # ............................................................ row_lights.py: row_colors
    Mutant("I4k-rowl-colors-own-sums", "cpu_raster/row_lights.py",
           "        s = lane_i[d, I_SOURCE]\n",
           "        s = d\n",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, EXACT, ROW_LIGHTS),
           "an entry takes its SOURCE's sums (a flat face without shadows: the face's first "
           "entry; only sources are summed): read from itself, every pixel of a flat face "
           "with highlights or point lights but the first gets the table's leftover sums"),
    Mutant("I4k-rowl-colors-ambient-of-object-0", "cpu_raster/row_lights.py",
           "                      (ambient[k, 0], ambient[k, 1], ambient[k, 2]))",
           "                      (ambient[0, 0], ambient[0, 1], ambient[0, 2]))",
           (LIGHTS, LIGHT_REF, TWINS_LIGHTS, ROW_LIGHTS),
           "the ambient term is the pixel's OBJECT's (Ka times the scene's ambient, "
           "docs/conventions.md; mesh.frag's u_ambient per draw): every table pixel takes "
           "object 0's, wrong wherever two objects' Ka differ and the second has highlights "
           "or a point light shines on it"),
    # ............................................................ row_lights.py: diffuse_sum
    Mutant("I4k-rowl-diffuse-sum-first-light-twice", "cpu_raster/row_lights.py",
           "    for k in range(1, n_lights):",
           "    for k in range(n_lights):",
           (SHADING, EXACT, TWINS, LIGHTS, ROW_LIGHTS),
           "the diffuse sum is over the lights once each (§8; section 4's image with one "
           "white light, same bytes): the loop after the first light's term starts at light "
           "0 again, so every flat and Phong pixel without highlights or point lights gets "
           "the first light twice (the lecture images brighter)"),
    Mutant("I4k-rowl-diffuse-sum-loop-shadow-of-light-0", "cpu_raster/row_lights.py",
           "        i = diffuse_term(lk, n, unit, p, vis[k])[2]",
           "        i = diffuse_term(lk, n, unit, p, vis[0])[2]",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS, ROW_LIGHTS),
           "s_k is light k's own shadow factor (§8): in the run loop's diffuse sum every "
           "light after the first takes light 0's factor, so a second light is shadowed "
           "where light 0 is, and its own map's shadows vanish (flat and Phong without "
           "highlights, two or more lights)"),
    # ............................................................ fragment.py: the routing
    Mutant("I4k-frag-long-sums-point-lights-only", "cpu_raster/fragment.py",
           "            long_sums = needs_p and mode != Shading.GOURAUD",
           "            long_sums = any_point and mode != Shading.GOURAUD",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "a pixel with highlights needs the long sums (ks spec_k, §8): routed by point "
           "lights only, flat and Phong objects with highlights under directional lights get "
           "diffuse_sum's (diffuse, 0): no highlights"),
    Mutant("I4k-frag-gouraud-sums-overwritten", "cpu_raster/fragment.py",
           "        if mode != Shading.GOURAUD and not long_sums:  # directional diffuse light",
           "        if not long_sums:  # directional diffuse light",
           (SHADING, EXACT, TWINS, LIGHTS, ROW_LIGHTS),
           "Gouraud's sums are the interpolated corner terms, clamped at the pixel (§4, §8): "
           "overwritten by diffuse_sum of fragment's unused face normal (zeros without "
           "shadows) at the face center, Gouraud pixels lose their diffuse light and "
           "highlights (ambient only, or flat-looking with shadows)"),
    Mutant("I4k-frag-first-only-after-flush", "cpu_raster/fragment.py",
           "            if i == i0 or first < 0:",
           "            if first < 0:",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, EXACT, ROW_LIGHTS),
           "a flat face is lit once, at ITS center with ITS normal (mesh.frag's flat "
           "varyings): with first set only after a flush, every flat face with highlights "
           "or point lights in a row's first table takes entry 0's sums (the row's first "
           "such face's light)"),
    Mutant("I4k-frag-flush-keeps-first", "cpu_raster/fragment.py",
           "                first = -1  # a flat face's next pixel makes its sums again "
           "(the same)\n",
           "",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, ROW_LIGHTS),
           "after a flush the table is empty, so a flat run cut by it must make its sums "
           "again in the next table: keeping the old first index, the run's pixels after "
           "the flush take the sums of whatever entry lands at that index in the new table "
           "(another face's source: its light), in rows with more than 64 table pixels"),
    Mutant("I4k-frag-flat-source-with-shadows", "cpu_raster/fragment.py",
           "n_shadows, first if mode == Shading.FLAT and n_shadows == 0 else nd)",
           "n_shadows, first if mode == Shading.FLAT else nd)",
           (SHADOWS, SHADOWS_GPU, TWINS_LIGHTS, ROW_LIGHTS),
           "with shadows a flat face's sums differ per pixel (s_k from the maps at the "
           "pixel's world position, §8): sharing the face's first entry, a flat face with "
           "highlights or point lights is lit or shadowed whole as its first pixel is "
           "(shadow edges across flat faces lost)"),
    Mutant("I4k-frag-phong-shares-source", "cpu_raster/fragment.py",
           "n_shadows, first if mode == Shading.FLAT and n_shadows == 0 else nd)",
           "n_shadows, first if n_shadows == 0 else nd)",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "Phong evaluates everything per pixel (§8): a Phong pixel taking its run's first "
           "entry's sums makes every triangle's run one colour (faceted highlights and "
           "point-light falloff) without shadows"),
    Mutant("I4k-frag-chunk-flush-without-sums", "cpu_raster/fragment.py",
           "                row_light_sums(b_lane, b_lane_i, nd, b_rows, n_lights, model, "
           "eye, n_shadows)\n"
           "                row_colors(j, b_lane, b_lane_i, nd, b_ambient, b_color)\n"
           "                nd = 0\n",
           "                row_colors(j, b_lane, b_lane_i, nd, b_ambient, b_color)\n"
           "                nd = 0\n",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "a full table is summed, then coloured (row_lights: every ROW_CHUNK entries and at "
           "the row's end): the flush colouring without summing gives the first 64 table "
           "pixels of a row the sums left from the previous table, in rows with more than "
           "64 pixels with highlights or point lights"),
    Mutant("I4k-frag-row-end-flush-missing", "cpu_raster/fragment.py",
           "    if nd > 0:\n"
           "        row_light_sums(b_lane, b_lane_i, nd, b_rows, n_lights, model, eye, "
           "n_shadows)\n"
           "        row_colors(j, b_lane, b_lane_i, nd, b_ambient, b_color)\n",
           "",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, EXACT, ROW_LIGHTS),
           "every covered pixel is shaded (only winners, all of them): without the flush at "
           "the row's end the table's last entries are never coloured, so the pixels with "
           "highlights or point lights after a row's last full table keep whatever the "
           "colour buffer held"),
    Mutant("I4k-frag-phong-lit-at-face-center", "cpu_raster/fragment.py",
           "        p = at3(pl.position, di, s)\n        unit = False\n",
           "        unit = False\n",
           (LIGHTS, LIGHT_REF, SHADING, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "Phong is lit at the pixel's interpolated world point (mesh.frag's v_world): "
           "returning fragment's default p (the face center, fetched only for flat: zeros), "
           "Phong's point lights and eye vectors are taken from the world origin"),
    # ............................................................ lights.py
    Mutant("I4k-lights-diffuse-unit-test-inverted", "cpu_raster/lights.py",
           "    i = lambert(n, l_dir) if unit else lambert_normalized(n, l_dir)",
           "    i = lambert_normalized(n, l_dir) if unit else lambert(n, l_dir)",
           (SHADING, EXACT, TWINS, LIGHTS, LIGHT_REF, TWINS_LIGHTS, ROW_LIGHTS),
           "a normal that is not unit counts by its direction only (Phong: the interpolated "
           "normal normalised, §4; lambert_normalized): with the unit test inverted Phong's "
           "interpolated normals are lit as if unit (darker between the corners), in the "
           "run loop, the table and light_sum alike"),
    Mutant("I4k-lights-eye-vector-reversed", "cpu_raster/lights.py",
           "    return nn, normalize3((eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]))",
           "    return nn, normalize3((p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]))",
           (LIGHTS, LIGHT_REF, SHADING, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "e is the unit vector from the pixel TO the eye (§8; mesh.frag's normalize(u_eye "
           "- p)): reversed, Blinn's h = normalize(e - l) and Phong's r·e point away from the "
           "viewer, so flat and Phong highlights vanish or land on the wrong side"),
    Mutant("I4k-lights-sum-diffuse-not-accumulated", "cpu_raster/lights.py",
           "        d = (d[0] + lk[L_R] * i, d[1] + lk[L_G] * i, d[2] + lk[L_B] * i)",
           "        d = (lk[L_R] * i, lk[L_G] * i, lk[L_B] * i)",
           (LIGHTS, TWINS_LIGHTS, LIGHT_REF, ROW_LIGHTS),
           "light_sum is mesh.frag's twin, diffuse += L_k * i over all the lights (§8: sum_k): "
           "assigned instead of added, light_sum's diffuse sum is the last light's term "
           "alone (the renderer's row_lights keep the right sums, so only light_sum's own "
           "twin checks can show it)"),
    # ............................................................ shading.py: specular_power
    Mutant("I4k-shading-power-square-first", "cpu_raster/shading.py",
           "        if k & 1:\n            r *= c\n        k >>= 1\n        c *= c\n",
           "        c *= c\n        if k & 1:\n            r *= c\n        k >>= 1\n",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "spec_k = max(0, n·h)^Ns (§8; GLSL pow): squaring before the multiply makes "
           "c^(2 Ns) for every whole Ns, so every highlight (Blinn, Phong, Gouraud's corners) "
           "is tighter and dimmer than the GPU's"),
    Mutant("I4k-shading-power-odd-test-inverted", "cpu_raster/shading.py",
           "        if k & 1:\n",
           "        if not k & 1:\n",
           (SHADING, LIGHTS, LIGHT_REF, TWINS_LIGHTS, LIGHT_REF_GPU, ROW_LIGHTS),
           "c^Ns multiplies in c^(2^b) for the SET bits b of Ns: multiplying for the clear "
           "bits makes c^(2^B - 1 - Ns) (Ns 32: c^31; Ns 1: 1, a highlight over the whole "
           "lit side), unlike blinn/phong_specular's GLSL twins"),
    Mutant("I4k-shading-power-fraction-truncated", "cpu_raster/shading.py",
           "    if k != ns or k < 0 or k > SQUARED_POWERS:",
           "    if k < 0 or k > SQUARED_POWERS:",
           (SHADING, LIGHTS, TWINS_LIGHTS, LIGHT_REF, ROW_LIGHTS),
           "squaring is for a WHOLE Ns only (specular_power's docstring; Ns is any real "
           "0..MAX_SHININESS, MTL Ns 96.078431 and the like): without the integer test a "
           "fractional Ns is truncated (Ns 0.5: c^0 = 1, a flat highlight; 2.5: c^2)"),
    # ............................................................ gouraud.py: shared corners
    Mutant("I4k-gouraud-share-ignores-normal", "cpu_raster/gouraud.py",
           "                if c >= 0 and (normals[c // 3, c % 3, 0] == normals[t, v, 0]\n"
           "                               and normals[c // 3, c % 3, 1] == normals[t, v, 1]\n"
           "                               and normals[c // 3, c % 3, 2] == normals[t, v, 2]):\n",
           "                if c >= 0:\n",
           (GOURAUD_CORNERS, LIGHTS, LIGHT_REF, SHADING, TWINS_LIGHTS),
           "Gouraud lights each corner from ITS OWN normal (§4: I_i from the corner's unit "
           "normal; mesh.vert's normalize(a_normal)); a crease's corners share a vertex but "
           "not a normal, so they make their own terms: shared by vertex alone, every "
           "corner of a cube's vertex takes the first face's diffuse and highlight terms "
           "(a Gouraud cube with highlights or a point light lit as if one face)"),
    Mutant("I4k-gouraud-share-normal-z-unchecked", "cpu_raster/gouraud.py",
           "                               and normals[c // 3, c % 3, 1] == normals[t, v, 1]\n"
           "                               and normals[c // 3, c % 3, 2] == normals[t, v, 2]):\n",
           "                               and normals[c // 3, c % 3, 1] == normals[t, v, 1]):\n",
           (GOURAUD_CORNERS, LIGHTS, LIGHT_REF),
           "a corner copies only a corner of the SAME normal (all three components): with z "
           "unchecked, a crease whose two normals differ in z alone ((a, b, c) and (a, b, "
           "-c): a roof's ridge along x, an octahedron's equator) lights both sides with "
           "one side's terms (an axis-aligned cube's normals differ in two components, so "
           "it cannot show this)"),
    Mutant("I4k-gouraud-copy-from-same-slot", "cpu_raster/gouraud.py",
           "                        out[t, v, j] = out[c // 3, c % 3, j]\n",
           "                        out[t, v, j] = out[c // 3, v, j]\n",
           (GOURAUD_CORNERS, LIGHTS, LIGHT_REF, SHADING, TWINS_LIGHTS),
           "the copy is of the corner ``seen`` names, (c // 3, c % 3), the same vertex: taken "
           "from that triangle's corner in slot v instead, a shared corner gets ANOTHER "
           "vertex's terms (its normal and point) wherever the vertex sits in a different "
           "slot of its earlier triangle: a smooth sphere's highlights and point-light "
           "falloff scrambled per corner"),
    Mutant("I4k-gouraud-copy-reversed", "cpu_raster/gouraud.py",
           "                        out[t, v, j] = out[c // 3, c % 3, j]\n",
           "                        out[c // 3, c % 3, j] = out[t, v, j]\n",
           (GOURAUD_CORNERS, LIGHTS, LIGHT_REF, SHADING, EXACT, TWINS_LIGHTS),
           "every Gouraud corner carries its terms (§4, §8): copying the new corner's "
           "still-zero terms over the made one leaves both at zero, so with highlights or a "
           "point light a shared vertex's corners go dark (no diffuse light, no highlight: "
           "ambient only, interpolated into dark blotches)"),
    Mutant("I4k-gouraud-seen-first-vertex", "cpu_raster/gouraud.py",
           "                seen[corners[t, v]] = 3 * t + v\n",
           "                seen[corners[t, 0]] = 3 * t + v\n",
           (GOURAUD_CORNERS, LIGHTS, LIGHT_REF, SHADING),
           "``seen`` maps a vertex to ITS corner: recorded under the triangle's first "
           "vertex, that vertex points at the triangle's other corners (other points), and "
           "a later corner of it with the same normal (any corner of a flat face: a cube's, "
           "a floor's) copies another vertex's highlights and point-light terms"),
    Mutant("I4k-gouraud-copy-diffuse-columns-only", "cpu_raster/gouraud.py",
           "                    for j in range(out.shape[2]):\n",
           "                    for j in range(n_lights):\n",
           (GOURAUD_CORNERS, LIGHTS, LIGHT_REF, SHADING, TWINS_LIGHTS),
           "a corner's terms are the diffuse term per light AND the highlights' rgb sum and "
           "each shadowing light's a spec (§8: Gouraud computes spec_k at the corners too): "
           "copying the diffuse columns only leaves the shared corners' highlights at zero, "
           "so Gouraud highlights survive at each vertex's first corner only (spotty)"),
    Mutant("I4k-gouraud-copy-without-shadow-columns", "cpu_raster/gouraud.py",
           "                    for j in range(out.shape[2]):\n",
           "                    for j in range(n_lights + 3 if highlights else n_lights):\n",
           (GOURAUD_CORNERS, SHADOWS, SHADOWS_GPU, TWINS_LIGHTS),
           "with shadows a shadowing light's highlight is its own column per corner "
           "(shadow-map order after the rgb sum, shadowed per pixel; mesh.vert's "
           "v_shadow_specular): not copied, a shared corner's highlights of every light with "
           "a shadow map are zero, so Gouraud highlights of shadowing lights fade toward "
           "the shared corners (with highlights and shadows only)"),
    # ............................................................ render.py: the corner index
    Mutant("I4k-gouraud-render-corners-reversed", "cpu_raster/render.py",
           "corners=prep.corner_index,\n",
           "corners=None if prep.corner_index is None else prep.corner_index[:, ::-1],\n",
           (LIGHTS, LIGHT_REF, SHADING, EXACT, TWINS_LIGHTS),
           "corners must be the vertex of EACH corner (world == positions[corners], "
           "Prepared.corner_index): with each triangle's corners reversed a corner is "
           "filed under another vertex, and wherever two corners so filed have the same "
           "normal (a flat face: the Gouraud cube's, a floor's) one copies the other's "
           "highlight and point-light terms from another point"),
]
