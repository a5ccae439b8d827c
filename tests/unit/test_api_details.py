"""The details of explain and grade from Python and of what a notebook shows, each a
property of docs/contract.md §9-11 and §14 (held against this round's independent
mutants, tools/mutants_round2.py): the card's pictures and text, the one-line reprs, a
VARIANTS.npz given to explain, grading a scene made in code where workers cannot fork,
the progress bars' names, a Camera made in code, the file cache's order.
"""

from __future__ import annotations

import base64
import html
import io
import re

import numpy as np
import pytest
from PIL import Image

import rasterlab
from rasterlab import Camera, RasterlabError, Scene, SceneObject, load_scene, shapes
from rasterlab.course.catalogue import BIT, FIX
from rasterlab.diff.compare import HEAT_COVERAGE, HEAT_EQUAL, HEAT_WITHIN
from rasterlab.grading.variants import render_variants, save_variants
from tests.unit.test_explain import cup_scene
from tests.unit.test_python_api import lab  # noqa: F401 (the module's fixture)


def _card_images(card: str) -> list[np.ndarray]:
    found = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', card)
    return [np.asarray(Image.open(io.BytesIO(base64.b64decode(b))).convert("RGB"))
            for b in found]


def test_the_card_shows_the_heat_map_in_its_place(lab):  # noqa: F811
    """The third picture is the heat map of the student's picture against the correct
    render: only its legend's colors (black equal, gray-blue within, yellow to red above,
    magenta where one of the two drew), never a rendered picture's."""
    _, scene, correct, flipped, vs = lab
    student, _, heat, best = _card_images(rasterlab.explain(flipped, scene,
                                                            variants=vs)._repr_html_())
    colors = {tuple(c) for c in heat.reshape(-1, 3)}
    legend = {HEAT_EQUAL, HEAT_WITHIN, HEAT_COVERAGE}
    assert all(c in legend or (c[0] == 255 and c[2] == 0) for c in colors), \
        sorted(colors - legend)[:5]
    assert not np.array_equal(heat, best)


def test_the_card_is_cut_to_what_either_picture_drew(lab):  # noqa: F811
    """A picture that drew too little (its right half is background) is shown with all of
    the correct render's drawn region, so what it misses is in sight."""
    _, scene, correct, _, vs = lab
    bg = np.array(scene.image.background, np.uint8)
    drawn = np.any(correct != bg, axis=2)
    xs = np.nonzero(drawn.any(axis=0))[0]
    half = correct.copy()
    half[:, (xs.min() + xs.max()) // 2:] = bg
    shown = _card_images(rasterlab.explain(half, scene, variants=vs)._repr_html_())[0]
    assert shown.shape[1] >= xs.max() - xs.min() + 1


def test_the_line_that_mends_is_shown_as_written(lab):  # noqa: F811
    """The fix of cull-inverted holds a "<": the card escapes it, so the line reads as
    the catalogue writes it."""
    _, scene, _, _, vs = lab
    assert "<" in FIX["cull-inverted"]
    ex = rasterlab.explain(np.asarray(vs.image(BIT["cull-inverted"])), scene, variants=vs)
    assert "cull-inverted" in ex.named
    card = ex._repr_html_()
    assert html.escape(FIX["cull-inverted"]) in card
    assert FIX["cull-inverted"] not in card


def test_an_unknown_explanation_names_no_mistake_in_its_repr(lab):  # noqa: F811
    _, scene, _, flipped, vs = lab
    odd = flipped.copy()  # upside down, and a patch no mistake makes: the closest is a mistake
    odd[40:60, 60:90] = (255, 0, 255)
    ex = rasterlab.explain(odd, scene, variants=vs)
    assert ex.verdict == "unknown" and ex.best.mistakes
    assert not any(m in repr(ex) for m in ex.best.mistakes)
    assert repr(ex).startswith("Explanation(unknown")


def test_the_grade_rows_repr_counts_each_verdict(lab, tmp_path):  # noqa: F811
    path, scene, correct, flipped, vs = lab
    for name, picture in (("a.png", correct), ("b.png", correct), ("c.png", flipped)):
        Image.fromarray(picture).save(tmp_path / name)
    rows = rasterlab.grade(tmp_path, scene, variants=vs)
    assert repr(rows) == "GradeRows(3 submissions: 2 correct, 1 mistake)"


def test_a_variants_file_is_checked_against_the_scene(lab, tmp_path):  # noqa: F811
    """explain(..., variants=PATH) reads the file as --variants does: made for this scene
    it is used; made for another, the one-line error that says to make it again."""
    path, scene, correct, _, vs = lab
    mine = save_variants(vs, tmp_path / "mine.npz")
    assert rasterlab.explain(correct, scene, variants=mine).verdict == "correct"
    (tmp_path / "cup").mkdir()
    other = load_scene(cup_scene(tmp_path / "cup"))
    theirs = save_variants(render_variants(other), tmp_path / "theirs.npz")
    with pytest.raises(RasterlabError, match="made for another scene"):
        rasterlab.explain(correct, scene, variants=theirs)


def test_a_scene_made_in_code_is_graded_where_workers_cannot_fork(lab, tmp_path,  # noqa: F811
                                                                   monkeypatch):
    """Workers that start afresh read the scene from its file; a Scene made in code has
    none, so it is graded in this process whatever ``jobs`` says."""
    import dataclasses
    import multiprocessing

    path, scene, correct, _, vs = lab
    in_code = dataclasses.replace(scene, source=None)
    spawn = multiprocessing.get_context("spawn")
    monkeypatch.setattr(multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    monkeypatch.setattr(multiprocessing, "get_context", lambda method=None: spawn)
    for name in ("a.png", "b.png"):
        Image.fromarray(correct).save(tmp_path / name)
    rows = rasterlab.grade(tmp_path, in_code, variants=vs, jobs=2)
    assert [r.verdict for r in rows] == ["correct", "correct"]


def test_a_frame_shows_its_picture_the_right_way_up():
    import cpu_raster

    scene = Scene(image=rasterlab.Image(32, 24), camera=Camera(eye=(0.0, 0.0, 4.0), fov=40.0),
                  objects=(SceneObject(mesh=shapes.uv_sphere(8, 16), translate=(0.0, 0.9, 0.0),
                                       scale=(0.5, 0.5, 0.5)),))
    frame = cpu_raster.render(scene)
    top, bottom = frame.coverage[:12].sum(), frame.coverage[12:].sum()
    assert top > bottom  # the sphere is up: the check below can tell a flip
    shown = np.asarray(Image.open(io.BytesIO(frame._repr_png_())).convert("RGB"))
    np.testing.assert_array_equal(shown, frame.color)


def test_the_progress_bars_are_named_after_the_command(lab, tmp_path, capsys):  # noqa: F811
    from rasterlab import cli

    path, _, correct, _, _ = lab
    Image.fromarray(correct).save(tmp_path / "s.png")
    assert cli.main(["explain", str(tmp_path / "s.png"), str(path)]) == 0
    err = capsys.readouterr().err
    assert "explain: variants [" in err
    assert cli.main(["variants", str(path), "-o", str(tmp_path / "v.npz")]) == 0
    err = capsys.readouterr().err
    assert "variants [" in err and "variants: variants" not in err


@pytest.mark.parametrize("fov", [0.0, 180.0, 200.0])
def test_a_camera_made_in_code_needs_a_fov_between_0_and_180(fov):
    """As the scene file's reader refuses [camera] fov = 180 (a degenerate projection),
    so does a Camera made in code."""
    import cpu_raster

    scene = Scene(camera=Camera(fov=fov), objects=(SceneObject(mesh=shapes.uv_sphere(4, 8)),))
    with pytest.raises(RasterlabError, match="fov"):
        cpu_raster.render(scene)


def test_a_mesh_read_again_is_the_newest_in_the_cache(tmp_path):
    """The file cache keeps the MAX_MESHES meshes used last: a file changed and read again
    is the newest, so the next new file drops the one unused longest, not that one."""
    from rasterlab import cache

    cache.clear()
    files = []
    for k in range(cache.MAX_MESHES + 1):
        f = tmp_path / f"m{k}.obj"
        f.write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 {k}\nf 1 2 3\n", encoding="utf-8")
        files.append(f)
    first = files[0]
    cache.load_mesh(first)
    cache.load_mesh(files[1])
    first.write_text("v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n# changed\n", encoding="utf-8")
    again = cache.load_mesh(first)  # a new mesh, stored as the newest
    for f in files[2:]:
        cache.load_mesh(f)  # one past the limit: the oldest goes, files[1]
    assert cache.load_mesh(first) is again
    cache.clear()
