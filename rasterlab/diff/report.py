"""The conformance report: one self-contained ``report.html`` and a ``report.json``.

The conformance runner renders each case on both backends, compares them with
:func:`rasterlab.diff.compare.compare_images`, saves the PNGs into the output directory and
hands a list of :class:`CaseResult` to :func:`write_report`. The HTML needs no JavaScript
and no other file except those PNGs (linked by relative name); the JSON holds the same
data for scripts.
"""

from __future__ import annotations

import html
import json
import math
import os
import platform
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np

from rasterlab.atomic import write_atomic
from rasterlab.diff.compare import Metrics
from rasterlab.errors import RasterlabError

__all__ = ["CaseResult", "default_environment", "write_report"]


@dataclass
class CaseResult:
    """One conformance case's outcome.

    Attributes:
        name: short unique name (also the stem of its PNG files, by the runner's choice).
        description: one sentence of what the case shows.
        tolerance: the case's stated tolerance, e.g. ``{"max_diff": 2,
            "max_bad_fraction": 0.001, "max_coverage_fraction": 0.0001, "reason": "..."}``;
            a pixel count may be given as ``"max_coverage_mismatch"`` instead of (or with) the
            fraction. ``reason`` says why the tolerance is what it is.
        metrics: the comparison, or None when the case crashed before one was made.
        passed: whether the case passed (decided by the runner).
        images: label -> PNG file name relative to the report directory, shown in this
            order, e.g. ``{"cpu": "x-cpu.png", "gpu": "x-gpu.png", "heatmap": "x-heat.png"}``.
        seconds: label -> seconds, e.g. ``{"cpu": 0.012, "gpu": 0.030}`` render times.
        error: what went wrong if the case crashed (it then counts as failed), else None.
        checks: further named checks of the case beyond the CPU/GPU comparison (exact
            references, coverage counts), label -> one line that starts with PASS or FAIL.
    """

    name: str
    description: str
    tolerance: dict[str, Any]
    metrics: Metrics | None
    passed: bool
    images: dict[str, str] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    error: str | None = None
    checks: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly; see :meth:`Metrics.to_dict` for how infinities are written."""
        return {
            "name": self.name,
            "description": self.description,
            "tolerance": _jsonable(self.tolerance),
            "metrics": None if self.metrics is None else self.metrics.to_dict(),
            "passed": bool(self.passed),
            "images": {str(k): str(v) for k, v in self.images.items()},
            "seconds": _jsonable(self.seconds),
            "error": self.error,
            "checks": {str(k): str(v) for k, v in self.checks.items()},
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> CaseResult:
        """The inverse of :meth:`to_dict` (for data that was JSON-friendly to begin with)."""
        return cls(
            name=d["name"],
            description=d["description"],
            tolerance=dict(d["tolerance"]),
            metrics=None if d.get("metrics") is None else Metrics.from_dict(d["metrics"]),
            passed=bool(d["passed"]),
            images=dict(d.get("images") or {}),
            seconds=dict(d.get("seconds") or {}),
            error=d.get("error"),
            checks=dict(d.get("checks") or {}),
        )

    @property
    def failed(self) -> bool:
        """A case fails when it did not pass or it crashed."""
        return not self.passed or self.error is not None


def default_environment() -> dict[str, str]:
    """Platform, Python, numpy and Pillow versions of this process."""
    env = {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
    }
    try:
        import PIL

        env["pillow"] = PIL.__version__
    except Exception:  # pragma: no cover - Pillow is a dependency
        pass
    return env


def _jsonable(x: Any) -> Any:
    """Strict-JSON data: non-finite floats as strings, numpy scalars as Python, rest str."""
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return x
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, int):
        return x
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, os.PathLike):
        return os.fspath(x)
    return str(x)


def _write_text_atomic(path: Path, text: str) -> None:
    write_atomic(path, lambda f: f.write(text.encode("utf-8")), "report")


def write_report(
    out_dir: str | os.PathLike,
    cases: Sequence[CaseResult],
    *,
    environment: Mapping[str, Any] | None = None,
    title: str = "rasterlab conformance",
    skipped: Sequence[tuple[str, str]] = (),
) -> tuple[Path, Path]:
    """Write ``report.html`` and ``report.json`` into ``out_dir``; returns their paths.

    ``environment``: machine info shown at the top (e.g. platform, python, numpy, GL
    renderer); default :func:`default_environment`. Cases keep the given order; failing
    rows are tinted red and listed, linked, in the summary. ``out_dir`` is created if
    needed; files are written atomically. ``skipped``: (name, reason) of each case that was
    not run, listed under the summary.

    report.json: ``{"title", "environment", "summary": {"passed", "failed", "total",
    "skipped"}, "cases": [CaseResult.to_dict(), ...], "skipped": [{"name", "reason"}, ...]}``,
    strict JSON; ``total`` counts the cases run.

    Raises:
        RasterlabError: the directory or a file cannot be written.
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RasterlabError(
            f"cannot create report directory: {e.strerror or e}", file=out
        ) from None
    env = dict(default_environment() if environment is None else environment)
    failed = sum(1 for c in cases if c.failed)
    summary = {"passed": len(cases) - failed, "failed": failed, "total": len(cases),
               "skipped": len(skipped)}

    data = {
        "title": title,
        "environment": _jsonable(env),
        "summary": summary,
        "cases": [c.to_dict() for c in cases],
        "skipped": [{"name": str(n), "reason": str(r)} for n, r in skipped],
    }
    json_path = out / "report.json"
    html_path = out / "report.html"
    _write_text_atomic(json_path, json.dumps(data, indent=2, allow_nan=False) + "\n")
    _write_text_atomic(html_path, _render_html(title, env, summary, cases, skipped))
    return html_path, json_path


# --------------------------------------------------------------------------- HTML

CSS = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { font-size: 1.4em; margin: 0 0 .3em 0; }
.summary { font-size: 1.15em; margin: .3em 0; }
.env { color: #555; font-size: .9em; margin-bottom: 1em; }
.env code { background: #f2f2f2; padding: 0 .3em; }
table { border-collapse: collapse; width: 100%; }
th, td { border: 1px solid #ccc; padding: 6px; vertical-align: top; text-align: left; }
th { background: #eee; }
tr.fail td { background: #fdecec; }
tr.fail td:first-child { border-left: 6px solid #c62828; }
tr.pass td:first-child { border-left: 6px solid #2e7d32; }
.status { font-weight: bold; padding: 2px 8px; border-radius: 3px; color: #fff; }
.status.pass { background: #2e7d32; }
.status.fail { background: #c62828; }
.name { font-weight: bold; font-family: monospace; }
.desc { color: #444; }
.thumbs { white-space: nowrap; }
figure { display: inline-block; margin: 0 6px 0 0; text-align: center; }
figure img { image-rendering: pixelated; border: 1px solid #999; background: #000; }
figcaption { font-size: .85em; color: #555; }
.metrics td, .metrics th { border: none; padding: 0 8px 0 0; background: none; }
.over { color: #c62828; font-weight: bold; }
.error { color: #c62828; font-family: monospace; white-space: pre-wrap; }
.reason { color: #444; font-style: italic; }
.check { font-size: 90%; margin-top: 4px; }
.check.fail { color: #b00; }
"""


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _num(x: float | None, fmt: str = ".4g") -> str:
    if x is None:
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return format(x, fmt)


def _skipped_html(skipped: Sequence[tuple[str, str]]) -> str:
    if not skipped:
        return ""
    items = "".join(f'<li><span class="name">{_e(n)}</span>: {_e(r)}</li>' for n, r in skipped)
    return f'<p class="summary">Skipped, not run here:</p><ul class="skipped">{items}</ul>'


def _render_html(
    title: str,
    env: Mapping[str, Any],
    summary: Mapping[str, int],
    cases: Sequence[CaseResult],
    skipped: Sequence[tuple[str, str]] = (),
) -> str:
    env_html = " &middot; ".join(f"{_e(k)} <code>{_e(v)}</code>" for k, v in env.items())
    failing = [(i, c) for i, c in enumerate(cases) if c.failed]
    status_line = (
        f'<span class="status pass">{summary["passed"]} passed</span> / '
        f'<span class="status {"fail" if summary["failed"] else "pass"}">'
        f"{summary['failed']} failed</span> of {summary['total']} cases"
    )
    if skipped:
        status_line += f", {len(skipped)} skipped"
    failing_html = ""
    if failing:
        links = ", ".join(f'<a href="#case-{i}">{_e(c.name)}</a>' for i, c in failing)
        failing_html = f'<p class="summary">Failing: {links}</p>'
    rows = "\n".join(_row(i, c) for i, c in enumerate(cases))
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{_e(title)}</title>
<style>{CSS}</style>
</head>
<body>
<h1>{_e(title)}</h1>
<p class="summary">{status_line}</p>
{failing_html}
{_skipped_html(skipped)}
<p class="env">{env_html}</p>
<table>
<thead><tr><th>case</th><th>images</th><th>metrics</th><th>tolerance</th>
<th>result</th></tr></thead>
<tbody>
{rows}
</tbody>
</table>
</body>
</html>
"""


def _thumbs(images: Mapping[str, str]) -> str:
    if not images:
        return "&mdash;"
    parts = []
    for label, filename in images.items():
        href = _e(quote(str(filename)))
        parts.append(
            f'<figure><a href="{href}"><img src="{href}" width="160" alt="{_e(label)}"></a>'
            f"<figcaption>{_e(label)}</figcaption></figure>"
        )
    return "".join(parts)


def _limit_cell(value: float | int | None, limit: Any, fmt: str) -> str:
    """``value`` against ``limit``: red when over, '&le; limit' when a limit is stated."""
    shown = _num(value, fmt)
    if limit is None:
        return _e(shown)
    try:
        over = value is None or float(value) > float(limit)
    except (TypeError, ValueError):
        return f"{_e(shown)} (limit {_e(limit)})"
    if over:
        return f'<span class="over">{_e(shown)} &gt; {_e(limit)}</span>'
    return f"{_e(shown)} &le; {_e(limit)}"


def _metrics_table(c: CaseResult) -> str:
    m = c.metrics
    if m is None:
        return "&mdash;"
    tol = c.tolerance
    max_diff = tol.get("max_diff", m.max_diff)
    rows = [
        ("size", _e(f"{m.width}x{m.height}")),
        ("max abs", _e(m.max_abs)),
        ("mean abs", _e(_num(m.mean_abs))),
        ("rms", _e(_num(m.rms))),
        ("psnr", _e("inf" if math.isinf(m.psnr) else f"{m.psnr:.2f} dB")),
        (
            f"bad (&gt; {_e(max_diff)})",
            _limit_cell(m.bad_fraction, tol.get("max_bad_fraction"), ".3g")
            + f" ({_e(m.bad_pixels)} px)",
        ),
    ]
    if "max_coverage_fraction" in tol or m.coverage_mismatch is None:
        cov = _limit_cell(m.coverage_fraction, tol.get("max_coverage_fraction"), ".3g")
        if m.coverage_mismatch is not None:
            cov += f" ({_e(m.coverage_mismatch)} px)"
        rows.append(("coverage", cov))
    if "max_coverage_mismatch" in tol or (
        "max_coverage_fraction" not in tol and m.coverage_mismatch is not None
    ):
        rows.append(
            (
                "coverage px",
                _limit_cell(m.coverage_mismatch, tol.get("max_coverage_mismatch"), "d"),
            )
        )
    if m.flip_mean is not None:
        rows.append(("flip", _e(_num(m.flip_mean))))
    body = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    return f'<table class="metrics">{body}</table>'


def _tolerance_cell(c: CaseResult) -> str:
    tol = c.tolerance
    items = [f"{_e(k)} = {_e(v)}" for k, v in tol.items() if not str(k).endswith("reason")]
    text = "<br>".join(items)
    for key in ("reason", "depth_reason"):  # why the image / the depth tolerance
        reason = tol.get(key)
        if reason:
            text += f'<div class="reason">{_e(reason)}</div>'
    for label, line in c.checks.items():
        cls = "fail" if not str(line).startswith("PASS") else "pass"
        text += f'<div class="check {cls}"><b>{_e(label)}</b>: {_e(line)}</div>'
    return text or "&mdash;"


def _row(i: int, c: CaseResult) -> str:
    state = "fail" if c.failed else "pass"
    label = "FAIL" if c.failed else "PASS"
    times = ""
    if c.seconds:
        times = "<br>".join(
            f"{_e(k)} {_e(_num(v, '.3f') if isinstance(v, (int, float)) else v)} s"
            for k, v in c.seconds.items()
        )
        times = f'<div class="desc">{times}</div>'
    error = f'<div class="error">{_e(c.error)}</div>' if c.error else ""
    return (
        f'<tr id="case-{i}" class="{state}">'
        f'<td><div class="name">{_e(c.name)}</div><div class="desc">{_e(c.description)}</div>'
        f"{error}</td>"
        f'<td class="thumbs">{_thumbs(c.images)}</td>'
        f"<td>{_metrics_table(c)}</td>"
        f"<td>{_tolerance_cell(c)}</td>"
        f'<td><span class="status {state}">{label}</span>{times}</td>'
        "</tr>"
    )
