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
EXPLAIN = "tests/unit/test_explain.py"
CACHE = "tests/unit/test_cache.py"
SCENE = "tests/unit/test_scene.py"
TRANSFORM = "tests/unit/test_transform.py"
LIGHT_REF = "tests/unit/test_light_reference.py"
LIGHT_REF_GPU = "tests/gpu/test_light_reference_gpu.py"
MTL_VALUES = "tests/unit/test_lights.py::test_mtl_values_unset_defaults_and_channel_order"
COURSE_DEFAULTS = "tests/unit/test_course_scene.py::test_course_default_light_and_corner_uvs"
EXPLAIN_RANKING = "tests/unit/test_explain_ranking.py"
SHADOW_FIT = "tests/unit/test_shadows.py::test_fit_is_the_box_of_the_corners_not_their_mean"
SHADOW_FIT_RADIUS = "tests/unit/test_shadows.py::test_fit_radius_is_the_half_diagonal_of_the_box"
COURSE_AVERAGE = "tests/unit/test_course_reference.py::" \
    "test_gouraud_average_normals_are_the_unit_faces_normals_summed"


def _mistake(name: str) -> tuple[str, ...]:
    """The reference's test of one catalogue mistake (and its pairs)."""
    return (COURSE_REF, "-k", f"mistake_variant and {name}")


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str
    original: str
    mutated: str
    tests: tuple[str, ...]  # pytest arguments: test files, or "-k", "expr"
    reason: str

    @property
    def independent(self) -> bool:
        """Written from the contract and the code without reading the tests (issue 17):
        the names that start with "I-"; the others are curated with the tests."""
        return self.name.startswith(INDEPENDENT_PREFIX)


INDEPENDENT_PREFIX = "I-"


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
           "g = min(max((gp[k, 0] * di + gp[k, 1]) * s, 0.0), 1.0)",
           "g = min(max((gp[k, 0] * di + gp[k, 1]), 0.0), 1.0)",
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
           "                        sr += lk[L_R] * h", "                        sr += h",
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
           "g = min(max((gp[k, 0] * di + gp[k, 1]) * s, 0.0), 1.0) * vis[k]",
           "g = min(max((gp[k, 0] * di + gp[k, 1]) * s, 0.0), 1.0)",
           (SHADOWS, "-k", "under_the_sphere"), "Gouraud objects ignore their shadows"),
    Mutant("shadow-gouraud-highlight", "cpu_raster/fragment.py",
           "h = (gp[n_lights + 3 + j, 0] * di + gp[n_lights + 3 + j, 1]) * s * vis[k]",
           "h = (gp[n_lights + 3 + j, 0] * di + gp[n_lights + 3 + j, 1]) * s",
           (SHADOWS, "-k", "gouraud_highlight"),
           "a shadowing light's Gouraud highlight shows in its own shadow"),
    Mutant("shadow-flat-unshadowed", "cpu_raster/fragment.py",
           "pl.face_center, u.eye, obj.ns, obj.highlights,\n"
           "                                          shadow)",
           "pl.face_center, u.eye, obj.ns, obj.highlights,\n"
           "                                          LIT)",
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
    # ---- independent mutants (issue 17): written from the contract and the code,
    # without reading the tests
    # (names start with "I-"; `--independent` selects them and reports their score apart)
    # ............................................................ rasterlab/shadow.py: the fit
    Mutant("I-shadow-fit-center", "rasterlab/shadow.py",
           "center = (lo + hi) / 2.0", "center = (hi - lo) / 2.0",
           (SHADOWS, SHADOWS_GPU),
           "the shadow map is centred on the box's half size, not its center"),
    Mutant("I-shadow-fit-eye-distance", "rasterlab/shadow.py",
           "EYE_DISTANCE = 2.0", "EYE_DISTANCE = 1.0",
           (SHADOWS, SHADOWS_GPU),
           "the light's eye at c - r l: the near plane (0.5 r) clips casters"),
    Mutant("I-shadow-ortho-depth-offset", "rasterlab/shadow.py",
           "m[2, 3] = -(far + near) / (far - near)", "m[2, 3] = (far + near) / (far - near)",
           (SHADOWS, SHADOWS_GPU),
           "glOrtho's depth offset with the wrong sign: every depth leaves [0, 1]"),
    Mutant("I-shadow-texel-depth-far", "rasterlab/shadow.py",
           "return 2.0 / (size * (FAR - NEAR))", "return 2.0 / (size * FAR)",
           (SHADOWS, SHADOWS_GPU),
           "texel_depth over the far distance, not the depth range (2 / (3 S))"),
    Mutant("I-shadow-up-most-aligned", "rasterlab/shadow.py",
           "up[int(np.argmin(np.abs(direction)))] = 1.0",
           "up[int(np.argmax(np.abs(direction)))] = 1.0",
           (SHADOWS, SHADOWS_GPU),
           "the light's up vector is the axis most aligned with it (parallel for an axis light)"),
    # ............................................................ rasterlab/prepare.py: lights, MTL
    Mutant("I-light-shadow-index-is-light-index", "rasterlab/prepare.py",
           "rows[k, LIGHT_SHADOW] = float(shadow)", "rows[k, LIGHT_SHADOW] = float(k)",
           (LIGHTS, SHADOWS, CONFORMANCE, LIGHT_REF),
           "shadow map index = light index: wrong past a non-shadowing light"),
    Mutant("I-shadow-owners-drop-first", "rasterlab/prepare.py",
           "lit = np.flatnonzero(idx >= 0)", "lit = np.flatnonzero(idx > 0)",
           (SHADOWS, LIGHTS, SHADOWS_GPU),
           "shadow map 0 has no owner light (its matrix is not made)"),
    Mutant("I-light-intensity-ignored", "rasterlab/prepare.py",
           "np.asarray(src.color, np.float64) / 255.0 * src.intensity",
           "np.asarray(src.color, np.float64) / 255.0",
           (LIGHTS, TWINS_LIGHTS), "a light's radiance ignores its intensity"),
    Mutant("I-light-headlight-reversed", "rasterlab/prepare.py",
           "src.direction if src.direction is not None else headlight,",
           "src.direction if src.direction is not None else -headlight,",
           (LIGHTS, EXACT, "tests/unit/test_prepare_arrays.py"),
           "a directional light without a direction travels toward the camera"),
    Mutant("I-mtl-ka-zero-counts", "rasterlab/prepare.py",
           "if main is not None and main.ka is not None and max(main.ka) > 0.0:",
           "if main is not None and main.ka is not None and max(main.ka) >= 0.0:",
           (LIGHTS, "tests/unit/test_prepare_arrays.py"),
           "'Ka 0 0 0' makes the ambient term black"),
    Mutant("I-mtl-specular-map-alone-ks-zero", "rasterlab/prepare.py",
           "ks = (1.0, 1.0, 1.0) if specular_map is not None else (0.0, 0.0, 0.0)",
           "ks = (0.0, 0.0, 0.0) if specular_map is not None else (0.0, 0.0, 0.0)",
           (LIGHTS, TWINS_LIGHTS), "a specular map without Ks / specular gives no highlight"),
    Mutant("I-mtl-ns-default", "rasterlab/prepare.py",
           "ns = main.ns if main is not None and main.ns is not None else 32.0",
           "ns = main.ns if main is not None and main.ns is not None else 10.0",
           (LIGHTS, SCENE), "the default shininess is not 32"),
    Mutant("I-mtl-map-ks-reads-map-kd", "rasterlab/prepare.py",
           "map_ks = main.map_ks", "map_ks = main.map_kd",
           (LIGHTS, OBJ), "the MTL's map_Kd used as the specular map"),
    Mutant("I-mtl-kd-times-texture", "rasterlab/prepare.py",
           "if texture is None and main is not None:  # untextured",
           "if main is not None:  # untextured",
           (MTL_VALUES, EXACT, OBJ, "tests/unit/test_prepare_arrays.py"),
           "Kd multiplies a textured object's texture too"),
    # ............................................................ rasterlab/obj.py: MTL
    Mutant("I-mtl-ns-unclamped", "rasterlab/mtl.py",
           "return min(max(ns, 0.0), MAX_SHININESS)", "return ns",
           (OBJ, LIGHTS), "Ns outside 0..10000 is warned about but not clamped"),
    Mutant("I-mtl-color-bgr", "rasterlab/mtl.py",
           "return (v[0], v[0], v[0]) if len(v) == 1 else (v[0], v[1], v[2])",
           "return (v[0], v[0], v[0]) if len(v) == 1 else (v[2], v[1], v[0])",
           (OBJ, LIGHTS), "Kd / Ks / Ka read as b g r"),
    # ............................................................ rasterlab/course.py
    Mutant("I-course-average-area-weighted", "rasterlab/course.py",
           "np.add.at(acc, faces[:, k], unit)", "np.add.at(acc, faces[:, k], n)",
           (COURSE_REF, "tests/unit/test_course_scene.py"),
           "course averaged normals sum the raw cross products, not the unit normals"),
    Mutant("I-course-average-normal-inward", "rasterlab/course.py",
           "n = np.cross(v1 - v2, v1 - v0)\n    length",
           "n = np.cross(v1 - v0, v1 - v2)\n    length",
           (COURSE_REF, "tests/unit/test_course_scene.py"),
           "course averaged normals point inward (the cross product's operands swapped)"),
    Mutant("I-course-default-light", "rasterlab/course.py",
           "else (0.0, 0.0, 1.0)", "else (0.0, 0.0, -1.0)",
           (COURSE_DEFAULTS, COURSE_REF, "tests/unit/test_course_scene.py"),
           "the labs' default light l = [0, 0, 1] reversed"),
    Mutant("I-course-missing-uv-index-zero", "rasterlab/course.py",
           "uv[np.asarray(mesh.face_uv) < 0] = 0.0", "uv[np.asarray(mesh.face_uv) <= 0] = 0.0",
           (COURSE_DEFAULTS, COURSE_REF, "tests/unit/test_course_scene.py"),
           "the corners that use vt 1 get uv (0, 0) too"),
    Mutant("I-course-one-based-no-wrap", "rasterlab/course.py",
           "return (index + 1) % count", "return np.minimum(index + 1, count - 1)",
           (EXPLAIN, COURSE_REF),
           "one-based-indices: the last index clamps instead of wrapping to the first"),
    Mutant("I-course-usual-ry-flipped", "rasterlab/course.py",
           "math.sin(b), math.cos(c), sign * math.sin(c))",
           "sign * math.sin(b), math.cos(c), sign * math.sin(c))",
           (EXPLAIN, COURSE_ROTATION, COURSE_REF),
           "rotation-transposed also turns Ry the other way"),
    Mutant("I-course-pixel-centers-not-raster", "rasterlab/check/catalogue.py",
           '"zbuffer-reversed",\n                   "pixel-centers")', '"zbuffer-reversed")',
           (EXPLAIN,),
           "explain's pixel-centers variant is drawn as the correct render (wrong stage)"),
    # ............................................................ rasterlab/check/explain.py
    Mutant("I-explain-match-threshold", "rasterlab/check/explain.py",
           "MATCH_BAD_FRACTION = 0.005", "MATCH_BAD_FRACTION = 0.05",
           (EXPLAIN_RANKING,), "a match allows 5% bad pixels, not 0.5%"),
    Mutant("I-explain-rank-mean-first", "rasterlab/check/explain.py",
           "return (not through[k], metrics[k][0], metrics[k][1], _order(members[k][0]))",
           "return (not through[k], metrics[k][1], metrics[k][0], _order(members[k][0]))",
           (EXPLAIN_RANKING,), "variants ranked by mean difference before the bad fraction"),
    Mutant("I-explain-tie-more-mistakes", "rasterlab/check/explain.py",
           "return (len(names), [MISTAKES.index(n) for n in names])",
           "return (-len(names), [MISTAKES.index(n) for n in names])",
           (EXPLAIN,),
           "a tie goes to the variant with more mistakes (the correct render loses ties)"),
    Mutant("I-explain-pairs-skip-neighbour", "rasterlab/check/catalogue.py",
           "for b in bits[i + 1:]]", "for b in bits[i + 2:]]",
           (EXPLAIN,),
           "pairs of neighbouring mistakes in the catalogue are never rendered (120, not 136)"),
    Mutant("I-explain-mean-per-pixel", "rasterlab/check/explain.py",
           "total / (3 * n) if n else 0.0", "total / n if n else 0.0",
           (EXPLAIN_RANKING,),
           "explain's mean difference is per pixel, not per channel (3x compare's)"),
    Mutant("I-explain-same-picture-has-best", "rasterlab/check/explain.py",
           "same = [e for e in ranking[1:] if e.picture == 0 and not e.bits & hidden]",
           "same = [e for e in ranking if e.picture == 0 and not e.bits & hidden]",
           (EXPLAIN_RANKING,), "same_picture lists the best variant itself"),
    # ............................................................ rasterlab/cache.py
    Mutant("I-cache-mesh-evict-newest", "rasterlab/cache.py",
           "_meshes.popitem(last=False)", "_meshes.popitem(last=True)",
           (CACHE,), "a full mesh cache drops the mesh just read, not the least recently used"),
    Mutant("I-cache-mesh-hit-not-recent", "rasterlab/cache.py",
           "if key in _meshes:\n                _meshes.move_to_end(key)",
           "if key in _meshes:\n                pass",
           (CACHE,), "a mesh cache hit does not make the mesh recently used (FIFO, not LRU)"),
    Mutant("I-cache-first-mtl-unchecked", "rasterlab/cache.py",
           "for s in hit[0][1:])", "for s in hit[0][2:])",
           (CACHE,), "a change to the OBJ's first MTL file is not noticed"),
    Mutant("I-cache-prepared-one", "rasterlab/cache.py",
           "while len(_prepared) > MAX_PREPARED:", "while len(_prepared) >= MAX_PREPARED:",
           (CACHE,), "the prepared-scene cache keeps MAX_PREPARED - 1 scenes"),
    # ............................................................ rasterlab/check/compare.py
    Mutant("I-compare-rms-is-mse", "rasterlab/check/compare.py",
           "rms=math.sqrt(mse),", "rms=mse,",
           (COMPARE,), "rms reported without the square root"),
    Mutant("I-compare-heatmap-ramp", "rasterlab/check/compare.py",
           "t = (per_pixel[bad].astype(np.float64) - max_diff) / (dmax - max_diff)",
           "t = (per_pixel[bad].astype(np.float64) - max_diff) / dmax",
           (COMPARE,), "the heat map's worst pixel is not pure red"),
    Mutant("I-compare-coverage-fraction", "rasterlab/check/compare.py",
           "cov_fraction = cov / n if n else 0.0", "cov_fraction = cov / (3 * n) if n else 0.0",
           (COMPARE,), "the coverage fraction counted over channels, not pixels"),
    # ............................................................ rasterlab/transform.py
    Mutant("I-transform-euler-order", "rasterlab/transform.py",
           "r = rotation_z(rz) @ rotation_y(ry) @ rotation_x(rx)",
           "r = rotation_x(rx) @ rotation_y(ry) @ rotation_z(rz)",
           (TRANSFORM, EXACT), "the model rotation applies z first, x last"),
    # ............................................................ cpu_raster/fragment.py: lights
    Mutant("I-cpu-fourth-light-row", "cpu_raster/fragment.py",
           "acc = _one_light(acc, lights[3], n, unit,", "acc = _one_light(acc, lights[2], n, unit,",
           (LIGHTS, LIGHT_REF), "the fourth light is drawn with the third's row"),
    Mutant("I-cpu-sixth-light-shadow", "cpu_raster/fragment.py",
           "lights[5], n, unit, nn, p, e, model, ns, highlights, shadow[5])",
           "lights[5], n, unit, nn, p, e, model, ns, highlights, shadow[4])",
           (LIGHTS, SHADOWS, LIGHT_REF), "the sixth light takes the fifth light's shadow factor"),
    Mutant("I-cpu-eighth-light-skipped", "cpu_raster/fragment.py",
           "if n_lights > 7:", "if n_lights > 8:",
           (LIGHTS, LIGHT_REF), "the eighth light is never added (Phong and flat)"),
    Mutant("I-cpu-specular-map-green", "cpu_raster/fragment.py",
           "ks[1] * spec_texel[1]", "ks[1] * spec_texel[0]",
           (LIGHTS, SHADING, LIGHT_REF), "the specular map's green channel read from its red"),
    Mutant("I-cpu-shadow-vis-map-index", "cpu_raster/fragment.py",
           "vis[k] = shadow_factor(", "vis[j] = shadow_factor(",
           (SHADOWS, LIGHTS, LIGHT_REF),
           "shadow map j darkens light j, not the light it belongs to"),
    Mutant("I-cpu-shadow-bias-map-index", "cpu_raster/fragment.py",
           "(radiance[k, R_DIR_X], radiance[k, R_DIR_Y],\n"
           "                                                radiance[k, R_DIR_Z]), u.texel_depth)",
           "(radiance[j, R_DIR_X], radiance[j, R_DIR_Y],\n"
           "                                                radiance[j, R_DIR_Z]), u.texel_depth)",
           (SHADOWS, LIGHT_REF), "the bias of shadow map j uses light j's direction"),
    Mutant("I-cpu-gouraud-shadow-spec-vis", "cpu_raster/fragment.py",
           "* s * vis[k]", "* s * vis[j]",
           (SHADOWS, LIGHTS, LIGHT_REF),
           "a Gouraud shadowing highlight takes the shadow of light j, not of map j's light"),
    Mutant("I-cpu-gouraud-first-map-unshadowed", "cpu_raster/fragment.py",
           "if lk[L_SHADOW] >= 0.0:", "if lk[L_SHADOW] > 0.0:",
           (SHADOWS, LIGHTS, LIGHT_REF),
           "the highlight of shadow map 0's light is summed unshadowed (Gouraud)"),
    Mutant("I-cpu-attenuation-l-q-swapped", "cpu_raster/fragment.py",
           "a = attenuation((lk[L_ATT_C], lk[L_ATT_L], lk[L_ATT_Q]),",
           "a = attenuation((lk[L_ATT_C], lk[L_ATT_Q], lk[L_ATT_L]),",
           (LIGHTS, LIGHT_REF), "a point light's linear and quadratic attenuation swapped"),
    Mutant("I-cpu-highlight-eye-reversed", "cpu_raster/fragment.py",
           "        e = normalize3((eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]))\n    acc",
           "        e = normalize3((p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]))\n    acc",
           (LIGHTS, SHADING, LIGHT_REF),
           "Phong / flat highlights with the vector from the eye, not to it"),
    Mutant("I-cpu-ambient-ka-dropped", "cpu_raster/render.py",
           "np.array([o.ambient_color for o in objs], np.float64) * float(prep.ambient),",
           "np.ones((len(objs), 3), np.float64) * float(prep.ambient),",
           (LIGHTS, SHADING), "the CPU ignores the MTL's Ka"),
    Mutant("I-cpu-shadow-bias-signed", "cpu_raster/shading.py",
           "c = abs(n[0] * l[0] + n[1] * l[1] + n[2] * l[2])",
           "c = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2])",
           (SHADOWS, SHADING),
           "cos θ signed: lit faces (n·l < 0) always get the capped slope bias"),
    # ............................................................ cpu_raster/course.py
    Mutant("I-course-perspective-correct-times-z", "cpu_raster/course.py",
           "q0 = l0 / vz[faces[f, 0]]", "q0 = l0 * vz[faces[f, 0]]",
           (EXPLAIN, COURSE_REF), "perspective-correct variant weights corner 0 by z, not 1/z"),
    Mutant("I-course-uv-swapped-col-scale", "cpu_raster/course.py",
           "col = course_texel(th * tv, tw)", "col = course_texel(tw * tv, tw)",
           (EXPLAIN, COURSE_REF),
           "uv-swapped reads tex[int(w u), int(w v)] (wrong scale of the column)"),
    Mutant("I-course-bresenham-half-step", "cpu_raster/course.py",
           "derror -= 2 * (x1 - x0)", "derror -= (x1 - x0)",
           (COURSE_REF, "tests/unit/test_course_examples.py"),
           "Bresenham's error loses dx, not 2 dx, per step"),
    Mutant("I-course-zbuffer-reversed-init", "cpu_raster/course.py",
           "-np.inf if zmode == Z_GREATER else np.inf", "np.inf",
           (EXPLAIN, COURSE_REF), "zbuffer-reversed starts at +inf: nothing is ever drawn"),
    Mutant("I-course-flat-instead-gouraud-only", "cpu_raster/course.py",
           "if mode != FLAT and (flags & FLAT_INSTEAD):",
           "if mode == GOURAUD and (flags & FLAT_INSTEAD):",
           (EXPLAIN, COURSE_REF), "flat-instead-of-gouraud leaves Phong objects smooth"),
    Mutant("I-course-distance-bad-ge", "cpu_raster/course.py",
           "if dmax > max_diff:", "if dmax >= max_diff:",
           (EXPLAIN_RANKING,),
           "explain's bad pixels include those off by exactly MAX_DIFF (compare's are >)"),
    # ............................................................ shaders / gpu_ref
    Mutant("I-glsl-shadow-vis-map-index", "shaders/mesh.frag",
           "vis[k] = shadow_factor(j, v_world,", "vis[j] = shadow_factor(j, v_world,",
           (LIGHT_REF_GPU, SHADOWS_GPU, CONFORMANCE),
           "GPU: shadow map j darkens light j, not its own light"),
    Mutant("I-glsl-specular-map-bgr", "shaders/mesh.frag",
           "ks = ks * texture(u_specular_map, v_uv).rgb;",
           "ks = ks * texture(u_specular_map, v_uv).bgr;",
           (LIGHT_REF_GPU, TWINS_LIGHTS, CONFORMANCE, GPU_RENDER),
           "GPU: a colored specular map read as b g r"),
    Mutant("I-glsl-gouraud-shadow-spec-map-index", "shaders/mesh.frag",
           "specular += u_light_radiance[k] * (v_shadow_specular[j] * vis[k]);",
           "specular += u_light_radiance[k] * (v_shadow_specular[j] * vis[j]);",
           (LIGHT_REF_GPU, SHADOWS_GPU, CONFORMANCE),
           "GPU: a Gouraud shadowing highlight takes light j's shadow"),
    Mutant("I-glsl-vert-first-map-unshadowed", "shaders/mesh.vert",
           "if (u_light_shadow[k] >= 0) {", "if (u_light_shadow[k] > 0) {",
           (LIGHT_REF_GPU, SHADOWS_GPU, CONFORMANCE),
           "GPU: shadow map 0's light's Gouraud highlight is unshadowed"),
    Mutant("I-glsl-three-lights-only", "shaders/mesh.frag",
           "for (int k = 0; k < LIGHT_COUNT; ++k) {\n        vec3 l = light_direction",
           "for (int k = 0; k < min(LIGHT_COUNT, 3); ++k) {\n        vec3 l = light_direction",
           (LIGHT_REF_GPU, TWINS_LIGHTS, CONFORMANCE, GPU_RENDER),
           "GPU: lights past the third are dropped (Phong, flat)"),
    Mutant("I-glsl-attenuation-l-q-swapped", "shaders/lighting.glsl",
           "return 1.0 / (att.x + att.y * d + att.z * d * d);",
           "return 1.0 / (att.x + att.z * d + att.y * d * d);",
           (TWINS_LIGHTS, TWINS), "GPU: linear and quadratic attenuation swapped"),
    Mutant("I-glsl-course-row-scale", "shaders/course.frag",
           "int row = course_texel(float(size.y) * v_uv.y, size.y);",
           "int row = course_texel(float(size.x) * v_uv.y, size.y);",
           (COURSE_TWINS, "tests/gpu/test_course_gpu.py"),
           "GPU course: texel row scaled by the width"),
    Mutant("I-gpu-ambient-ka-dropped", "gpu_ref/render.py",
           "for x in obj.ambient_color))", "for x in (1.0, 1.0, 1.0)))",
           (GPU_RENDER, CONFORMANCE, TWINS_LIGHTS), "GPU ignores the MTL's Ka"),
    Mutant("I-gpu-shadow-owner-is-map-index", "gpu_ref/render.py",
           '_set_array(prog, "u_shadow_light", shadow_owners(rows).astype(np.int32))',
           '_set_array(prog, "u_shadow_light", np.arange(n, dtype=np.int32))',
           (LIGHT_REF_GPU, SHADOWS_GPU, CONFORMANCE), "GPU: map j belongs to light j"),
    Mutant("I-gpu-highlights-red-only", "gpu_ref/render.py",
           'bool(np.any(obj.specular > 0.0))', 'bool(obj.specular[0] > 0.0)',
           (LIGHT_REF_GPU, CONFORMANCE, GPU_RENDER, TWINS_LIGHTS),
           "GPU: a ks without red gives no highlight"),
    Mutant("I-gpu-course-no-half-pixel", "gpu_ref/course.py",
           "2.0 * (prep.cx + 0.5 + pad) / w - 1.0", "2.0 * (prep.cx + pad) / w - 1.0",
           ("tests/gpu/test_course_gpu.py", COURSE_TWINS),
           "GPU course: x sampled at pixel centers (u + 1/2)"),
    # ------------------------------------------- issue 17: the independent light reference
    # (tests/light_reference.py): lights past the third, shadowing lights that are not
    # first, specular maps whose channels differ
    Mutant("light-ref-cpu-spec-map-channel", "cpu_raster/fragment.py",
           "ks = (ks[0] * spec_texel[0], ks[1] * spec_texel[1], ks[2] * spec_texel[2])",
           "ks = (ks[0] * spec_texel[0], ks[1] * spec_texel[0], ks[2] * spec_texel[0])",
           (LIGHT_REF,), "the CPU reads the specular map's red channel for all three"),
    Mutant("light-ref-glsl-spec-map-rrr", "shaders/mesh.frag",
           "ks = ks * texture(u_specular_map, v_uv).rgb;",
           "ks = ks * texture(u_specular_map, v_uv).rrr;",
           (LIGHT_REF_GPU,), "the GPU reads the specular map's red channel for all three"),
    Mutant("light-ref-cpu-fourth-light", "cpu_raster/fragment.py",
           "acc = _one_light(acc, lights[3], n, unit, nn, p, e, model, ns, highlights, "
           "shadow[3])",
           "acc = _one_light(acc, lights[2], n, unit, nn, p, e, model, ns, highlights, "
           "shadow[3])",
           (LIGHT_REF,), "the CPU's light loop lights the 4th light with the 3rd's row"),
    Mutant("light-ref-glsl-shadow-of-map-j", "shaders/mesh.frag",
           "        vis[k] = shadow_factor(j, v_world,",
           "        vis[j] = shadow_factor(j, v_world,",
           (LIGHT_REF_GPU,), "the GPU shadows light j with map j, not map j's light"),
    Mutant("light-ref-glsl-bias-light", "shaders/mesh.frag",
           "shadow_bias(v_face_normal, u_light_direction[k], u_texel_depth));",
           "shadow_bias(v_face_normal, u_light_direction[j], u_texel_depth));",
           (LIGHT_REF_GPU,), "the GPU's bias of map j from light j's direction"),
    Mutant("light-ref-cpu-shadow-of-map-j", "cpu_raster/fragment.py",
           "vis[k] = shadow_factor(smaps, j, m, pw, u.shadow_size, bias)",
           "vis[j] = shadow_factor(smaps, j, m, pw, u.shadow_size, bias)",
           (LIGHT_REF,), "the CPU shadows light j with map j, not map j's light"),
    Mutant("light-ref-cpu-bias-light", "cpu_raster/fragment.py",
           "bias = shadow_bias(pl.face_normal, (radiance[k, R_DIR_X], radiance[k, R_DIR_Y],\n"
           "                                                radiance[k, R_DIR_Z]), u.texel_depth)",
           "bias = shadow_bias(pl.face_normal, (radiance[j, R_DIR_X], radiance[j, R_DIR_Y],\n"
           "                                                radiance[j, R_DIR_Z]), u.texel_depth)",
           (LIGHT_REF,), "the CPU's bias of map j from light j's direction"),
    # ------------------------------------------------------------------ issue 17, items 2-4
    # explain's distance, ranking and match bound (tests/unit/test_explain_ranking.py)
    Mutant("explain-max-diff-x10", "rasterlab/check/explain.py",
           "MAX_DIFF = 2  #", "MAX_DIFF = 20  #",
           (EXPLAIN_RANKING,), "a pixel is bad only above 20, not 2"),
    Mutant("explain-match-bound-x10", "rasterlab/check/explain.py",
           "MATCH_BAD_FRACTION = 0.005", "MATCH_BAD_FRACTION = 0.05",
           (EXPLAIN_RANKING,), "a match allows 5% bad pixels, not 0.5%"),
    Mutant("explain-match-bound-strict", "rasterlab/check/explain.py",
           "if best.bad_fraction > bound:",
           "if best.bad_fraction >= bound:",
           (EXPLAIN_RANKING,), "exactly 0.5% bad pixels is no match"),
    Mutant("explain-rank-mean-first", "rasterlab/check/explain.py",
           "metrics[k][0], metrics[k][1], _order(members[k][0]))",
           "metrics[k][1], metrics[k][0], _order(members[k][0]))",
           (EXPLAIN_RANKING,), "variants ranked by mean difference before bad fraction"),
    Mutant("explain-distance-ge", "cpu_raster/course.py",
           "if dmax > max_diff:", "if dmax >= max_diff:",
           (EXPLAIN_RANKING,), "explain's own distance counts a difference of 2 as bad"),
    # the shadow map's fit (docs/contract.md §8)
    Mutant("shadow-fit-center-mean", "rasterlab/shadow.py",
           "center = (lo + hi) / 2.0", "center = pts.mean(axis=0).astype(np.float64)",
           (SHADOW_FIT,), "the map centered on the corners' mean, not their box's center"),
    Mutant("shadow-fit-radius-farthest", "rasterlab/shadow.py",
           "radius = float(np.linalg.norm(hi - lo) / 2.0)",
           "radius = float(np.linalg.norm(pts - center, axis=1).max())",
           (SHADOW_FIT_RADIUS,), "the radius is the farthest corner's distance, not the "
           "box's half diagonal"),
    # the mesh and image caches (rasterlab/cache.py)
    Mutant("cache-mesh-evicts-newest", "rasterlab/cache.py",
           "_meshes.popitem(last=False)", "_meshes.popitem(last=True)",
           (CACHE,), "past MAX_MESHES the newest mesh is evicted, not the oldest"),
    Mutant("cache-image-evicts-newest", "rasterlab/cache.py",
           "_images.popitem(last=False)", "_images.popitem(last=True)",
           (CACHE,), "past MAX_IMAGES the newest image is evicted, not the oldest"),
    Mutant("cache-prepared-evicts-newest", "rasterlab/cache.py",
           "_prepared.popitem(last=False)", "_prepared.popitem(last=True)",
           (CACHE,), "past MAX_PREPARED the newest scene is evicted, not the oldest"),
    Mutant("cache-mesh-hit-not-refreshed", "rasterlab/cache.py",
           "            if key in _meshes:\n                _meshes.move_to_end(key)\n",
           "            if key in _meshes:\n                pass\n",
           (CACHE,), "a mesh used again is still evicted first (FIFO, not LRU)"),
    # course mode: averaged normals (SPEC §7) and one break of each catalogue mistake,
    # caught by the lab-formula reference with the mistake written in
    # (tests/unit/test_course_reference.py)
    Mutant("course-average-area-weighted", "rasterlab/course.py",
           "np.add.at(acc, faces[:, k], unit)", "np.add.at(acc, faces[:, k], n)",
           (COURSE_AVERAGE,), "averaged normals weighted by the faces' areas"),
    Mutant("mistake-no-final-flip-rotates", "cpu_raster/course.py",
           '    if not mistakes & BIT["no-final-flip"]:\n        out = out[::-1]\n',
           '    out = out[::-1] if not mistakes & BIT["no-final-flip"] else out[::-1, ::-1]\n',
           _mistake("no-final-flip"), "no-final-flip turns the picture by 180 degrees"),
    Mutant("mistake-texture-not-flipped-off-by-one", "cpu_raster/course.py",
           "row = th - 1 - row", "row = max(th - 2 - row, 0)",
           _mistake("texture-not-flipped"), "the unflipped texture read one row off"),
    Mutant("mistake-uv-swapped-column", "cpu_raster/course.py",
           "col = course_texel(th * tv, tw)", "col = course_texel(tw * tv, tw)",
           _mistake("uv-swapped"), "uv-swapped's column index int(w v), not int(h v)"),
    Mutant("mistake-transposed-square-right", "cpu_raster/course.py",
           "out[:m, :m] = np.swapaxes(buf[:m, :m], 0, 1)",
           "out[:m, w - m:] = np.swapaxes(buf[:m, :m], 0, 1)",
           _mistake("transposed"), "the transposed square put at the right edge"),
    Mutant("mistake-cull-inverted-draws-all", "rasterlab/course.py",
           'keep &= (nz > 0.0) if mistakes & BIT["cull-inverted"] else (nz < 0.0)',
           'keep &= (nz != 0.0) if mistakes & BIT["cull-inverted"] else (nz < 0.0)',
           _mistake("cull-inverted"), "cull-inverted draws the front faces too"),
    Mutant("mistake-no-culling-wrong-bit", "rasterlab/course.py",
           'if prep.cull and not mistakes & BIT["no-culling"]:',
           'if prep.cull and not mistakes & BIT["cull-inverted"]:',
           _mistake("no-culling"), "no-culling still culls (the switch reads another bit)"),
    Mutant("mistake-no-zbuffer-reversed", "cpu_raster/course.py",
           '    if mistakes & BIT["no-zbuffer"]:\n        zmode = Z_NONE',
           '    if mistakes & BIT["no-zbuffer"]:\n        zmode = Z_GREATER',
           _mistake("no-zbuffer"), "no-zbuffer keeps the farthest fragment"),
    Mutant("mistake-zbuffer-reversed-starts-at-inf", "cpu_raster/course.py",
           "zbuf = np.full((h, w), -np.inf if zmode == Z_GREATER else np.inf)",
           "zbuf = np.full((h, w), np.inf)",
           _mistake("zbuffer-reversed"), "the reversed z-buffer starts at +inf: nothing drawn"),
    Mutant("mistake-light-sign-not-gouraud", "cpu_raster/course.py",
           "inten = sign * (l0 * corner_cos[f, 0]", "inten = -(l0 * corner_cos[f, 0]",
           _mistake("light-sign"), "Gouraud keeps -cos under light-sign"),
    Mutant("mistake-no-clamp-mirrors", "cpu_raster/course.py",
           "return int(value) & 255", "return abs(int(value)) & 255",
           _mistake("no-clamp"), "no-clamp mirrors negative values instead of wrapping"),
    Mutant("mistake-unnormalized-divides-by-l", "cpu_raster/course.py",
           "    if not normalized:\n        return d\n",
           "    if not normalized:\n        return d / math.sqrt(lx * lx + ly * ly + lz * lz)\n",
           _mistake("unnormalized-normals"), "unnormalized-normals still divides by |l|"),
    Mutant("mistake-flat-instead-not-phong", "cpu_raster/course.py",
           "if mode != FLAT and (flags & FLAT_INSTEAD):",
           "if mode == GOURAUD and (flags & FLAT_INSTEAD):",
           _mistake("flat-instead-of-gouraud"), "Phong keeps its normals under "
           "flat-instead-of-gouraud"),
    Mutant("mistake-uv-by-normal-index", "rasterlab/course.py",
           "idx = _shift(mesh.face_pos, nv, one_based) % nt",
           "idx = _shift(mesh.face_nrm, len(mesh.normals), one_based) % nt",
           _mistake("vertex-index-for-uv"), "vt looked up with the vn index, not the v index"),
    Mutant("mistake-one-based-previous", "rasterlab/course.py",
           "return (index + 1) % count", "return (index - 1) % count",
           _mistake("one-based-indices"), "one-based-indices takes the previous element"),
    Mutant("mistake-rotation-transposed-normals", "rasterlab/course.py",
           "n = apply_rotation(r, mesh.normals)[",
           "n = apply_rotation(lab_rotation(obj.rotate), mesh.normals)[",
           _mistake("rotation-transposed"), "rotation-transposed turns the normals by the "
           "labs' R"),
    Mutant("mistake-pixel-centers-minus-half", "cpu_raster/course.py",
           "                x = xi + offset\n", "                x = xi - offset\n",
           _mistake("pixel-centers"), "pixel-centers samples at x - 0.5"),
    Mutant("mistake-perspective-correct-corner", "cpu_raster/course.py",
           "q2 = l2 / vz[faces[f, 2]]", "q2 = l2 / vz[faces[f, 1]]",
           _mistake("perspective-correct"), "perspective-correct divides l2 by z1"),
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
    parser.add_argument("--independent", action="store_true",
                        help=f"only the independent mutants (names {INDEPENDENT_PREFIX}*, "
                        "written without reading the tests); their score is always "
                        "reported apart")
    args = parser.parse_args(argv)
    mutants = select(MUTANTS, args.pattern)
    if args.independent:
        mutants = [m for m in mutants if m.independent]
    if args.list:
        for m in mutants:
            path = ROOT / m.file
            found = path.read_text(encoding="utf-8").count(m.original) if path.is_file() else 0
            state = "" if found == 1 else f"  [stale: original found {found} times]"
            print(f"{m.name:32s} {m.file:32s} {' '.join(m.tests)}{state}\n    {m.reason}")
        stale = sum(1 for m in mutants if not (ROOT / m.file).is_file()
                    or (ROOT / m.file).read_text(encoding="utf-8").count(m.original) != 1)
        n_ind = sum(m.independent for m in mutants)
        print(f"{len(mutants)} mutants ({n_ind} independent, {len(mutants) - n_ind} curated), "
              f"{stale} stale")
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
    for label, group in (("independent", [o for o in outcomes if o.mutant.independent]),
                         ("curated", [o for o in outcomes if not o.mutant.independent])):
        if group:
            killed = sum(o.result == "killed" for o in group)
            print(f"{label}: {killed}/{len(group)} killed")
    return 0 if counts["killed"] == len(outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
