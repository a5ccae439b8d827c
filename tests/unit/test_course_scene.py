"""The scene keys of the course conventions (docs/contract.md §7, rasterlab/scene/reader.py):
[render] conventions and mode, [camera] projection, and the keys that make no sense under
"course" as errors naming the key (exit 2 from the CLI, one line)."""

from __future__ import annotations

import numpy as np
import pytest

from rasterlab import load_scene
from rasterlab.cli import main
from rasterlab.course.conventions import lab_rotation
from rasterlab.errors import RasterlabError
from rasterlab.scene import apply_overrides

CAMERA = "[camera]\nfx = 100.0\nfy = 100.0\ncx = 50.0\ncy = 40.0\n"
RENDER = '[render]\nconventions = "course"\n'
OBJECT = '[[object]]\nmesh = "m.obj"\n'


def _write(tmp_path, text: str):
    (tmp_path / "m.obj").write_text("v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n")
    path = tmp_path / "s.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_course_scene_reads(tmp_path):
    s = load_scene(_write(tmp_path, CAMERA + 'projection = "scale"\nnear = 0.0\n' + RENDER
                          + 'mode = "wireframe"\ncull = "none"\n' + OBJECT
                          + "rotate = [10.0, 20.0, 30.0]\n"))
    assert s.render.conventions == "course" and s.render.mode == "wireframe"
    assert s.camera.projection == "scale" and s.camera.fov is None
    assert (s.camera.fx, s.camera.fy, s.camera.cx, s.camera.cy) == (100.0, 100.0, 50.0, 40.0)
    assert s.render.cull == "none" and s.lights[0].direction is None


def test_defaults_stay_opengl(tmp_path):
    s = load_scene(_write(tmp_path, OBJECT))
    assert s.render.conventions == "opengl" and s.render.mode == "fill"
    assert s.camera.projection == "perspective"


@pytest.mark.parametrize("table,line,key", [
    ("camera", "eye = [0.0, 0.0, 3.0]", "[camera] eye"),
    ("camera", "target = [0.0, 0.0, 0.0]", "[camera] target"),
    ("camera", "up = [0.0, 1.0, 0.0]", "[camera] up"),
    ("camera", "fov = 45.0", "[camera] fov"),
    ("light", "ambient = 0.1", "[light] ambient"),
    ("light", "color = [255, 0, 0]", "[light] color"),
    ("light", "shadows = true", "[light] shadows"),
    ("render", 'interpolation = "affine"', "[render] interpolation"),
    ("render", 'filter = "bilinear"', "[render] filter"),
    ("render", 'wrap = "clamp"', "[render] wrap"),
    ("object", "quaternion = [1.0, 0.0, 0.0, 0.0]", "[[object]] #1 quaternion"),
    ("object", 'normal_map = "m.obj"', "[[object]] #1 normal_map"),
])
def test_keys_without_meaning_under_course_name_the_key(tmp_path, table, line, key):
    parts = {"camera": CAMERA, "light": "[light]\n", "render": RENDER, "object": OBJECT}
    parts[table] += line + "\n"
    path = _write(tmp_path, "".join(parts[k] for k in ("camera", "light", "render", "object")))
    with pytest.raises(RasterlabError) as e:
        load_scene(path)
    assert key in str(e.value) and "course" in str(e.value)
    assert str(path) in str(e.value)


def test_missing_intrinsics_and_bad_values(tmp_path):
    with pytest.raises(RasterlabError, match="needs fx, fy, cx, cy.*missing cx, cy"):
        load_scene(_write(tmp_path, "[camera]\nfx = 1.0\nfy = 1.0\n" + RENDER + OBJECT))
    with pytest.raises(RasterlabError, match=r"\[camera\] fx must not be 0"):
        load_scene(_write(tmp_path, CAMERA.replace("fx = 100.0", "fx = 0.0") + RENDER + OBJECT))
    with pytest.raises(RasterlabError, match=r"\[camera\] projection must be one of"):
        load_scene(_write(tmp_path, CAMERA + 'projection = "ortho"\n' + RENDER + OBJECT))
    with pytest.raises(RasterlabError, match=r"\[render\] conventions must be one of"):
        load_scene(_write(tmp_path, '[render]\nconventions = "labs"\n' + OBJECT))


def test_course_only_keys_under_opengl(tmp_path):
    with pytest.raises(RasterlabError, match=r"\[camera\] projection is a key of"):
        load_scene(_write(tmp_path, '[camera]\nprojection = "scale"\n' + OBJECT))
    with pytest.raises(RasterlabError, match=r"\[render\] mode = 'points' is a mode of"):
        load_scene(_write(tmp_path, '[render]\nmode = "points"\n' + OBJECT))


def test_flags_without_meaning_under_course(tmp_path):
    s = load_scene(_write(tmp_path, CAMERA + RENDER + OBJECT))
    for kw in ({"interpolation": "affine"}, {"filter": "bilinear"}, {"wrap": "clamp"}):
        with pytest.raises(RasterlabError, match="--.* has no meaning under"):
            apply_overrides(s, **kw)
    assert apply_overrides(s, shading="flat").objects[0].shading == "flat"


def test_cli_one_line_error(tmp_path, capsys):
    path = _write(tmp_path, CAMERA + "fov = 30.0\n" + RENDER + OBJECT)
    assert main(["render", str(path), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "[camera] fov has no meaning" in err[0]


def test_lab_rotation_matrices():
    """R = Rx(a) Ry(b) Rz(c) as the lab prints them, +sin above the diagonal in each (Rx
    and Rz the transposes of the usual counter-clockwise ones, Ry the usual one)."""
    a = 30.0
    c, s = np.cos(np.radians(a)), np.sin(np.radians(a))
    np.testing.assert_allclose(lab_rotation([a, 0, 0]), [[1, 0, 0], [0, c, s], [0, -s, c]])
    np.testing.assert_allclose(lab_rotation([0, a, 0]), [[c, 0, s], [0, 1, 0], [-s, 0, c]])
    np.testing.assert_allclose(lab_rotation([0, 0, a]), [[c, s, 0], [-s, c, 0], [0, 0, 1]])
    r = lab_rotation([10.0, 20.0, 30.0])
    np.testing.assert_allclose(r, lab_rotation([10, 0, 0]) @ lab_rotation([0, 20, 0])
                               @ lab_rotation([0, 0, 30]))
    np.testing.assert_allclose(lab_rotation([10.0, 20.0, 30.0], usual=True),
                               lab_rotation([-10, 0, 0]) @ lab_rotation([0, 20, 0])
                               @ lab_rotation([0, 0, -30]))


def test_light_tables_without_meaning_under_course(tmp_path):
    path = _write(tmp_path, CAMERA + RENDER + "[[light]]\ndirection = [0, 0, 1]\n" + OBJECT)
    with pytest.raises(RasterlabError, match=r"\[\[light\]\] tables have no meaning"):
        load_scene(path)


def test_degenerate_triangle_under_course(tmp_path):
    """A zero-area triangle (zero normal) is unlit, not a division by zero: the picture is
    the one without it (it covers no pixel)."""
    from cpu_raster.render import render

    text = CAMERA + RENDER + 'cull = "none"\n' + OBJECT + 'shading = "flat"\n'
    (tmp_path / "m.obj").write_text("v 0 0 1\nv 1 0 1\nv 0 1 1\nv 2 2 1\n"
                                    "f 1 2 3\nf 1 4 4\n")
    path = tmp_path / "s.toml"
    path.write_text(text, encoding="utf-8")
    with_degenerate = render(load_scene(path))
    (tmp_path / "m.obj").write_text("v 0 0 1\nv 1 0 1\nv 0 1 1\nv 2 2 1\nf 1 2 3\n")
    assert np.array_equal(with_degenerate.color, render(load_scene(path)).color)
    # the other triangle's pixels: corners (50, 40), (150, 40), (50, 140), the labs'
    # barycentric test (SPEC §7) at every integer point of the box; of the 5151 points
    # i + j <= 100, float64 rounding of l2 = 1 - l0 - l1 drops some on the hypotenuse
    ys, xs = np.mgrid[40:141, 50:151].astype(np.float64)
    x0, y0, x1, y1, x2, y2 = 50.0, 40.0, 150.0, 40.0, 50.0, 140.0
    den = (x0 - x2) * (y1 - y2) - (x1 - x2) * (y0 - y2)
    l0 = ((xs - x2) * (y1 - y2) - (x1 - x2) * (ys - y2)) / den
    l1 = ((x0 - x2) * (ys - y2) - (xs - x2) * (y0 - y2)) / den
    inside = (l0 >= 0) & (l1 >= 0) & (1.0 - l0 - l1 >= 0)
    assert 5100 < int(inside.sum()) <= 5151
    assert int(with_degenerate.coverage.sum()) == int(inside.sum())


def test_course_default_light_and_corner_uvs(tmp_path):
    """Under the course conventions (docs/contract.md §7), by hand: without a [light]
    direction the labs' l = [0, 0, 1] (camera space, as given); each corner's uv is its
    own vt, the first vt of the file included (vt 1 is uv index 0), and (0, 0) for a
    corner without vt."""
    from rasterlab.course.conventions import prepare_course

    (tmp_path / "m.obj").write_text("v 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
                                    "vt 0.25 0.75\nvt 0.5 0.125\n"
                                    "f 1/1 2/2 3/1\nf 2 4 3\n")
    path = tmp_path / "s.toml"
    path.write_text("[image]\nwidth = 8\nheight = 8\n"
                    "[camera]\nfx = 4.0\nfy = 4.0\ncx = 4.0\ncy = 4.0\n"
                    '[render]\nconventions = "course"\n[[object]]\nmesh = "m.obj"\n',
                    encoding="utf-8")
    prep = prepare_course(load_scene(path))
    assert np.asarray(prep.light).tolist() == [0.0, 0.0, 1.0]
    assert prep.uvs.tolist() == [[[0.25, 0.75], [0.5, 0.125], [0.25, 0.75]],
                                 [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]]
