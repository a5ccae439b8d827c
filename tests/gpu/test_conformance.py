"""The conformance suite (rasterlab.conformance.cases) under pytest: every case on both backends,
judged by the same rule as ``rasterlab conformance``. On failure the case's cpu, gpu and
heat-map images are written to ``RASTERLAB_FAILURE_DIR`` (default ./image-failures)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from cpu_raster import CpuBackend
from gpu_ref import GpuBackend
from rasterlab.conformance.cases import all_cases
from rasterlab.conformance.runner import run_case
from rasterlab.paths import models_dir


def _case_names(tmp: Path) -> list[str]:
    return [c.name for c in all_cases(tmp)]


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    work = tmp_path_factory.mktemp("cases")
    return {c.name: c for c in all_cases(work)}


# collected once at import; the builders are cheap (meshes are made in memory)
_NAMES = _case_names(Path(os.environ.get("TMPDIR", "/tmp")))


@pytest.mark.parametrize("name", _NAMES)
def test_case(name, cases, renderer, tmp_path):
    case = cases[name]
    out = Path(os.environ.get("RASTERLAB_FAILURE_DIR", "image-failures")) / "conformance"
    res = run_case(case, CpuBackend(), GpuBackend(renderer), tmp_path)
    if not res.passed:
        out.mkdir(parents=True, exist_ok=True)
        for file in res.images.values():
            (out / file).write_bytes((tmp_path / file).read_bytes())
    m = res.metrics
    assert res.passed, (
        f"{name}: bad {m.bad_fraction:.4%} (max {case.tolerance.max_bad_fraction:.4%}), "
        f"coverage {m.coverage_fraction:.4%} (max {case.tolerance.max_coverage_fraction:.4%}),"
        f" checks {res.checks}; images in {out}"
    )


def test_model_cases_present():
    """The real-model cases run when ../shared/models is there; CI requires it."""
    names = [n for n in _NAMES if n.startswith("model-")]
    if models_dir() is None:
        if os.environ.get("RASTERLAB_REQUIRE_MODELS") == "1":
            pytest.fail("RASTERLAB_REQUIRE_MODELS=1 but ../shared/models is missing")
        pytest.skip("../shared/models is not beside the checkout")
    assert len(names) == 6, names
