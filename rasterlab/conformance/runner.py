"""``rasterlab conformance``: every case of :mod:`rasterlab.conformance.cases` on both backends.

For each case: prepare the scene once, draw it with the CPU rasterizer and with gpu_ref
(OpenGL), compare (docs/contract.md §6) the images and the depths against the case's
tolerance, run the case's extra checks (an exact reference image, coverage counted over
passes), save cpu / gpu / heat map PNGs, and finally write report.html and report.json.
Exit 1 if any case fails.
"""

from __future__ import annotations

import fnmatch
import sys
import tempfile
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import TypeVar

import numpy as np

from rasterlab.backend import Backend, prepare_for_drawing
from rasterlab.backends import open_backend
from rasterlab.conformance.cases import Case, Skipped, all_cases
from rasterlab.diff.compare import compare_images, heatmap
from rasterlab.diff.report import CaseResult, default_environment, write_report
from rasterlab.io.images import save_png

T = TypeVar("T", Case, Skipped)


def select(cases: Sequence[T], pattern: str | None) -> list[T]:
    """Cases (or skipped cases) whose name contains ``pattern`` or matches it as a glob
    (``-k``)."""
    if not pattern:
        return list(cases)
    return [c for c in cases if pattern in c.name or fnmatch.fnmatch(c.name, pattern)]


def reference_check(name: str, image: np.ndarray, case: Case) -> str:
    """PASS/FAIL line: the fraction of reference pixels within the reference's max_diff."""
    ref = case.reference
    d = np.abs(image.astype(np.int16) - ref.image.astype(np.int16)).max(axis=2)
    n = int(ref.mask.sum())
    ok = float((d[ref.mask] <= ref.max_diff).mean()) if n else 0.0
    verdict = "PASS" if ok >= ref.min_fraction else "FAIL"
    return (f"{verdict} {name}: {ok:.4%} of {n} exact pixels within {ref.max_diff} "
            f"(need {ref.min_fraction:.2%}; max diff {int(d[ref.mask].max()) if n else 0})")


def coverage_count(coverages: list[np.ndarray]) -> np.ndarray:
    """(H, W) int: how many passes covered each pixel."""
    return np.sum(np.stack(coverages), axis=0)


def count_check(name: str, counts: np.ndarray) -> str:
    zero = int((counts == 0).sum())
    many = int((counts > 1).sum())
    verdict = "PASS" if zero == 0 and many == 0 else "FAIL"
    return (f"{verdict} {name}: {counts.size - zero - many} of {counts.size} pixels covered "
            f"exactly once ({zero} never, {many} more than once)")


def depth_check(cpu, gpu, max_depth_diff: float) -> str:
    """PASS/FAIL line: the largest difference of the two Frames' depth (view-space units)
    on the pixels both drew, against ``max_depth_diff``."""
    both = cpu.coverage & gpu.coverage
    n = int(both.sum())
    diff = np.abs(cpu.depth[both].astype(np.float64) - gpu.depth[both].astype(np.float64))
    worst = float(diff.max()) if n else 0.0
    finite = bool(np.isfinite(diff).all())
    verdict = "PASS" if finite and worst <= max_depth_diff else "FAIL"
    return (f"{verdict} depth: max |cpu - gpu| {worst:.3g} view-space units on the {n} "
            f"pixels both drew (allowed {max_depth_diff:g})")


def ids_check(cpu, gpu) -> str:
    """PASS/FAIL line: the two Frames' object_id agree on every pixel both drew, and each
    is -1 exactly where its own frame drew nothing (docs/contract.md §11)."""
    both = cpu.coverage & gpu.coverage
    differ = int((cpu.object_id != gpu.object_id)[both].sum())
    wrong = [name for name, f in (("cpu", cpu), ("gpu", gpu))
             if not np.array_equal(f.object_id >= 0, f.coverage)
             or not bool(np.all(f.object_id >= -1))]
    verdict = "PASS" if differ == 0 and not wrong else "FAIL"
    also = f"; -1 not exactly where nothing was drawn on {', '.join(wrong)}" if wrong else ""
    return (f"{verdict} ids: object_id differs on {differ} of the {int(both.sum())} pixels "
            f"both drew (allowed 0){also}")


def normals_check(cpu, gpu, max_normal_diff: float, max_bad_fraction: float) -> str:
    """PASS/FAIL line: the fraction of the pixels both drew with the same object where the
    two Frames' normals differ by more than ``max_normal_diff`` (the length of the
    difference), against ``max_bad_fraction``; and every drawn normal unit, every other 0."""
    both = cpu.coverage & gpu.coverage & (cpu.object_id == gpu.object_id)
    n = int(both.sum())
    diff = np.linalg.norm(cpu.normal.astype(np.float64) - gpu.normal, axis=-1)[both]
    bad = float((~(diff <= max_normal_diff)).mean()) if n else 0.0
    units = []
    for name, f in (("cpu", cpu), ("gpu", gpu)):
        length = np.linalg.norm(f.normal.astype(np.float64), axis=-1)
        if not (np.all(np.abs(length[f.coverage] - 1.0) <= 1e-5)
                and not f.normal[~f.coverage].any()):
            units.append(name)
    verdict = "PASS" if bad <= max_bad_fraction and not units else "FAIL"
    also = f"; not unit where drawn or not 0 elsewhere on {', '.join(units)}" if units else ""
    worst = float(diff.max()) if n else 0.0
    return (f"{verdict} normals: |cpu - gpu| > {max_normal_diff:g} on {bad:.4%} of the {n} "
            f"pixels both drew (allowed {max_bad_fraction:.2%}; max {worst:.3g}){also}")


def run_case(case: Case, cpu: Backend, gpu: Backend, out_dir: Path) -> CaseResult:
    """Render one case on both backends (prepared once) and judge it."""
    tol = case.tolerance
    prep, _ = prepare_for_drawing(case.scene)
    t0 = time.perf_counter()
    mine = cpu.draw_prepared(prep)
    t1 = time.perf_counter()
    ref = gpu.draw_prepared(prep)
    t2 = time.perf_counter()
    metrics = compare_images(mine.color, ref.color, max_diff=tol.max_diff,
                             coverage_a=mine.coverage, coverage_b=ref.coverage)
    passed = metrics.within(max_bad_fraction=tol.max_bad_fraction,
                            max_coverage_fraction=tol.max_coverage_fraction)
    checks: dict[str, str] = {"cpu vs gpu depth": depth_check(mine, ref, tol.max_depth_diff)}
    if mine.object_id is not None and ref.object_id is not None:  # not a course frame
        checks["cpu vs gpu ids"] = ids_check(mine, ref)
        checks["cpu vs gpu normals"] = normals_check(mine, ref, tol.max_normal_diff,
                                                     tol.max_normal_bad_fraction)
    images = {"cpu": f"{case.name}-cpu.png", "gpu": f"{case.name}-gpu.png",
              "heatmap": f"{case.name}-heat.png"}
    save_png(out_dir / images["cpu"], mine.color)
    save_png(out_dir / images["gpu"], ref.color)
    save_png(out_dir / images["heatmap"], heatmap(mine.color, ref.color,
                                                  max_diff=tol.max_diff,
                                                  coverage_a=mine.coverage,
                                                  coverage_b=ref.coverage))
    if case.reference is not None:
        images["exact"] = f"{case.name}-exact.png"
        save_png(out_dir / images["exact"], case.reference.image)
        checks["cpu vs exact"] = reference_check("cpu", mine.color, case)
        checks["gpu vs exact"] = reference_check("gpu", ref.color, case)
    if case.passes:
        preps = [prepare_for_drawing(s)[0] for s in case.passes]
        for name, backend in (("cpu", cpu), ("gpu", gpu)):
            counts = coverage_count([backend.draw_prepared(p).coverage for p in preps])
            checks[f"{name} coverage"] = count_check(name, counts)
    passed = passed and all(v.startswith("PASS") for v in checks.values())
    return CaseResult(case.name, case.description, tol.as_dict(), metrics, passed, images,
                      {"cpu": t1 - t0, "gpu": t2 - t1}, None, checks)


def run(out_dir: Path, pattern: str | None = None, *, progress=None,
        skipped: list[Skipped] | None = None) -> list[CaseResult]:
    """Run the selected cases and write the report into ``out_dir``. The selected cases
    that cannot be built here (a shared model missing) are named with the reason on stderr
    (with ``progress``), in the report and, when given, in ``skipped``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    results: list[CaseResult] = []
    left_out: list[Skipped] = []
    with (tempfile.TemporaryDirectory(prefix="rasterlab-cases-") as work,
          open_backend("cpu") as cpu, open_backend("gpu") as gpu):
        cases = select(all_cases(Path(work), left_out), pattern)
        left_out = select(left_out, pattern)
        if skipped is not None:
            skipped.extend(left_out)
        if progress is not None:
            for s in left_out:
                print(f"[skip] {s.name}: {s.reason}", file=sys.stderr, flush=True)
        for k, case in enumerate(cases, 1):
            try:
                res = run_case(case, cpu, gpu, out_dir)
            except Exception as e:  # noqa: BLE001 - a crashed case is reported, not fatal
                res = CaseResult(case.name, case.description, case.tolerance.as_dict(), None,
                                 False, error="".join(traceback.format_exception_only(e)))
                if progress is not None:
                    traceback.print_exc()
            results.append(res)
            if progress is not None:
                progress(k, len(cases), res)
        env = default_environment()
        env["gl_renderer"] = gpu.gl_renderer
        write_report(out_dir, results, environment=env,
                     skipped=[(s.name, s.reason) for s in left_out])
    return results


