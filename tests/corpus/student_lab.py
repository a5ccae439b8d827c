"""A student's solution of the course's labs (labs 2 to 4), written from docs/course.md
and the lecture alone, with switches that add mistakes.

It reads a course scene (``[render] conventions = "course"``) itself, reads the OBJ
itself (``v``, ``vt``, ``vn``, ``f v/vt/vn`` with their own 1-based indices), and draws
the picture the labs' way: v' = R·(s·v) + t with the labs' matrices, the projective
transform (or lab 1/2's "scale" projection), back-face culling by
n = (v1 - v2) × (v1 - v0) and cos(n, [0, 0, 1]) < 0, barycentric filling of each
triangle's bounding box, a z-buffer, flat / Gouraud / Phong shading, the texel
tex[int(h·v), int(w·u)] of the vertically flipped texture, np.clip(...).astype(uint8) and
a final np.flipud.

Only numpy, Pillow and the standard library: this file must run from any checkout and
knows nothing of rasterlab's own renderer.

``render(scene, **options)`` takes the options of ``Options`` as keyword arguments; the
default is the correct solution. The options are of three kinds (``HARMLESS``,
``OUTSIDE`` and ``CATALOGUE`` below list the named presets used by the corpus):

- harmless choices, which a grader must still call correct: ``strict_edges``,
  ``float32``, ``round_color``, ``alt_barycentric``;
- mistakes outside rasterlab explain's catalogue (holes, patches, a wrong texture on a
  part, an off-by-one texture row, a wrong projection constant, faces wound the other
  way, another light direction, abs() instead of the clip);
- mistakes of the catalogue (docs/explain.md), implemented here from their description:
  ``no_zbuffer``, ``texture_not_flipped``, ``cull_inverted``, ``light_sign``,
  ``no_final_flip``, ``flat_instead_of_gouraud``, ``pixel_centers``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the backport of the standard library's reader
    import tomli as tomllib

Box = tuple[int, int, int, int]  # (row0, row1, col0, col1) of the final picture, ends excluded


@dataclass(frozen=True)
class Options:
    """What the solution does; every default is the labs' rule."""

    # harmless choices
    strict_edges: bool = False  # draw when all l > 0 instead of >= 0
    float32: bool = False  # every computation in float32 instead of float64
    round_color: bool = False  # np.round before the uint8 cast instead of truncation
    alt_barycentric: bool = False  # edge functions, l2 computed directly
    # mistakes outside the catalogue
    skip_every: int = 0  # every Nth face (file order) left out: holes
    skip_box: Box | None = None  # faces whose projected centroid is in the box left out
    patch_box: Box | None = None  # the pixels in the box get their color times ...
    patch_factor: float = 1.0  # ... this factor (0.5: a dark patch, 1.6: a bright one)
    wrong_texture_box: Box | None = None  # faces with their centroid there: wrong texture
    tex_row_offset: int = 0  # texel row int(h·v) + offset
    cx_offset: float = 0.0  # u0 + offset
    cy_offset: float = 0.0  # v0 + offset
    f_scale: float = 1.0  # ax, ay times this
    flip_winding_box: Box | None = None  # faces with their centroid there wound the other way
    light: tuple[float, float, float] | None = None  # another light direction than the scene's
    abs_intensity: bool = False  # I = |...| instead of clipping negative values
    # mistakes of the catalogue (docs/explain.md)
    no_zbuffer: bool = False
    zbuffer_reversed: bool = False
    texture_not_flipped: bool = False
    cull_inverted: bool = False
    light_sign: bool = False
    no_final_flip: bool = False
    flat_instead_of_gouraud: bool = False
    pixel_centers: bool = False


OPTION_NAMES = tuple(f.name for f in fields(Options))


# ---------------------------------------------------------------------------- the OBJ


@dataclass
class Mesh:
    """The OBJ's streams and each face corner's own 0-based index into them."""

    v: np.ndarray  # (N, 3)
    vt: np.ndarray  # (M, 2)
    vn: np.ndarray  # (K, 3)
    fv: np.ndarray  # (F, 3) int
    ft: np.ndarray  # (F, 3) int, -1 without vt
    fn: np.ndarray  # (F, 3) int, -1 without vn


def _index(token: str, count: int) -> int:
    """An OBJ index (1-based, or negative: counted from the end) as a 0-based one."""
    i = int(token)
    return i - 1 if i > 0 else count + i


_MESHES: dict[tuple[str, float], Mesh] = {}


def read_obj(path: str | Path) -> Mesh:
    """Read ``v``, ``vt``, ``vn`` and ``f`` lines; polygons are split into a fan."""
    key = (str(path), Path(path).stat().st_mtime)
    if key in _MESHES:
        return _MESHES[key]
    v: list[list[float]] = []
    vt: list[list[float]] = []
    vn: list[list[float]] = []
    fv: list[list[int]] = []
    ft: list[list[int]] = []
    fn: list[list[int]] = []
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            tag = parts[0]
            if tag == "v":
                v.append([float(x) for x in parts[1:4]])
            elif tag == "vt":
                vt.append([float(x) for x in parts[1:3]])
            elif tag == "vn":
                vn.append([float(x) for x in parts[1:4]])
            elif tag == "f":
                corners = []
                for token in parts[1:]:
                    idx = token.split("/")
                    a = _index(idx[0], len(v))
                    b = _index(idx[1], len(vt)) if len(idx) > 1 and idx[1] else -1
                    c = _index(idx[2], len(vn)) if len(idx) > 2 and idx[2] else -1
                    corners.append((a, b, c))
                for k in range(1, len(corners) - 1):
                    tri = (corners[0], corners[k], corners[k + 1])
                    fv.append([c[0] for c in tri])
                    ft.append([c[1] for c in tri])
                    fn.append([c[2] for c in tri])
    mesh = Mesh(
        np.array(v, np.float64).reshape(-1, 3),
        np.array(vt, np.float64).reshape(-1, 2),
        np.array(vn, np.float64).reshape(-1, 3),
        np.array(fv, np.int64).reshape(-1, 3),
        np.array(ft, np.int64).reshape(-1, 3),
        np.array(fn, np.int64).reshape(-1, 3),
    )
    _MESHES[key] = mesh
    return mesh


# ---------------------------------------------------------------------------- the scene


@dataclass
class Scene:
    path: Path
    width: int
    height: int
    background: tuple[int, int, int]
    fx: float
    fy: float
    cx: float
    cy: float
    near: float
    projection: str
    light: tuple[float, float, float]
    cull: str
    objects: list[dict[str, Any]]


def read_scene(path: str | Path) -> Scene:
    """The keys of a course scene this solution knows (docs/course.md, "A course scene")."""
    path = Path(path)
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    image = data.get("image", {})
    camera = data.get("camera", {})
    render_t = data.get("render", {})
    if render_t.get("conventions") != "course":
        raise ValueError(f"{path}: not a course scene")
    if render_t.get("mode", "fill") != "fill":
        raise ValueError(f"{path}: only mode = 'fill' is drawn by this solution")
    objects = []
    for obj in data["object"]:
        o = dict(obj)
        o["mesh"] = (path.parent / obj["mesh"]).resolve()
        tex = obj.get("texture")
        o["texture"] = None if tex in (None, "none") else (path.parent / tex).resolve()
        objects.append(o)
    light = data.get("light", {}).get("direction", [0.0, 0.0, 1.0])
    return Scene(
        path=path,
        width=int(image.get("width", 800)),
        height=int(image.get("height", 600)),
        background=tuple(image.get("background", [0, 0, 0])),
        fx=float(camera["fx"]),
        fy=float(camera["fy"]),
        cx=float(camera["cx"]),
        cy=float(camera["cy"]),
        near=float(camera.get("near", 0.1)),
        projection=camera.get("projection", "perspective"),
        light=tuple(float(x) for x in light),
        cull=render_t.get("cull", "back"),
        objects=objects,
    )


def lab_rotation(a: float, b: float, c: float) -> np.ndarray:
    """R = Rx(a)·Ry(b)·Rz(c), degrees, the labs' matrices (+sin above the diagonal)."""
    a, b, c = (math.radians(x) for x in (a, b, c))
    rx = np.array([[1, 0, 0], [0, math.cos(a), math.sin(a)], [0, -math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rz = np.array([[math.cos(c), math.sin(c), 0], [-math.sin(c), math.cos(c), 0], [0, 0, 1]])
    return rx @ ry @ rz


_TEXTURES: dict[str, np.ndarray] = {}


def read_texture(path: Path) -> np.ndarray:
    """The texture as loaded (row 0 = its top row), RGB."""
    key = str(path)
    if key not in _TEXTURES:
        _TEXTURES[key] = np.array(Image.open(path).convert("RGB"))
    return _TEXTURES[key]


def _cos(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """cos(a, b) = a·b / (|a| |b|) along the last axis; 0 where a is zero."""
    dot = a[..., 0] * b[0] + a[..., 1] * b[1] + a[..., 2] * b[2]
    na = np.sqrt(a[..., 0] * a[..., 0] + a[..., 1] * a[..., 1] + a[..., 2] * a[..., 2])
    nb = math.sqrt(float(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]))
    with np.errstate(divide="ignore", invalid="ignore"):
        c = dot / (na * nb)
    return np.where(na > 0, c, 0.0).astype(a.dtype)


def _in_box(rows: np.ndarray, cols: np.ndarray, box: Box | None) -> np.ndarray:
    if box is None:
        return np.zeros(rows.shape, bool)
    r0, r1, c0, c1 = box
    return (rows >= r0) & (rows < r1) & (cols >= c0) & (cols < c1)


# ---------------------------------------------------------------------------- drawing


def render(scene: str | Path | Scene, **options: Any) -> np.ndarray:
    """The picture (H, W, 3) uint8, as the PNG's rows (after the final flip)."""
    unknown = set(options) - set(OPTION_NAMES)
    if unknown:
        raise TypeError(f"unknown options: {sorted(unknown)}")
    opt = replace(Options(), **options)
    sc = scene if isinstance(scene, Scene) else read_scene(scene)
    dt = np.float32 if opt.float32 else np.float64
    W, H = sc.width, sc.height
    img = np.zeros((H, W, 3), np.uint8)
    img[:] = sc.background
    zbuf = np.full((H, W), -np.inf if opt.zbuffer_reversed else np.inf, dt)
    for obj in sc.objects:
        _draw_object(img, zbuf, sc, obj, opt, dt)
    if not opt.no_final_flip:
        img = np.flipud(img)
    return np.ascontiguousarray(img)


def _draw_object(img: np.ndarray, zbuf: np.ndarray, sc: Scene,  # noqa: C901
                 obj: dict[str, Any], opt: Options, dt: type) -> None:
    """Draw one object: a student's single loop over the triangles, every switch inline."""
    W, H = sc.width, sc.height
    mesh = read_obj(obj["mesh"])
    R = lab_rotation(*obj.get("rotate", [0.0, 0.0, 0.0])).astype(dt)
    t = np.array(obj.get("translate", [0.0, 0.0, 0.0]), dt)
    s = obj.get("scale", 1.0)
    s = np.array(s if isinstance(s, list) else [s, s, s], dt)
    vv = mesh.v.astype(dt) * s
    # v' = R·v + t, term by term
    x = R[0, 0] * vv[:, 0] + R[0, 1] * vv[:, 1] + R[0, 2] * vv[:, 2] + t[0]
    y = R[1, 0] * vv[:, 0] + R[1, 1] * vv[:, 1] + R[1, 2] * vv[:, 2] + t[1]
    z = R[2, 0] * vv[:, 0] + R[2, 1] * vv[:, 1] + R[2, 2] * vv[:, 2] + t[2]
    cam = np.stack([x, y, z], axis=1)
    fx = dt(sc.fx * opt.f_scale)
    fy = dt(sc.fy * opt.f_scale)
    cx = dt(sc.cx + opt.cx_offset)
    cy = dt(sc.cy + opt.cy_offset)
    perspective = sc.projection != "scale"
    with np.errstate(divide="ignore", invalid="ignore"):
        if perspective:
            pu = fx * x / z + cx
            pv = fy * y / z + cy
        else:
            pu = fx * x + cx
            pv = fy * y + cy

    fv = mesh.fv.copy()
    ft = mesh.ft.copy()
    fn = mesh.fn.copy()
    F = len(fv)

    # faces wound the other way (a defect): corners 1 and 2 exchanged
    if opt.flip_winding_box is not None:
        cu = pu[fv].mean(axis=1)
        crow = (H - 1) - pv[fv].mean(axis=1)
        sel = _in_box(crow, cu, opt.flip_winding_box)
        for arr in (fv, ft, fn):
            arr[sel, 1], arr[sel, 2] = arr[sel, 2].copy(), arr[sel, 1].copy()

    # normals: the face's own vn rotated by R; without vn, the sum of the unit face
    # normals of the faces around the vertex
    p0, p1, p2 = cam[fv[:, 0]], cam[fv[:, 1]], cam[fv[:, 2]]
    face_n = np.cross(p1 - p2, p1 - p0).astype(dt)
    mode = obj.get("normals", "auto")
    use_file = len(mesh.vn) > 0 and bool(np.all(fn >= 0)) and mode != "average"
    if use_file:
        nn = mesh.vn.astype(dt)
        rn = np.stack([R[i, 0] * nn[:, 0] + R[i, 1] * nn[:, 1] + R[i, 2] * nn[:, 2]
                       for i in range(3)], axis=1)
        corner_n = rn[fn]  # (F, 3, 3)
    else:
        length = np.sqrt((face_n * face_n).sum(axis=1))
        with np.errstate(divide="ignore", invalid="ignore"):
            unit = np.where(length[:, None] > 0, face_n / length[:, None], 0.0).astype(dt)
        acc = np.zeros((len(mesh.v), 3), dt)
        for k in range(3):
            np.add.at(acc, fv[:, k], unit)
        corner_n = acc[fv]

    light = np.array(opt.light if opt.light is not None else sc.light, dt)
    shading = obj.get("shading", "phong")
    if opt.flat_instead_of_gouraud:
        shading = "flat"
    sign = dt(1.0) if opt.light_sign else dt(-1.0)
    flat_i = sign * _cos(face_n, light)  # (F,)
    corner_i = _cos(corner_n, light)  # (F, 3): I_i = cos(n_i, l)

    color = np.array(obj.get("color", [255, 255, 255]), dt)
    tex_path = obj.get("texture")
    if tex_path is not None:
        tex = read_texture(tex_path)
        if not opt.texture_not_flipped:
            tex = np.flipud(tex)
        tex = tex.astype(dt)
        th, tw = tex.shape[:2]
        uv = mesh.vt.astype(dt)[ft]  # (F, 3, 2)
        # a wrong texture (the atlas turned by half its width) for a part of the model
        alt_tex = np.roll(tex, tw // 2, axis=1) if opt.wrong_texture_box is not None else tex
    wrong_color = color * np.array([1.0, 0.45, 0.3], dt)

    # which faces are drawn
    drawn = np.ones(F, bool)
    if perspective:
        zf = z[fv]
        drawn &= np.all(zf > sc.near, axis=1)
    if sc.cull == "back":
        nz_cos = _cos(face_n, np.array([0.0, 0.0, 1.0], dt))
        drawn &= (nz_cos > 0) if opt.cull_inverted else (nz_cos < 0)
    if opt.skip_every:
        drawn &= (np.arange(F) % opt.skip_every) != opt.skip_every - 1
    if opt.skip_box is not None or opt.wrong_texture_box is not None:
        cu = pu[fv].mean(axis=1)
        crow = (H - 1) - pv[fv].mean(axis=1)
        drawn &= ~_in_box(crow, cu, opt.skip_box)
        wrong = _in_box(crow, cu, opt.wrong_texture_box)
    else:
        wrong = np.zeros(F, bool)

    half = dt(0.5) if opt.pixel_centers else dt(0.0)
    zero = dt(0.0)
    one = dt(1.0)
    d255 = dt(255.0)
    strict, noz, zrev = opt.strict_edges, opt.no_zbuffer, opt.zbuffer_reversed
    patch = opt.patch_box
    xs_all = np.arange(W, dtype=dt) + half
    ys_all = np.arange(H, dtype=dt) + half
    order = np.nonzero(drawn)[0]  # the drawn faces, in file order
    fo = fv[order]
    ux, vy, zz = pu[fo], pv[fo], z[fo]
    flat_l, corner_l, wrong_l = flat_i[order], corner_i[order], wrong[order]
    corner_nl = corner_n[order]
    uv_l = uv[order] if tex_path is not None else None
    if not opt.float32:  # plain Python floats are faster per triangle (same float64 values)
        ux, vy, zz = ux.tolist(), vy.tolist(), zz.tolist()
        flat_l, corner_l = flat_l.tolist(), corner_l.tolist()
        uv_l = uv_l.tolist() if uv_l is not None else None

    flat_plain = shading == "flat" and tex_path is None and patch is None
    for f in range(len(order)):
        x0, x1, x2 = ux[f]
        y0, y1, y2 = vy[f]
        xmin = max(math.floor(min(x0, x1, x2)), 0)
        xmax = min(math.ceil(max(x0, x1, x2)), W - 1)
        ymin = max(math.floor(min(y0, y1, y2)), 0)
        ymax = min(math.ceil(max(y0, y1, y2)), H - 1)
        if xmin > xmax or ymin > ymax:
            continue
        X = xs_all[xmin:xmax + 1][None, :]
        Y = ys_all[ymin:ymax + 1][:, None]
        if opt.alt_barycentric:
            area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
            if area == 0:
                continue
            l0 = ((x2 - x1) * (Y - y1) - (y2 - y1) * (X - x1)) / area
            l1 = ((x0 - x2) * (Y - y2) - (y0 - y2) * (X - x2)) / area
            l2 = ((x1 - x0) * (Y - y0) - (y1 - y0) * (X - x0)) / area
        else:
            den = (x0 - x2) * (y1 - y2) - (x1 - x2) * (y0 - y2)
            if den == 0:
                continue
            dx, dy = X - x2, Y - y2  # (x - x2) and (y - y2), each used twice
            l0 = (dx * (y1 - y2) - (x1 - x2) * dy) / den
            l1 = ((x0 - x2) * dy - dx * (y0 - y2)) / den
            l2 = one - l0 - l1
        low = np.minimum(np.minimum(l0, l1), l2)  # all three >= 0 <=> the smallest is
        inside = low > zero if strict else low >= zero
        z0, z1, z2 = zz[f]
        zpix = l0 * z0 + l1 * z1 + l2 * z2
        zsub = zbuf[ymin:ymax + 1, xmin:xmax + 1]
        if noz:
            m = inside
        elif zrev:
            m = inside & (zpix > zsub)
        else:
            m = inside & (zpix < zsub)
        if not m.any():
            continue
        zsub[m] = zpix[m]
        if flat_plain:  # one color for the whole face: the same value at every pixel
            value = flat_l[f] * (wrong_color if wrong_l[f] else color)
            if opt.abs_intensity:
                value = np.abs(value)
            if opt.round_color:
                value = np.round(value)
            img[ymin:ymax + 1, xmin:xmax + 1][m] = np.fmin(np.fmax(value, zero),
                                                           d255).astype(np.uint8)
            continue
        a, b, c = l0[m], l1[m], l2[m]
        if shading == "flat":
            inten = np.full(a.shape, flat_l[f], dt)
        elif shading == "gouraud":
            i0, i1, i2 = corner_l[f]
            inten = sign * (a * i0 + b * i1 + c * i2)
        else:  # phong
            n0, n1, n2 = corner_nl[f]
            n = a[:, None] * n0 + b[:, None] * n1 + c[:, None] * n2
            inten = sign * _cos(n, light)
        if opt.abs_intensity:
            inten = np.abs(inten)
        if tex_path is not None:
            (u0, v0), (u1, v1), (u2, v2) = uv_l[f]
            uu = a * u0 + b * u1 + c * u2
            vv_ = a * v0 + b * v1 + c * v2
            row = (th * vv_).astype(np.int64)
            if opt.tex_row_offset:
                row += opt.tex_row_offset
            col = (tw * uu).astype(np.int64)
            row = np.minimum(np.maximum(row, 0), th - 1)  # clamped to the image
            col = np.minimum(np.maximum(col, 0), tw - 1)
            texel = (alt_tex if wrong_l[f] else tex)[row, col]
            value = texel * inten[:, None] * color / d255
        else:
            value = inten[:, None] * (wrong_color if wrong_l[f] else color)
        if patch is not None:
            rr, cc = np.nonzero(m)
            rows = (H - 1) - (rr + ymin)
            cols = cc + xmin
            pm = _in_box(rows, cols, patch)
            value[pm] = value[pm] * dt(opt.patch_factor)
        if opt.round_color:
            value = np.round(value)
        # np.clip(value, 0, 255).astype(np.uint8); fmax/fmin also turn NaN into 0
        img[ymin:ymax + 1, xmin:xmax + 1][m] = np.fmin(np.fmax(value, zero), d255).astype(np.uint8)


def drawn_mask(picture: np.ndarray, background: tuple[int, int, int] = (0, 0, 0)) -> np.ndarray:
    """Where the picture is not the background color."""
    return np.any(picture != np.array(background, np.uint8), axis=2)
