"""The assertion of image tests: :func:`check_images` (the verdict, the metrics, a short
message and the failure images saved) and :func:`assert_images_close`, its pytest form,
on :mod:`rasterlab.diff.compare`'s metrics, heat maps and strips. Both are also
importable from :mod:`rasterlab.diff`.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rasterlab.diff.compare import (
    ImageLike,
    Metrics,
    check_rgb,
    compare_images,
    heatmap,
    percent,
    side_by_side,
)
from rasterlab.errors import RasterlabError
from rasterlab.io.images import load_rgb, save_png


def _test_name_from_env() -> str:
    """The running pytest test's name from PYTEST_CURRENT_TEST, made file-name safe."""
    current = os.environ.get("PYTEST_CURRENT_TEST", "")
    # "tests/unit/test_x.py::TestClass::test_name[param-1] (call)"
    node = current.rsplit(" (", 1)[0] if current.endswith(")") else current
    parts = node.split("::")
    if len(parts) < 2 or not parts[-1]:
        return "image"
    return _safe_name(parts[-1]) or "image"


def _safe_name(name: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", name).strip("-.")
    return name[:120]


def load_any(name: str, x: ImageLike) -> np.ndarray:
    if isinstance(x, (str, os.PathLike)):
        return load_rgb(x)
    return check_rgb(name, x)


@dataclass(frozen=True)
class ImageCheck:
    """The outcome of :func:`check_images`.

    Attributes:
        passed: whether the images are within the tolerance.
        metrics: the comparison; None when the sizes differ.
        message: empty when passed, else a few lines (at most 11): why, the metrics and
            where the failure images were saved.
        files: label (``"actual"``, ``"expected"``, ``"heatmap"``, ``"side"``) -> path of
            each failure image saved (none when passed, or when saving failed).
    """

    passed: bool
    metrics: Metrics | None
    message: str = ""
    files: dict[str, Path] = field(default_factory=dict)


def check_images(
    actual: ImageLike,
    expected: ImageLike,
    *,
    max_diff: int = 2,
    max_bad_fraction: float = 0.001,
    max_coverage_mismatch: int | None = None,
    background: Sequence[int] | None = None,
    coverage_actual: np.ndarray | None = None,
    coverage_expected: np.ndarray | None = None,
    out_dir: str | os.PathLike | None = None,
    name: str | None = None,
) -> ImageCheck:
    """:func:`assert_images_close` without the raise: the verdict, the metrics, the
    message and the failure images saved (see there for the arguments)."""
    if (
        max_coverage_mismatch is not None
        and background is None
        and (coverage_actual is None or coverage_expected is None)
    ):
        raise ValueError("max_coverage_mismatch needs a background or both coverage masks")
    a = load_any("actual", actual)
    b = load_any("expected", expected)
    safe = _safe_name(name) if name is not None else _test_name_from_env()
    safe = safe or "image"

    if a.shape != b.shape:
        problem = (
            f"images differ in size: actual {a.shape[1]}x{a.shape[0]}, "
            f"expected {b.shape[1]}x{b.shape[0]}"
        )
        images = {"actual": a, "expected": b,
                  "side": side_by_side([a, b], ["actual", "expected"])}
        line, files = save_failure(out_dir, safe, images)
        return ImageCheck(False, None, problem + "\n" + line, files)

    masks = {"background": background, "coverage_a": coverage_actual,
             "coverage_b": coverage_expected}
    metrics = compare_images(a, b, max_diff=max_diff, **masks)
    if metrics.within(
        max_bad_fraction=max_bad_fraction, max_coverage_mismatch=max_coverage_mismatch
    ):
        return ImageCheck(True, metrics)

    reasons = []
    if metrics.bad_fraction > max_bad_fraction:
        reasons.append(
            f"{metrics.bad_pixels} of {metrics.width * metrics.height} pixels "
            f"({percent(metrics.bad_fraction)}) differ by more than {max_diff}, "
            f"allowed fraction {max_bad_fraction:g}"
        )
    if max_coverage_mismatch is not None:
        reasons.append(
            f"coverage mismatch {metrics.coverage_mismatch} pixels, allowed {max_coverage_mismatch}"
        )
    heat = heatmap(a, b, max_diff=max_diff, **masks)
    images = {"actual": a, "expected": b, "heatmap": heat,
              "side": side_by_side([a, b, heat], ["actual", "expected", "heat map"])}
    line, files = save_failure(out_dir, safe, images)
    message = "images not close: " + "; ".join(reasons) + "\n" + metrics.format() + "\n" + line
    return ImageCheck(False, metrics, message, files)


def assert_images_close(
    actual: ImageLike,
    expected: ImageLike,
    *,
    max_diff: int = 2,
    max_bad_fraction: float = 0.001,
    max_coverage_mismatch: int | None = None,
    background: Sequence[int] | None = None,
    coverage_actual: np.ndarray | None = None,
    coverage_expected: np.ndarray | None = None,
    out_dir: str | os.PathLike | None = None,
    name: str | None = None,
) -> Metrics:
    """Assert that two images match within a tolerance, for pytest tests; returns the Metrics.

    ``actual`` / ``expected``: (H, W, 3) uint8 arrays or paths to image files (read with
    :func:`load_rgb`). They pass when the fraction of pixels whose largest channel difference
    exceeds ``max_diff`` is at most ``max_bad_fraction`` and, if ``max_coverage_mismatch``
    (a pixel count) is given, the coverage mismatch is at most that (this needs
    ``background`` or both coverage masks).

    On failure an AssertionError carries the metrics (at most 11 lines; this function's
    frame is hidden from pytest's traceback) and says where
    ``<name>-actual.png``, ``<name>-expected.png``, ``<name>-heatmap.png`` (see
    :func:`heatmap`) and ``<name>-side.png`` (the three side by side) were saved: in
    ``out_dir``, default ``$RASTERLAB_FAILURE_DIR`` or ``./image-failures`` (created if
    needed). ``name`` defaults to the running pytest test's name, else ``"image"``. Images of
    different sizes fail too (no heat map then). If saving fails the assertion still says why
    the images differ, and why they could not be saved.
    """
    __tracebackhide__ = True  # pytest shows the caller's line, not this function's source
    result = check_images(
        actual,
        expected,
        max_diff=max_diff,
        max_bad_fraction=max_bad_fraction,
        max_coverage_mismatch=max_coverage_mismatch,
        background=background,
        coverage_actual=coverage_actual,
        coverage_expected=coverage_expected,
        out_dir=out_dir,
        name=name,
    )
    if not result.passed:
        raise AssertionError(result.message)
    assert result.metrics is not None  # passed: the sizes agree
    return result.metrics


def failure_dir(out_dir: str | os.PathLike | None = None) -> Path:
    """Where failure images go: ``out_dir``, else ``$RASTERLAB_FAILURE_DIR``, else
    ``./image-failures`` (absolute)."""
    if out_dir is None:
        out_dir = os.environ.get("RASTERLAB_FAILURE_DIR") or "image-failures"
    return Path(out_dir).absolute()


def save_failure(
    out_dir: str | os.PathLike | None, stem: str, images: dict[str, np.ndarray]
) -> tuple[str, dict[str, Path]]:
    """Save ``<stem>-<label>.png`` for each image; a line saying where (or why not) and the
    paths saved."""
    directory = failure_dir(out_dir)
    names = {label: f"{stem}-{label}.png" for label in images}
    try:
        directory.mkdir(parents=True, exist_ok=True)
        files = {label: save_png(directory / names[label], im) for label, im in images.items()}
    except (OSError, RasterlabError) as e:
        return f"could not save the failure images in {directory}: {e}", {}
    return f"saved in {directory}: " + ", ".join(names.values()), files
