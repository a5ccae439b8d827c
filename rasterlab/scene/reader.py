"""``load_scene``: a scene file (TOML, docs/scene.md), a bare ``.obj`` or the built-in
demo, read into the model of :mod:`rasterlab.scene.model`, every value checked; a
mistake is a RasterlabError at FILE:LINE naming the table and key."""

from __future__ import annotations

import difflib
import math
import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from rasterlab.errors import RasterlabError
from rasterlab.limits import (
    MAX_LIGHTS,
    MAX_SHADOW_MAP,
    MAX_SHADOWS,
    MAX_SHININESS,
    MIN_SHADOW_MAP,
)
from rasterlab.scene.framing import default_camera
from rasterlab.scene.model import (
    CONVENTIONS,
    CULLS,
    FILTERS,
    INTERPOLATIONS,
    LIGHT_TYPES,
    MODES,
    NORMALS,
    PROJECTIONS,
    SHADINGS,
    SPECULARS,
    WRAPS,
    Camera,
    Image,
    Light,
    RenderSettings,
    Scene,
    SceneObject,
)
from rasterlab.scene.opencv_camera import (
    camera_convention,
    check_opengl_keys,
    read_opencv_camera,
)
from rasterlab.scene.values import (
    _MISSING,
    Invalid,
    _color,
    _enum,
    _file,
    _int,
    _is_number,
    _nonzero_direction,
    _norm,
    _num,
    _Table,
    _vec,
    check_camera_fields,
    check_size,
    show,
)

_HEADER_RE = re.compile(r"\s*(\[\[?)\s*([A-Za-z0-9_-]+)\s*\]\]?\s*(#.*)?$")
_KEY_RE = re.compile(r"\s*(?:\"([^\"]*)\"|'([^']*)'|([A-Za-z0-9_-]+))\s*=")


def key_line(text: str, table: str | None, index: int | None, key: str | None) -> int | None:
    """The 1-based line of a scene file's ``text`` where ``key`` of ``table`` is written:
    table None is the top level, index the 1-based number of an array table (``[[object]]``
    #index; None for a plain table), key None the table's header line; None when not found.
    A top-level ``key`` that is a table is found at its first header."""
    current: tuple[str | None, int | None] = (None, None)
    seen: dict[str, int] = {}
    for lineno, line in enumerate(text.splitlines(), start=1):
        head = _HEADER_RE.match(line)
        if head is not None:
            name = head.group(2)
            if head.group(1) == "[[":
                seen[name] = seen.get(name, 0) + 1
                current = (name, seen[name])
            else:
                current = (name, None)
            if table is None and key == name:
                return lineno
            if key is None and current == (table, index):
                return lineno
            continue
        m = _KEY_RE.match(line)
        if m is not None and current == (table, index) and key is not None:
            if next(g for g in m.groups() if g is not None) == key:
                return lineno
    return None


_TOP = ("image", "camera", "light", "render", "object", "grade")  # [grade]: read by
# rasterlab.grading.grade (rasterlab grade), ignored by render
_IMAGE_KEYS = ("width", "height", "background")
_CAMERA_KEYS = ("eye", "target", "up", "fov", "fx", "fy", "cx", "cy", "near", "far",
                "projection", "convention", "K", "world_to_camera")
_LIGHT_KEYS = ("type", "direction", "position", "color", "intensity", "attenuation",
               "shadows", "ambient")
_RENDER_KEYS = ("interpolation", "filter", "wrap", "cull", "mode", "conventions", "specular",
                "shadow_map_size")
_OBJECT_KEYS = (
    "mesh",
    "shading",
    "normals",
    "texture",
    "normal_map",
    "color",
    "translate",
    "rotate",
    "quaternion",
    "scale",
    "specular",
    "shininess",
    "specular_map",
)


def _read_image(data: Any) -> Image:
    t = _Table(data, "[image]", _IMAGE_KEYS)
    d = Image()
    width = d.width if not t.has("width") else _int(t.get("width"), t.name("width"))
    height = d.height if not t.has("height") else _int(t.get("height"), t.name("height"))
    for key, value in (("width", width), ("height", height)):
        if value < 1:
            raise Invalid(f"{t.name(key)} must be at least 1, got {value}", t.at(key))
    check_size(width, height, "[image]")
    bg = d.background
    if t.has("background"):
        bg = _color(t.get("background"), t.name("background"))
    return Image(width=width, height=height, background=bg)


def _read_camera(t: _Table) -> Camera:
    """``[camera]`` under the OpenGL conventions (docs/contract.md §3)."""
    if t.has("projection"):
        raise Invalid(f"{t.name('projection')} is a key of {_COURSE_ONLY}", t.at('projection'))
    check_opengl_keys(t)
    d = Camera()
    vals: dict[str, Any] = {}
    for key in ("eye", "target", "up"):
        vals[key] = _vec(t.get(key), t.name(key)) if t.has(key) else getattr(d, key)
    for key in ("near", "far"):
        vals[key] = _num(t.get(key), t.name(key)) if t.has(key) else getattr(d, key)
    if not vals["near"] > 0.0:
        raise Invalid(f"{t.name('near')} must be greater than 0, got {vals['near']:g}",
                       t.at('near'))

    intrinsics = ("fx", "fy", "cx", "cy")
    given = [k for k in intrinsics if t.has(k)]
    if given:
        if t.has("fov"):
            raise Invalid("[camera] give either fov or fx, fy, cx, cy, not both")
        missing = [k for k in intrinsics if k not in given]
        if missing:
            raise Invalid(
                f"[camera] fx, fy, cx, cy must be given together (missing {', '.join(missing)})"
            )
        for key in intrinsics:
            vals[key] = _num(t.get(key), t.name(key))
        for key in ("fx", "fy"):
            if not vals[key] > 0.0:
                raise Invalid(f"{t.name(key)} must be greater than 0, got {vals[key]:g}",
                               t.at(key))
        vals["fov"] = None
    else:
        fov = _num(t.get("fov"), t.name("fov")) if t.has("fov") else d.fov
        assert fov is not None
        if not 0.0 < fov < 180.0:
            raise Invalid(f"{t.name('fov')} must be between 0 and 180 degrees, got {fov:g}",
                           t.at('fov'))
        vals["fov"] = fov
    cam = Camera(**vals)
    check_camera_fields(cam, "[camera]")
    return cam


_COURSE = '[render] conventions = "course"'
_COURSE_ONLY = f'{_COURSE} (docs/contract.md section 7)'


def _not_in_course(t: _Table, keys: tuple[str, ...], why: str) -> None:
    for key in keys:
        if t.has(key):
            raise Invalid(f"{t.name(key)} has no meaning under {_COURSE}: {why}", t.at(key))


def _read_course_camera(t: _Table) -> Camera:
    """The labs' camera (docs/contract.md §7): a pinhole at the origin looking along +z,
    fx, fy, cx, cy required (the labs' ax, ay, u0, v0; v counted from the bottom)."""
    _not_in_course(t, ("convention", "K", "world_to_camera"),
                   "the labs' camera is their own (fx, fy, cx, cy; v counted from the bottom)")
    _not_in_course(t, ("eye", "target", "up", "fov"),
                   "the labs' camera sits at the origin and looks along +z; "
                   "place the model with [[object]] translate and rotate, "
                   "and give fx, fy, cx, cy (the labs' ax, ay, u0, v0)")
    missing = [k for k in ("fx", "fy", "cx", "cy") if not t.has(k)]
    if missing:
        raise Invalid(f"[camera] under {_COURSE} needs fx, fy, cx, cy (the labs' ax, ay, "
                       f"u0, v0; missing {', '.join(missing)})")
    vals: dict[str, Any] = {k: _num(t.get(k), t.name(k)) for k in ("fx", "fy", "cx", "cy")}
    for key in ("fx", "fy"):
        if vals[key] == 0.0:
            raise Invalid(f"{t.name(key)} must not be 0", t.at(key))
    d = Camera()
    for key in ("near", "far"):
        vals[key] = _num(t.get(key), t.name(key)) if t.has(key) else getattr(d, key)
    if not vals["near"] >= 0.0:
        raise Invalid(f"{t.name('near')} must be at least 0, got {vals['near']:g}", t.at('near'))
    if not vals["far"] > vals["near"]:
        raise Invalid(f"{t.name('far')} ({vals['far']:g}) must be greater than near "
                       f"({vals['near']:g})", t.at('far'))
    if t.has("projection"):
        vals["projection"] = _enum(t.get("projection"), t.name("projection"), PROJECTIONS)
    return Camera(fov=None, **vals)


def _read_course_light(t: _Table) -> Light:
    """The labs' one light (docs/contract.md §7): ``[light] direction`` only, the labs' l in
    camera space (None: [0, 0, 1])."""
    if t.get("shadows") is True:
        raise Invalid(f"[light] shadows = true has no meaning under {_COURSE} (the labs "
                       "draw no shadows)", t.at("shadows"))
    _not_in_course(t, ("ambient",), "the labs' light has no ambient term")
    extra = [k for k in _LIGHT_KEYS if k != "direction" and t.has(k)]
    if extra:
        raise Invalid(f"[light] {extra[0]} has no meaning under {_COURSE}: the labs have "
                       "one light, [light] direction (docs/course.md)", t.at(extra[0]))
    direction = None
    if t.has("direction"):
        direction = _vec(t.get("direction"), t.name("direction"))
        _nonzero_direction(direction, t.name("direction"))
    return Light(direction=direction)  # type: ignore[arg-type]


def _read_light(t: _Table) -> Light:
    """One ``[light]`` or ``[[light]]`` table."""
    kind = _enum(t.get("type"), t.name("type"), LIGHT_TYPES) if t.has("type") else Light().type
    vals = _read_light_place(t, kind)
    if t.has("color"):
        vals["color"] = _color(t.get("color"), t.name("color"))
    if t.has("intensity"):
        vals["intensity"] = _num(t.get("intensity"), t.name("intensity"))
        if vals["intensity"] < 0.0:
            raise Invalid(f"{t.name('intensity')} must be >= 0, got {vals['intensity']:g}",
                           t.at('intensity'))
    if t.has("shadows"):
        v = t.get("shadows")
        if not isinstance(v, bool):
            raise Invalid(f"{t.name('shadows')} must be true or false, got {show(v)}",
                           t.at('shadows'))
        if v and kind != "directional":
            raise Invalid(f"{t.name('shadows')}: only directional lights cast shadows here",
                           t.at('shadows'))
        vals["shadows"] = v
    if t.has("ambient"):
        vals["ambient"] = _num(t.get("ambient"), t.name("ambient"))
        if not 0.0 <= vals["ambient"] <= 1.0:
            raise Invalid(f"{t.name('ambient')} must be 0..1, got {vals['ambient']:g}",
                           t.at('ambient'))
    return Light(**vals)


def _read_light_place(t: _Table, kind: str) -> dict[str, Any]:
    """A light's type and where it is: a directional light's direction, a point light's
    position and attenuation."""
    vals: dict[str, Any] = {"type": kind}
    if t.has("direction"):
        if kind != "directional":
            raise Invalid(f"{t.name('direction')}: a point light has a position, not a "
                           "direction", t.at("direction"))
        vals["direction"] = _vec(t.get("direction"), t.name("direction"))
        _nonzero_direction(vals["direction"], t.name("direction"))
    for key in ("position", "attenuation"):
        if t.has(key):
            if kind != "point":
                raise Invalid(f"{t.name(key)}: only a point light has a {key}", t.at(key))
            vals[key] = _vec(t.get(key), t.name(key))
    if kind == "point" and not t.has("position"):
        raise Invalid(f"{t.where} a point light needs a position", t.at())
    if "attenuation" in vals:
        att = vals["attenuation"]
        if min(att) < 0.0 or att[0] + att[1] + att[2] <= 0.0:
            raise Invalid(f"{t.name('attenuation')} must be >= 0 and not all 0, "
                           f"got {show(att)}", t.at('attenuation'))
    return vals


def _read_lights(data: Any, rules: _Rules) -> tuple[Light, ...]:
    """``[light]`` (one light) or ``[[light]]`` tables. No table: the white headlight."""
    if isinstance(data, dict):
        return (rules.light(_Table(data, "[light]", _LIGHT_KEYS)),)
    if not isinstance(data, list) or not all(isinstance(x, dict) for x in data):
        raise Invalid(f"light must be a [light] table or [[light]] tables, got {show(data)}",
                       (None, None, "light"))
    return rules.light_tables(data)


def _no_course_light_tables(data: list) -> tuple[Light, ...]:
    """``[[light]]`` under the course conventions: an error."""
    if any(x.get("shadows") is True for x in data):
        raise Invalid(f"[[light]] shadows = true has no meaning under {_COURSE} (the "
                       "labs draw no shadows)", ("light", 1, None))
    raise Invalid(f"[[light]] tables have no meaning under {_COURSE}: the labs have one "
                   "light, [light] direction (docs/course.md)", ("light", 1, None))


def _read_light_tables(data: list) -> tuple[Light, ...]:
    """``[[light]]`` tables: 1 to MAX_LIGHTS; their ambient terms add up to at most 1; at
    most MAX_SHADOWS cast shadows."""
    if not 1 <= len(data) <= MAX_LIGHTS:
        raise Invalid(f"[[light]]: 1 to {MAX_LIGHTS} lights, got {len(data)}",
                       (None, None, "light"))
    lights = tuple(_read_light(_Table(x, f"[[light]] #{i}", _LIGHT_KEYS))
                   for i, x in enumerate(data, start=1))
    ambient = sum(x.ambient for x in lights)
    if ambient > 1.0:
        raise Invalid(f"[[light]] ambient terms add up to {ambient:g}, more than 1",
                       (None, None, "light"))
    shadowing = sum(x.shadows for x in lights)
    if shadowing > MAX_SHADOWS:
        raise Invalid(f"[[light]]: at most {MAX_SHADOWS} lights cast shadows, got {shadowing}",
                       (None, None, "light"))
    return lights


def _read_material(t: _Table, base: Path) -> dict[str, Any]:
    """An object's material keys: specular (ks 0..1, or [r, g, b] 0..255), shininess (Ns
    >= 0), specular_map (a file, or "none")."""
    vals: dict[str, Any] = {}
    if t.has("specular"):
        v = t.get("specular")
        if _is_number(v):
            ks = _num(v, t.name("specular"))
            if not 0.0 <= ks <= 1.0:
                raise Invalid(f"{t.name('specular')} must be 0..1, got {ks:g}", t.at('specular'))
            vals["specular"] = (ks, ks, ks)
        else:
            c = _color(v, t.name("specular"))
            vals["specular"] = (c[0] / 255.0, c[1] / 255.0, c[2] / 255.0)
    if t.has("shininess"):
        ns = _num(t.get("shininess"), t.name("shininess"))
        if not 0.0 <= ns <= MAX_SHININESS:
            raise Invalid(f"{t.name('shininess')} must be 0..{MAX_SHININESS:g}, got {ns:g}",
                           t.at('shininess'))
        vals["shininess"] = ns
    if t.has("specular_map"):
        if t.get("specular_map") == "none":
            vals["specular_map"], vals["use_mtl_specular_map"] = None, False
        else:
            vals["specular_map"] = _file(t.get("specular_map"), t.name("specular_map"), base)
    return vals


def _read_render(data: Any) -> RenderSettings:
    t = _Table(data, "[render]", _RENDER_KEYS)
    choices = {"interpolation": INTERPOLATIONS, "filter": FILTERS, "wrap": WRAPS, "cull": CULLS,
               "specular": SPECULARS}
    choices.update(mode=MODES, conventions=CONVENTIONS)
    vals: dict[str, Any] = {k: _enum(t.get(k), t.name(k), c) for k, c in choices.items()
                            if t.has(k)}
    if t.has("shadow_map_size"):
        size = _int(t.get("shadow_map_size"), t.name("shadow_map_size"))
        if not MIN_SHADOW_MAP <= size <= MAX_SHADOW_MAP:
            raise Invalid(f"{t.name('shadow_map_size')} must be "
                           f"{MIN_SHADOW_MAP}..{MAX_SHADOW_MAP}, got {size}",
                           t.at('shadow_map_size'))
        vals["shadow_map_size"] = size
    if vals.get("conventions") == "course":
        _not_in_course(t, ("interpolation", "filter", "wrap"),
                       "the labs interpolate in screen space and read the nearest texel "
                       "tex[int(h v), int(w u)], clamped to the image")
    elif vals.get("mode", "fill") != "fill":
        raise Invalid(f"{t.name('mode')} = {show(vals['mode'])} is a mode of {_COURSE_ONLY}",
                       t.at('mode'))
    return RenderSettings(**vals)


def _check_course_object(t: _Table) -> None:
    """The ``[[object]]`` keys the labs do not have."""
    _not_in_course(t, ("quaternion",), "the labs rotate by rotate = [a, b, c] degrees, "
                   "R = Rx(a) Ry(b) Rz(c)")
    if t.get("normal_map") not in (_MISSING, "none"):
        _not_in_course(t, ("normal_map",), "the labs' normals come from vn or are averaged")


def _read_object(t: _Table, base: Path) -> SceneObject:
    """One ``[[object]]``; paths relative to ``base``."""
    if not t.has("mesh"):
        raise Invalid(f"{t.where} is missing the required key 'mesh'", t.at())
    vals: dict[str, Any] = {"mesh": _file(t.get("mesh"), t.name("mesh"), base)}
    if t.has("shading"):
        vals["shading"] = _enum(t.get("shading"), t.name("shading"), SHADINGS)
    if t.has("normals"):
        vals["normals"] = _enum(t.get("normals"), t.name("normals"), NORMALS)
    if t.has("texture"):
        if t.get("texture") == "none":
            vals["texture"], vals["use_mtl_texture"] = None, False
        else:
            vals["texture"] = _file(t.get("texture"), t.name("texture"), base)
    if t.has("normal_map") and t.get("normal_map") != "none":
        vals["normal_map"] = _file(t.get("normal_map"), t.name("normal_map"), base)
    if t.has("color"):
        vals["color"] = _color(t.get("color"), t.name("color"))
    vals.update(_read_placement(t))
    vals.update(_read_material(t, base))
    return SceneObject(**vals)


def _read_placement(t: _Table) -> dict[str, Any]:
    """An object's translate, rotate or quaternion (stored normalised), and scale."""
    vals: dict[str, Any] = {}
    if t.has("translate"):
        vals["translate"] = _vec(t.get("translate"), t.name("translate"))
    if t.has("rotate") and t.has("quaternion"):
        raise Invalid(f"{t.where} give either rotate or quaternion, not both", t.at())
    if t.has("rotate"):
        vals["rotate"] = _vec(t.get("rotate"), t.name("rotate"))
    if t.has("quaternion"):
        q = _vec(t.get("quaternion"), t.name("quaternion"), 4)
        n = _norm(q)
        if n == 0.0 or not math.isfinite(n):
            raise Invalid(f"{t.name('quaternion')} must have a non-zero norm, got {show(q)}",
                           t.at('quaternion'))
        vals["quaternion"] = tuple(x / n for x in q)
    if t.has("scale"):
        s = t.get("scale")
        if _is_number(s):
            f = _num(s, t.name("scale"))
            scale: tuple[float, ...] = (f, f, f)
        elif isinstance(s, list):
            scale = _vec(s, t.name("scale"))
        else:
            raise Invalid(
                f"{t.name('scale')} must be a number or a list of 3 numbers, got {show(s)}",
                t.at('scale'))
        if any(x == 0.0 for x in scale):
            raise Invalid(f"{t.name('scale')} must be non-zero, got {show(s)}", t.at('scale'))
        vals["scale"] = scale
    return vals


@dataclass(frozen=True)
class _Rules:
    """How a scene's conventions read the tables they differ in: the camera, a [light]
    table, [[light]] tables, and the checks of an [[object]] (docs/contract.md §3, §7)."""

    camera: Callable[[_Table], Camera]
    light: Callable[[_Table], Light]
    light_tables: Callable[[list], tuple[Light, ...]]
    check_object: Callable[[_Table], None]


_RULES = {
    "opengl": _Rules(_read_camera, _read_light, _read_light_tables, lambda t: None),
    "course": _Rules(_read_course_camera, _read_course_light, _no_course_light_tables,
                     _check_course_object),
}


def _toml_error_line(message: str, text: str) -> int | None:
    m = re.search(r"at line (\d+)", message)
    if m:
        return int(m.group(1))
    if "end of document" in message:
        return max(1, text.count("\n") + (0 if text.endswith("\n") else 1))
    return None


def _load_toml(path: Path) -> Scene:
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise RasterlabError(f"cannot read the scene file: {e.strerror or e}", file=path) from e
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[: e.start].count(b"\n") + 1
        raise RasterlabError("the scene file is not UTF-8 text", file=path, line=line) from e
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        msg = str(e)
        line = getattr(e, "lineno", None) or _toml_error_line(msg, text)
        reason = re.sub(r"\s*\(at (line \d+, column \d+|end of document)\)", "", msg)
        raise RasterlabError(f"TOML syntax error: {reason}", file=path, line=line) from e

    base = path.parent
    try:
        for key in data:
            if key not in _TOP:
                hint = difflib.get_close_matches(key, _TOP, n=1)
                also = f"; did you mean '{hint[0]}'?" if hint else ""
                raise Invalid(f"unknown table or key '{key}' (known: {', '.join(_TOP)}){also}",
                               (None, None, key))
        image = _read_image(data.get("image", {}))
        render = _read_render(data.get("render", {}))
        rules = _RULES[render.conventions]
        cam_table = _Table(data.get("camera", {}), "[camera]", _CAMERA_KEYS)
        if render.conventions == "opengl" and camera_convention(cam_table) == "opencv":
            camera = read_opencv_camera(cam_table, image)
        else:
            camera = rules.camera(cam_table)
        lights = _read_lights(data.get("light", {}), rules)
        objs = data.get("object", [])
        if isinstance(objs, dict):
            raise Invalid("objects are written [[object]] (an array of tables), not [object]")
        if not isinstance(objs, list) or not all(isinstance(o, dict) for o in objs):
            raise Invalid(f"object must be [[object]] tables, got {show(objs)}")
        if not objs:
            raise Invalid("the scene needs at least one [[object]] (with a mesh)")
        tables = [_Table(o, f"[[object]] #{i}", _OBJECT_KEYS) for i, o in enumerate(objs, 1)]
        for t in tables:
            rules.check_object(t)
        objects = tuple(_read_object(t, base) for t in tables)
    except Invalid as e:
        line = key_line(text, *e.at) if e.at is not None else None
        raise RasterlabError(str(e), file=path, line=line) from None
    return Scene(image, camera, lights, render, objects, source=path)


def _load_bare_obj(path: Path) -> Scene:
    from rasterlab.cache import load_mesh  # late: only bare OBJ input needs the reader

    mesh = load_mesh(path)  # prepare_scene gets it from the cache
    if len(mesh.positions) == 0:
        raise RasterlabError("the OBJ file has no vertices (v lines)", file=path)
    image = Image()
    camera = default_camera(mesh.positions, image.width, image.height)
    obj = SceneObject(mesh=path, shading="phong", normals="auto", texture=None)
    return Scene(image, camera, (Light(),), RenderSettings(), (obj,), source=path)


def load_scene(path: str | os.PathLike[str] | None = None) -> Scene:
    """Read a scene.

    - ``None``: the built-in demo scene (``rasterlab.paths.demo_scene_path()``).
    - a ``.toml`` file: the scene format of docs/scene.md, fully validated.
    - a ``.obj`` file: a default scene: one object with that mesh, Phong shading, normals
      "auto", the MTL's ``map_Kd`` texture if any (``texture=None, use_mtl_texture=True``),
      a headlight (``direction=None``), ambient 0, an 800x600 black image, default render
      settings and the camera of :func:`default_camera` (fov 45, eye on +z of the model's
      bounding-sphere center at 1.1 r / sin(22.5 deg) ~ 2.87 r, near/far at d -/+ 1.2 r).

    Every user mistake raises :class:`RasterlabError` naming the file (and, for TOML syntax
    errors, the line) and the table and key at fault.
    """
    if path is None:
        try:
            from rasterlab.paths import demo_scene_path

            demo = demo_scene_path()
        except FileNotFoundError as e:
            raise RasterlabError(f"the built-in demo assets are missing ({e})") from None
        if not demo.is_file():
            reason = "the built-in demo scene is missing (the demo assets are missing)"
            raise RasterlabError(reason, file=demo)
        return _load_toml(demo.resolve())

    p = Path(os.fspath(path)).expanduser()
    if p.is_dir():
        raise RasterlabError("is a directory, not a scene file (.toml) or mesh (.obj)", file=p)
    if not p.is_file():
        raise RasterlabError("no such file", file=p)
    p = p.resolve()
    suffix = p.suffix.lower()
    if suffix == ".toml":
        return _load_toml(p)
    if suffix == ".obj":
        return _load_bare_obj(p)
    raise RasterlabError(
        f"unknown input type '{p.suffix or '(no suffix)'}': expected a scene file (.toml) "
        "or a mesh (.obj)",
        file=p,
    )
