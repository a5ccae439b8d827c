"""The numbers behind a pixel (docs/contract.md §14, docs/course.md "The numbers behind a
pixel"): ``trace(scene, x, y)`` says what the pipeline computes at one pixel, in the lab's
own terms for a course scene, so that a student whose picture is off there can compare
them with the prints of their own program.

Pixel coordinates are the picture's, as a student reads the PNG: column x from the left,
row y from the top. The labs draw into img[v, u] with v counted from the bottom and flip
the image at the end, so the lab's pixel is (u, v) = (x, H - 1 - y).

Under the course conventions (fill mode) the numbers come from the render's own code:
the prepared arrays of :func:`rasterlab.backend.prepare_for_drawing`, the projection of
:func:`rasterlab.course.conventions.project`, the fill kernel
:func:`cpu_raster.course.rasterize` (the face that won the z-buffer, its l0, l1 and z),
the labs' formulas as the kernels' own helpers (:func:`cpu_raster.course.lab_den`,
``lab_barycentric``, ``lab_blend``, ``course_cos``, ``course_texel``, ``course_quantize``,
called in the kernels' order in float64) and the shading kernel run on the one pixel
(:func:`cpu_raster.course.shade_at`). The traced color is then CHECKED against the pixel of
the render (:func:`cpu_raster.render`); a difference is a bug of rasterlab and raises
:class:`TraceMismatch` (an AssertionError), never a quiet answer.

Under the OpenGL conventions only the render's maps at the pixel are read (the object drawn,
its depth, its unit world-space shading normal, the color: ``Frame.object_id``, ``depth``,
``normal``, ``color``); the triangle, its barycentric coordinates and the lighting terms
are not traced there. Wireframe and points (lab 1): the color, and for points the vertices
that land on the pixel.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field

import numpy as np

from rasterlab.enums import Mode, Shading
from rasterlab.errors import RasterlabError
from rasterlab.mesh import Mesh
from rasterlab.scene import Scene, load_scene

#: at most this many rival faces (covered but lost, culled, near the pixel) are listed
MAX_LISTED = 12


class TraceMismatch(AssertionError):
    """The traced numbers do not give the render's pixel: a bug of rasterlab (please
    report it with the scene and the pixel), not a mistake of the input."""


@dataclass(frozen=True)
class Corner:
    """One corner of the traced triangle: ``vertex`` the 0-based index of its ``v`` line in
    the object's OBJ (the file's f line names vertex + 1); (u, v) projected (v from the
    bottom); z its camera z; ``normal`` the corner normal (R vn, or the average); ``cos``
    cos(n_i, l); ``uv`` its texture coordinates."""

    vertex: int
    u: float
    v: float
    z: float
    normal: tuple[float, float, float]
    cos: float
    uv: tuple[float, float]


@dataclass(frozen=True)
class Rival:
    """Another face at the pixel: ``why`` is "lost the z test" (it covers the pixel, its
    z >= the z-buffer's), "culled" (a back face that covers it), "behind near" (a corner at
    z <= near), or "bounding box only" (its bounding box holds the pixel, some l_i < 0)."""

    object: int
    face: int
    why: str
    z: float | None
    barycentric: tuple[float, float, float] | None


@dataclass(frozen=True)
class Texel:
    """The texel read: uv interpolated; tex[row, col] of the flipped texture (row 0 = the
    image's bottom row, row = int(h v), col = int(w u), clamped); ``file_row`` the same
    texel's row in the image file (from the top): height - 1 - row."""

    width: int
    height: int
    uv: tuple[float, float]
    row: int
    col: int
    file_row: int
    rgb: tuple[int, int, int]


@dataclass(frozen=True)
class Trace:
    """What the pipeline computes at the pixel (x, y) (column from the left, row from the
    top of the PNG); (u, v) = (x, H - 1 - y) the lab's pixel (course scenes). Fields that do
    not apply are None (or empty). See the module docstring for what is traced where."""

    scene: str
    conventions: str
    mode: str
    x: int
    y: int
    width: int
    height: int
    drawn: bool
    color: tuple[int, int, int]
    background: tuple[int, int, int]
    u: int | None = None
    v: int | None = None
    object: int | None = None
    face: int | None = None          # 0-based triangle of the object's mesh
    f_index: int | None = None       # 0-based index of its f line among the OBJ's faces
    obj_file: str | None = None
    obj_line: int | None = None      # 1-based line of that f line in the file
    corners: tuple[Corner, ...] = ()
    barycentric: tuple[float, float, float] | None = None
    z: float | None = None
    zbuffer: float | None = None     # the z-buffer's winning z (None: nothing drawn)
    rivals: tuple[Rival, ...] = ()
    shading: str | None = None
    light: tuple[float, float, float] | None = None
    face_normal: tuple[float, float, float] | None = None
    normal: tuple[float, float, float] | None = None   # the normal used (flat, Phong)
    cos: float | None = None         # flat, Phong: cos(n, l); Gouraud: l0 cos0 + l1 cos1 + l2 cos2
    intensity: float | None = None
    texel: Texel | None = None
    object_color: tuple[float, float, float] | None = None
    depth: float | None = None       # OpenGL conventions: Frame.depth
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        """The numbers as JSON-able plain data (inf and NaN as None)."""
        return _plain(asdict(self))

    def format(self) -> str:
        """The trace as short text lines in the lab's terms."""
        from rasterlab.grading.trace_text import format_trace

        return format_trace(self)

    def __repr__(self) -> str:
        what = (f"face {self.face}" if self.face is not None else
                f"object {self.object}" if self.object is not None else
                "drawn" if self.drawn else "background")
        return f"<Trace ({self.x}, {self.y}): {what}, color {self.color}>"

    def _repr_html_(self) -> str:
        from rasterlab.grading.trace_text import trace_html

        return trace_html(self)


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _f(a) -> float:
    return float(a)


def _vec(a) -> tuple[float, ...]:
    return tuple(float(t) for t in a)


# ------------------------------------------------------------------------------ input


def check_pixel(x, y, width: int, height: int) -> tuple[int, int]:
    """x, y as ints inside the image, else RasterlabError (one line)."""
    for name, value in (("x", x), ("y", y)):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise RasterlabError(f"pixel {name} must be an integer, got {value!r}")
    x, y = int(x), int(y)
    if not (0 <= x < width and 0 <= y < height):
        raise RasterlabError(f"pixel ({x}, {y}) is outside the {width}x{height} image "
                             f"(x 0..{width - 1} from the left, y 0..{height - 1} from the top)")
    return x, y


def scene_of(scene: Scene | str | os.PathLike[str]) -> tuple[Scene, str]:
    """The Scene and its name for the trace: a Scene, or a path to a .toml scene file."""
    if isinstance(scene, Scene):
        return scene, "<Scene>"
    if not isinstance(scene, (str, os.PathLike)):
        raise RasterlabError(f"scene must be a path to a .toml file or a Scene, got "
                             f"{type(scene).__name__}")
    if not str(scene).lower().endswith(".toml"):
        raise RasterlabError("trace needs a scene file (.toml)", file=scene)
    return load_scene(scene), os.fspath(scene)


# ------------------------------------------------------------------------------ trace


def trace(scene: Scene | str | os.PathLike[str], x: int, y: int) -> Trace:
    """What the pipeline computes at the pixel (x, y) of ``scene``'s picture (column x from
    the left, row y from the top of the PNG). scene: a .toml path or a Scene. Bad input
    raises RasterlabError; a trace that does not give the render's pixel raises
    :class:`TraceMismatch`."""
    import cpu_raster

    sc, name = scene_of(scene)
    x, y = check_pixel(x, y, sc.image.width, sc.image.height)
    frame = cpu_raster.render(sc, maps=sc.render.conventions != "course")
    color = tuple(int(c) for c in frame.color[y, x])
    base = dict(scene=name, conventions=sc.render.conventions, x=x, y=y,
                width=sc.image.width, height=sc.image.height, color=color,
                background=tuple(int(c) for c in sc.image.background))
    if sc.render.conventions != "course":
        return _trace_opengl(frame, base)
    return _trace_course(sc, frame, base)


def _trace_opengl(frame, base: dict) -> Trace:
    x, y = base["x"], base["y"]
    oid = int(frame.object_id[y, x]) if frame.object_id is not None else -1
    drawn = oid >= 0
    notes = ("OpenGL conventions: the render's maps at the pixel (object, depth, normal, "
             "color); the triangle and the lighting terms are not traced",)
    return Trace(mode="fill", drawn=drawn, object=oid if drawn else None,
                 depth=float(frame.depth[y, x]) if drawn else None,
                 normal=_vec(frame.normal[y, x]) if drawn and frame.normal is not None
                 else None, notes=notes, **base)


def _trace_course(sc: Scene, frame, base: dict) -> Trace:
    from rasterlab.backend import prepare_for_drawing
    from rasterlab.course.conventions import project

    prep, _ = prepare_for_drawing(sc)
    x, y = base["x"], base["y"]
    u, v = x, prep.height - 1 - y  # the labs' img[v, u], v from the bottom (final flip)
    base.update(u=u, v=v, mode=Mode(prep.mode).name.lower(),
                light=_vec(prep.light))
    us, vs = project(prep)
    if prep.mode == Mode.POINTS:
        return _trace_points(prep, us, vs, base)
    if prep.mode != Mode.FILL:
        drawn = base["color"] != base["background"]
        return Trace(drawn=drawn, notes=("wireframe (lab 1's Bresenham): only the color is "
                                         "traced, not which edge drew the pixel",), **base)
    return _trace_fill(sc, prep, us, vs, frame, base)


def _trace_points(prep, us, vs, base: dict) -> Trace:
    u, v = base["u"], base["v"]
    with np.errstate(invalid="ignore"):
        hit = np.isfinite(us) & np.isfinite(vs) & (np.trunc(us) == u) & (np.trunc(vs) == v)
    if prep.perspective:
        hit &= prep.vertices[:, 2] > prep.near
    idx = np.flatnonzero(hit)
    first = _first_vertex(prep)
    corners = tuple(Corner(int(i - first[prep.vertex_object[i]]), _f(us[i]), _f(vs[i]),
                           _f(prep.vertices[i, 2]), (0.0, 0.0, 0.0), 0.0, (0.0, 0.0))
                    for i in idx[:MAX_LISTED])
    obj = int(prep.vertex_object[idx[-1]]) if len(idx) else None
    want = base["background"] if obj is None else tuple(
        int(c) for c in prep.color[obj].astype(np.uint8))
    if want != base["color"]:
        raise TraceMismatch(f"trace: at ({base['x']}, {base['y']}) the traced vertices give "
                            f"{want}, the render's pixel is {base['color']}")
    return Trace(drawn=len(idx) > 0, object=obj, corners=corners,
                 notes=("points (lab 1): the vertices whose (int(u), int(v)) is the pixel; "
                        "the last one drawn gives the color",), **base)


def _first_vertex(prep) -> np.ndarray:
    """(O,) the first row of each object in the concatenated vertices."""
    return np.searchsorted(prep.vertex_object, np.arange(len(prep.shading)))


def _first_face(prep) -> np.ndarray:
    return np.searchsorted(prep.tri_object, np.arange(len(prep.shading)))


def _candidates(prep, us, vs, u: int, v: int) -> np.ndarray:
    """The triangles whose bounding box (the fill kernel's: floor of the minimum to ceil of
    the maximum, clipped to the image) holds the pixel, in file order."""
    cu, cv = us[prep.faces], vs[prep.faces]
    with np.errstate(invalid="ignore"):
        finite = np.all(np.isfinite(cu), axis=1) & np.all(np.isfinite(cv), axis=1)
        xmin = np.maximum(np.floor(cu.min(axis=1)), 0.0)
        xmax = np.minimum(np.ceil(cu.max(axis=1)), prep.width - 1.0)
        ymin = np.maximum(np.floor(cv.min(axis=1)), 0.0)
        ymax = np.minimum(np.ceil(cv.max(axis=1)), prep.height - 1.0)
        inside = finite & (xmin <= u) & (u <= xmax) & (ymin <= v) & (v <= ymax)
    return np.flatnonzero(inside)


def _trace_fill(sc: Scene, prep, us, vs, frame, base: dict) -> Trace:
    from cpu_raster import course
    from rasterlab.course.conventions import drawn_faces, face_normals

    u, v = base["u"], base["v"]
    vis = course.rasterize(prep)  # the render's fill kernel: winner, l0, l1, z per pixel
    keep = drawn_faces(prep)
    zc = prep.vertices[:, 2]
    first_face = _first_face(prep)
    near = (np.any(zc[prep.faces] <= prep.near, axis=1) if prep.perspective
            else np.zeros(len(prep.faces), bool))

    # the pixel's z test, face by face in file order, as the fill kernel does it
    zbuf, win, win_l = math.inf, -1, None
    covering, others = [], []
    for f in _candidates(prep, us, vs, u, v).tolist():
        i0, i1, i2 = (int(k) for k in prep.faces[f])
        x0, y0, x1, y1, x2, y2 = (_f(us[i0]), _f(vs[i0]), _f(us[i1]), _f(vs[i1]),
                                  _f(us[i2]), _f(vs[i2]))
        den = course.lab_den(x0, y0, x1, y1, x2, y2)
        if den == 0.0:
            continue  # zero area: never filled
        lam = course.lab_barycentric(float(u), float(v), x0, y0, x1, y1, x2, y2, den)
        inside = lam[0] >= 0.0 and lam[1] >= 0.0 and lam[2] >= 0.0
        z = course.lab_blend(*lam, _f(zc[i0]), _f(zc[i1]), _f(zc[i2]))
        o = int(prep.tri_object[f])
        if keep[f] and inside:
            covering.append((f, z, lam))
            if z < zbuf:
                zbuf, win, win_l = z, f, lam
        elif inside:
            others.append(Rival(o, f - int(first_face[o]),
                                "behind near" if near[f] else "culled", z, _vec(lam)))
        elif not keep[f]:
            continue
        else:
            others.append(Rival(o, f - int(first_face[o]), "bounding box only", z, _vec(lam)))
    kernel_win = int(vis.ids[v, u])
    if win != kernel_win:
        raise TraceMismatch(f"trace: at ({base['x']}, {base['y']}) the fill kernel kept "
                            f"triangle {kernel_win}, the traced z test {win}")
    lost = [Rival(int(prep.tri_object[f]), f - int(first_face[prep.tri_object[f]]),
                  "lost the z test", z, _vec(lam)) for f, z, lam in covering if f != win]
    if win < 0:
        rivals = tuple((lost + others)[:MAX_LISTED])
        if base["color"] != base["background"]:
            raise TraceMismatch(f"trace: ({base['x']}, {base['y']}) is drawn in the render "
                                "but no triangle covers it")
        return Trace(drawn=False, rivals=rivals, notes=(
            "nothing is drawn here: the background color",), **base)
    if (float(vis.l0[v, u]), float(vis.l1[v, u]), float(vis.z[v, u])) != (
            win_l[0], win_l[1], zbuf):
        raise TraceMismatch(f"trace: at ({base['x']}, {base['y']}) the traced barycentric "
                            "coordinates or z differ from the fill kernel's")
    rivals = tuple((lost + [r for r in others if r.why != "bounding box only"])[:MAX_LISTED])
    return _shade_traced(sc, prep, us, vs, frame, base, win, win_l, zbuf, rivals,
                         face_normals(prep))


def _shade_traced(sc, prep, us, vs, frame, base, f, lam, z, rivals, fnorm) -> Trace:
    from cpu_raster import course
    from rasterlab.io.obj import face_lines

    surface, paint = course.bundles(prep, 0, fnorm)  # the render's cosines
    l0, l1, l2 = lam
    o = int(prep.tri_object[f])
    mode = int(prep.shading[o])
    lx, ly, lz = _vec(prep.light)
    sign = -1.0  # I = -cos(n, l): the light shines along l
    normal = None
    if mode == course.FLAT:
        cos = _f(surface.face_cos[f])
        normal = _vec(fnorm[f])
    elif mode == course.GOURAUD:
        cc = surface.corner_cos[f]
        cos = course.lab_blend(l0, l1, l2, _f(cc[0]), _f(cc[1]), _f(cc[2]))
    else:
        nrm = prep.normals[f]
        normal = tuple(course.lab_blend(l0, l1, l2, _f(nrm[0, k]), _f(nrm[1, k]),
                                        _f(nrm[2, k])) for k in range(3))
        cos = course.course_cos(*normal, lx, ly, lz, True)
    inten = sign * cos
    tex = None
    col = prep.color[o]
    offset, tw, th = (int(t) for t in prep.tex_rows[o])
    if tw == 0:
        rgb = tuple(course.course_quantize(inten * _f(col[k]), True) for k in range(3))
    else:
        uvs = prep.uvs[f]
        tu = course.lab_blend(l0, l1, l2, _f(uvs[0, 0]), _f(uvs[1, 0]), _f(uvs[2, 0]))
        tv = course.lab_blend(l0, l1, l2, _f(uvs[0, 1]), _f(uvs[1, 1]), _f(uvs[2, 1]))
        row, column = course.course_texel(th * tv, th), course.course_texel(tw * tu, tw)
        texel = prep.texels[offset + row * tw + column]
        rgb = tuple(course.course_quantize(_f(texel[k]) * inten * (_f(col[k]) / 255.0), True)
                    for k in range(3))
        tex = Texel(tw, th, (tu, tv), int(row), int(column), th - 1 - int(row),
                    tuple(int(t) for t in texel))
    rgb = tuple(int(c) for c in rgb)
    kernel = tuple(int(c) for c in course.shade_at(surface, paint, prep.light, f, l0, l1))
    where = f"at ({base['x']}, {base['y']})"
    if rgb != kernel:
        raise TraceMismatch(f"trace: {where} the traced color {rgb} is not the shading "
                            f"kernel's {kernel}")
    if rgb != base["color"]:
        raise TraceMismatch(f"trace: {where} the traced color {rgb} is not the render's "
                            f"pixel {base['color']}")

    first_v = _first_vertex(prep)
    corners = []
    for i in range(3):
        p = int(prep.faces[f, i])
        corners.append(Corner(p - int(first_v[o]), _f(us[p]), _f(vs[p]),
                              _f(prep.vertices[p, 2]), _vec(prep.normals[f, i]),
                              _f(surface.corner_cos[f, i]), _vec(prep.uvs[f, i])))
    local = f - int(_first_face(prep)[o])
    mesh = sc.objects[o].mesh
    f_index = obj_file = obj_line = None
    if not isinstance(mesh, Mesh):
        owner, lines = face_lines(mesh)
        if local < len(owner):
            f_index, obj_line, obj_file = int(owner[local]), int(lines[local]), str(mesh)
    return Trace(drawn=True, object=o, face=local, f_index=f_index, obj_file=obj_file,
                 obj_line=obj_line, corners=tuple(corners), barycentric=(l0, l1, l2), z=z,
                 zbuffer=z,
                 rivals=rivals, shading=Shading(mode).name.lower(), face_normal=_vec(fnorm[f]),
                 normal=normal, cos=cos, intensity=inten, texel=tex,
                 object_color=_vec(col), **base)


# ------------------------------------------------------------------------------ explain


def differs_most(student, correct, background) -> tuple[int, int] | None:
    """The pixel (x, y) (column from the left, row from the top) where ``student`` (H, W, 3)
    differs most from ``correct`` (H, W, 3): the largest difference of a channel, ties to
    the first in row-major order, among the pixels drawn in either picture (not
    ``background`` (3,)). None when they do not differ there."""
    a = np.asarray(student)
    b = np.asarray(correct)
    if a.shape != b.shape or a.ndim != 3 or a.shape[2] != 3:
        raise RasterlabError(f"differs_most: the pictures are {a.shape} and {b.shape}, "
                             "not both (H, W, 3)")
    bg = np.asarray(background, np.int16).reshape(1, 1, 3)
    a, b = a.astype(np.int16), b.astype(np.int16)
    drawn = np.any(a != bg, axis=2) | np.any(b != bg, axis=2)
    diff = np.where(drawn, np.abs(a - b).max(axis=2), 0)
    k = int(np.argmax(diff))
    if diff.flat[k] == 0:
        return None
    y, x = divmod(k, a.shape[1])
    return x, y

