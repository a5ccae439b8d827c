"""The three pages the tools write, opened in headless Chromium at 1280 x 900 as a user
would open them (by their file:// URL) and judged by tests/browser/pagecheck.py: the load
event fired, every image decoded, nothing needs the network, the page does not scroll
sideways at 1280 px (see there for the rules). On a failure the screenshot and the page's
path are under $RASTERLAB_FAILURE_DIR/browser (default ./image-failures/browser).

The pages are made with the commands, as a user makes them: ``rasterlab conformance -k``
a few cases (the conformance report; it needs the GPU backend, so without EGL it skips,
or fails under RASTERLAB_REQUIRE_GPU=1), ``rasterlab explain`` of one student picture
(explain's page) and ``rasterlab grade`` of a small class (the gallery and each
submission's page), on the course's lab 4 scene (examples/course) drawn at 1/8 of its
size on the generated stand-in model, so each page takes seconds. The submissions'
names are an LMS's long ones, as a teacher's folder has them.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from rasterlab import load_scene
from rasterlab.cli import main
from rasterlab.course.catalogue import BIT
from rasterlab.course.standins import write_standin
from rasterlab.errors import GpuUnavailableError
from rasterlab.grading.renderer import CourseVariants
from rasterlab.io.images import save_png
from tests.browser.pagecheck import assert_page_works

LAB4 = Path(__file__).resolve().parents[2] / "examples" / "course" / "lab4-gouraud-texture.toml"
# 1000 x 1000 -> 125 x 125: the same picture, 1/64 of the pixels
SMALLER = {"width = 1000": "width = 125", "height = 1000": "height = 125",
           "fx = 1200.0": "fx = 150.0", "fy = 1200.0": "fy = 150.0",
           "cx = 500.0": "cx = 62.5", "cy = 500.0": "cy = 62.5"}
LONG = "Alexandra_Konstantinopoulou_1234567_assignsubmission_file_lab4_final_render"


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """(scene path, CourseVariants) of lab 4 at 125 x 125 on the stand-in model."""
    folder = tmp_path_factory.mktemp("lab4")
    write_standin(folder)
    text = LAB4.read_text(encoding="utf-8")
    for old, new in SMALLER.items():
        assert text.count(old) == 1, f"{LAB4.name} has changed: {old!r}"
        text = text.replace(old, new)
    path = folder / "lab4.toml"
    path.write_text(text, encoding="utf-8")
    return path, CourseVariants(load_scene(path))


def _patched(image) -> np.ndarray:
    """``image`` with a magenta square painted on the model: no variant explains it."""
    a = np.array(image)
    a[55:67, 55:67] = (255, 0, 255)
    return a


def test_conformance_report(browser, tmp_path, capsys):
    from gpu_ref.context import create_context
    from tests.gpu.conftest import no_gpu

    try:
        create_context().release()
    except GpuUnavailableError as e:
        no_gpu(str(e))
    out = tmp_path / "conformance"
    # three cases, two of them with an exact reference: four images a row
    assert main(["conformance", "-k", "opencv-*", "--out", str(out)]) == 0, capsys.readouterr()
    check = assert_page_works(browser, out / "report.html", "conformance-report")
    assert check.images == 3 * 3 + 2, check.images


def test_explain_page(browser, lab, tmp_path, capsys):
    scene, variants = lab
    folder = tmp_path / "Lab 4 submissions" / f"{LONG[:45]}_"
    folder.mkdir(parents=True)
    student = save_png(folder / f"{LONG}.png",
                       _patched(variants.image(BIT["texture-not-flipped"])))
    out = tmp_path / "explain-out"
    assert main(["explain", str(student), str(scene), "--out", str(out)]) == 1  # unknown
    assert capsys.readouterr().out.startswith("verdict: unknown")
    # the student's, the correct, the best, two heat maps and the region, enlarged, twice
    check = assert_page_works(browser, out / "explain.html", "explain-page")
    assert check.images == 7, check.images


def test_grade_gallery_and_submission_pages(browser, lab, tmp_path, capsys):
    scene, variants = lab
    correct = np.asarray(variants.image(0))
    flipped = variants.image(BIT["texture-not-flipped"])
    cls = tmp_path / "class"
    cls.mkdir()
    save_png(cls / "a-correct.png", correct)
    save_png(cls / f"{LONG}.png", flipped)  # a mistake
    save_png(cls / "c-swapped.png", np.ascontiguousarray(correct[..., ::-1]))  # unknown
    save_png(cls / "d-patched.png", _patched(correct))  # unknown, with a region
    (cls / f"{LONG}_v2.png").write_bytes(b"\x89PNG\r\n\x1a\n not an image")  # an error
    out = tmp_path / "gallery"
    assert main(["grade", str(cls), str(scene), "--out", str(out), "--jobs", "1"]) == 0
    capsys.readouterr()
    index = out / "index.html"
    check = assert_page_works(browser, index, "grade-gallery")
    assert check.images == 2 * 4, check.images  # a thumbnail and a heat map a picture
    links = re.findall(r'href="([^"#]+)"', index.read_text(encoding="utf-8"))
    pages = sorted({out / link for link in links})
    assert len(pages) == 4 and all(p.is_file() for p in pages), links
    for k, page in enumerate(pages):
        check = assert_page_works(browser, page, f"grade-submission-{k}")
        assert check.images >= 5, (page, check.images)
