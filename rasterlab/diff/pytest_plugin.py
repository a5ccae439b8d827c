"""The pytest plugin (the contract's §12; docs/library.md): image tests against baselines.

Registered as the ``pytest11`` entry point ``rasterlab`` (so installing rasterlab enables
it; ``-p no:rasterlab`` turns it off, ``-p rasterlab.diff.pytest_plugin`` loads it from a
checkout that is not installed)::

    def test_teapot(image_snapshot):
        image_snapshot(render(load_scene("teapot.toml")).color)     # or a PNG path

- The baseline is ``<test file's folder>/baselines/<test file stem>/<test name>.png``, or
  ``<rasterlab_baseline_dir>/<test file stem>/<test name>.png`` with that ini option
  (relative to the rootdir). A test name that is not a safe file name (parametrize ids,
  ``[`` ``]``, ``/``, spaces) is mapped to one, with 8 hex digits of its hash so two names
  never share a file: ``test_a[x/1]`` -> ``test_a-x-1-<hash>.png``. The second unnamed call in
  one test is ``<test name>-2``, and so on; ``name="side"`` gives ``<test name>-side``.
- ``pytest --rasterlab-update`` writes or overwrites the baselines (the tests pass); without
  it a missing baseline fails, saying so.
- ``max_diff=2, max_bad_fraction=0.001`` (keywords) as :func:`~rasterlab.diff.compare.
  assert_images_close`; a failure's message is at most 15 lines (the metrics and the paths),
  this module's frames are hidden from the traceback, and actual, expected, heat map and
  side-by-side PNGs go to ``$RASTERLAB_FAILURE_DIR`` (else the ``--rasterlab-report``
  folder, else ``./image-failures``).
- ``--rasterlab-report DIR`` writes ``DIR/report.html`` (and ``report.json``, by
  :func:`rasterlab.diff.report.write_report`) at the end of the session: every image
  check, the failures tinted and linked at the top with their images.

Importing this module imports pytest and the ``rasterlab`` package (numpy, not numba nor
moderngl, which no image check imports either); Pillow and the comparison are imported at
the first image check. It has no
``assert`` to rewrite: PYTEST_DONT_REWRITE (no warning when it was imported before pytest
registers it).
"""

from __future__ import annotations

import hashlib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

__all__ = ["ImageSnapshot", "baseline_file_name", "image_snapshot"]

MAX_DIFF = 2
MAX_BAD_FRACTION = 0.001
UPDATE_HINT = "pytest --rasterlab-update"


@dataclass
class _Record:
    """One image check of the session, for the report."""

    test: str
    baseline: str  # as shown: relative to the rootdir when inside it
    tolerance: dict[str, Any]
    passed: bool
    metrics: Any = None  # rasterlab.diff.compare.Metrics
    files: dict[str, Path] = field(default_factory=dict)
    error: str | None = None


@dataclass
class _Session:
    records: list[_Record] = field(default_factory=list)
    written: list[Path] = field(default_factory=list)


_SESSION = pytest.StashKey[_Session]()


# --------------------------------------------------------------------------- hooks


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("rasterlab", "rasterlab image tests (image_snapshot)")
    group.addoption("--rasterlab-update", action="store_true", default=False,
                    help="write or overwrite the baseline PNGs of image_snapshot")
    group.addoption("--rasterlab-report", metavar="DIR", default=None,
                    help="write DIR/report.html with every image check of the session")
    parser.addini("rasterlab_baseline_dir", default="",
                  help="folder of the baselines, relative to the rootdir (default: "
                       "baselines/ beside each test file); <test file stem>/<test name>.png "
                       "below it")


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_SESSION] = _Session()


def pytest_sessionfinish(session: pytest.Session) -> None:
    config = session.config
    report_dir = config.getoption("rasterlab_report")
    if report_dir and _SESSION in config.stash and not hasattr(config, "workerinput"):
        _write_report(Path(report_dir).absolute(), config.stash[_SESSION].records)


def pytest_terminal_summary(terminalreporter: Any, config: pytest.Config) -> None:
    state = config.stash.get(_SESSION, None)
    if state is None:
        return
    if state.written:
        terminalreporter.write_line(f"rasterlab: wrote {len(state.written)} baseline image(s)")
    report_dir = config.getoption("rasterlab_report")
    if report_dir:
        failed = sum(1 for r in state.records if not r.passed)
        terminalreporter.write_line(
            f"rasterlab: {len(state.records)} image check(s), {failed} failed; report: "
            f"{Path(report_dir).absolute() / 'report.html'}")


# --------------------------------------------------------------------------- names


_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")
_MAX_STEM = 100


def baseline_file_name(test_name: str) -> str:
    """A file name (``.png``) for ``test_name``: the name itself when it is made of letters,
    digits, ``_ . -`` only (and not too long), else a safe form plus 8 hex digits of the
    name's SHA-1, so that different names never map to one file."""
    safe = _UNSAFE.sub("-", test_name).strip("-.")
    if safe == test_name and 0 < len(safe) <= _MAX_STEM:
        return f"{safe}.png"
    digest = hashlib.sha1(test_name.encode("utf-8")).hexdigest()[:8]
    return f"{safe[:_MAX_STEM]}-{digest}.png" if safe else f"{digest}.png"


def _test_name(item: pytest.Item) -> str:
    """The test's name within its file: ``test_a[x-1]``, ``TestCase.test_b``."""
    parts = item.nodeid.split("::")[1:]
    return ".".join(parts) if parts else item.name


def _baseline_dir(item: pytest.Item) -> Path:
    config = item.config
    option = str(config.getini("rasterlab_baseline_dir") or "")
    stem = item.path.stem
    if option:
        return Path(config.rootpath, option) / stem
    return item.path.parent / "baselines" / stem


def _shown(path: Path, root: Path) -> str:
    """``path`` relative to ``root`` when it is inside, else absolute."""
    try:
        return str(path.relative_to(root))
    except ValueError:
        return str(path)


# --------------------------------------------------------------------------- fixture


class ImageSnapshot:
    """The ``image_snapshot`` fixture's value: call it with the test's image."""

    def __init__(self, item: pytest.Item) -> None:
        self._item = item
        self._calls = 0

    def __repr__(self) -> str:
        return f"<image_snapshot of {self._item.nodeid}>"

    def baseline_path(self, name: str | None = None) -> Path:
        """The baseline file of the next call (with ``name``, of that named image)."""
        key = _test_name(self._item)
        if name is not None:
            key = f"{key}-{name}"
        elif self._calls > 0:
            key = f"{key}-{self._calls + 1}"
        return _baseline_dir(self._item) / baseline_file_name(key)

    def __call__(self, image: Any, *, max_diff: int = MAX_DIFF,
                 max_bad_fraction: float = MAX_BAD_FRACTION, name: str | None = None) -> None:
        """Compare ``image`` ((H, W, 3) uint8, a PNG path, or a Frame) with its baseline.

        Raises:
            AssertionError: no baseline (and no ``--rasterlab-update``), or the images are
                not within ``max_diff`` / ``max_bad_fraction``; at most 15 lines.
        """
        __tracebackhide__ = True
        from rasterlab.diff.image_check import load_any

        baseline = self.baseline_path(name)
        self._calls += 1
        actual = load_any("image", getattr(image, "color", image))
        tolerance = {"max_diff": max_diff, "max_bad_fraction": max_bad_fraction}
        config = self._item.config
        if config.getoption("rasterlab_update"):
            self._write_baseline(baseline, actual)
            return
        if not baseline.is_file():
            message = self._missing(baseline, actual, tolerance)
        else:
            message = self._compare(baseline, actual, tolerance)
        if message:
            raise AssertionError(message)

    # the steps, each of which returns a message (empty: passed) -------------------------

    @property
    def _root(self) -> Path:
        return self._item.config.rootpath

    @property
    def _state(self) -> _Session:
        return self._item.config.stash[_SESSION]

    def _failure_stem(self, baseline: Path) -> str:
        return f"{baseline.parent.name}-{baseline.stem}"

    def _out_dir(self) -> Path:
        from rasterlab.diff.image_check import failure_dir

        report = self._item.config.getoption("rasterlab_report")
        if not os.environ.get("RASTERLAB_FAILURE_DIR") and report:
            return Path(report).absolute()
        return failure_dir()

    def _write_baseline(self, baseline: Path, actual: Any) -> None:
        from rasterlab.io.images import save_png

        baseline.parent.mkdir(parents=True, exist_ok=True)
        save_png(baseline, actual)
        self._state.written.append(baseline)

    def _missing(self, baseline: Path, actual: Any, tolerance: dict[str, Any]) -> str:
        from rasterlab.diff.image_check import save_failure

        saved, files = save_failure(self._out_dir(), self._failure_stem(baseline),
                                     {"actual": actual})
        shown = _shown(baseline, self._root)
        self._state.records.append(_Record(self._item.nodeid, shown, tolerance, False,
                                           files=files, error=f"no baseline {shown}"))
        return (f"no baseline image {shown}\n"
                f"run `{UPDATE_HINT}` to write it from this image (then look at it and "
                f"commit it)\n{saved}")

    def _compare(self, baseline: Path, actual: Any, tolerance: dict[str, Any]) -> str:
        from rasterlab.diff.image_check import check_images

        result = check_images(actual, baseline, out_dir=self._out_dir(),
                              name=self._failure_stem(baseline), **tolerance)
        shown = _shown(baseline, self._root)
        error = None if result.passed or result.metrics else result.message.split("\n")[0]
        self._state.records.append(_Record(self._item.nodeid, shown, tolerance,
                                           result.passed, result.metrics, result.files, error))
        if result.passed:
            return ""
        return (f"image differs from its baseline {shown}\n{result.message}\n"
                f"if the new image is right: `{UPDATE_HINT}`")


@pytest.fixture
def image_snapshot(request: pytest.FixtureRequest) -> ImageSnapshot:
    """Compare an image with its baseline PNG: ``image_snapshot(frame.color)``."""
    return ImageSnapshot(request.node)


# --------------------------------------------------------------------------- report


def _write_report(out: Path, records: list[_Record]) -> None:
    from rasterlab.diff.report import CaseResult, write_report

    cases = []
    for r in records:
        images = {label: _relative_link(path, out) for label, path in r.files.items()}
        tolerance = dict(r.tolerance, reason="image_snapshot's keywords (default "
                         f"max_diff={MAX_DIFF}, max_bad_fraction={MAX_BAD_FRACTION:g})")
        cases.append(CaseResult(r.test, f"against {r.baseline}", tolerance, r.metrics,
                                r.passed, images, error=r.error))
    write_report(out, cases, title="rasterlab image tests")


def _relative_link(path: Path, start: Path) -> str:
    try:
        return Path(os.path.relpath(path, start)).as_posix()
    except ValueError:  # another drive (Windows)
        return path.as_uri()
