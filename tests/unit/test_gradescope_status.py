"""``rasterlab explain ... --gradescope results.json`` (docs/explain.md, "Output"): each
test's ``status`` is "passed" for a correct picture and "failed" for anything else (a
mistake, an unknown picture, a file that cannot be explained), the only two values of
Gradescope's schema; and the points are the scene's ``[grade]`` table's.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rasterlab import load_scene
from rasterlab.cli import main
from rasterlab.course.catalogue import BIT
from rasterlab.course.standins import write_standin
from rasterlab.grading.variants import render_variants, save_variants

SCENE = """
[image]
width = 64
height = 60
background = [10, 20, 30]
[camera]
fx = 90.0
fy = 90.0
cx = 32.0
cy = 30.0
near = 0.01
[light]
direction = [0.2, -0.3, 1.0]
[render]
conventions = "course"
[[object]]
mesh = "model_1.obj"
texture = "bunny-atlas.jpg"
shading = "gouraud"
rotate = [0.0, 150.0, 0.0]
translate = [0.004, -0.05, 0.2]
[grade]
points = 8
deduct = { light-sign = 3 }
"""


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gradescope")
    write_standin(folder)
    path = folder / "lab4.toml"
    path.write_text(SCENE, encoding="utf-8")
    vs = render_variants(load_scene(path))
    npz = save_variants(vs, folder / "variants.npz")
    return path, vs, npz


def _results(lab, tmp_path: Path, image: np.ndarray, name: str, capsys, **save) -> tuple:
    path, _, npz = lab
    student = tmp_path / name
    Image.fromarray(np.ascontiguousarray(image)).save(student, **save)
    out = tmp_path / f"{name}.results.json"
    code = main(["explain", str(student), str(path), "--variants", str(npz),
                 "--gradescope", str(out)])
    capsys.readouterr()
    return code, json.loads(out.read_text(encoding="utf-8"))


def _one_test(data: dict) -> dict:
    assert len(data["tests"]) == 1
    test = data["tests"][0]
    assert test["status"] in ("passed", "failed"), test["status"]  # Gradescope's values
    assert data["score"] == test["score"]  # the top-level score is the tests' sum
    return test


@pytest.mark.parametrize("kind", ["png", "jpeg"])
def test_a_correct_picture_passes(lab, tmp_path, capsys, kind):
    _, vs, _ = lab
    save = {"quality": 90} if kind == "jpeg" else {}
    code, data = _results(lab, tmp_path, np.asarray(vs.correct), f"s.{kind[:3]}", capsys,
                          **save)
    test = _one_test(data)
    assert code == 0
    assert test["status"] == "passed"
    assert (test["score"], test["max_score"]) == (8.0, 8.0)


@pytest.mark.parametrize("mistake", ["light-sign", "no-final-flip"])
def test_a_mistake_fails(lab, tmp_path, capsys, mistake):
    _, vs, _ = lab
    image = np.asarray(vs.image(BIT[mistake]))
    assert not np.array_equal(image, np.asarray(vs.correct))  # the mistake shows here
    code, data = _results(lab, tmp_path, image, "s.png", capsys)
    test = _one_test(data)
    assert code == 1 and mistake in test["output"]
    assert test["status"] == "failed"
    # the points of the [grade] table: light-sign takes 3 off, another mistake 8 / 2
    assert test["score"] == (5.0 if mistake == "light-sign" else 4.0)


def test_a_pair_of_mistakes_fails(lab, tmp_path, capsys):
    _, vs, _ = lab
    image = np.asarray(vs.image(BIT["light-sign"] | BIT["no-final-flip"]))
    code, data = _results(lab, tmp_path, image, "s.png", capsys)
    test = _one_test(data)
    assert code == 1 and test["status"] == "failed" and test["score"] == 1.0


def test_an_unknown_picture_fails(lab, tmp_path, capsys):
    _, vs, _ = lab
    rng = np.random.default_rng(3)
    noise = rng.integers(0, 256, size=np.asarray(vs.correct).shape, dtype=np.uint8)
    code, data = _results(lab, tmp_path, noise, "s.png", capsys)
    test = _one_test(data)
    assert code == 1 and "unknown" in test["output"]
    assert test["status"] == "failed" and test["score"] == 0.0


def test_a_picture_that_cannot_be_explained_fails(lab, tmp_path, capsys):
    # another size: exit 2, and still a results.json the student can read
    code, data = _results(lab, tmp_path, np.zeros((7, 9, 3), np.uint8), "s.png", capsys)
    test = _one_test(data)
    assert code == 2
    assert test["status"] == "failed" and test["score"] == 0.0 and test["max_score"] == 8.0
