"""Conformance cases left out for want of the shared models: each is named, with why, in
the log and the report (docs/conformance.md)."""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import pytest

import rasterlab.conformance.cases.base as cases_module
from rasterlab import cli
from rasterlab.conformance import runner as conformance
from rasterlab.conformance.cases import Skipped
from rasterlab.conformance.cases.course import course_cases
from rasterlab.conformance.cases.geometry import model_cases
from rasterlab.conformance.cases.lights import shadow_cases
from rasterlab.paths import models_dir

MODEL_CASES = {
    "model-spot": "spot/spot.obj",
    "model-spot-quads": "spot/spot_quadrangulated.obj",
    "model-spot-ngons": "spot/spot_control_mesh.obj",
    "model-bob": "bob/bob_tri.obj",
    "model-blub-quads": "blub/blub_quadrangulated.obj",
    "model-african-head": "african_head/african_head.obj",
    "course-model-african-head": "african_head/african_head.obj",
    "shadow-model-spot": "spot/spot_triangulated.obj",
}


def model_builders(work: Path, skipped: list[Skipped]) -> list[str]:
    """The names of the cases built by the three builders that use the shared models."""
    built = model_cases(skipped) + course_cases(work, skipped) + shadow_cases(skipped)
    return [c.name for c in built]


def test_an_empty_models_folder_skips_the_eight_model_cases(tmp_path, monkeypatch):
    empty = tmp_path / "models"
    empty.mkdir()
    monkeypatch.setenv("RASTERLAB_MODELS", str(empty))
    skipped: list[Skipped] = []
    built = model_builders(tmp_path, skipped)
    assert {s.name: s.reason for s in skipped} == {
        name: f"needs the shared model {rel}: not in {empty.resolve()}"
        for name, rel in MODEL_CASES.items()
    }
    assert not set(built) & set(MODEL_CASES)


def test_no_models_folder_says_where_it_was_looked_for(tmp_path, monkeypatch):
    monkeypatch.setattr(cases_module, "models_dir", lambda: None)
    skipped: list[Skipped] = []
    model_builders(tmp_path, skipped)
    assert sorted(s.name for s in skipped) == sorted(MODEL_CASES)
    assert all("../shared/models" in s.reason and "RASTERLAB_MODELS" in s.reason
               for s in skipped)


def test_with_the_models_nothing_is_skipped(tmp_path):
    if models_dir() is None:
        pytest.skip("../shared/models is not beside the checkout")
    skipped: list[Skipped] = []
    built = model_builders(tmp_path, skipped)
    assert skipped == []
    assert set(MODEL_CASES) <= set(built)


class _Backend:
    gl_renderer = "none (a stand-in: no case is drawn)"


@contextlib.contextmanager
def _no_backend(name):
    yield _Backend()


def test_the_log_the_summary_and_the_report_name_the_skipped(tmp_path, monkeypatch, capsys):
    def all_cases(work, skipped=None):
        skipped.extend([Skipped("model-bob", "needs the shared model bob/bob_tri.obj: x"),
                        Skipped("model-spot", "needs the shared model spot/spot.obj: x")])
        return []

    monkeypatch.setattr(conformance, "all_cases", all_cases)
    monkeypatch.setattr(conformance, "open_backend", _no_backend)
    assert cli.main(["conformance", "--out", str(tmp_path), "-k", "model-b*"]) == 0
    out, err = capsys.readouterr()
    assert "[skip] model-bob: needs the shared model bob/bob_tri.obj: x" in err
    assert "model-spot" not in err + out  # not selected by -k
    assert "0 passed, 0 failed, 1 skipped (model-bob" in out
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["summary"]["skipped"] == 1
    assert data["skipped"] == [{"name": "model-bob",
                                "reason": "needs the shared model bob/bob_tri.obj: x"}]
    page = (tmp_path / "report.html").read_text()
    assert "1 skipped" in page and "bob/bob_tri.obj" in page
