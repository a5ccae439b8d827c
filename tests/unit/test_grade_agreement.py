"""grade's ``agreement`` (docs/explain.md, "rasterlab grade"; docs/contract.md §10): the
fraction of the pixels drawn in either image, the student's or the correct render, that
are within 2 of the correct render. Where neither draws anything there is nothing that
disagrees: two blank pictures agree completely (1), they do not disagree (0).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from rasterlab.cli import main
from rasterlab.grading.grade import agreement

BG = (10, 20, 30)


def _blank(h: int = 30, w: int = 40, bg=BG) -> np.ndarray:
    img = np.empty((h, w, 3), np.uint8)
    img[:] = bg
    return img


@pytest.mark.parametrize("bg", [(0, 0, 0), BG, (255, 255, 255)])
def test_two_blank_pictures_agree_completely(bg):
    assert agreement(_blank(bg=bg), _blank(bg=bg), bg) == 1.0


def test_background_noise_within_two_is_not_drawn():
    # +-1 (and 2) on the background: nothing drawn in either, nothing disagrees
    noisy = _blank().astype(np.int16)
    noisy[::2] += 2
    noisy[1::3] -= 1
    assert agreement(noisy.astype(np.uint8), _blank(), BG) == 1.0


def test_the_same_drawing_agrees_and_nothing_drawn_disagrees():
    correct = _blank()
    correct[5:15, 10:30] = (200, 100, 50)  # 200 pixels drawn
    assert agreement(correct.copy(), correct, BG) == 1.0
    assert agreement(_blank(), correct, BG) == 0.0  # the student drew nothing of it


def test_the_fraction_is_over_the_pixels_drawn_in_either_picture():
    correct = _blank()
    correct[0:10, 0:10] = (200, 100, 50)  # 100 pixels
    student = correct.copy()
    student[20:25, 0:20] = (90, 90, 90)  # 100 more, where the correct render has none
    assert agreement(student, correct, BG) == pytest.approx(100 / 200)
    student[0:5, 0:10] = (201, 99, 52)  # within 2 of the correct render: still agrees
    assert agreement(student, correct, BG) == pytest.approx(100 / 200)
    student[5:10, 0:10] = (0, 0, 0)  # 50 drawn but wrong
    assert agreement(student, correct, BG) == pytest.approx(50 / 200)


SCENE = """
[image]
width = 24
height = 20
background = [10, 20, 30]
[camera]
fx = 40.0
fy = 40.0
cx = 12.0
cy = 10.0
near = 0.01
[render]
conventions = "course"
[[object]]
mesh = "tri.obj"
translate = [0.0, 0.0, -2.0]
"""
TRI = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n"


def test_grade_gives_a_blank_picture_of_a_blank_scene_full_agreement(tmp_path, capsys):
    # the scene's one triangle is behind the camera: its correct render is blank
    (tmp_path / "tri.obj").write_text(TRI, encoding="utf-8")
    scene = tmp_path / "blank.toml"
    scene.write_text(SCENE, encoding="utf-8")
    subs = tmp_path / "class"
    subs.mkdir()
    Image.fromarray(_blank(20, 24)).save(subs / "blank.png")
    assert main(["grade", str(subs), str(scene), "--json", "--jobs", "1"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == ["blank.png"]
    assert rows[0]["verdict"] == "correct", rows[0]
    assert rows[0]["agreement"] == 1.0
