"""The mutants' type and the test files they name (tools/mutants.py runs them)."""

from __future__ import annotations

from dataclasses import dataclass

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
ROW_LIGHTS = "tests/unit/test_row_lights.py"  # the table of pixels and light_sum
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
MAPS = "tests/unit/test_maps.py"
VIEWS = "tests/unit/test_views.py"
VIEWS_GPU = "tests/gpu/test_views_gpu.py"
OPENCV_GPU = "tests/gpu/test_opencv_gpu.py"
CONF_MAPS = "tests/unit/test_conformance_maps.py"
CLI_MAPS = "tests/unit/test_cli_maps.py"
CLI_MAPS_GPU = "tests/gpu/test_cli_maps_gpu.py"
DISTRIBUTED = "tests/unit/test_distributed.py"
KERNEL_CACHE = "tests/unit/test_kernel_cache.py"
API_CHECKS = "tests/unit/test_api_checks.py"
ROBUSTNESS = "tests/unit/test_robustness.py"
# the grader: its unit tests, and the acceptance corpus (slow: set
# RASTERLAB_CORPUS_DIR to a corpus written by `python -m tests.corpus.make_corpus DIR`)
TRUST = "tests/unit/test_trust.py"
GRADE = "tests/unit/test_grade.py"
HINTS_LUMA = "tests/unit/test_hints_luma.py"
CORPUS_VERDICTS = "tests/corpus/test_corpus_verdicts.py"


def mistake_test(name: str) -> tuple[str, ...]:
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
        """Written from the contract and the code without reading the tests:
        the names that start with "I-" (or "I2-", "I2k-", "I3k-", "I4k-", "I5b-", "I6b-",
        "I7b-": the later rounds'); the others are curated with the tests."""
        return self.name.startswith((INDEPENDENT_PREFIX, ROUND2_PREFIX, ROUND3_PREFIX,
                                     ROUND4_PREFIX, ROUND5_PREFIX, ROUND6_PREFIX,
                                     ROUND7_PREFIX))

    @property
    def round2(self) -> bool:
        """Of the fresh independent set written for this round's code (reported apart)."""
        return self.name.startswith(ROUND2_PREFIX)

    @property
    def round3(self) -> bool:
        """Of the independent set written for issue 26's speed work (reported apart)."""
        return self.name.startswith(ROUND3_PREFIX)

    @property
    def round5(self) -> bool:
        """Of the independent set written for the install's background compile (reported
        apart)."""
        return self.name.startswith(ROUND5_PREFIX)

    @property
    def round6(self) -> bool:
        """Of the independent set written for the compile's two locks (renders go on before
        the clipper's kernels) and its single-version kernels (reported apart)."""
        return self.name.startswith(ROUND6_PREFIX)

    @property
    def round7(self) -> bool:
        """Of the independent set written for the fragment kernel's helpers compiled first,
        the OBJ reader after the release and its general parser while the install compiles
        it (reported apart)."""
        return self.name.startswith(ROUND7_PREFIX)

    @property
    def round4(self) -> bool:
        """Of the independent set written for b96f7e9's table of light sums (reported apart)."""
        return self.name.startswith(ROUND4_PREFIX)


INDEPENDENT_PREFIX = "I-"
ROUND2_PREFIX = "I2"  # "I2-" the Python API, card, pages, CLI; "I2k-" the trace, kernels
ROUND5_PREFIX = "I5"  # "I5b-": the editable install's compile beside pip (build_lock)
ROUND6_PREFIX = "I6"  # "I6b-": the render's lock released before the clipper's kernels
ROUND7_PREFIX = "I7"  # "I7b-": the fragment kernel's helpers first, the OBJ reader after
ROUND3_PREFIX = "I3"  # "I3k-": issue 26's faster kernels
ROUND4_PREFIX = "I4"  # "I4k-": b96f7e9's light sums a table at a time (row_lights)
