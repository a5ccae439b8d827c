"""``rasterlab explain`` (docs/contract.md §9, docs/explain.md): every catalogued variant,
single mistakes and pairs, fed back to explain is named first (the correct image is
called correct), on two generated models and a real one; the CLI's output and errors.

The confusion table (which variants give one picture, so explain names them together)
is written to $RASTERLAB_EXPLAIN_TABLE when that is set.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from rasterlab import load_scene
from rasterlab.cli import main
from rasterlab.course.catalogue import BIT, MISTAKES, mistake_names
from rasterlab.course.standins import standin_arrays, write_standin
from rasterlab.grading.explain import explain, variant_list
from rasterlab.grading.renderer import CourseVariants
from rasterlab.paths import models_dir

REQUIRE_MODELS = os.environ.get("RASTERLAB_REQUIRE_MODELS") == "1"


class Cached:
    """A CourseVariants whose pictures are made once (explain asks for all of them per
    student image)."""

    def __init__(self, scene) -> None:
        self.images = dict(CourseVariants(scene).each(variant_list()))

    def each(self, bit_sets):
        for b in bit_sets:
            yield b, self.images[b]


_RENDERED: dict[str, tuple] = {}


def rendered(make, folder: Path):
    """(scene, Cached) of a scene maker, made once per test session."""
    if make.__name__ not in _RENDERED:
        scene = load_scene(make(folder))
        _RENDERED[make.__name__] = (scene, Cached(scene))
    return _RENDERED[make.__name__]


def scene_text(model: str, texture: str | None, *, w: int, h: int, shading: str,
               translate, rotate, fx: float, cx: float, cy: float, cull: str = "back") -> str:
    tex = f'texture = "{texture}"\n' if texture else ""
    return f"""
[image]
width = {w}
height = {h}
background = [30, 50, 80]
[camera]
fx = {fx!r}
fy = {fx!r}
cx = {cx!r}
cy = {cy!r}
near = 0.01
[light]
direction = [0.2, -0.3, 1.0]
[render]
conventions = "course"
cull = "{cull}"
[[object]]
mesh = "{model}"
shading = "{shading}"
translate = {list(translate)}
rotate = {list(rotate)}
{tex}"""


def write_cup(folder: Path) -> Path:
    """The stand-in's upper part only (an open cup), so back faces show inside it; its
    vt and vn run in other orders than its v, as in the closed stand-in."""
    pos, uv, nrm, tri = standin_arrays(16, 32)
    keep = np.all(pos[tri, 1] > 0.09, axis=1)
    tri = tri[keep]
    n = len(pos)
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in pos]
    lines += [f"vt {u:.17g} {v:.17g}" for u, v in uv[::-1]]
    lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in np.roll(nrm, -7, axis=0)]
    for a, b, c in tri:
        lines.append("f " + " ".join(f"{i + 1}/{n - i}/{(i - 7) % n + 1}" for i in (a, b, c)))
    path = folder / "cup.obj"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def standin_scene(folder: Path) -> Path:
    write_standin(folder)
    path = folder / "standin.toml"
    path.write_text(scene_text("model_1.obj", "bunny-atlas.jpg", w=150, h=110,
                               shading="gouraud", translate=[-0.0018, -0.0097, 0.33],
                               rotate=[20.0, 35.0, 10.0], fx=330.0, cx=75.0, cy=20.0),
                    encoding="utf-8")
    return path


def cup_scene(folder: Path) -> Path:
    write_standin(folder)
    write_cup(folder)
    path = folder / "cup.toml"
    path.write_text(scene_text("cup.obj", "bunny-atlas.jpg", w=120, h=140, shading="phong",
                               translate=[0.01, -0.08, 0.28], rotate=[-50.0, 20.0, 15.0],
                               fx=420.0, cx=60.0, cy=50.0), encoding="utf-8")
    return path


def head_scene(folder: Path) -> Path:
    root = models_dir()
    model = None if root is None else root / "african_head" / "african_head.obj"
    if model is None or not model.is_file():
        if REQUIRE_MODELS:
            pytest.fail("RASTERLAB_REQUIRE_MODELS=1 but african_head.obj is missing")
        pytest.skip("../shared/models/african_head is not here")
    path = folder / "head.toml"
    path.write_text(scene_text(model.as_posix(), (model.parent / "african_head_diffuse.tga")
                               .as_posix(), w=130, h=150, shading="gouraud",
                               translate=[0.1, 0.0, 2.6], rotate=[10.0, 200.0, 5.0],
                               fx=160.0, cx=65.0, cy=75.0), encoding="utf-8")
    return path


def confusion(scene, cached: Cached) -> tuple[dict[int, list[int]], dict[int, set[int]]]:
    """For every variant fed back: the variants explain names first (best and same
    picture), and the variants that have its very picture."""
    named: dict[int, list[int]] = {}
    same: dict[int, set[int]] = {}
    for bits, image in cached.images.items():
        ex = explain(image, scene, renderer=cached)
        # the verdict's picture: best, same_picture, and the variants that differ from
        # them only by names that cannot change this scene's picture (reported apart)
        named[bits] = [e.bits for e in ex.ranking if e.picture == 0]
        hidden = {BIT[m] for m in ex.indistinguishable}
        assert all(not {BIT[m] for m in e.mistakes} & hidden for e in ex.same_picture)
        same[bits] = {b for b, im in cached.images.items() if np.array_equal(im, image)}
        if bits == 0 or 0 in same[bits]:
            assert ex.verdict == "correct", mistake_names(bits)
        else:
            assert ex.verdict == "mistake", mistake_names(bits)
        assert ex.best.bad_fraction == 0.0
    return named, same


def _record(name: str, same: dict[int, set[int]]) -> None:
    out = os.environ.get("RASTERLAB_EXPLAIN_TABLE")
    if not out:
        return
    groups = {frozenset(s) for s in same.values() if len(s) > 1}
    rows = sorted((sorted(" + ".join(mistake_names(b)) or "correct" for b in g) for g in groups),
                  key=lambda r: (-len(r), r))
    path = Path(out)
    table = json.loads(path.read_text()) if path.is_file() else {}
    table[name] = {"variants": len(same), "pictures": len({frozenset(s) for s in same.values()}),
                   "same_picture": rows}
    path.write_text(json.dumps(table, indent=1))


@pytest.mark.parametrize("make", [standin_scene, cup_scene, head_scene],
                         ids=["standin", "cup", "african_head"])
def test_every_variant_is_named_first(tmp_path, make):
    named, same = confusion(*rendered(make, tmp_path))
    assert set(named) == set(variant_list())
    for bits, first in named.items():
        assert bits in first, (mistake_names(bits), [mistake_names(b) for b in first])
        # explain names exactly the variants with this very picture
        assert set(first) == same[bits]
    _record(make.__name__, same)


def test_every_mistake_shows_on_the_two_generated_models(tmp_path):
    """Each single mistake changes the picture of at least one of the two generated scenes
    (so the test above is not passed by ties), and most pairs differ from both singles."""
    shown = set()
    distinct = []
    for make in (standin_scene, cup_scene):
        folder = tmp_path / make.__name__
        folder.mkdir()
        _, cached = rendered(make, folder)
        correct = cached.images[0]
        for m in MISTAKES:
            if not np.array_equal(cached.images[BIT[m]], correct):
                shown.add(m)
        distinct.append(len({im.tobytes() for im in cached.images.values()}))
    assert shown == set(MISTAKES), set(MISTAKES) - shown
    assert max(distinct) >= 120, distinct


def test_noisy_student_images_are_still_named(tmp_path):
    """±1 noise on every channel, and 0.05% of the pixels replaced by garbage: the variant
    is still named first (among its ties), for every single mistake."""
    scene, cached = rendered(standin_scene, tmp_path)
    rng = np.random.default_rng(3)
    for bits in [0] + [BIT[m] for m in MISTAKES]:
        image = cached.images[bits].astype(np.int16)
        image += rng.integers(-1, 2, image.shape, dtype=np.int16)
        flat = image.reshape(-1, 3)
        k = rng.choice(len(flat), max(1, len(flat) // 2000), replace=False)
        flat[k] = rng.integers(0, 256, (len(k), 3))
        ex = explain(np.clip(image, 0, 255).astype(np.uint8), scene, renderer=cached)
        first = {e.bits for e in ex.ranking if e.picture == 0}
        assert bits in first, (mistake_names(bits), [mistake_names(b) for b in first])


# ------------------------------------------------------------------ the command line


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_html_and_exit_codes(tmp_path, capsys):
    scene_path = standin_scene(tmp_path)
    scene = load_scene(scene_path)
    renderer = CourseVariants(scene)
    from rasterlab.io.images import save_png

    good = save_png(tmp_path / "good.png", renderer.image(0))
    bad = save_png(tmp_path / "bad.png", renderer.image(BIT["light-sign"] | BIT["uv-swapped"]))

    code, out, err = _run(capsys, "explain", str(good), str(scene_path), "--json")
    assert code == 0
    record = json.loads(out)
    assert record["verdict"] == "correct" and record["best"] == []
    assert len(record["ranking"]) == 1 + 17 + 136
    assert set(record["ranking"][0]) >= {"mistakes", "bad_fraction", "mean_abs",
                                         "coverage_mismatch"}
    assert "154/154" in err  # progress

    code, out, err = _run(capsys, "explain", str(bad), str(scene_path), "--out",
                          str(tmp_path / "page"), "--top", "3")
    assert code == 1
    first = out.splitlines()[0]
    assert first.startswith("verdict: mistake: uv-swapped + light-sign"), first
    assert len([ln for ln in out.splitlines() if ln[:4].strip().rstrip(".").isdigit()]) == 3
    page = (tmp_path / "page" / "explain.html").read_text()
    for name in ("student.png", "correct.png", "best.png", "heat-correct.png",
                 "heat-best.png"):
        assert (tmp_path / "page" / name).is_file()
        assert name in page
    assert "uv-swapped + light-sign" in page


def test_cli_other_size_is_one_line_error(tmp_path, capsys):
    scene_path = standin_scene(tmp_path)
    from rasterlab.io.images import save_png

    small = save_png(tmp_path / "small.png", np.zeros((10, 12, 3), np.uint8))
    code, out, err = _run(capsys, "explain", str(small), str(scene_path))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("rasterlab: error:")
    assert "12x10" in lines[0] and "150x110" in lines[0] and "small.png" in lines[0]


def test_cli_bad_inputs(tmp_path, capsys):
    scene_path = standin_scene(tmp_path)
    code, _, err = _run(capsys, "explain", str(tmp_path / "missing.png"), str(scene_path))
    assert code == 2 and "missing.png" in err and len(err.strip().splitlines()) == 1
    code, _, err = _run(capsys, "explain", str(scene_path), str(tmp_path / "model_1.obj"))
    assert code == 2 and ".toml" in err
    code, _, err = _run(capsys, "explain", "a.png", str(scene_path), "--top", "0")
    assert code == 2 and "--top" in err


def test_wireframe_scene_and_opengl_scene(tmp_path, capsys):
    """A lab-1 wireframe: only the prepare and output mistakes can show, the rest are
    named as the same picture. An OpenGL scene has no catalogue: correct or unknown."""
    from rasterlab.io.images import save_png

    write_standin(tmp_path)
    wire = tmp_path / "wire.toml"
    wire.write_text(scene_text("model_1.obj", None, w=150, h=110, shading="flat",
                               translate=[-0.0018, -0.0097, 0.33], rotate=[20.0, 35.0, 10.0],
                               fx=330.0, cx=75.0, cy=20.0).replace(
        'conventions = "course"', 'conventions = "course"\nmode = "wireframe"'),
        encoding="utf-8")
    scene = load_scene(wire)
    image = CourseVariants(scene).image(BIT["no-final-flip"])
    ex = explain(image, scene)
    named = {e.bits for e in ex.ranking if e.picture == 0}
    assert ex.verdict == "mistake" and ex.best.bits == BIT["no-final-flip"]
    assert BIT["no-final-flip"] | BIT["light-sign"] in named  # shading cannot show here

    opengl = tmp_path / "gl.toml"
    opengl.write_text('[image]\nwidth = 64\nheight = 48\n[[object]]\nmesh = "model_1.obj"\n',
                      encoding="utf-8")
    from cpu_raster import render

    good = save_png(tmp_path / "gl.png", render(load_scene(opengl)).color)
    assert main(["explain", str(good), str(opengl), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["verdict"] == "correct" and len(record["ranking"]) == 1
    white = save_png(tmp_path / "white.png", np.full((48, 64, 3), 255, np.uint8))
    assert main(["explain", str(white), str(opengl)]) == 1
    assert capsys.readouterr().out.startswith("verdict: unknown")
