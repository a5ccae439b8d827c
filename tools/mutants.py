#!/usr/bin/env python3
"""A mutation check of the test suite: deliberate one-line bugs that the tests must catch.

Each mutant is (file, exact original text, mutated text, the pytest arguments that should
kill it, a one-line reason). For each, this script copies the repository's files (tracked
and untracked-but-not-ignored, as ``git ls-files`` lists them) into a temporary folder,
replaces the original text (which must occur exactly once) by the mutated one, and runs
those tests there with ``PYTHONPATH`` pointing at the copy and a fresh, empty
``NUMBA_CACHE_DIR`` (so no kernel comes from a cache). A mutant is *killed* when pytest
fails, *survived* when it passes, *stale* when its original text is not found once (the
code moved on: update the list). A baseline run of every named test file on the
unmutated copy comes first (``--no-baseline`` skips it): a failing baseline would make
every mutant look killed.

    python tools/mutants.py              # all, one at a time (slow: minutes)
    python tools/mutants.py --list       # the list
    python tools/mutants.py -k clip --jobs 2

Exit status 0 only when every selected mutant was killed (and the baseline passed).
Not part of CI; run it after changing kernels, shaders, prepare, clip, obj or compare.
"""

from __future__ import annotations

import argparse
import fnmatch
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

EXACT = "tests/unit/test_exact_references.py"
SHADING = "tests/unit/test_shading_cpu.py"
COVERAGE = "tests/unit/test_coverage.py"
CLIPPING = "tests/unit/test_clipping.py"
OBJ = "tests/unit/test_obj.py"
CORPUS = "tests/unit/test_obj_corpus.py"
COMPARE = "tests/unit/test_compare.py"
TWINS = "tests/gpu/test_twins.py"
GPU_EXACT = "tests/gpu/test_exact_gpu.py"
GPU_RENDER = "tests/gpu/test_gpu_render.py"
DEPTH_CHECK = "tests/unit/test_conformance_depth.py"
COURSE_REF = "tests/unit/test_course_reference.py"
COURSE_ROTATION = "tests/unit/test_course_scene.py::test_lab_rotation_matrices"
COURSE_TWINS = "tests/gpu/test_course_twins.py"
LIGHTS = "tests/unit/test_lights.py"
COURSE_SCENE_DEGENERATE = "tests/unit/test_course_scene.py::test_degenerate_triangle_under_course"
SHADOWS = "tests/unit/test_shadows.py"
TWINS_LIGHTS = "tests/gpu/test_twins_lights.py"
SHADOWS_GPU = "tests/gpu/test_shadows_gpu.py"
CONFORMANCE = "tests/gpu/test_conformance.py"


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str
    original: str
    mutated: str
    tests: tuple[str, ...]  # pytest arguments: test files, or "-k", "expr"
    reason: str


MUTANTS: list[Mutant] = [
    # ------------------------------------------------------------------ cpu_raster/clip.py
    Mutant("S1-clip-noperspective-weights", "cpu_raster/clip.py",
           "qn[m, j] = pn[a, j] + sn * (pn[b, j] - pn[a, j])",
           "qn[m, j] = pn[a, j] + s * (pn[b, j] - pn[a, j])",
           (EXACT,), "affine attributes of a cut edge take the clip-space fraction"),
    Mutant("clip-intersection-fraction", "cpu_raster/clip.py",
           "s = da / (da - db)", "s = db / (da - db)",
           (CLIPPING,), "the new vertex of a cut edge lands in the wrong place"),
    Mutant("clip-near-plane", "cpu_raster/clip.py",
           "    if plane == 0:\n        return z + w",
           "    if plane == 0:\n        return z + 0.5 * w",
           (CLIPPING,), "the near plane moves away from the camera"),
    Mutant("clip-guard-band", "cpu_raster/clip.py",
           "GUARD = 64.0", "GUARD = 0.5",
           (CLIPPING, EXACT), "the guard band cuts away visible parts of the viewport"),
    # ---------------------------------------------------------------- cpu_raster/raster.py
    Mutant("raster-tie-rule", "cpu_raster/raster.py",
           "if dy < 0 or (dy == 0 and bx < ax):", "if dy > 0 or (dy == 0 and bx < ax):",
           (COVERAGE,), "centers on edges covered by the wrong edges (top-left rule)"),
    Mutant("raster-depth-test-lequal", "cpu_raster/raster.py",
           "if win_z < depth[j, i]:", "if win_z <= depth[j, i]:",
           (SHADING,), "equal depth: the later triangle wins (LEQUAL instead of LESS)"),
    Mutant("raster-snap-floor", "cpu_raster/raster.py",
           "x = np.int64(np.rint((c[0] * iw * hw + hw) * SUBPIXEL))",
           "x = np.int64(np.floor((c[0] * iw * hw + hw) * SUBPIXEL))",
           (EXACT, COVERAGE), "x snapped down instead of to the nearest 1/256 px"),
    Mutant("raster-cull-front", "cpu_raster/raster.py",
           "if cull_back and not front:", "if cull_back and front:",
           (SHADING,), "culls front faces instead of back faces"),
    Mutant("raster-depth-clear", "cpu_raster/raster.py",
           "depth[j, :] = 1.0", "depth[j, :] = 0.5",
           (SHADING,), "the z-buffer is cleared to 0.5: far geometry vanishes"),
    Mutant("raster-depth-slope", "cpu_raster/raster.py",
           "win_dzdx = (s1 * win_dz1 + s2 * win_dz2) * inv_area",
           "win_dzdx = (s1 * win_dz1 - s2 * win_dz2) * inv_area",
           (EXACT,), "window depth along a row has the wrong slope"),
    # -------------------------------------------------------------- cpu_raster/fragment.py
    Mutant("S5-affine-depth-arguments", "cpu_raster/fragment.py",
           "depth[j, i] = window_to_distance(zbuf[j, i], proj_zz, proj_zw)",
           "depth[j, i] = window_to_distance(zbuf[j, i], proj_zw, proj_zz)",
           (EXACT,), "affine mode's Frame.depth from swapped projection entries"),
    Mutant("fragment-window-to-distance", "cpu_raster/fragment.py",
           "return b / (2.0 * np.float64(z) - 1.0 + a)",
           "return b / (2.0 * np.float64(z) - 1.0 - a)",
           (EXACT,), "window depth -> distance formula wrong"),
    Mutant("fragment-flip-weights", "cpu_raster/fragment.py",
           "q1, q2 = q2, q1", "q1, q2 = q1, q2",
           (SHADING,), "a flipped triangle's corner weights are not swapped back"),
    Mutant("fragment-round-to-8-bits", "cpu_raster/fragment.py",
           "color[j, i, 1] = np.uint8(np.int32(c[1] * 255.0 + 0.5))",
           "color[j, i, 1] = np.uint8(np.int32(c[1] * 255.0))",
           (SHADING,), "green truncated instead of rounded to 8 bits"),
    Mutant("fragment-gouraud-perspective", "cpu_raster/fragment.py",
           "g = min(max((gp[c, 0] * di + gp[c, 1]) * s, 0.0), 1.0)",
           "g = min(max((gp[c, 0] * di + gp[c, 1]), 0.0), 1.0)",
           (SHADING,), "Gouraud intensity not divided by the interpolated 1/w"),
    Mutant("fragment-handedness", "cpu_raster/fragment.py",
           "handedness = -1.0 if _at(pl.tangent[3], di) < 0.0 else 1.0",
           "handedness = 1.0 if _at(pl.tangent[3], di) < 0.0 else 1.0",
           (EXACT,), "mirrored UVs lose their tangent handedness"),
    # -------------------------------------------------------------- cpu_raster/shading.py
    Mutant("shading-lambert-sign", "cpu_raster/shading.py",
           "return -(n[0] * l[0] + n[1] * l[1] + n[2] * l[2])",
           "return -(n[0] * l[0] + n[1] * l[1] - n[2] * l[2])",
           (SHADING,), "the diffuse term uses a wrong z component"),
    Mutant("shading-bitangent", "cpu_raster/shading.py",
           "tt[0] * m[0] + b[0] * m[1] + nn[0] * m[2],",
           "tt[0] * m[0] - b[0] * m[1] + nn[0] * m[2],",
           (EXACT,), "the normal map's y goes the wrong way along x"),
    Mutant("shading-clamp-index", "cpu_raster/shading.py",
           "return min(max(i, 0), size - 1)", "return min(max(i, 0), size)",
           (SHADING,), "clamp-to-edge reads one texel past the edge"),
    Mutant("shading-floor", "cpu_raster/shading.py",
           "return i - 1 if x < i else i", "return i if x < i else i",
           (SHADING,), "negative texel coordinates truncated instead of floored"),
    Mutant("shading-bilinear-weight", "cpu_raster/shading.py",
           "return (top * (1.0 - b) + bot * b) * INV255",
           "return (top * (1.0 - b) + bot * (1.0 - b)) * INV255",
           (SHADING,), "bilinear filter's vertical weights do not sum to 1"),
    Mutant("shading-ambient", "cpu_raster/shading.py",
           "min(max(base[1] * (diffuse[1] + ambient[1]) + specular[1], 0.0), 1.0),",
           "min(max(base[1] * diffuse[1] * (1.0 + ambient[1]) + specular[1], 0.0), 1.0),",
           (TWINS, TWINS_LIGHTS), "ambient multiplies instead of adds (the lectures' formula, "
           "which shade_lit must equal for one white light)"),
    # --------------------------------------------------------------------------- shaders
    Mutant("glsl-lambert-sign", "shaders/lighting.glsl",
           "return -(n.x * l.x + n.y * l.y + n.z * l.z);",
           "return (n.x * l.x + n.y * l.y + n.z * l.z);",
           (TWINS,), "the GPU's diffuse term has the wrong sign"),
    Mutant("glsl-bitangent", "shaders/lighting.glsl",
           "vec3 b = cross(nn, tt) * handedness;", "vec3 b = cross(tt, nn) * handedness;",
           (TWINS, GPU_EXACT), "the GPU's bitangent points the wrong way"),
    Mutant("glsl-decode-normal", "shaders/lighting.glsl",
           "return texel * 2.0 - 1.0;", "return texel * 2.0 - 0.5;",
           (TWINS,), "normal-map texels decoded off center"),
    Mutant("glsl-flat-normal", "shaders/mesh.frag",
           "light_sum(v_face_normal, true, v_face_center, vis, diffuse, specular);",
           "light_sum(-v_face_normal, true, v_face_center, vis, diffuse, specular);",
           (GPU_RENDER,), "flat shading lit from behind on the GPU"),
    Mutant("glsl-uv-swapped", "shaders/mesh.vert",
           "v_uv = a_uv;", "v_uv = a_uv.yx;",
           (GPU_RENDER,), "the GPU swaps u and v"),
    Mutant("glsl-texture-channels", "shaders/mesh.frag",
           "base = base * texture(u_texture, v_uv).rgb;",
           "base = base * texture(u_texture, v_uv).bgr;",
           (GPU_RENDER,), "the GPU reads texels as BGR"),
    # ------------------------------------------------------------- cpu_raster/course.py
    Mutant("course-fill-exclusive-edge", "cpu_raster/course.py",
           "if l0 >= 0.0 and l1 >= 0.0 and l2 >= 0.0:",
           "if l0 > 0.0 and l1 >= 0.0 and l2 >= 0.0:",
           (COURSE_REF, "-k", "integer_grid"),
           "pixels on a triangle's edge l0 = 0 not drawn (the labs' test is >= 0)"),
    Mutant("course-fill-l1-typo", "cpu_raster/course.py",
           "l1 = ((x0 - x2) * (y - y2) - (x - x2) * (y0 - y2)) / den",
           "l1 = ((x0 - x2) * (y - y2) - (x - x2) * (y1 - y2)) / den",
           (COURSE_REF, "-k", "integer_grid"), "the second barycentric formula mistyped"),
    Mutant("course-zbuffer-lequal", "cpu_raster/course.py",
           "(zmode == Z_LESS and z < zbuf[yi, xi])", "(zmode == Z_LESS and z <= zbuf[yi, xi])",
           (COURSE_REF, "-k", "integer_grid or coarse_grid"),
           "equal z: the later triangle wins (the labs draw where z < zbuf)"),
    Mutant("course-cos-light-not-normalized", "cpu_raster/course.py",
           "s = math.sqrt(nx * nx + ny * ny + nz * nz) * math.sqrt(lx * lx + ly * ly + lz * lz)",
           "s = math.sqrt(nx * nx + ny * ny + nz * nz)",
           (COURSE_TWINS, COURSE_REF, "-k", "course_cos or integer_grid"),
           "cos(n, l) divides by |n| only: a light that is not unit scales the picture"),
    Mutant("course-cos-degenerate", "cpu_raster/course.py",
           "return d / s if s > 0.0 else 0.0", "return d / s",
           (COURSE_SCENE_DEGENERATE,), "a degenerate triangle divides by zero (a traceback)"),
    Mutant("course-texel-rounded", "cpu_raster/course.py",
           "return min(max(int(s), 0), n - 1)", "return min(max(int(s + 0.5), 0), n - 1)",
           (COURSE_TWINS, COURSE_REF, "-k", "course_texel or (labs_2_to_4 and True)"),
           "texel index rounded instead of int() (truncated)"),
    Mutant("course-quantize-rounded", "cpu_raster/course.py",
           "return int(min(max(value, 0.0), 255.0))",
           "return int(min(max(value, 0.0), 255.0) + 0.5)",
           (COURSE_TWINS, COURSE_REF, "-k", "course_quantize or integer_grid"),
           "channels rounded instead of astype(uint8)'s truncation"),
    Mutant("course-bresenham-tie", "cpu_raster/course.py",
           "if derror > (x1 - x0):", "if derror >= (x1 - x0):",
           (COURSE_REF, "-k", "lines_and_points and wireframe"),
           "Bresenham steps y at derror == dx (the labs step only above it)"),
    Mutant("course-points-rounded", "cpu_raster/course.py",
           "_plot(out, int(u[i]), int(v[i]),", "_plot(out, int(u[i] + 0.5), int(v[i]),",
           (COURSE_REF, "-k", "lines_and_points and points"),
           "a vertex's pixel rounded instead of int(u)"),
    Mutant("course-final-flip-horizontal", "cpu_raster/course.py",
           "        out = out[::-1]\n", "        out = out[:, ::-1]\n",
           (COURSE_REF, "-k", "integer_grid"), "the last flip mirrors left-right (fliplr)"),
    # ------------------------------------------------------------- rasterlab/course.py
    Mutant("course-ry-transposed", "rasterlab/course.py",
           "ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])",
           "ry = np.array([[cb, 0.0, -sb], [0.0, 1.0, 0.0], [sb, 0.0, cb]])",
           (COURSE_ROTATION, COURSE_REF, "-k", "lab_rotation or (labs_2_to_4 and flat)"),
           "Ry transposed like Rx and Rz (the lab prints the usual Ry)"),
    Mutant("course-project-v-from-top", "rasterlab/course.py",
           "return prep.fx * x / z + prep.cx, prep.fy * y / z + prep.cy",
           "return prep.fx * x / z + prep.cx, prep.cy - prep.fy * y / z",
           (COURSE_REF, "-k", "labs_2_to_4 and flat"), "v counted from the top"),
    Mutant("course-cull-sign", "rasterlab/course.py",
           "else (nz < 0.0)", "else (nz > 0.0)",
           (COURSE_REF, "-k", "integer_grid"),
           "culling keeps the faces with n_z > 0 (the labs keep cos(n, [0, 0, 1]) < 0)"),
    # --------------------------------------------------------------- rasterlab/prepare.py
    Mutant("P1-normals-model-matrix", "rasterlab/prepare.py",
           "return meshlib.unit_rows(meshlib.rows_product(n, normal_matrix(model).T)), index",
           "return meshlib.unit_rows(meshlib.rows_product(n, model[:3, :3].T)), index",
           (EXACT,), "normals transformed by the model matrix, not its inverse transpose"),
    Mutant("prepare-light-unit", "rasterlab/prepare.py",
           "rows[k, LIGHT_DIRECTION] = d / np.linalg.norm(d)", "rows[k, LIGHT_DIRECTION] = d",
           (EXACT, SHADING), "a light direction that is not unit is used as it is"),
    Mutant("prepare-color-scale", "rasterlab/prepare.py",
           "color = np.asarray(obj.color, dtype=np.float64) / 255.0",
           "color = np.asarray(obj.color, dtype=np.float64) / 256.0",
           (SHADING,), "object colors scaled by 1/256"),
    Mutant("prepare-texture-rows", "rasterlab/prepare.py",
           "return np.ascontiguousarray(rgb[::-1])", "return np.ascontiguousarray(rgb)",
           (SHADING,), "textures upside down (v = 0 at the top row)"),
    Mutant("mesh-handedness", "rasterlab/mesh.py",
           "np.cross(fn, tan), bit) < 0.0, -1.0, 1.0)",
           "np.cross(fn, tan), bit) > 0.0, -1.0, 1.0)",
           (EXACT,), "tangent handedness inverted"),
    # ------------------------------------------------------------------- rasterlab/obj.py
    Mutant("obj-index-base", "rasterlab/obj.py",
           "            idx = col - 1\n", "            idx = col\n",
           (OBJ, CORPUS), "OBJ indices read as 0-based"),
    Mutant("obj-negative-index", "rasterlab/obj.py",
           "            neg = col < 0\n", "            neg = col < -1\n",
           (OBJ, CORPUS), "index -1 (the last vertex) not resolved as relative"),
    Mutant("obj-max-coordinate", "rasterlab/limits.py",
           "MAX_COORDINATE = 1e30", "MAX_COORDINATE = 1e300",
           (OBJ, CORPUS), "absurd coordinates accepted"),
    Mutant("obj-fan-winding", "rasterlab/obj.py",
           "corners = np.stack((a, a + k, a + k + 1), axis=1)",
           "corners = np.stack((a, a + k + 1, a + k), axis=1)",
           (OBJ, CORPUS), "polygons fan-triangulated with reversed winding"),
    # -------------------------------------------------------------- rasterlab/obj_fast.py
    Mutant("obj-fast-index-base", "rasterlab/obj_fast.py",
           "p = p + nv_before if p < 0 else p - 1", "p = p + nv_before if p < 0 else p",
           (OBJ, CORPUS), "the compiled path reads position indices as 0-based"),
    Mutant("obj-fast-negative-index", "rasterlab/obj_fast.py",
           "t = t + nt_before if t < 0 else t - 1", "t = t + nt_before - 1 if t < 0 else t - 1",
           (OBJ, CORPUS), "the compiled path resolves vt index -1 to the second-to-last"),
    Mutant("obj-fast-exponent-sign", "rasterlab/obj_fast.py",
           "exp10 += -e if eneg else e", "exp10 += e",
           (OBJ, CORPUS), "the compiled path reads 1e-3 as 1e3"),
    Mutant("obj-fast-hard-column", "rasterlab/obj_fast.py",
           "hard[n_hard, 2] = cnt", "hard[n_hard, 2] = 0",
           (CORPUS,), "a number left to Python's float is written into the first column"),
    Mutant("obj-fast-chunk-lines", "rasterlab/obj_fast.py",
           "line_no = base[_C_LINES]", "line_no = np.int64(0)",
           (CORPUS,), "line numbers counted from each chunk's start, not the file's"),
    Mutant("obj-fast-chunk-rows", "rasterlab/obj_fast.py",
           "rv = base[_C_V]", "rv = np.int64(0)",
           (CORPUS,), "each chunk's v rows written from row 0"),
    Mutant("obj-fast-count-tokens", "rasterlab/obj_fast.py",
           "                ntri += tokens - 2\n", "                ntri += tokens - 3\n",
           (CORPUS,), "pass 1 counts one triangle too few per face"),
    Mutant("obj-fast-common-face-t-base", "rasterlab/obj_fast.py",
           "                p -= 1\n                t -= 1\n",
           "                p -= 1\n                t -= 0\n",
           (CORPUS,), "the common-face loop reads vt indices as 0-based"),
    Mutant("obj-fast-common-face-index-zero", "rasterlab/obj_fast.py",
           "if p <= 0 or t <= 0 or q <= 0:", "if p < 0 or t <= 0 or q <= 0:",
           (CORPUS,), "the common-face loop takes position index 0 (no error)"),
    Mutant("obj-fast-common-face-t-digit", "rasterlab/obj_fast.py",
           "t, j, good = _index_at(b, j + 1, hi)", "t, j, good = _index_at(b, j + 2, hi)",
           (CORPUS,), "the common-face loop skips the first digit of a vt index"),
    Mutant("obj-fast-common-v-line-end", "rasterlab/obj_fast.py",
           "if good and j < hi and _at(b, j) == 10:", "if good and j < hi:",
           (CORPUS,), "the common v loop takes a line with more numbers than it read"),
    Mutant("obj-fast-common-vt-column", "rasterlab/obj_fast.py",
           "uv[rt, 1] = y", "uv[rt, 1] = x",
           (CORPUS,), "the common vt loop writes u as v"),
    Mutant("obj-fast-swar-token-carry", "rasterlab/obj_fast.py",
           "before = (nz << _U8) | (_FIRST_HIGH if in_token else _U0)",
           "before = nz << _U8",
           (CORPUS,), "pass 1 counts a token again where it crosses 8 bytes"),
    Mutant("obj-fast-swar-comment", "rasterlab/obj_fast.py",
           "if _has_control(w) or _has_zero_byte(w ^ _HASHES):", "if _has_control(w):",
           (CORPUS,), "pass 1 counts the tokens of a face line's comment"),
    Mutant("obj-fast-special-backslash", "rasterlab/obj_fast.py",
           "            high |= w\n            special |= _has_zero_byte(w ^ _BACKSLASHES)\n",
           "            high |= w\n",
           (CORPUS,), "pass 1 misses a backslash in 8 bytes of a non-face line"),
    Mutant("obj-fast-special-high", "rasterlab/obj_fast.py",
           "return special or (high & _HIGH) != _U0", "return special",
           (CORPUS,), "pass 1 misses non-ASCII bytes read 8 at a time"),
    Mutant("obj-fast-special-table", "rasterlab/obj_fast.py",
           "int(c >= 128 or c in (0, 13, 92))", "int(c >= 128 or c in (0, 13))",
           (CORPUS,), "pass 1 misses a backslash read one byte at a time"),
    Mutant("obj-fast-recount", "rasterlab/obj_fast.py",
           "if data is not raw:", "if False:",
           (CORPUS,), "pass 1 not run again after CRLF became LF (positions shift)"),
    # --------------------------------------------------------- rasterlab/check/compare.py
    Mutant("compare-bad-threshold", "rasterlab/check/compare.py",
           "bad_pixels = int(np.count_nonzero(per_pixel > max_diff))",
           "bad_pixels = int(np.count_nonzero(per_pixel >= max_diff))",
           (COMPARE,), "a difference equal to max_diff counted as bad"),
    Mutant("compare-psnr", "rasterlab/check/compare.py",
           "10.0 * math.log10(255.0**2 / mse)", "10.0 * math.log10(255.0 / mse)",
           (COMPARE,), "PSNR without the square of the peak"),
    Mutant("compare-coverage-xor", "rasterlab/check/compare.py",
           "cov = int(np.count_nonzero(masks[0] != masks[1]))",
           "cov = int(np.count_nonzero(masks[0] & ~masks[1]))",
           (COMPARE,), "coverage mismatch counts only pixels a drew and b did not"),
    Mutant("compare-within", "rasterlab/check/compare.py",
           "if self.bad_fraction > max_bad_fraction:",
           "if self.bad_fraction > 2 * max_bad_fraction:",
           (COMPARE,), "the tolerance lets twice the bad pixels through"),
    Mutant("compare-int16", "rasterlab/check/compare.py",
           "return np.abs(a.astype(np.int16) - b.astype(np.int16))",
           "return np.abs(a - b)",
           (COMPARE,), "uint8 differences wrap around"),
    # ------------------------------------------------------ rasterlab/check/conformance.py
    Mutant("conformance-depth-limit", "rasterlab/check/conformance.py",
           'verdict = "PASS" if finite and worst <= max_depth_diff else "FAIL"',
           'verdict = "PASS" if finite and worst <= 10 * max_depth_diff else "FAIL"',
           (DEPTH_CHECK,), "the depth comparison lets ten times its tolerance through"),
    # ------------------------------------- lights and materials (docs/contract.md §8)
    Mutant("light-blinn-half-vector", "cpu_raster/shading.py",
           "h = normalize3((e[0] - l[0], e[1] - l[1], e[2] - l[2]))",
           "h = normalize3((e[0] + l[0], e[1] - l[1], e[2] - l[2]))",
           (TWINS_LIGHTS, LIGHTS), "Blinn's half vector made with the wrong sign of l.x"),
    Mutant("light-phong-reflect", "cpu_raster/shading.py",
           "r = (l[0] - 2.0 * nl * n[0], l[1] - 2.0 * nl * n[1], l[2] - 2.0 * nl * n[2])",
           "r = (l[0] - nl * n[0], l[1] - 2.0 * nl * n[1], l[2] - 2.0 * nl * n[2])",
           (TWINS_LIGHTS,), "the reflected ray's x loses its factor 2"),
    Mutant("light-attenuation-quadratic", "cpu_raster/shading.py",
           "return 1.0 / (att[0] + att[1] * d + att[2] * d * d)",
           "return 1.0 / (att[0] + att[1] * d + att[2] * d)",
           (TWINS_LIGHTS, LIGHTS), "the quadratic attenuation term is linear"),
    Mutant("light-specular-behind", "cpu_raster/shading.py",
           "    if lambert(n, l) <= 0.0:\n        return 0.0\n    h = normalize3",
           "    if lambert(n, l) <= -1.0:\n        return 0.0\n    h = normalize3",
           (TWINS_LIGHTS,), "a Blinn highlight from a light behind the surface"),
    Mutant("light-second-light-skipped", "cpu_raster/fragment.py",
           "    if n_lights > 1:\n        acc = _one_light(acc, lights[1]",
           "    if n_lights > 2:\n        acc = _one_light(acc, lights[1]",
           (LIGHTS,), "Phong and flat light only the first of two lights"),
    Mutant("light-gouraud-specular-radiance", "cpu_raster/fragment.py",
           "                        sr += lk[7] * h", "                        sr += h",
           (LIGHTS,), "Gouraud's red highlight ignores the light's color"),
    Mutant("glsl-blinn-half-vector", "shaders/lighting.glsl",
           "float c = dot(n, normalize(e - l));", "float c = dot(n, normalize(e + l));",
           (TWINS_LIGHTS,), "the GPU's Blinn half vector has the wrong sign"),
    Mutant("glsl-attenuation-linear", "shaders/lighting.glsl",
           "return 1.0 / (att.x + att.y * d + att.z * d * d);",
           "return 1.0 / (att.x + att.y * d + att.z * d);",
           (TWINS_LIGHTS,), "the GPU's quadratic attenuation is linear"),
    Mutant("fragment-face-center", "cpu_raster/fragment.py",
           "    return (np.float64(np.float32((np.float64(world[o, 0, 0]) + "
           "np.float64(world[o, 1, 0])\n                                   + "
           "np.float64(world[o, 2, 0])) / 3.0)),",
           "    return (np.float64(np.float32((np.float64(world[o, 0, 0]) + "
           "np.float64(world[o, 1, 0])\n                                   + "
           "np.float64(world[o, 2, 0])) / 2.0)),",
           (CONFORMANCE, "-k", "specular-flat-perspective-blinn"),
           "flat shading lights a face at the wrong point (x of its center)"),
    Mutant("fragment-corner-terms-parts", "cpu_raster/fragment.py",
           "    for t in range(f * part // parts, f * (part + 1) // parts):\n        k = "
           "tri_object[t]",
           "    for t in range(f * part // parts, f * (part + 1) // parts - 1):\n        k = "
           "tri_object[t]",
           (SHADING, LIGHTS), "Gouraud's corner terms skip the last triangle of each part"),
    # --------------------------------------------- shadow maps (rasterlab.shadow, §8)
    Mutant("shadow-bias-no-slope", "cpu_raster/shading.py",
           "return texel_depth * (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE * t)",
           "return texel_depth * SHADOW_BIAS_CONSTANT",
           (SHADOWS,), "no slope term in the bias: sloped receivers shadow themselves (acne)"),
    Mutant("shadow-visible-sign", "cpu_raster/shading.py",
           "return 0.0 if depth - bias > stored else 1.0",
           "return 0.0 if depth + bias > stored else 1.0",
           (SHADOWS,), "the bias pushes receivers into their own shadow"),
    Mutant("shadow-coords-y-down", "cpu_raster/shading.py",
           "return ((qx * 0.5 + 0.5) * size, (qy * 0.5 + 0.5) * size, qz * 0.5 + 0.5)",
           "return ((qx * 0.5 + 0.5) * size, (0.5 - qy * 0.5) * size, qz * 0.5 + 0.5)",
           (SHADOWS,), "the lookup counts the map's rows from the top"),
    Mutant("shadow-map-rows", "cpu_raster/shadow.py",
           "out[k] = depth[::-1]", "out[k] = depth",
           (SHADOWS, SHADOWS_GPU), "the CPU's map keeps the rasterizer's top-down rows"),
    Mutant("shadow-map-culled", "cpu_raster/shadow.py",
           "size, size,\n                                False,", "size, size,\n"
           "                                True,",
           (SHADOWS_GPU,), "the CPU's shadow pass culls back faces (the GPU's does not)"),
    Mutant("shadow-fit-radius", "rasterlab/shadow.py",
           "radius = float(np.linalg.norm(hi - lo) / 2.0)",
           "radius = float(np.linalg.norm(hi - lo) / 4.0)",
           (SHADOWS,), "the map covers half the scene: casters are cut off"),
    Mutant("shadow-gouraud-diffuse", "cpu_raster/fragment.py",
           "g = min(max((gp[c, 0] * di + gp[c, 1]) * s, 0.0), 1.0) * vis[c]",
           "g = min(max((gp[c, 0] * di + gp[c, 1]) * s, 0.0), 1.0)",
           (SHADOWS, "-k", "under_the_sphere"), "Gouraud objects ignore their shadows"),
    Mutant("shadow-gouraud-highlight", "cpu_raster/fragment.py",
           "h = (gp[n_lights + 3 + sj, 0] * di + gp[n_lights + 3 + sj, 1]) * s * vis[lj]",
           "h = (gp[n_lights + 3 + sj, 0] * di + gp[n_lights + 3 + sj, 1]) * s",
           (SHADOWS, "-k", "gouraud_highlight"),
           "a shadowing light's Gouraud highlight shows in its own shadow"),
    Mutant("shadow-flat-unshadowed", "cpu_raster/fragment.py",
           "            given = light_sum(lights, n_lights, model, face_n, True, face_c, eye, "
           "obj.ns,\n                              obj.highlights, shadow)",
           "            given = light_sum(lights, n_lights, model, face_n, True, face_c, eye, "
           "obj.ns,\n                              obj.highlights, LIT)",
           (SHADOWS, "-k", "under_the_sphere"), "flat objects ignore their shadows"),
    Mutant("glsl-shadow-visible-sign", "shaders/lighting.glsl",
           "return depth - bias > stored ? 0.0 : 1.0;",
           "return depth + bias > stored ? 0.0 : 1.0;",
           (SHADOWS_GPU,), "the GPU's bias pushes receivers into their own shadow"),
    Mutant("glsl-shadow-map-row", "shaders/mesh.frag",
           "int row = int(c.y) + j * int(u_shadow_size);", "int row = int(c.y);",
           (CONFORMANCE, "-k", "shadow-two-lights"),
           "every light reads the first shadow map on the GPU"),
    Mutant("gpu-non-indexed", "gpu_ref/render.py",
           "                index_buffer=ibo, index_element_size=4, skip_errors=True,",
           "                skip_errors=True,",
           ("tests/unit/test_robustness.py::test_corpus_cpu_and_gpu_coverage_agree",),
           "non-indexed draws: llvmpipe drops empty_fields.obj's three-triangle draw"),
    Mutant("glsl-shadow-pass-culled", "gpu_ref/shadow.py",
           "ctx.disable(moderngl.CULL_FACE)  # both sides of a face cast",
           "ctx.enable(moderngl.CULL_FACE)",
           (SHADOWS_GPU,), "the GPU's shadow pass culls (the CPU's does not)"),
    Mutant("glsl-gouraud-shadow-highlight", "shaders/mesh.frag",
           "specular += u_light_radiance[k] * (v_shadow_specular[j] * vis[k]);",
           "specular += u_light_radiance[k] * v_shadow_specular[j];",
           (CONFORMANCE, "-k", "shadow-gouraud"),
           "a shadowing light's Gouraud highlight shows in its shadow on the GPU"),
]


def select(mutants: list[Mutant], pattern: str | None) -> list[Mutant]:
    """Mutants whose name or file contains ``pattern`` or matches it as a glob."""
    if not pattern:
        return mutants
    return [m for m in mutants if pattern in m.name or pattern in m.file
            or fnmatch.fnmatch(m.name, pattern)]


def repo_files(root: Path) -> list[str]:
    """Tracked and untracked-but-not-ignored files of the checkout that exist."""
    out = subprocess.run(["git", "-C", str(root), "ls-files", "-z", "--cached", "--others",
                          "--exclude-standard"], check=True, capture_output=True).stdout
    names = sorted({n for n in out.decode().split("\0") if n})
    return [n for n in names if (root / n).is_file()]


def make_copy(root: Path, files: list[str], dest: Path) -> None:
    for name in files:
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / name, target)


def apply(copy: Path, m: Mutant) -> str | None:
    """Apply the mutant in ``copy``; None, or why it is stale."""
    path = copy / m.file
    if not path.is_file():
        return f"{m.file} does not exist"
    text = path.read_text(encoding="utf-8")
    n = text.count(m.original)
    if n != 1:
        return f"original text found {n} times in {m.file}"
    path.write_text(text.replace(m.original, m.mutated), encoding="utf-8")
    return None


def test_env(copy: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy) + (os.pathsep + env["PYTHONPATH"]
                                     if env.get("PYTHONPATH") else "")
    env["NUMBA_CACHE_DIR"] = str(copy / ".numba-cache-mutant")  # fresh: the copy is new
    env["RASTERLAB_FAILURE_DIR"] = str(copy / "image-failures")
    env.setdefault("PYTHONHASHSEED", "0")
    if "RASTERLAB_MODELS" not in env:  # the copy is elsewhere: point at the checkout's
        models = ROOT.parent / "shared" / "models"
        if models.is_dir():
            env["RASTERLAB_MODELS"] = str(models)
    return env


def run_tests(copy: Path, tests: tuple[str, ...], timeout: float) -> tuple[int, str]:
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests]
    try:
        proc = subprocess.run(cmd, cwd=copy, env=test_env(copy), capture_output=True,
                              text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return -1, "timed out"
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip()]
    return proc.returncode, lines[-1] if lines else proc.stderr.strip()[-200:]


@dataclass
class Outcome:
    mutant: Mutant
    result: str  # killed | survived | stale | timeout
    seconds: float
    detail: str


def run_one(m: Mutant, source: Path, files: list[str], timeout: float,
            keep: bool) -> Outcome:
    t0 = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix=f"mutant-{m.name}-"))
    try:
        make_copy(source, files, work)
        missing = [t for t in m.tests if t.startswith("tests/") and
                   not (work / t.split("::")[0]).exists()]
        if missing:
            return Outcome(m, "stale", time.perf_counter() - t0, f"no test file {missing}")
        why = apply(work, m)
        if why is not None:
            return Outcome(m, "stale", time.perf_counter() - t0, why)
        rc, last = run_tests(work, m.tests, timeout)
        result = "timeout" if rc == -1 else ("survived" if rc == 0 else "killed")
        return Outcome(m, result, time.perf_counter() - t0, f"rc {rc}: {last}")
    finally:
        if not keep:
            shutil.rmtree(work, ignore_errors=True)


def imports_from(copy: Path) -> bool:
    """Whether Python started as the tests are imports the packages from ``copy`` (and not
    from the checkout an editable install points at)."""
    code = ("import cpu_raster, gpu_ref, rasterlab, rasterlab.paths as p; "
            "print(cpu_raster.__file__, gpu_ref.__file__, rasterlab.__file__, p.shaders_dir())")
    out = subprocess.run([sys.executable, "-c", code], cwd=copy, env=test_env(copy),
                         capture_output=True, text=True).stdout.split()
    return len(out) == 4 and all(Path(f).resolve().is_relative_to(copy.resolve()) for f in out)


def baseline(mutants: list[Mutant], source: Path, files: list[str],
             timeout: float) -> tuple[bool, str]:
    """Run every test file the mutants name on an unmutated copy; True if all pass."""
    tests = sorted({t for m in mutants for t in m.tests if t.startswith("tests/")})
    work = Path(tempfile.mkdtemp(prefix="mutant-baseline-"))
    try:
        make_copy(source, files, work)
        if not imports_from(work):
            return False, "the copy's packages are not the ones imported (PYTHONPATH?)"
        rc, last = run_tests(work, tuple(tests), timeout * 4)
        return rc == 0, f"rc {rc}: {last}"
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="print the mutants and exit")
    parser.add_argument("-k", dest="pattern", help="only mutants whose name or file "
                        "contains PATTERN (or whose name matches the glob)")
    parser.add_argument("--jobs", type=int, default=1, help="mutants run at once (default 1)")
    parser.add_argument("--timeout", type=float, default=900.0,
                        help="seconds per mutant's test run (default 900)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip the run of the named tests on the unmutated code")
    parser.add_argument("--keep", action="store_true", help="keep the temporary copies")
    args = parser.parse_args(argv)
    mutants = select(MUTANTS, args.pattern)
    if args.list:
        for m in mutants:
            path = ROOT / m.file
            found = path.read_text(encoding="utf-8").count(m.original) if path.is_file() else 0
            state = "" if found == 1 else f"  [stale: original found {found} times]"
            print(f"{m.name:32s} {m.file:32s} {' '.join(m.tests)}{state}\n    {m.reason}")
        stale = sum(1 for m in mutants if not (ROOT / m.file).is_file()
                    or (ROOT / m.file).read_text(encoding="utf-8").count(m.original) != 1)
        print(f"{len(mutants)} mutants, {stale} stale")
        return 1 if stale else 0
    if not mutants:
        print(f"no mutant matches {args.pattern!r}", file=sys.stderr)
        return 2
    files = repo_files(ROOT)
    # one snapshot of the working tree, so that edits made during the run change nothing
    snapshot = Path(tempfile.mkdtemp(prefix="mutant-snapshot-"))
    try:
        make_copy(ROOT, files, snapshot)
        return _run_all(mutants, snapshot, files, args)
    finally:
        shutil.rmtree(snapshot, ignore_errors=True)


def _run_all(mutants: list[Mutant], snapshot: Path, files: list[str],
             args: argparse.Namespace) -> int:
    if not args.no_baseline:
        t0 = time.perf_counter()
        passed, detail = baseline(mutants, snapshot, files, args.timeout)
        print(f"baseline: {'passed' if passed else 'FAILED'} in "
              f"{time.perf_counter() - t0:.0f} s ({detail})", flush=True)
        if not passed:
            return 1
    outcomes: list[Outcome] = []
    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        futures = [pool.submit(run_one, m, snapshot, files, args.timeout, args.keep)
                   for m in mutants]
        for k, fut in enumerate(futures, 1):
            o = fut.result()
            outcomes.append(o)
            print(f"[{k:2d}/{len(mutants)}] {o.result:8s} {o.seconds:6.1f} s  "
                  f"{o.mutant.name}: {o.detail}", flush=True)
    print()
    print("| mutant | file | result | seconds |")
    print("|---|---|---|---:|")
    for o in outcomes:
        print(f"| {o.mutant.name} | {o.mutant.file} | {o.result} | {o.seconds:.0f} |")
    counts = {r: sum(o.result == r for o in outcomes)
              for r in ("killed", "survived", "stale", "timeout")}
    print("\n" + ", ".join(f"{v} {k}" for k, v in counts.items()))
    return 0 if counts["killed"] == len(outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
