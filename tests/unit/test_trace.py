"""``rasterlab trace`` / ``rasterlab.grading.trace.trace`` (docs/course.md "The numbers
behind a pixel"): the traced color is the render's pixel, the numbers are the lab's, one
pixel is checked against the lab formulas written here from docs/course.md (not by calling
rasterlab's course code), the CLI's JSON and its error lines."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from PIL import Image

import cpu_raster
from rasterlab import Image as SceneImage
from rasterlab import Mesh, RasterlabError, Scene, SceneObject, load_scene
from rasterlab.cli import main
from rasterlab.course.conventions import prepare_course
from rasterlab.course.standins import write_standin
from rasterlab.grading import trace as trace_mod
from rasterlab.grading.trace import TraceMismatch, differs_most, trace
from rasterlab.grading.trace_text import trace_html

SCENE = """\
[image]
width = 160
height = 160
background = [10, 20, 30]

[camera]
fx = 192.0
fy = 192.0
cx = 80.0
cy = 80.0
near = 0.01

[render]
conventions = "course"
cull = "back"

[[object]]
mesh = "model_1.obj"
shading = "{shading}"
{texture}
color = {color}
rotate = [0.0, 150.0, 0.0]
translate = [0.0065, -0.0495, 0.19]
"""

CASES = {
    "flat": ("flat", "", "[200, 180, 90]"),
    "gouraud": ("gouraud", 'texture = "bunny-atlas.jpg"', "[255, 255, 255]"),
    "phong": ("phong", 'texture = "bunny-atlas.jpg"', "[255, 255, 255]"),
}


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("trace")
    write_standin(folder)
    paths = {}
    for name, (shading, texture, color) in CASES.items():
        path = folder / f"{name}.toml"
        path.write_text(SCENE.format(shading=shading, texture=texture, color=color))
        paths[name] = path
    return paths


def drawn_pixels(frame, count=6):
    ys, xs = np.nonzero(frame.coverage)
    pick = np.linspace(0, len(xs) - 1, count).astype(int)
    return [(int(xs[k]), int(ys[k])) for k in pick]


@pytest.mark.parametrize("name", sorted(CASES))
def test_traced_pixels_are_the_render(scenes, name):
    from cpu_raster.course import rasterize

    scene = load_scene(scenes[name])
    frame = cpu_raster.render(scene)
    vis = rasterize(prepare_course(scene))
    h = scene.image.height
    for x, y in drawn_pixels(frame):
        t = trace(scenes[name], x, y)
        assert t.drawn and t.shading == name
        assert t.color == tuple(int(c) for c in frame.color[y, x])
        assert (t.u, t.v) == (x, h - 1 - y)
        l0, l1, l2 = t.barycentric
        assert min(t.barycentric) >= 0.0  # the labs' inclusive rule
        assert l0 + l1 + l2 == pytest.approx(1.0, abs=1e-12)
        assert t.face == int(vis.ids[t.v, t.u])  # the face the z-buffer kept
        assert t.z == t.zbuffer == float(vis.z[t.v, t.u])
        assert t.z == pytest.approx(sum(lam * c.z for lam, c in zip(t.barycentric, t.corners,
                                                                    strict=True)), rel=1e-12)
        assert t.f_index == t.face and t.obj_line is not None  # the stand-in has triangles
        for r in t.rivals:
            assert r.why in ("lost the z test", "culled", "behind near")
            if r.why == "lost the z test":
                assert r.z >= t.zbuffer
        if name == "flat":
            assert t.texel is None and t.normal == t.face_normal
        else:
            uv = [sum(lam * c.uv[k] for lam, c in zip(t.barycentric, t.corners, strict=True))
                  for k in range(2)]
            assert t.texel.uv == pytest.approx(uv, abs=1e-15)
        assert t.intensity == -t.cos
        json.dumps(t.to_dict(), allow_nan=False)
        assert f"({x}, {y})" in repr(t) and "<table" in t._repr_html_()


def test_rasterlab_trace_is_public_and_lazy():
    import subprocess
    import sys

    import rasterlab

    assert rasterlab.trace is trace and "trace" in rasterlab.__all__
    code = "import sys, rasterlab; rasterlab.trace; assert 'numba' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_undrawn_pixel(scenes):
    t = trace(scenes["gouraud"], 0, 0)
    assert not t.drawn and t.color == t.background == (10, 20, 30)
    assert t.face is None and t.zbuffer is None
    assert "background" in t.format()
    # beside the model: faces whose bounding box holds the pixel, each with an l_i < 0
    scene = load_scene(scenes["gouraud"])
    cov = cpu_raster.render(scene).coverage
    ys, xs = np.nonzero(~cov & np.roll(cov, 1, axis=1))
    t = trace(scene, int(xs[len(xs) // 2]), int(ys[len(ys) // 2]))
    assert not t.drawn and t.rivals
    assert {r.why for r in t.rivals} <= {"bounding box only", "culled"}
    assert all(min(r.barycentric) < 0 for r in t.rivals if r.why == "bounding box only")


def test_rivals_lost_the_z_test(scenes):
    # the stand-in's back is culled; without culling its back faces lose the z test
    scene = load_scene(scenes["flat"])
    from dataclasses import replace

    scene = replace(scene, render=replace(scene.render, cull="none"))
    frame = cpu_raster.render(scene)
    found = False
    for x, y in drawn_pixels(frame, 10):
        t = trace(scene, x, y)
        assert t.color == tuple(int(c) for c in frame.color[y, x])
        lost = [r for r in t.rivals if r.why == "lost the z test"]
        assert all(r.z >= t.zbuffer for r in lost)
        found = found or bool(lost)
    assert found


def test_back_faces_at_a_pixel_are_culled_rivals(scenes):
    """With culling the back faces that cover a pixel are listed as "culled"; without it the
    same faces lose the z test instead: culled + lost with culling = lost without."""
    from dataclasses import replace

    scene = load_scene(scenes["flat"])
    open_scene = replace(scene, render=replace(scene.render, cull="none"))
    frame = cpu_raster.render(scene)
    seen_culled = False
    for x, y in drawn_pixels(frame, 10):
        t, u = trace(scene, x, y), trace(open_scene, x, y)
        if t.face != u.face:
            continue  # a back face nearer than the front: not this property's case
        culled = {(r.object, r.face) for r in t.rivals if r.why == "culled"}
        lost = {(r.object, r.face) for r in t.rivals if r.why == "lost the z test"}
        lost_open = {(r.object, r.face) for r in u.rivals if r.why == "lost the z test"}
        if len(t.rivals) < 12 and len(u.rivals) < 12:  # the lists are cut at 12
            assert culled | lost == lost_open
        seen_culled = seen_culled or bool(culled)
    assert seen_culled  # the stand-in's back lies behind its front


# ------------------------------------------------------------------ by hand, from docs/course.md


def lab_obj(path):
    v, vt, vn, faces = [], [], [], []
    for line in open(path, encoding="utf-8"):
        p = line.split()
        if not p:
            continue
        if p[0] == "v":
            v.append([float(s) for s in p[1:4]])
        elif p[0] == "vt":
            vt.append([float(s) for s in p[1:3]])
        elif p[0] == "vn":
            vn.append([float(s) for s in p[1:4]])
        elif p[0] == "f":
            faces.append([[int(i) - 1 for i in c.split("/")] for c in p[1:4]])
    return v, vt, vn, faces


def test_one_pixel_by_hand(scenes):
    """The lab's program for one pixel: rotate, project, barycentric, Gouraud, texel."""
    v, vt, vn, faces = lab_obj(scenes["gouraud"].parent / "model_1.obj")
    b = math.radians(150.0)
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    t_ = np.array([0.0065, -0.0495, 0.19])
    tex = np.flipud(np.array(Image.open(scenes["gouraud"].parent / "bunny-atlas.jpg")))
    th, tw = tex.shape[:2]
    x, y = 80, 75
    t = trace(scenes["gouraud"], x, y)
    u_pix, v_pix = x, 160 - 1 - y
    assert (t.u, t.v) == (u_pix, v_pix)
    face = faces[t.face]
    p = [ry @ np.array(v[c[0]]) + t_ for c in face]
    uv = [(192.0 * q[0] / q[2] + 80.0, 192.0 * q[1] / q[2] + 80.0) for q in p]
    for c, q, (pu, pv) in zip(t.corners, p, uv, strict=True):
        assert (c.u, c.v, c.z) == pytest.approx((pu, pv, q[2]), rel=1e-12)
    (x0, y0), (x1, y1), (x2, y2) = uv
    den = (x0 - x2) * (y1 - y2) - (x1 - x2) * (y0 - y2)
    l0 = ((u_pix - x2) * (y1 - y2) - (x1 - x2) * (v_pix - y2)) / den
    l1 = ((x0 - x2) * (v_pix - y2) - (u_pix - x2) * (y0 - y2)) / den
    l2 = 1 - l0 - l1
    assert min(l0, l1, l2) >= 0
    assert t.barycentric == pytest.approx((l0, l1, l2), rel=1e-9, abs=1e-12)
    assert t.z == pytest.approx(l0 * p[0][2] + l1 * p[1][2] + l2 * p[2][2], rel=1e-12)
    light = np.array([0.0, 0.0, 1.0])
    cos_i = []
    for c, corner in zip(t.corners, face, strict=True):
        n = ry @ np.array(vn[corner[2]])
        assert c.normal == pytest.approx(tuple(n), rel=1e-12, abs=1e-15)
        cos_i.append(float(n @ light / (np.linalg.norm(n) * np.linalg.norm(light))))
        assert c.cos == pytest.approx(cos_i[-1], rel=1e-12)
    inten = -(l0 * cos_i[0] + l1 * cos_i[1] + l2 * cos_i[2])
    assert t.intensity == pytest.approx(inten, rel=1e-12)
    tu = l0 * vt[face[0][1]][0] + l1 * vt[face[1][1]][0] + l2 * vt[face[2][1]][0]
    tv = l0 * vt[face[0][1]][1] + l1 * vt[face[1][1]][1] + l2 * vt[face[2][1]][1]
    row, col = min(max(int(th * tv), 0), th - 1), min(max(int(tw * tu), 0), tw - 1)
    assert (t.texel.row, t.texel.col, t.texel.file_row) == (row, col, th - 1 - row)
    assert t.texel.rgb == tuple(int(c) for c in tex[row, col])
    assert t.color == tuple(int(c) for c in np.clip(tex[row, col] * inten, 0, 255)
                            .astype(np.uint8))


# ------------------------------------------------------------------ the check, other scenes


def test_a_render_that_differs_is_a_bug(scenes, monkeypatch):
    real = cpu_raster.render

    def off(scene, maps=True):
        frame = real(scene, maps)
        frame.color[...] = 7
        return frame

    monkeypatch.setattr(cpu_raster, "render", off)
    x, y = drawn_pixels(real(load_scene(scenes["phong"])), 1)[0]
    with pytest.raises(TraceMismatch):
        trace(scenes["phong"], x, y)


def test_opengl_scene_reads_the_maps():
    mesh = Mesh.from_arrays(np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]]),
                            np.array([[0, 1, 2]]))
    scene = Scene(objects=[SceneObject(mesh=mesh)], image=SceneImage(40, 30, (0, 0, 0)))
    frame = cpu_raster.render(scene)
    t = trace(scene, 20, 15)
    assert t.conventions == "opengl" and t.drawn and t.object == 0
    assert t.color == tuple(int(c) for c in frame.color[15, 20])
    assert t.depth == pytest.approx(float(frame.depth[15, 20]))
    assert t.normal == pytest.approx(tuple(float(c) for c in frame.normal[15, 20]))
    assert not trace(scene, 0, 0).drawn


def test_bad_pixels_and_scenes(scenes):
    for x, y in ((-1, 0), (0, 160), (160, 5)):
        with pytest.raises(RasterlabError, match="outside the 160x160 image"):
            trace(scenes["flat"], x, y)
    with pytest.raises(RasterlabError, match="integer"):
        trace(scenes["flat"], 1.5, 2)
    with pytest.raises(RasterlabError, match=r"\.toml"):
        trace(scenes["flat"].parent / "model_1.obj", 1, 2)


# ------------------------------------------------------------------ the CLI


def test_cli_json(scenes, capsys):
    frame = cpu_raster.render(load_scene(scenes["phong"]))
    x, y = drawn_pixels(frame, 1)[0]
    assert main(["trace", str(scenes["phong"]), "--pixel", f"{x},{y}", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["color"] == [int(c) for c in frame.color[y, x]]
    assert record["shading"] == "phong" and record["texel"]["rgb"]
    assert sum(record["barycentric"]) == pytest.approx(1.0)
    assert main(["trace", str(scenes["phong"]), "--pixel", f"{x},{y}"]) == 0
    text = capsys.readouterr().out
    assert "barycentric: l0=" in text and "texel: tex[" in text


@pytest.mark.parametrize("args, message", [
    (["--pixel", "400,3"], "outside the 160x160 image"),
    (["--pixel", "3;4"], "expected X,Y"),
    (["--pixel", "3"], "expected X,Y"),
])
def test_cli_errors(scenes, capsys, args, message):
    assert main(["trace", str(scenes["flat"]), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rasterlab: error:") and message in err[0]


def test_cli_not_a_scene(scenes, capsys):
    assert main(["trace", str(scenes["flat"].parent / "model_1.obj"), "--pixel", "1,1"]) == 2
    assert "needs a scene file (.toml)" in capsys.readouterr().err


# ------------------------------------------------------------------ explain's helpers


def test_differs_most():
    bg = (0, 0, 0)
    a = np.zeros((4, 5, 3), np.uint8)
    b = a.copy()
    assert differs_most(a, b, bg) is None
    a[1, 2] = (10, 0, 0)
    b[1, 2] = (10, 0, 40)   # 40 at (x=2, y=1)
    a[3, 0] = (0, 40, 0)    # also 40, later in row-major order
    b[2, 4] = (5, 5, 5)
    assert differs_most(a, b, bg) == (2, 1)
    assert differs_most(a, b, (10, 0, 40)) == (2, 1)  # drawn in one of the two
    with pytest.raises(RasterlabError):
        differs_most(a, b[:3], bg)


def test_trace_html_escapes(scenes):
    t = trace(scenes["flat"], 0, 0)
    page = trace_html(t)
    assert page.startswith("<table") and page.endswith("</table>")
    assert "<script" not in trace_html(trace_mod.Trace(**{**t.__dict__,
                                                          "scene": "<script>"}))


# ------------------------------------------------------------------ ties, polygons, objects

TIE_OBJ = """\
# a square as one quad: its fan's diagonal runs through the sampled pixels
v 0 0 1
v 10 0 1
v 10 10 1
v 0 10 1
f 1 2 \\
  3 4
f 1 2
"""

TIE_SCENE = """\
[image]
width = 16
height = 16

[camera]
projection = "scale"
fx = 1.0
fy = 1.0
cx = 2.0
cy = 2.0

[light]
direction = [0.0, 0.0, -1.0]

[render]
conventions = "course"
cull = "none"

[[object]]
mesh = "square.obj"
shading = "flat"
{more}"""


@pytest.fixture()
def square(tmp_path):
    (tmp_path / "square.obj").write_text(TIE_OBJ)
    path = tmp_path / "square.toml"
    path.write_text(TIE_SCENE.format(more=""))
    return path


def test_a_tie_goes_to_the_first_face_and_the_quad_is_one_f_line(square):
    from rasterlab.io.obj import face_lines

    assert [a.tolist() for a in face_lines(square.parent / "square.obj")] == [[0, 0], [6, 6]]
    t = trace(square, 5, 16 - 1 - 5)  # lab pixel (5, 5), on the diagonal
    assert (t.u, t.v) == (5, 5) and t.face == 0 and t.color == (255, 255, 255)
    assert (t.f_index, t.obj_line) == (0, 6)
    # the text names the f line as the student counts them: the first one, line 6
    assert "square.obj:6, f line #1)" in t.format()
    assert [(r.face, r.why, r.z) for r in t.rivals] == [(1, "lost the z test", t.z)]
    assert min(t.barycentric) == 0.0  # on the shared edge: inclusive
    t = trace(square, 3, 16 - 1 - 8)  # lab (3, 8): the fan's second triangle
    assert t.face == 1 and (t.f_index, t.obj_line) == (0, 6) and t.rivals == ()
    t = trace(square, 14, 0)
    assert not t.drawn and t.rivals == ()


def test_two_objects(square):
    square.write_text(TIE_SCENE.format(more='\n[[object]]\nmesh = "square.obj"\n'
                                       'shading = "flat"\ntranslate = [1.0, 0.0, -0.5]\n'))
    t = trace(square, 7, 16 - 1 - 4)  # lab (7, 4): both squares, the second one nearer
    assert t.object == 1 and t.face == 0 and t.z == 0.5
    assert [c.vertex for c in t.corners] == [0, 1, 2]  # the object's own v lines
    assert [(r.object, r.face, r.why) for r in t.rivals] == [(0, 0, "lost the z test")]
    assert "object 1, triangle 0" in t.format()


@pytest.mark.parametrize("mode", ["points", "wireframe"])
def test_lab1_modes(square, mode):
    square.write_text(TIE_SCENE.format(more="").replace('cull = "none"',
                                                        f'cull = "none"\nmode = "{mode}"'))
    t = trace(square, 2, 16 - 1 - 2)  # lab (2, 2): vertex 0
    assert t.mode == mode and t.drawn and t.color == (255, 255, 255)
    if mode == "points":
        assert [(c.vertex, c.u, c.v) for c in t.corners] == [(0, 2.0, 2.0)]
    assert not trace(square, 7, 16 - 1 - 7).drawn or mode == "wireframe"
    assert not trace(square, 0, 0).drawn


def test_explain_traces_where_a_student_differs_most(scenes):
    """What explain's page does: the pixel where the student's picture is most off, and
    the numbers of the correct render there."""
    from cpu_raster.course import draw_course

    scene = load_scene(scenes["gouraud"])
    prep = prepare_course(scene)
    correct = draw_course(prep).color
    student = draw_course(prep, ("texture-not-flipped",)).color
    x, y = differs_most(student, correct, scene.image.background)
    d = np.abs(student.astype(int) - correct.astype(int)).max(axis=2)
    assert d[y, x] == d.max() and np.flatnonzero(d == d.max())[0] == y * d.shape[1] + x
    t = trace(scene, x, y)
    assert t.color == tuple(int(c) for c in correct[y, x]) != tuple(student[y, x])
    assert f"({x}, {y})" in trace_html(t)
