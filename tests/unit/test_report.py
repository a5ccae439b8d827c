"""Tests for rasterlab.diff.report: report.html and report.json."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from rasterlab.diff.compare import compare_images
from rasterlab.diff.report import CaseResult, default_environment, write_report
from rasterlab.errors import RasterlabError

ENV = {"platform": "Linux-test", "python": "3.11.7", "numpy": "2.4.6", "gl": "llvmpipe <x>"}


def _cases() -> list[CaseResult]:
    a = np.zeros((4, 4, 3), np.uint8)
    b = a.copy()
    b[0, 0] = 9
    same = compare_images(a, a, background=(0, 0, 0))
    diff = compare_images(a, b, background=(0, 0, 0))
    tol = {"max_diff": 2, "max_bad_fraction": 0.001, "max_coverage_fraction": 0.0, "reason": ""}
    return [
        CaseResult(
            name="flat_cube",
            description="a flat-shaded cube",
            tolerance={**tol, "reason": "exact coverage rule & flat color"},
            metrics=same,
            passed=True,
            images={"cpu": "flat_cube-cpu.png", "gpu": "flat_cube-gpu.png", "heatmap": "h.png"},
            seconds={"cpu": 0.0123, "gpu": 0.25},
        ),
        CaseResult(
            name="<b>bold</b> case",
            description='quotes " and <script>alert(1)</script>',
            tolerance={**tol, "max_coverage_mismatch": 0, "reason": "texels <differ>"},
            metrics=diff,
            passed=False,
            images={"cpu": "my case.png"},
            seconds={"cpu": 1.5},
        ),
        CaseResult(
            name="crashed",
            description="the GPU renderer raised",
            tolerance=tol,
            metrics=None,
            passed=False,
            error="Traceback: ValueError <boom>",
        ),
    ]


def test_write_report_files(tmp_path) -> None:
    html_path, json_path = write_report(tmp_path / "out", _cases(), environment=ENV)
    assert html_path == tmp_path / "out" / "report.html"
    assert json_path == tmp_path / "out" / "report.json"
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["report.html", "report.json"]


def test_html_content_and_escaping(tmp_path) -> None:
    html_path, _ = write_report(tmp_path, _cases(), environment=ENV)
    text = html_path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert "1 passed</span>" in text
    assert "2 failed</span>" in text
    assert "of 3 cases" in text
    assert "flat_cube" in text and "crashed" in text
    # escaped, never raw
    assert "<b>bold</b>" not in text
    assert "&lt;b&gt;bold&lt;/b&gt; case" in text
    assert "<script>" not in text
    assert "&lt;script&gt;" in text
    assert "llvmpipe &lt;x&gt;" in text
    assert "texels &lt;differ&gt;" in text
    assert "exact coverage rule &amp; flat color" in text
    assert "ValueError &lt;boom&gt;" in text
    # thumbnails link to full images, 160 wide; a space in a file name is URL-quoted
    assert '<a href="flat_cube-cpu.png"><img src="flat_cube-cpu.png" width="160"' in text
    assert 'src="my%20case.png"' in text
    assert text.count("<img ") == 4
    # one row per case, failing ones marked
    assert len(re.findall(r'<tr id="case-\d+" class="(?:pass|fail)"', text)) == 3
    assert len(re.findall(r'<tr id="case-\d+" class="fail"', text)) == 2
    assert text.count(">PASS<") == 1 and text.count(">FAIL<") == 2
    # given order is kept
    assert text.index('id="case-0"') < text.index('id="case-1"') < text.index('id="case-2"')
    assert text.index("flat_cube-cpu.png") < text.index("my%20case.png")
    # metrics against tolerance: 1/16 bad is over 0.001
    assert '<span class="over">0.0625 &gt; 0.001</span>' in text
    assert "inf" in text  # identical case's psnr
    assert "<script" not in text.lower()


def test_json_round_trips(tmp_path) -> None:
    cases = _cases()
    _, json_path = write_report(tmp_path, cases, environment=ENV)
    raw = json_path.read_text(encoding="utf-8")
    assert "Infinity" not in raw and "NaN" not in raw
    data = json.loads(raw)
    assert data["environment"] == ENV
    assert data["summary"] == {"passed": 1, "failed": 2, "total": 3, "skipped": 0}
    assert [c["name"] for c in data["cases"]] == [c.name for c in cases]
    assert data["cases"][0]["metrics"]["psnr"] == "inf"
    assert data["cases"][1]["metrics"]["bad_pixels"] == 1
    assert data["cases"][2]["metrics"] is None
    back = [CaseResult.from_dict(c) for c in data["cases"]]
    assert back == cases


def test_json_handles_numpy_and_inf_in_free_form_fields(tmp_path) -> None:
    case = _cases()[0]
    case.seconds = {"cpu": np.float32(0.5), "gpu": float("inf")}
    case.tolerance = {"max_diff": np.int64(3), "reason": "numpy"}
    _, json_path = write_report(tmp_path, [case], environment={"n": np.int32(2)})
    data = json.loads(json_path.read_text())
    assert data["cases"][0]["seconds"] == {"cpu": 0.5, "gpu": "inf"}
    assert data["cases"][0]["tolerance"]["max_diff"] == 3
    assert data["environment"] == {"n": 2}


def test_empty_and_default_environment(tmp_path) -> None:
    html_path, json_path = write_report(tmp_path, [])
    data = json.loads(json_path.read_text())
    assert data["summary"] == {"passed": 0, "failed": 0, "total": 0, "skipped": 0}
    assert set(default_environment()) >= {"platform", "python", "numpy"}
    assert data["environment"]["numpy"] == np.__version__
    assert "0 passed" in html_path.read_text()


def test_passed_case_with_error_counts_as_failed(tmp_path) -> None:
    case = _cases()[0]
    case.error = "oops"
    _, json_path = write_report(tmp_path, [case], environment=ENV)
    assert json.loads(json_path.read_text())["summary"]["failed"] == 1


def test_unwritable_dir_is_user_error(tmp_path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(RasterlabError):
        write_report(blocker / "out", _cases(), environment=ENV)


def test_skipped_cases_are_listed_with_their_reasons(tmp_path) -> None:
    html_path, json_path = write_report(tmp_path, _cases(), environment=ENV,
                                        skipped=[("model-bob", "needs <bob>")])
    data = json.loads(json_path.read_text())
    assert data["summary"] == {"passed": 1, "failed": 2, "total": 3, "skipped": 1}
    assert data["skipped"] == [{"name": "model-bob", "reason": "needs <bob>"}]
    text = html_path.read_text()
    assert "of 3 cases, 1 skipped" in text
    assert '<span class="name">model-bob</span>: needs &lt;bob&gt;' in text
    assert "skipped" not in write_report(tmp_path / "b", [])[0].read_text()
