"""The pytest plugin (the contract's §12, docs/library.md), run on tiny projects with
pytester."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import numpy as np
import pytest

from rasterlab.diff.pytest_plugin import baseline_file_name
from rasterlab.io.images import load_rgb, save_png

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[2]

# A project's image test: a square whose gray level comes from level.txt, so that the
# image can change while the test (and its baseline's name) stays the same.
PROJECT_TEST = """
from pathlib import Path

import numpy as np


def square():
    level = int((Path(__file__).parent / "level.txt").read_text())
    image = np.zeros((20, 30, 3), np.uint8)
    image[5:15, 5:20] = level
    return image


def test_square(image_snapshot):
    image_snapshot(square())
"""


def square(level: int) -> np.ndarray:
    image = np.zeros((20, 30, 3), np.uint8)
    image[5:15, 5:20] = level
    return image


def plugin_args() -> list[str]:
    """``-p rasterlab.diff.pytest_plugin`` unless the installed entry point loads it already
    (naming it twice would register it twice)."""
    if any(ep.value == "rasterlab.diff.pytest_plugin" for ep in entry_points(group="pytest11")):
        return []
    return ["-p", "rasterlab.diff.pytest_plugin"]


def run(pytester: pytest.Pytester, *args: str) -> pytest.RunResult:
    return pytester.runpytest(*plugin_args(), *args)


def assertion_lines(output: str) -> list[str]:
    """The ``E   `` lines pytest prints of the failure's message."""
    return [line for line in output.splitlines() if line.startswith("E ")]


def failures_section(output: str) -> str:
    """What pytest prints under ``= FAILURES =``, up to the next ``= ... =`` header (the
    warnings summary, say: a ResourceWarning of an earlier test can land in this run)."""
    after = output.split("= FAILURES =", 1)[1]
    return re.split(r"\n=+ [^\n]* =+\n", after, maxsplit=1)[0]


@pytest.fixture
def project(pytester: pytest.Pytester, monkeypatch: pytest.MonkeyPatch) -> pytest.Pytester:
    monkeypatch.setenv("RASTERLAB_FAILURE_DIR", str(pytester.path / "failures"))
    pytester.makepyfile(test_shapes=PROJECT_TEST)
    (pytester.path / "level.txt").write_text("100")
    return pytester


def test_missing_baseline_fails_saying_how_to_make_it(project: pytest.Pytester) -> None:
    result = run(project)
    result.assert_outcomes(failed=1)
    out = result.stdout.str()
    assert "no baseline image baselines/test_shapes/test_square.png" in out
    assert "--rasterlab-update" in out
    assert not (project.path / "baselines").exists()
    # this run's image is saved, so that it can be looked at before updating
    actual = project.path / "failures" / "test_shapes-test_square-actual.png"
    assert np.array_equal(load_rgb(actual), square(100))


def test_update_writes_the_baseline_then_the_test_passes(project: pytest.Pytester) -> None:
    run(project, "--rasterlab-update").assert_outcomes(passed=1)
    baseline = project.path / "baselines" / "test_shapes" / "test_square.png"
    assert np.array_equal(load_rgb(baseline), square(100))
    run(project).assert_outcomes(passed=1)
    # --rasterlab-update overwrites
    (project.path / "level.txt").write_text("180")
    run(project, "--rasterlab-update").assert_outcomes(passed=1)
    assert np.array_equal(load_rgb(baseline), square(180))


def test_a_changed_image_fails_shortly_with_its_images(project: pytest.Pytester) -> None:
    run(project, "--rasterlab-update").assert_outcomes(passed=1)
    (project.path / "level.txt").write_text("140")
    result = run(project, "--rasterlab-report", "report")
    result.assert_outcomes(failed=1)
    out = result.stdout.str()
    failure = failures_section(out)
    message = assertion_lines(failure)
    assert 10 <= len(message) <= 15, "\n".join(message)
    assert "150 of 600 pixels" in message[1]  # the 15 x 10 square differs by 40
    assert "pytest_plugin.py" not in failure  # the plugin's frames are hidden
    assert "compare.py" not in failure
    assert "PytestAssertRewriteWarning" not in out
    failures = project.path / "failures"
    stem = "test_shapes-test_square"
    assert np.array_equal(load_rgb(failures / f"{stem}-actual.png"), square(140))
    assert np.array_equal(load_rgb(failures / f"{stem}-expected.png"), square(100))
    heat = load_rgb(failures / f"{stem}-heatmap.png")
    assert int(np.count_nonzero(heat.any(axis=2))) == 150
    assert load_rgb(failures / f"{stem}-side.png").shape[1] > 3 * 30

    page = project.path / "report" / "report.html"
    assert "test_shapes.py::test_square" in page.read_text()
    for src in re.findall(r'<img src="([^"]+)"', page.read_text()):
        assert (page.parent / src).is_file(), src
    data = json.loads((page.parent / "report.json").read_text())
    assert data["summary"] == {"passed": 0, "failed": 1, "total": 1, "skipped": 0}
    assert data["cases"][0]["metrics"]["bad_pixels"] == 150


def test_report_lists_passes_and_failures_and_holds_the_images(
    project: pytest.Pytester, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("RASTERLAB_FAILURE_DIR")  # then the images go beside the page
    project.makepyfile(test_other="""
        import numpy as np

        def test_black(image_snapshot):
            image_snapshot(np.zeros((4, 4, 3), np.uint8))
    """)
    run(project, "--rasterlab-update").assert_outcomes(passed=2)
    (project.path / "level.txt").write_text("101")  # within max_diff=2: passes
    run(project, "--rasterlab-report", "rep").assert_outcomes(passed=2)
    (project.path / "level.txt").write_text("90")
    run(project, "--rasterlab-report", "rep").assert_outcomes(passed=1, failed=1)
    data = json.loads((project.path / "rep" / "report.json").read_text())
    assert data["summary"] == {"passed": 1, "failed": 1, "total": 2, "skipped": 0}
    failed = [c for c in data["cases"] if not c["passed"]]
    assert [c["name"] for c in failed] == ["test_shapes.py::test_square"]
    for filename in failed[0]["images"].values():
        assert (project.path / "rep" / filename).is_file()


def test_tolerance_keywords(pytester: pytest.Pytester, tmp_path: Path,
                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RASTERLAB_FAILURE_DIR", str(tmp_path))
    base = np.zeros((20, 50, 3), np.uint8)  # 1000 pixels
    save_png(pytester.path / "base.png", base)
    pytester.makepyfile(test_tol="""
        import numpy as np
        from rasterlab.io.images import load_rgb

        def image(n, by):
            a = np.array(load_rgb("base.png"))
            a.reshape(-1, 3)[:n] = by
            return a

        def test_two_pixels_by_3_fail(image_snapshot):
            image_snapshot(image(2, 3))

        def test_max_diff_3(image_snapshot):
            image_snapshot(image(2, 3), max_diff=3)

        def test_one_bad_pixel_is_allowed(image_snapshot):
            image_snapshot(image(1, 200))

        def test_max_bad_fraction(image_snapshot):
            image_snapshot(image(2, 200), max_bad_fraction=0.002)
    """)
    folder = pytester.path / "baselines" / "test_tol"
    folder.mkdir(parents=True)
    for name in ("test_two_pixels_by_3_fail", "test_max_diff_3",
                 "test_one_bad_pixel_is_allowed", "test_max_bad_fraction"):
        save_png(folder / f"{name}.png", base)
    result = run(pytester)
    result.assert_outcomes(passed=3, failed=1)
    assert "test_tol.py::test_two_pixels_by_3_fail" in result.stdout.str()


def test_second_named_parametrized_and_png_inputs(pytester: pytest.Pytester) -> None:
    save_png(pytester.path / "given.png", square(30))
    pytester.makepyfile(test_many="""
        import numpy as np
        import pytest

        class Frame:
            color = np.full((3, 3, 3), 7, np.uint8)

        def test_twice(image_snapshot):
            image_snapshot(np.zeros((2, 2, 3), np.uint8))
            image_snapshot(np.ones((2, 2, 3), np.uint8))
            image_snapshot("given.png", name="file")
            image_snapshot(Frame(), name="frame")

        @pytest.mark.parametrize("what", ["a/b", "a b"])
        def test_ids(image_snapshot, what):
            image_snapshot(np.full((2, 2, 3), len(what), np.uint8))

        class TestGroup:
            def test_method(self, image_snapshot):
                image_snapshot(np.zeros((2, 2, 3), np.uint8))
    """)
    run(pytester, "--rasterlab-update").assert_outcomes(passed=4)
    folder = pytester.path / "baselines" / "test_many"
    names = sorted(p.name for p in folder.iterdir())
    expected = sorted([
        "test_twice.png", "test_twice-2.png", "test_twice-file.png", "test_twice-frame.png",
        baseline_file_name("test_ids[a/b]"), baseline_file_name("test_ids[a b]"),
        "TestGroup.test_method.png",
    ])
    assert names == expected
    assert int(load_rgb(folder / "test_twice-2.png").max()) == 1
    assert np.array_equal(load_rgb(folder / "test_twice-file.png"), square(30))
    assert int(load_rgb(folder / "test_twice-frame.png").min()) == 7
    run(pytester).assert_outcomes(passed=4)


def test_ini_baseline_dir(pytester: pytest.Pytester) -> None:
    pytester.makeini("[pytest]\nrasterlab_baseline_dir = snapshots/images\n")
    pytester.mkpydir("sub")
    pytester.path.joinpath("sub", "test_deep.py").write_text(
        "import numpy as np\n\n"
        "def test_x(image_snapshot):\n"
        "    image_snapshot(np.zeros((2, 2, 3), np.uint8))\n")
    run(pytester, "--rasterlab-update").assert_outcomes(passed=1)
    assert (pytester.path / "snapshots" / "images" / "test_deep" / "test_x.png").is_file()
    assert not (pytester.path / "sub" / "baselines").exists()


@pytest.mark.parametrize("name", [
    "test_a[x/1]", "test_a[x 1]", "test_a[x-1]", "test_é[..]", "[]", "t" * 300,
    "TestA.test_b[1.5-con]",
])
def test_baseline_file_names_are_safe_and_distinct(name: str) -> None:
    file = baseline_file_name(name)
    assert re.fullmatch(r"[A-Za-z0-9_.-]+\.png", file), file
    assert len(file) <= 100 + len("-12345678.png")
    assert not file.startswith((".", "-"))
    others = ["test_a[x/1]", "test_a[x 1]", "test_a[x-1]", "test_a-x-1", "test_a"]
    assert sum(baseline_file_name(o) == file for o in others if o != name) == 0


def test_plain_names_stay_as_they_are() -> None:
    assert baseline_file_name("test_square") == "test_square.png"
    assert baseline_file_name("TestGroup.test_method") == "TestGroup.test_method.png"


def test_assert_images_close_fails_shortly_under_pytest(pytester: pytest.Pytester,
                                                        tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RASTERLAB_FAILURE_DIR", str(tmp_path))
    pytester.makepyfile(test_close="""
        import numpy as np
        from rasterlab.diff import assert_images_close

        def test_differ():
            a = np.zeros((10, 10, 3), np.uint8)
            assert_images_close(a, a + 9)
    """)
    result = pytester.runpytest("-p", "no:rasterlab")
    result.assert_outcomes(failed=1)
    failure = failures_section(result.stdout.str())
    assert "def assert_images_close" not in failure
    assert len(failure.splitlines()) <= 20, failure
    assert 10 <= len(assertion_lines(failure)) <= 15
    assert (tmp_path / "test_differ-heatmap.png").is_file()


def test_importing_the_plugin_imports_no_backend() -> None:
    code = ("import sys, rasterlab.diff.pytest_plugin; print(' '.join(m for m in "
            "('numba', 'moderngl', 'cpu_raster', 'gpu_ref') if m in sys.modules))")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, env=env, check=True)
    assert done.stdout.split() == []


README_SCENE = """
[image]
width = 48
height = 32

[[object]]
mesh = "cube.obj"
shading = "flat"
rotate = [20.0, 30.0, 0.0]
"""

CUBE_OBJ = "".join(f"v {x} {y} {z}\n" for x in (-0.5, 0.5) for y in (-0.5, 0.5)
                   for z in (-0.5, 0.5)) + """\
f 1 3 4 2
f 5 6 8 7
f 1 2 6 5
f 3 7 8 4
f 1 5 7 3
f 2 4 8 6
"""


def readme_snippet() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Image tests in your own project", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_the_readme_snippet_runs_as_it_stands(pytester: pytest.Pytester) -> None:
    """The README's image test, copied as it stands (in a file of its own name: the suite
    has a test_scene.py), with its scene and a `my_renderer`
    (here: rasterlab's CPU renderer writing a PNG): no baseline, then --rasterlab-update,
    then both tests pass."""
    snippet = readme_snippet()
    pytester.makepyfile(test_readme_scene=snippet, my_project="""
        from cpu_raster import render
        from rasterlab import load_scene
        from rasterlab.io.images import save_png

        def my_renderer(scene_path):
            return save_png(scene_path.with_name("mine.png"), render(load_scene(scene_path)).color)
    """)
    (pytester.path / "scene.toml").write_text(README_SCENE)
    (pytester.path / "cube.obj").write_text(CUBE_OBJ)
    first = run(pytester)
    first.assert_outcomes(passed=1, failed=1)
    assert "--rasterlab-update" in first.stdout.str()
    run(pytester, "--rasterlab-update").assert_outcomes(passed=2)
    baseline = load_rgb(pytester.path / "baselines" / "test_readme_scene" / "test_scene.png")
    assert baseline.shape == (32, 48, 3)
    assert int(np.count_nonzero(baseline.any(axis=2))) > 100  # the cube is in the picture
    run(pytester).assert_outcomes(passed=2)


def test_a_baseline_of_another_size_fails_saying_both_sizes(pytester: pytest.Pytester,
                                                            tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch
                                                            ) -> None:
    monkeypatch.setenv("RASTERLAB_FAILURE_DIR", str(tmp_path))
    pytester.makepyfile(test_size="""
        import numpy as np

        def test_wide(image_snapshot):
            image_snapshot(np.zeros((4, 6, 3), np.uint8))
    """)
    folder = pytester.path / "baselines" / "test_size"
    folder.mkdir(parents=True)
    save_png(folder / "test_wide.png", np.zeros((4, 5, 3), np.uint8))
    result = run(pytester, "--rasterlab-report", "rep")
    result.assert_outcomes(failed=1)
    message = assertion_lines(failures_section(result.stdout.str()))
    assert "images differ in size: actual 6x4, expected 5x4" in message[1]
    assert len(message) <= 15
    assert (tmp_path / "test_size-test_wide-side.png").is_file()
    case = json.loads((pytester.path / "rep" / "report.json").read_text())["cases"][0]
    assert case["error"].startswith("images differ in size")
