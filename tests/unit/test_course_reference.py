"""The course mode (docs/contract.md §7) held to a reference written from the lab formulas
alone: one plain function per lab, a loop per triangle, as a student writes it. The CPU
must agree pixel for pixel (0 differing pixels) in fill, wireframe and points mode, on
meshes that force ties (edges through the integer pixels the labs sample) and on a real
model from ../shared/models.

Each mistake of ``rasterlab explain``'s catalogue (docs/explain.md) is written into the
reference from its description there, and the CPU's variant of that mistake (the one
explain compares a student's picture with) must agree pixel for pixel too.

The reference imports none of rasterlab's course code: it reads the OBJ text itself.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from cpu_raster import render
from rasterlab import load_scene
from rasterlab.course.standins import standin_arrays, write_standin
from rasterlab.diff import assert_images_close
from rasterlab.paths import models_dir

REQUIRE_MODELS = os.environ.get("RASTERLAB_REQUIRE_MODELS") == "1"


# ------------------------------------------------------------------ the student's code


def read_obj(path, one_based=False):
    """v, vt, vn lists and faces [[(v, vt, vn) x 3], ...] with 0-based indices (-1: none).
    ``one_based`` (the mistake one-based-indices): the file's numbers as they are, no -1."""
    v, vt, vn, faces = [], [], [], []
    for line in open(path, encoding="utf-8"):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            v.append([float(p) for p in parts[1:4]])
        elif parts[0] == "vt":
            vt.append([float(p) for p in parts[1:3]])
        elif parts[0] == "vn":
            vn.append([float(p) for p in parts[1:4]])
        elif parts[0] == "f":
            corners = []
            for p in parts[1:]:
                idx = (p.split("/") + ["", ""])[:3]
                corners.append([(int(i) if one_based else int(i) - 1) if i else -1
                                for i in idx])
            for k in range(1, len(corners) - 1):
                faces.append([corners[0], corners[k], corners[k + 1]])
    return v, vt, vn, faces


def rotation(a, b, c, usual=False):
    """The labs' R = Rx Ry Rz (degrees). ``usual`` (the mistake rotation-transposed): the
    textbook's counter-clockwise matrices, -sin above the diagonal of Rx and Rz."""
    a, b, c = math.radians(a), math.radians(b), math.radians(c)
    if usual:
        rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)],
                       [0, math.sin(a), math.cos(a)]])
        ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0],
                       [-math.sin(b), 0, math.cos(b)]])
        rz = np.array([[math.cos(c), -math.sin(c), 0], [math.sin(c), math.cos(c), 0],
                       [0, 0, 1]])
        return rx @ ry @ rz
    rx = np.array([[1, 0, 0], [0, math.cos(a), math.sin(a)], [0, -math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rz = np.array([[math.cos(c), math.sin(c), 0], [-math.sin(c), math.cos(c), 0], [0, 0, 1]])
    return rx @ ry @ rz


def transform(p, r, t, s):
    """v' = R (s v) + t, one vertex."""
    x, y, z = p[0] * s, p[1] * s, p[2] * s
    return [r[i][0] * x + r[i][1] * y + r[i][2] * z + t[i] for i in range(3)]


def rotate_only(n, r):
    return [r[i][0] * n[0] + r[i][1] * n[1] + r[i][2] * n[2] for i in range(3)]


def project(p, cam):
    if cam["projection"] == "scale":
        return cam["fx"] * p[0] + cam["cx"], cam["fy"] * p[1] + cam["cy"]
    return cam["fx"] * p[0] / p[2] + cam["cx"], cam["fy"] * p[1] / p[2] + cam["cy"]


def cosine(n, lt, normalized=True):
    """cos(n, l) = (n . l) / (|n| |l|); not ``normalized`` (the mistake
    unnormalized-normals): the dot product alone."""
    d = n[0] * lt[0] + n[1] * lt[1] + n[2] * lt[2]
    if not normalized:
        return d
    return d / (np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
                * np.sqrt(lt[0] * lt[0] + lt[1] * lt[1] + lt[2] * lt[2]))


def face_normal(v0, v1, v2):
    a = [v1[i] - v2[i] for i in range(3)]
    b = [v1[i] - v0[i] for i in range(3)]
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def put(img, x, y, color, transposed=False):
    """img[y, x] = color where (x, y) is in the image; ``transposed`` (the mistake):
    img[x, y] instead, left out where that is not in the image (docs/explain.md)."""
    h, w = img.shape[:2]
    if 0 <= x < w and 0 <= y < h:
        if not transposed:
            img[y, x] = color
        elif x < h and y < w:
            img[x, y] = color


def bresenham(img, x0, y0, x1, y1, color, transposed=False):
    steep = False
    if abs(x0 - x1) < abs(y0 - y1):
        x0, y0, x1, y1 = y0, x0, y1, x1
        steep = True
    if x0 > x1:
        x0, x1, y0, y1 = x1, x0, y1, y0
    y = y0
    dy = 2 * abs(y1 - y0)
    derror = 0
    step = 1 if y1 > y0 else -1
    for x in range(x0, x1 + 1):
        px, py = (y, x) if steep else (x, y)
        put(img, px, py, color, transposed)
        derror += dy
        if derror > x1 - x0:
            derror -= 2 * (x1 - x0)
            y += step


def lab1_points(model, scene, mistakes=frozenset()):
    """Lab 1: every vertex's pixel (int(u), int(v)); the image flipped at the end.
    ``mistakes``: those of the catalogue that can show here, as in :func:`labs_2_to_4`."""
    v, _, _, _ = read_obj(model)
    img = np.zeros((scene["h"], scene["w"], 3), np.uint8)
    r = rotation(*scene["rotate"], usual="rotation-transposed" in mistakes)
    for p in v:
        q = transform(p, r, scene["translate"], scene["scale"])
        if scene["projection"] != "scale" and q[2] <= scene["near"]:
            continue
        x, y = project(q, scene)
        put(img, int(x), int(y), scene["color"], "transposed" in mistakes)
    return img if "no-final-flip" in mistakes else np.flipud(img)


def lab1_wireframe(model, scene, mistakes=frozenset()):
    """Lab 1: the edges of every face with the integer Bresenham (``mistakes`` as in
    :func:`labs_2_to_4`; one-based indices wrap past the end)."""
    one_based = "one-based-indices" in mistakes
    v, _, _, faces = read_obj(model, one_based)
    img = np.zeros((scene["h"], scene["w"], 3), np.uint8)
    r = rotation(*scene["rotate"], usual="rotation-transposed" in mistakes)
    q = [transform(p, r, scene["translate"], scene["scale"]) for p in v]
    for face in faces:
        corners = [q[c[0] % len(q)] if one_based else q[c[0]] for c in face]
        if scene["projection"] != "scale" and min(c[2] for c in corners) <= scene["near"]:
            continue
        pts = [project(c, scene) for c in corners]
        for a, b in ((0, 1), (1, 2), (2, 0)):
            bresenham(img, int(pts[a][0]), int(pts[a][1]), int(pts[b][0]), int(pts[b][1]),
                      scene["color"], "transposed" in mistakes)
    return img if "no-final-flip" in mistakes else np.flipud(img)


def barycentric(x, y, x0, y0, x1, y1, x2, y2):
    l0 = ((x - x2) * (y1 - y2) - (x1 - x2) * (y - y2)) / (
        (x0 - x2) * (y1 - y2) - (x1 - x2) * (y0 - y2))
    l1 = ((x0 - x2) * (y - y2) - (x - x2) * (y0 - y2)) / (
        (x0 - x2) * (y1 - y2) - (x1 - x2) * (y0 - y2))
    l2 = 1.0 - l0 - l1
    return l0, l1, l2


def average_normals(q, faces, normalise=True):
    """The lecture's second way to get normals: per vertex, the average of the unit normals
    (v1 - v2) x (v1 - v0) of the faces around it (here in camera space, where the labs
    shade), normalised; not ``normalise``: their sum, as docs/course.md states it (the
    same cosines, so the same Gouraud picture; Phong interpolates the lengths too).
    Zero-area faces have no direction and add nothing."""
    acc = [[0.0, 0.0, 0.0] for _ in q]
    for face in faces:
        n = face_normal(*(q[c[0]] for c in face))
        length = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
        if length == 0.0:
            continue
        for c in face:
            for i in range(3):
                acc[c[0]][i] += n[i] / length
    out = []
    for a in acc:
        length = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
        out.append([x / length for x in a] if length > 0.0 and normalise else a)
    return out


def labs_2_to_4(model, scene, texture=None, mistakes=frozenset()):
    """Lab 2 (filling, flat shading, culling, z-buffer), lab 3 (projection, rotation) and
    lab 4 (Gouraud, Phong, texture): one loop over the triangles, the bounding box of each
    in numpy.

    ``mistakes``: names of docs/explain.md's catalogue, each written here as a student
    would write it wrong, from its description there (``if "name" in m`` marks each)."""
    m = mistakes
    one_based = "one-based-indices" in m
    v, vt, vn, faces = read_obj(model, one_based)

    def at(seq, i):  # one-based: the index past the end wraps to the first (docs/explain.md)
        return seq[i % len(seq)] if one_based else seq[i]

    def vi(c):  # the v index a corner uses
        return c[0] % len(v) if one_based else c[0]

    h, w = scene["h"], scene["w"]
    img = np.zeros((h, w, 3), np.uint8)
    img[:] = scene["background"]
    reversed_z = "zbuffer-reversed" in m and "no-zbuffer" not in m
    zbuf = np.full((h, w), -np.inf if reversed_z else np.inf)
    r = rotation(*scene["rotate"], usual="rotation-transposed" in m)
    q = [transform(p, r, scene["translate"], scene["scale"]) for p in v]
    averaged = scene.get("normals", "auto") == "average" or not vn
    n_vertex = average_normals(q, [[(vi(c),) for c in face] for face in faces],
                               scene.get("average", "unit") == "unit") if averaged else None
    n_rot = [rotate_only(n, r) for n in vn]
    light = scene["light"]
    normalized = "unnormalized-normals" not in m
    sign = 1.0 if "light-sign" in m else -1.0  # the lecture's I = -cos
    color = np.array(scene["color"], np.float64)
    tex = None
    if texture is not None:
        tex = np.array(Image.open(texture).convert("RGB"))
        if "texture-not-flipped" not in m:
            tex = np.flipud(tex)
    shading = scene["shading"]
    if "flat-instead-of-gouraud" in m:
        shading = "flat"
    for face in faces:
        v0, v1, v2 = (q[vi(c)] for c in face)
        if scene["projection"] != "scale" and min(v0[2], v1[2], v2[2]) <= scene["near"]:
            continue
        n = face_normal(v0, v1, v2)
        if scene["cull"] and "no-culling" not in m:
            if "cull-inverted" in m:
                if not cosine(n, [0.0, 0.0, 1.0]) > 0:
                    continue
            elif not cosine(n, [0.0, 0.0, 1.0]) < 0:
                continue
        (x0, y0), (x1, y1), (x2, y2) = (project(p, scene) for p in (v0, v1, v2))
        if (x0 - x2) * (y1 - y2) - (x1 - x2) * (y0 - y2) == 0:
            continue
        xmin = max(math.floor(min(x0, x1, x2)), 0)
        xmax = min(math.ceil(max(x0, x1, x2)), w - 1)
        ymin = max(math.floor(min(y0, y1, y2)), 0)
        ymax = min(math.ceil(max(y0, y1, y2)), h - 1)
        if xmin > xmax or ymin > ymax:
            continue
        ys, xs = np.mgrid[ymin:ymax + 1, xmin:xmax + 1].astype(np.float64)
        if "pixel-centers" in m:  # sampled at the pixel's center, as OpenGL does
            l0, l1, l2 = barycentric(xs + 0.5, ys + 0.5, x0, y0, x1, y1, x2, y2)
        else:
            l0, l1, l2 = barycentric(xs, ys, x0, y0, x1, y1, x2, y2)
        inside = (l0 >= 0) & (l1 >= 0) & (l2 >= 0)
        z = l0 * v0[2] + l1 * v1[2] + l2 * v2[2]
        if "no-zbuffer" in m:
            win = inside
        elif reversed_z:
            win = inside & (z > zbuf[ymin:ymax + 1, xmin:xmax + 1])
        else:
            win = inside & (z < zbuf[ymin:ymax + 1, xmin:xmax + 1])
        if not win.any():
            continue
        l0, l1, l2, z = l0[win], l1[win], l2[win], z[win]
        if "perspective-correct" in m:  # (l_i / z_i) / sum(l_j / z_j) for the attributes
            w0, w1, w2 = l0 / v0[2], l1 / v1[2], l2 / v2[2]
            ws = w0 + w1 + w2
            l0, l1, l2 = w0 / ws, w1 / ws, w2 / ws
        if shading == "flat":
            inten = sign * cosine(n, light, normalized) * np.ones_like(l0)
        else:
            if averaged:
                ns = [n_vertex[vi(c)] for c in face]
            else:
                ns = [at(n_rot, c[2]) for c in face]
            if shading == "gouraud":
                i0, i1, i2 = (cosine(nn, light, normalized) for nn in ns)
                inten = sign * (l0 * i0 + l1 * i1 + l2 * i2)
            else:
                nx = l0 * ns[0][0] + l1 * ns[1][0] + l2 * ns[2][0]
                ny = l0 * ns[0][1] + l1 * ns[1][1] + l2 * ns[2][1]
                nz = l0 * ns[0][2] + l1 * ns[1][2] + l2 * ns[2][2]
                inten = sign * cosine([nx, ny, nz], light, normalized)
        if tex is None:
            value = inten[:, None] * color[None, :]
        else:
            th, tw = tex.shape[:2]
            if "vertex-index-for-uv" in m:  # vt looked up with the v index
                uvs = [vt[vi(c) % len(vt)] for c in face]
            else:
                uvs = [at(vt, c[1]) for c in face]
            u = l0 * uvs[0][0] + l1 * uvs[1][0] + l2 * uvs[2][0]
            vv = l0 * uvs[0][1] + l1 * uvs[1][1] + l2 * uvs[2][1]
            if "uv-swapped" in m:  # tex[int(w u), int(h v)]: row from u, column from v
                rows = np.array([min(max(int(s), 0), th - 1) for s in tw * u])
                cols = np.array([min(max(int(s), 0), tw - 1) for s in th * vv])
            else:
                rows = np.array([min(max(int(s), 0), th - 1) for s in th * vv])
                cols = np.array([min(max(int(s), 0), tw - 1) for s in tw * u])
            value = tex[rows, cols] * inten[:, None] * (color[None, :] / 255.0)
        yy, xx = ys[win].astype(int), xs[win].astype(int)
        zbuf[yy, xx] = z
        if "no-clamp" in m:
            # value.astype(np.uint8) without the clip: x86's cast of the truncated value,
            # which numpy's int64 -> uint8 cast gives portably (int(value) mod 256)
            out = value.astype(np.int64).astype(np.uint8)
        else:
            out = np.clip(value, 0, 255).astype(np.uint8)
        if "transposed" in m:  # img[x, y]: what falls outside the image is not drawn
            ok = (xx < h) & (yy < w)
            img[xx[ok], yy[ok]] = out[ok]
        else:
            img[yy, xx] = out
    return img if "no-final-flip" in m else np.flipud(img)


# ------------------------------------------------------------------ scenes on both sides


def scene_dict(**kw):
    d = dict(w=160, h=120, fx=1.0, fy=1.0, cx=0.0, cy=0.0, projection="perspective",
             near=0.01, rotate=(0.0, 0.0, 0.0), translate=(0.0, 0.0, 0.0), scale=1.0,
             light=(0.0, 0.0, 1.0), color=(255, 255, 255), background=(0, 0, 0),
             shading="flat", cull=True, mode="fill", texture=None, normals="auto")
    d.update(kw)
    return d


def write_scene(folder: Path, model: Path, s: dict) -> Path:
    tex = f'texture = "{Path(s["texture"]).as_posix()}"\n' if s["texture"] else ""
    text = f"""
[image]
width = {s["w"]}
height = {s["h"]}
background = {list(s["background"])}
[camera]
fx = {s["fx"]!r}
fy = {s["fy"]!r}
cx = {s["cx"]!r}
cy = {s["cy"]!r}
near = {s["near"]!r}
projection = "{s["projection"]}"
[light]
direction = {[float(x) for x in s["light"]]}
[render]
conventions = "course"
mode = "{s["mode"]}"
cull = "{"back" if s["cull"] else "none"}"
[[object]]
mesh = "{model.as_posix()}"
shading = "{s["shading"]}"
normals = "{s["normals"]}"
color = {list(s["color"])}
rotate = {[float(x) for x in s["rotate"]]}
translate = {[float(x) for x in s["translate"]]}
scale = {float(s["scale"])!r}
{tex}"""
    path = folder / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return path


def reference(model: Path, s: dict, mistakes=frozenset()) -> np.ndarray:
    if s["mode"] == "points":
        return lab1_points(model, s, mistakes)
    if s["mode"] == "wireframe":
        return lab1_wireframe(model, s, mistakes)
    return labs_2_to_4(model, s, s["texture"], mistakes)


def check_same(tmp_path: Path, model: Path, s: dict) -> np.ndarray:
    expected = reference(model, s)
    got = render(load_scene(write_scene(tmp_path, model, s))).color
    assert got.shape == expected.shape
    differing = int(np.count_nonzero(np.any(got != expected, axis=2)))
    if differing:  # saves the images and heat map
        assert_images_close(got, expected, max_diff=0, max_bad_fraction=0.0)
    assert differing == 0
    return got


def tie_grid_obj(path: Path, nx: int = 12, ny: int = 9, cell: int = 10, z: float = 1.0,
                 flipped_every: int = 5) -> Path:
    """A grid of squares cell px wide split along alternating diagonals, vertices at integer
    pixels (fx = fy = 1, cx = cy = 0 and z = 1: u = x): every shared edge passes through
    pixel positions the labs sample, so ties (l = 0) are everywhere. Every
    ``flipped_every``-th triangle is wound the other way (back-facing), and z varies so
    the z-buffer decides."""
    lines = []
    for j in range(ny + 1):
        for i in range(nx + 1):
            zz = z + 0.01 * ((i * 7 + j * 3) % 5)
            lines.append(f"v {i * cell * zz!r} {j * cell * zz!r} {zz!r}")
    k = 0
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i + 1
            b, c, d = a + 1, a + nx + 1, a + nx + 2
            tris = [(a, d, b), (a, c, d)] if (i + j) % 2 else [(a, c, b), (b, c, d)]
            for t in tris:
                k += 1
                if k % flipped_every == 0:
                    t = (t[0], t[2], t[1])
                lines.append("f " + " ".join(str(x) for x in t))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# ------------------------------------------------------------------ tests


@pytest.mark.parametrize("cull", [True, False])
def test_fill_ties_on_integer_grid(tmp_path, cull):
    model = tie_grid_obj(tmp_path / "grid.obj")
    s = scene_dict(cull=cull, color=(200, 150, 100), light=(0.3, -0.2, 1.0))
    got = check_same(tmp_path, model, s)
    assert np.count_nonzero(np.any(got != 0, axis=2)) > 5000


def test_fill_ties_on_a_coarse_grid_and_large_triangles(tmp_path):
    """Cells 40 px wide (the kernel's per-row spans), and 40 random triangles up to twice
    the image with corners on integer and half-integer pixels, in both windings."""
    model = tie_grid_obj(tmp_path / "grid.obj", nx=4, ny=3, cell=40, flipped_every=3)
    check_same(tmp_path, model, scene_dict(cull=False, color=(200, 150, 100),
                                           light=(0.3, -0.2, 1.0)))
    g = np.random.default_rng(5)
    pts = np.round(g.uniform(-160.0, 320.0, (40, 3, 2)) * 2.0) / 2.0
    zs = g.uniform(1.0, 3.0, (40, 3))
    lines = [f"v {x!r} {y!r} 1.0" for x, y in pts.reshape(-1, 2).tolist()]
    lines += ["vn 0 0 -1"]
    lines += [f"f {3 * k + 1}//1 {3 * k + 2}//1 {3 * k + 3}//1" for k in range(40)]
    (tmp_path / "big.obj").write_text("\n".join(lines) + "\n", encoding="utf-8")
    for scale in (False, True):  # scale: z varies (the z-buffer decides)
        if scale:
            lines = [f"v {x!r} {y!r} {z!r}" for (x, y), z in zip(
                pts.reshape(-1, 2).tolist(), zs.reshape(-1).tolist(), strict=True)]
            lines += ["vn 0 0 -1"]
            lines += [f"f {3 * k + 1}//1 {3 * k + 2}//1 {3 * k + 3}//1" for k in range(40)]
            (tmp_path / "big.obj").write_text("\n".join(lines) + "\n", encoding="utf-8")
        s = scene_dict(cull=False, shading="gouraud", projection="scale" if scale
                       else "perspective", light=(0.3, -0.2, 1.0))
        check_same(tmp_path, tmp_path / "big.obj", s)


def test_fill_ties_scale_projection_with_translate(tmp_path):
    """lab 2's u = fx x + cx with a half-integer cx: ties at every shared edge too."""
    model = tie_grid_obj(tmp_path / "grid.obj", z=0.5)
    s = scene_dict(projection="scale", fx=2.0, fy=2.0, cx=3.5, cy=-2.0, cull=False,
                   color=(90, 255, 30))
    check_same(tmp_path, model, s)


@pytest.mark.parametrize("mode", ["wireframe", "points"])
@pytest.mark.parametrize("projection", ["perspective", "scale"])
def test_lines_and_points_on_standin(tmp_path, mode, projection):
    model, _ = write_standin(tmp_path)
    if projection == "scale":
        s = scene_dict(mode=mode, projection="scale", w=300, h=260, fx=1500.0, fy=1500.0,
                       cx=170.0, cy=-40.0, color=(255, 80, 0))
    else:
        s = scene_dict(mode=mode, w=300, h=260, fx=500.0, fy=500.0, cx=150.0, cy=20.0,
                       translate=(0.003, 0.0026, 0.324), rotate=(10.0, 35.0, -5.0))
    got = check_same(tmp_path, model, s)
    assert np.count_nonzero(np.any(got != 0, axis=2)) > (3000 if mode == "wireframe" else 500)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("textured", [False, True])
def test_labs_2_to_4_on_standin(tmp_path, shading, textured):
    model, tex = write_standin(tmp_path)
    s = scene_dict(w=320, h=280, fx=600.0, fy=600.0, cx=160.0, cy=40.0, shading=shading,
                   translate=(0.003, 0.0026, 0.324), rotate=(15.0, 40.0, 5.0),
                   light=(0.2, -0.3, 1.0), color=(255, 220, 180),
                   texture=tex if textured else None, background=(10, 20, 30))
    got = check_same(tmp_path, model, s)
    assert np.count_nonzero(np.any(got != (10, 20, 30), axis=2)) > 10000


def test_lab2_flat_scale_projection_on_standin(tmp_path):
    model, _ = write_standin(tmp_path)
    s = scene_dict(projection="scale", w=300, h=300, fx=1800.0, fy=1800.0, cx=180.0,
                   cy=-50.0, shading="flat", rotate=(0.0, 0.0, 0.0))
    check_same(tmp_path, model, s)


def _african_head() -> Path | None:
    root = models_dir()
    path = None if root is None else root / "african_head" / "african_head.obj"
    if path is None or not path.is_file():
        if REQUIRE_MODELS:
            pytest.fail("RASTERLAB_REQUIRE_MODELS=1 but african_head.obj is missing")
        pytest.skip("../shared/models/african_head is not here")
    return path


@pytest.mark.parametrize("mode,shading", [("fill", "gouraud"), ("fill", "phong"),
                                          ("fill", "flat"), ("wireframe", "flat"),
                                          ("points", "flat")])
def test_real_model(tmp_path, mode, shading):
    model = _african_head()
    tex = model.parent / "african_head_diffuse.tga"
    s = scene_dict(w=360, h=400, fx=700.0, fy=700.0, cx=180.0, cy=200.0, mode=mode,
                   shading=shading, translate=(0.0, 0.0, 2.5), rotate=(5.0, 200.0, 0.0),
                   texture=tex if mode == "fill" and shading != "flat" else None)
    got = check_same(tmp_path, model, s)
    assert np.count_nonzero(np.any(got != 0, axis=2)) > (1000 if mode == "points" else 8000)


# ------------------------------------------------------------------ the catalogue's mistakes


def write_cup(folder: Path) -> Path:
    """The stand-in's upper part (an open cup: back faces show inside it, so no-culling
    can), its vt in reverse order and its vn rolled, so a corner's three indices differ."""
    pos, uv, nrm, tri = standin_arrays(12, 24)
    tri = tri[np.all(pos[tri, 1] > 0.09, axis=1)]
    n = len(pos)
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in pos.tolist()]
    lines += [f"vt {a!r} {b!r}" for a, b in uv[::-1].tolist()]
    lines += [f"vn {x!r} {y!r} {z!r}" for x, y, z in np.roll(nrm, -5, axis=0).tolist()]
    for a, b, c in tri.tolist():
        lines.append("f " + " ".join(f"{i + 1}/{n - i}/{(i - 5) % n + 1}" for i in (a, b, c)))
    path = folder / "cup.obj"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def mistake_scenes(folder: Path) -> dict[str, tuple[Path, dict]]:
    """Two small textured scenes (test_explain's): the closed stand-in in Gouraud, wider
    than high, and the open cup in Phong, higher than wide."""
    model, tex = write_standin(folder, rings=14, segments=28)
    cup = write_cup(folder)
    light = (0.2, -0.3, 1.0)
    return {
        "standin": (model, scene_dict(w=96, h=72, fx=210.0, fy=210.0, cx=50.0, cy=12.0,
                                      shading="gouraud", translate=(0.003, 0.0026, 0.324),
                                      rotate=(20.0, 35.0, 10.0), light=light,
                                      texture=tex, background=(30, 50, 80))),
        "cup": (cup, scene_dict(w=72, h=84, fx=250.0, fy=250.0, cx=36.0, cy=30.0,
                                shading="phong", translate=(0.01, -0.08, 0.28),
                                rotate=(-50.0, 20.0, 15.0), light=light, texture=tex,
                                background=(30, 50, 80))),
    }


def variant(folder: Path, model: Path, s: dict, names: tuple[str, ...]) -> np.ndarray:
    """The CPU's picture of the scene with the mistakes ``names``, made both ways the
    project makes it (the renderer of one variant and explain's shared stages), which must
    be the same bytes."""
    from cpu_raster.course import draw_course
    from rasterlab.course.catalogue import mistake_bits
    from rasterlab.course.conventions import prepare_course
    from rasterlab.grading.renderer import CourseVariants

    folder.mkdir(exist_ok=True)
    scene = load_scene(write_scene(folder, model, s))
    bits = mistake_bits(names)
    one = draw_course(prepare_course(scene, bits), bits).color
    shared = CourseVariants(scene).image(bits)
    assert np.array_equal(one, shared)
    return one


def differing(a: np.ndarray, b: np.ndarray) -> int:
    return int(np.count_nonzero(np.any(a != b, axis=2)))


def assert_same(got: np.ndarray, expected: np.ndarray) -> None:
    assert got.shape == expected.shape
    if differing(got, expected):  # saves the images and heat map
        assert_images_close(got, expected, max_diff=0, max_bad_fraction=0.0)
    assert differing(got, expected) == 0


#: (scene, least pixels the mistake changes there): each mistake is checked on both
#: scenes; here the one where it shows, with a floor about half of what it changes there
#: (of 6912 pixels, 6172 drawn, in the stand-in's picture; 6048 and 1250 in the cup's),
#: so that a variant that stopped doing anything fails even where the reference and the
#: CPU agree.
SHOWS = {
    "no-final-flip": ("standin", 3000), "texture-not-flipped": ("standin", 3000),
    "uv-swapped": ("standin", 3000), "transposed": ("standin", 3000),
    "cull-inverted": ("standin", 3000), "no-culling": ("cup", 1500),
    "no-zbuffer": ("standin", 45), "zbuffer-reversed": ("standin", 75),
    "light-sign": ("standin", 3000), "no-clamp": ("standin", 65),
    "unnormalized-normals": ("standin", 3000), "flat-instead-of-gouraud": ("standin", 3000),
    "vertex-index-for-uv": ("standin", 3000), "one-based-indices": ("standin", 3000),
    "rotation-transposed": ("standin", 3000), "pixel-centers": ("standin", 2500),
    "perspective-correct": ("standin", 300),
}
PAIRS = [("cull-inverted", "no-culling"), ("no-zbuffer", "zbuffer-reversed"),
         ("texture-not-flipped", "uv-swapped"), ("no-final-flip", "transposed"),
         ("vertex-index-for-uv", "one-based-indices"), ("pixel-centers", "perspective-correct"),
         ("light-sign", "no-clamp"), ("rotation-transposed", "flat-instead-of-gouraud")]


def test_the_mistakes_here_are_explains_catalogue():
    from rasterlab.course.catalogue import MISTAKES

    assert sorted(SHOWS) == sorted(MISTAKES)


@pytest.mark.parametrize("names", [(m,) for m in SHOWS] + PAIRS,
                         ids=lambda names: "+".join(names))
def test_mistake_variant_is_the_students_wrong_code(tmp_path, names):
    """The CPU's variant = the reference with the mistake written in, on both scenes, 0
    differing pixels; and the mistake changes its scene's picture (SHOWS)."""
    for name, (model, s) in mistake_scenes(tmp_path).items():
        expected = reference(model, s, frozenset(names))
        got = variant(tmp_path / name, model, s, names)
        assert_same(got, expected)
        if len(names) == 1 and SHOWS[names[0]][0] == name:
            changed = differing(expected, reference(model, s))
            assert changed >= SHOWS[names[0]][1], (names, changed)


def _average_scene(folder: Path, shading: str, **kw) -> tuple[Path, dict]:
    model, _ = write_standin(folder, rings=14, segments=28)
    return model, scene_dict(w=96, h=72, fx=210.0, fy=210.0, cx=50.0, cy=12.0,
                             shading=shading, normals="average",
                             translate=(0.003, 0.0026, 0.324), rotate=(20.0, 35.0, 10.0),
                             light=(0.6, -0.5, 1.0), color=(255, 200, 120), **kw)


@pytest.mark.parametrize("rule", ["unit", "sum"])
def test_gouraud_average_normals_are_the_unit_faces_normals_summed(tmp_path, rule):
    """normals = "average" (SPEC §7, the lecture's second source of normals): each vertex
    takes the sum of the unit normals of its faces, whatever their areas (the stand-in's
    faces shrink toward its poles, so area weights would turn the normals), normalised or
    not (Gouraud takes one cosine per corner: the same picture)."""
    model, s = _average_scene(tmp_path, "gouraud", average=rule)
    got = check_same(tmp_path, model, s)
    # not the picture of the file's vn (which it would be if the key were ignored)
    assert differing(got, reference(model, dict(s, normals="auto"))) >= 3000


def test_phong_average_normals_are_the_sum_docs_course_states(tmp_path):
    """Phong interpolates the corner normals themselves: with "average" the project gives
    it the sums of docs/course.md (lengths about the number of faces around a vertex)."""
    model, s = _average_scene(tmp_path, "phong", average="sum")
    check_same(tmp_path, model, s)


@pytest.mark.xfail(strict=True, reason="docs/course.md: the averaged normals are the sums, "
                   "not divided ('the division does not change a cosine'), but Phong "
                   "interpolates them first: a student who normalises them gets a picture "
                   "1 level off on about 8% of the pixels (reported to the lead)")
def test_phong_average_normals_normalised_as_a_student_may(tmp_path):
    model, s = _average_scene(tmp_path, "phong", average="unit")
    check_same(tmp_path, model, s)


@pytest.mark.parametrize("mode", ["wireframe", "points"])
@pytest.mark.parametrize("names", [("rotation-transposed",), ("one-based-indices",),
                                   ("no-final-flip",), ("transposed",),
                                   ("transposed", "rotation-transposed"),
                                   ("light-sign", "no-zbuffer")],
                         ids=lambda names: "+".join(names))
def test_lab1_mistakes(tmp_path, mode, names):
    """Lab 1's pictures with the mistakes that can show there (prepare and output; the
    others change nothing: the last case), 0 differing pixels; a mistake of the points'
    picture that cannot show there (one-based indices: no faces) gives the correct one."""
    model, _ = write_standin(tmp_path, rings=14, segments=28)
    s = scene_dict(mode=mode, w=96, h=80, fx=300.0, fy=300.0, cx=48.0, cy=8.0,
                   translate=(0.003, 0.0026, 0.324), rotate=(10.0, 35.0, -25.0))
    expected = reference(model, s, frozenset(names))
    assert_same(variant(tmp_path / "v", model, s, names), expected)
    changed = differing(expected, reference(model, s))
    silent = names == ("light-sign", "no-zbuffer") or (
        mode == "points" and names == ("one-based-indices",))
    if silent:
        assert changed == 0
    else:
        assert changed >= 100, changed
