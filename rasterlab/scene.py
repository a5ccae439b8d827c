"""The scene: frozen dataclasses (docs/contract.md §3), ``load_scene`` and the CLI overrides.

A scene comes from a TOML file, from a bare ``.obj`` (a default scene with a camera that
frames the model), or is the built-in demo scene (``load_scene(None)``).

Scene file format
-----------------
TOML, UTF-8. Every table is optional except at least one ``[[object]]``; a missing key takes
the default shown. Unknown tables or keys, wrong types and out-of-range values are errors
(:class:`~rasterlab.errors.RasterlabError`) that name the table and key. Integers are
accepted wherever a number is expected (booleans are not); every number must be finite.
Relative paths are relative to the scene file's folder and are stored absolute; a missing
file, or a folder where a file is expected, is an error. ::

    [image]
    width = 800                  # integer 1..16384
    height = 600                 # integer 1..16384; width * height <= 64 Mpx (67,108,864)
    background = [0, 0, 0]       # RGB, integers 0..255

    [camera]
    eye = [0.0, 0.0, 3.0]        # must differ from target
    target = [0.0, 0.0, 0.0]
    up = [0.0, 1.0, 0.0]         # must not be zero or parallel to target - eye
    fov = 45.0                   # vertical field of view in degrees, 0 < fov < 180
    # or, instead of fov, all four pinhole intrinsics in pixels (then fov is None):
    # fx = 5000.0, fy = 5000.0   # > 0
    # cx = 400.0, cy = 300.0     # principal point from the top-left corner
    near = 0.1                   # > 0
    far = 100.0                  # > near

    [light]
    direction = [0.0, 0.0, -1.0] # where light travels (world space), non-zero;
                                 # default: none given = headlight (the viewing direction)
    ambient = 0.0                # 0..1, added to the diffuse term
    # or, with the keys of [[light]] below, one light of them

    [[light]]                    # instead of [light]: 1 to 8 lights (docs/contract.md §8)
    type = "directional"         # "directional" | "point"
    direction = [0.0, 0.0, -1.0] # directional only, non-zero; default: the headlight
    position = [0.0, 0.0, 0.0]   # point only, required there
    color = [255, 255, 255]      # RGB integers 0..255
    intensity = 1.0              # >= 0
    attenuation = [1.0, 0.0, 0.0]  # point only: (c, l, q) >= 0, not all 0
    shadows = false              # directional only: cast shadows (a shadow map, at most 4)
    ambient = 0.0                # 0..1; the tables' ambient terms add up to at most 1

    [render]
    interpolation = "perspective"  # "perspective" | "affine"
    filter = "nearest"             # "nearest" | "bilinear"
    wrap = "repeat"                # "repeat" | "clamp"
    cull = "back"                  # "back" | "none"
    mode = "fill"                  # "fill" | "wireframe" | "points" (these two: course only)
    conventions = "opengl"         # "opengl" | "course" (below)
    specular = "blinn"             # "blinn" | "phong": the highlight model
    shadow_map_size = 2048         # integer 16..8192: texels per side of each shadow map

    [[object]]                     # one or more; they share one z-buffer
    mesh = "models/thing.obj"      # required
    shading = "phong"              # "flat" | "gouraud" | "phong"
    normals = "auto"               # "auto" | "file" | "average"
    texture = "thing.png"          # default: the MTL's map_Kd if any; "none": no texture at all
    normal_map = "thing_nm.png"    # default: none; "none" also means none
    color = [255, 255, 255]        # RGB integers 0..255, multiplies the texture
    translate = [0.0, 0.0, 0.0]
    rotate = [0.0, 0.0, 0.0]       # degrees about x, then y, then z
    # or quaternion = [w, x, y, z] # non-zero, stored normalised; not together with rotate
    scale = 1.0                    # non-zero number, or [sx, sy, sz] each non-zero
    specular = 0.0                 # ks 0..1, or [r, g, b] 0..255; default: MTL Ks, else 0
    shininess = 32.0               # Ns 0..10000; default: the MTL's Ns, else 32
    specular_map = "spec.png"      # ks per texel; default: the MTL's map_Ks; "none": none

Under ``[render] conventions = "course"`` (docs/contract.md §7, the labs' own pictures;
docs/course.md) the camera is the labs' pinhole at the origin looking along +z:
``[camera]`` takes ``fx, fy, cx, cy`` (required; fx, fy non-zero), ``near`` (>= 0:
triangles with a corner at z <= near are skipped), ``far`` (> near; unused: the labs
have no far plane) and ``projection = "perspective" | "scale"`` (lab 1:
u = fx x + cx, no division); ``eye``, ``target``, ``up``, ``fov``, ``[light] ambient``,
``[render] interpolation / filter / wrap`` and ``[[object]] quaternion / normal_map`` are
errors naming the key. ``[light] direction`` is the labs' l in camera space (default
[0, 0, 1]); ``rotate = [a, b, c]`` is R = Rx(a) Ry(b) Rz(c) of the labs' matrices.
``projection`` under "opengl", and ``mode`` other than "fill" under "opengl", are errors.

A bare ``.obj`` gets the default scene described in :func:`default_camera` and
:func:`load_scene`. Command-line flags are applied with :func:`apply_overrides`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from rasterlab import enums
from rasterlab.errors import RasterlabError
from rasterlab.mesh import Mesh

Vec3 = tuple[float, float, float]
Color = tuple[int, int, int]

# the choices of the scene file, declared once in rasterlab.enums: ("flat", "gouraud", ...)
SHADINGS = enums.choices(enums.Shading)
NORMALS = ("auto", "file", "average")
INTERPOLATIONS = enums.choices(enums.Interpolation)
FILTERS = enums.choices(enums.Filter)
WRAPS = enums.choices(enums.Wrap)
CULLS = enums.choices(enums.Cull)
SPECULARS = enums.choices(enums.Specular)
LIGHT_TYPES = enums.choices(enums.LightType)
MAX_SHADOW_MAP = 8192  # texels per side
CONVENTIONS = ("opengl", "course")  # docs/contract.md §7 (rasterlab/course.py)
MODES = ("fill", "wireframe", "points")
PROJECTIONS = ("perspective", "scale")

MAX_SIDE = 16384  # pixels, per side
MAX_PIXELS = 64 * 1024 * 1024  # width * height

# The bare-OBJ default camera (see default_camera).
DEFAULT_FOV = 45.0  # vertical, degrees
FRAME_MARGIN = 1.1  # distance factor beyond the tight fit of the bounding sphere
DEPTH_MARGIN = 1.2  # near / far planes at d -/+ DEPTH_MARGIN * r
NEAR_MIN_FRACTION = 0.01  # near is at least this fraction of d


@dataclass(frozen=True)
class Image:
    """Output size in pixels and the background color (RGB 0..255)."""

    width: int = 800
    height: int = 600
    background: Color = (0, 0, 0)


@dataclass(frozen=True)
class Camera:
    """A look-at pinhole camera: either ``fov`` (vertical, degrees) or intrinsics fx, fy, cx, cy
    in pixels (cx, cy from the top-left corner). Exactly one of the two is set."""

    eye: Vec3 = (0.0, 0.0, 3.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov: float | None = 45.0
    fx: float | None = None
    fy: float | None = None
    cx: float | None = None
    cy: float | None = None
    near: float = 0.1
    far: float = 100.0
    projection: str = "perspective"  # course only: "perspective" (u = fx x/z + cx) | "scale"


@dataclass(frozen=True)
class Light:
    """Directional light: ``direction`` is where light travels (world space), None = headlight
    (the camera's viewing direction). ``ambient`` is added to the diffuse term."""

    direction: Vec3 | None = None
    ambient: float = 0.0


@dataclass(frozen=True)
class LightSource:
    """One ``[[light]]`` (docs/contract.md §8). Directional: ``direction`` is where light
    travels (world space), None = headlight; point: ``position`` (world space) and
    ``attenuation`` (c, l, q): radiance / (c + l d + q d^2) at distance d. ``color``
    RGB 0..255 times ``intensity`` is the radiance; ``shadows``: a directional light casts
    shadows (a shadow map)."""

    type: str = "directional"
    direction: Vec3 | None = None
    position: Vec3 = (0.0, 0.0, 0.0)
    color: Color = (255, 255, 255)
    intensity: float = 1.0
    attenuation: Vec3 = (1.0, 0.0, 0.0)
    shadows: bool = False


MAX_LIGHTS = 8
MAX_SHADOWS = 4  # shadowing directional lights per scene (rasterlab.shadow)


@dataclass(frozen=True)
class RenderSettings:
    interpolation: str = "perspective"
    filter: str = "nearest"
    wrap: str = "repeat"
    cull: str = "back"
    mode: str = "fill"  # "fill" | "wireframe" | "points" (the last two: course only)
    conventions: str = "opengl"  # "opengl" (docs/contract.md §3-4) | "course" (§7)
    specular: str = "blinn"  # the highlight model: "blinn" | "phong"
    shadow_map_size: int = 2048  # texels per side of each shadow map


@dataclass(frozen=True)
class SceneObject:
    """One ``[[object]]``: a mesh file and how to draw it. Paths are absolute."""

    mesh: Path | Mesh  # a file (as loaded from a scene) or an in-memory Mesh (Python API)
    shading: str = "phong"
    normals: str = "auto"
    texture: Path | None = None  # None: the MTL's map_Kd if any, else plain color
    use_mtl_texture: bool = True  # False when the scene or CLI said texture = "none"
    normal_map: Path | None = None
    color: Color = (255, 255, 255)
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)
    quaternion: tuple[float, float, float, float] | None = None  # [w, x, y, z]; replaces rotate
    scale: Vec3 = (1.0, 1.0, 1.0)
    specular: Vec3 | None = None  # ks per channel 0..1; None: the MTL's Ks, else 0
    shininess: float | None = None  # Ns; None: the MTL's Ns, else 32
    specular_map: Path | None = None  # None: the MTL's map_Ks if any
    use_mtl_specular_map: bool = True  # False when the scene said specular_map = "none"


@dataclass(frozen=True)
class Scene:
    """A scene. ``lights`` are the ``[[light]]`` tables; empty means one white directional
    light of ``light.direction`` (today's ``[light]``); ``light.ambient`` is the ambient
    term either way (see :func:`scene_lights`)."""

    image: Image
    camera: Camera
    light: Light
    render: RenderSettings
    objects: tuple[SceneObject, ...]
    source: Path | None = None  # the scene file (or OBJ) it was loaded from
    lights: tuple[LightSource, ...] = ()


def scene_lights(scene: Scene) -> tuple[LightSource, ...]:
    """The lights a scene is drawn with: its ``lights``, or the one directional white
    light of ``[light]`` (its direction, or the headlight) when it has none."""
    return scene.lights or (LightSource(direction=scene.light.direction),)


# --------------------------------------------------------------------------------------------
# Value checks. ``name`` is how the value is called in messages: "[camera] fov", "--light".
# --------------------------------------------------------------------------------------------

_MISSING = object()


class _Invalid(Exception):
    """A bad value; turned into a RasterlabError with the right file by the caller."""


def _show(v: Any) -> str:
    """A value as the user wrote it (TOML-ish), for messages."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    return str(v)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _int(v: Any, name: str) -> int:
    if not isinstance(v, int) or isinstance(v, bool):
        raise _Invalid(f"{name} must be an integer, got {_show(v)}")
    return int(v)


def _num(v: Any, name: str) -> float:
    if not _is_number(v):
        raise _Invalid(f"{name} must be a number, got {_show(v)}")
    f = float(v)
    if not math.isfinite(f):
        raise _Invalid(f"{name} must be a finite number, got {_show(v)}")
    return f


def _vec(v: Any, name: str, n: int = 3) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or len(v) != n or not all(_is_number(x) for x in v):
        raise _Invalid(f"{name} must be a list of {n} numbers, got {_show(v)}")
    out = tuple(float(x) for x in v)
    if not all(math.isfinite(x) for x in out):
        raise _Invalid(f"{name} must hold finite numbers, got {_show(v)}")
    return out


def _color(v: Any, name: str) -> Color:
    ok = isinstance(v, (list, tuple)) and len(v) == 3
    ok = ok and all(isinstance(x, int) and not isinstance(x, bool) for x in v)
    if not ok:
        raise _Invalid(f"{name} must be a list of 3 integers 0..255, got {_show(v)}")
    if not all(0 <= x <= 255 for x in v):
        raise _Invalid(f"{name} components must be 0..255, got {_show(v)}")
    return (int(v[0]), int(v[1]), int(v[2]))


def _enum(v: Any, name: str, choices: tuple[str, ...]) -> str:
    if not isinstance(v, str) or v not in choices:
        raise _Invalid(f"{name} must be one of {', '.join(map(repr, choices))}, got {_show(v)}")
    return v


def _file(v: Any, name: str, base: Path) -> Path:
    """A path to an existing file, relative to ``base``, made absolute."""
    if isinstance(v, os.PathLike):
        v = os.fspath(v)
    if not isinstance(v, str) or not v:
        raise _Invalid(f"{name} must be a file path (a string), got {_show(v)}")
    p = Path(v).expanduser()
    p = (p if p.is_absolute() else base / p).resolve()
    if p.is_dir():
        raise _Invalid(f"{name}: is a directory, not a file: {p}")
    if not p.is_file():
        raise _Invalid(f"{name}: no such file: {p}")
    return p


def _check_size(width: int, height: int, name: str) -> None:
    if width < 1 or height < 1:
        raise _Invalid(f"{name}: image size {width}x{height} must be at least 1x1")
    if width > MAX_SIDE or height > MAX_SIDE or width * height > MAX_PIXELS:
        raise _Invalid(
            f"{name}: image size {width}x{height} is too large "
            f"(max {MAX_SIDE} per side and {MAX_PIXELS} pixels in all)"
        )


def _nonzero_direction(v: tuple[float, ...], name: str) -> None:
    if math.sqrt(sum(x * x for x in v)) == 0.0:
        raise _Invalid(f"{name} must not be the zero vector")


def _sub(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(x - y for x, y in zip(a, b, strict=True))


def _norm(a: tuple[float, ...]) -> float:
    return math.sqrt(sum(x * x for x in a))


def _cross(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class _Table:
    """A TOML table being read: take keys one by one, then complain about the rest."""

    def __init__(self, data: Any, where: str, known: tuple[str, ...]) -> None:
        if not isinstance(data, dict):
            raise _Invalid(f"{where} must be a table, got {_show(data)}")
        self.data = data
        self.where = where
        self.known = known
        for key in data:
            if key not in known:
                hint = difflib.get_close_matches(key, known, n=1)
                also = f"; did you mean '{hint[0]}'?" if hint else ""
                raise _Invalid(f"{where} unknown key '{key}' (known: {', '.join(known)}){also}")

    def name(self, key: str) -> str:
        return f"{self.where} {key}"

    def get(self, key: str) -> Any:
        return self.data.get(key, _MISSING)

    def has(self, key: str) -> bool:
        return key in self.data


# --------------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------------

_TOP = ("image", "camera", "light", "render", "object", "grade")  # [grade]: read by
# rasterlab.check.grade (rasterlab grade), ignored by render
_IMAGE_KEYS = ("width", "height", "background")
_CAMERA_KEYS = ("eye", "target", "up", "fov", "fx", "fy", "cx", "cy", "near", "far",
                "projection")
_LIGHT_KEYS = ("direction", "ambient")
_LIGHT_SOURCE_KEYS = ("type", "direction", "position", "color", "intensity", "attenuation",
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
            raise _Invalid(f"{t.name(key)} must be at least 1, got {value}")
    _check_size(width, height, "[image]")
    bg = d.background
    if t.has("background"):
        bg = _color(t.get("background"), t.name("background"))
    return Image(width=width, height=height, background=bg)


def _check_camera(cam: Camera, where: str) -> None:
    """The checks that involve several camera fields."""
    forward = _sub(cam.target, cam.eye)
    if _norm(forward) == 0.0:
        raise _Invalid(f"{where} eye and target must differ, both are {_show(cam.eye)}")
    up_len = _norm(cam.up)
    if up_len == 0.0:
        raise _Invalid(f"{where} up must not be the zero vector")
    if _norm(_cross(forward, cam.up)) <= 1e-9 * _norm(forward) * up_len:
        raise _Invalid(
            f"{where} up {_show(cam.up)} is parallel to the viewing direction "
            f"target - eye {_show(forward)}"
        )
    if not cam.far > cam.near:
        raise _Invalid(f"{where} far ({cam.far:g}) must be greater than near ({cam.near:g})")


def _read_camera(data: Any, course: bool = False) -> Camera:
    t = _Table(data, "[camera]", _CAMERA_KEYS)
    if course:
        return _read_course_camera(t)
    if t.has("projection"):
        raise _Invalid(f"{t.name('projection')} is a key of {_COURSE_ONLY}")
    d = Camera()
    vals: dict[str, Any] = {}
    for key in ("eye", "target", "up"):
        vals[key] = _vec(t.get(key), t.name(key)) if t.has(key) else getattr(d, key)
    for key in ("near", "far"):
        vals[key] = _num(t.get(key), t.name(key)) if t.has(key) else getattr(d, key)
    if not vals["near"] > 0.0:
        raise _Invalid(f"{t.name('near')} must be greater than 0, got {vals['near']:g}")

    intrinsics = ("fx", "fy", "cx", "cy")
    given = [k for k in intrinsics if t.has(k)]
    if given:
        if t.has("fov"):
            raise _Invalid("[camera] give either fov or fx, fy, cx, cy, not both")
        missing = [k for k in intrinsics if k not in given]
        if missing:
            raise _Invalid(
                f"[camera] fx, fy, cx, cy must be given together (missing {', '.join(missing)})"
            )
        for key in intrinsics:
            vals[key] = _num(t.get(key), t.name(key))
        for key in ("fx", "fy"):
            if not vals[key] > 0.0:
                raise _Invalid(f"{t.name(key)} must be greater than 0, got {vals[key]:g}")
        vals["fov"] = None
    else:
        fov = _num(t.get("fov"), t.name("fov")) if t.has("fov") else d.fov
        assert fov is not None
        if not 0.0 < fov < 180.0:
            raise _Invalid(f"{t.name('fov')} must be between 0 and 180 degrees, got {fov:g}")
        vals["fov"] = fov
    cam = Camera(**vals)
    _check_camera(cam, "[camera]")
    return cam


_COURSE = '[render] conventions = "course"'
_COURSE_ONLY = f'{_COURSE} (docs/contract.md section 7)'


def _not_in_course(t: _Table, keys: tuple[str, ...], why: str) -> None:
    for key in keys:
        if t.has(key):
            raise _Invalid(f"{t.name(key)} has no meaning under {_COURSE}: {why}")


def _read_course_camera(t: _Table) -> Camera:
    """The labs' camera (docs/contract.md §7): a pinhole at the origin looking along +z,
    fx, fy, cx, cy required (the labs' ax, ay, u0, v0; v counted from the bottom)."""
    _not_in_course(t, ("eye", "target", "up", "fov"),
                   "the labs' camera sits at the origin and looks along +z; "
                   "place the model with [[object]] translate and rotate, "
                   "and give fx, fy, cx, cy (the labs' ax, ay, u0, v0)")
    missing = [k for k in ("fx", "fy", "cx", "cy") if not t.has(k)]
    if missing:
        raise _Invalid(f"[camera] under {_COURSE} needs fx, fy, cx, cy (the labs' ax, ay, "
                       f"u0, v0; missing {', '.join(missing)})")
    vals: dict[str, Any] = {k: _num(t.get(k), t.name(k)) for k in ("fx", "fy", "cx", "cy")}
    for key in ("fx", "fy"):
        if vals[key] == 0.0:
            raise _Invalid(f"{t.name(key)} must not be 0")
    d = Camera()
    for key in ("near", "far"):
        vals[key] = _num(t.get(key), t.name(key)) if t.has(key) else getattr(d, key)
    if not vals["near"] >= 0.0:
        raise _Invalid(f"{t.name('near')} must be at least 0, got {vals['near']:g}")
    if not vals["far"] > vals["near"]:
        raise _Invalid(f"{t.name('far')} ({vals['far']:g}) must be greater than near "
                       f"({vals['near']:g})")
    if t.has("projection"):
        vals["projection"] = _enum(t.get("projection"), t.name("projection"), PROJECTIONS)
    return Camera(fov=None, **vals)


def _read_light(data: Any, course: bool = False) -> Light:
    t = _Table(data, "[light]", _LIGHT_KEYS)
    if course:
        _not_in_course(t, ("ambient",), "the labs' light has no ambient term")
    direction = None
    if t.has("direction"):
        direction = _vec(t.get("direction"), t.name("direction"))
        _nonzero_direction(direction, t.name("direction"))
    ambient = Light().ambient
    if t.has("ambient"):
        ambient = _num(t.get("ambient"), t.name("ambient"))
        if not 0.0 <= ambient <= 1.0:
            raise _Invalid(f"{t.name('ambient')} must be 0..1, got {ambient:g}")
    return Light(direction=direction, ambient=ambient)  # type: ignore[arg-type]


def _is_light_source(t: _Table) -> bool:
    """Whether a ``[light]`` table uses more than today's direction and ambient."""
    return any(t.has(k) for k in _LIGHT_SOURCE_KEYS if k not in _LIGHT_KEYS)


def _read_light_source(data: Any, where: str) -> tuple[LightSource, float]:
    """One ``[[light]]`` table (or a ``[light]`` that uses its keys) and its ambient."""
    t = _Table(data, where, _LIGHT_SOURCE_KEYS)
    d = LightSource()
    vals: dict[str, Any] = {}
    kind = _enum(t.get("type"), t.name("type"), LIGHT_TYPES) if t.has("type") else d.type
    vals["type"] = kind
    if t.has("direction"):
        if kind != "directional":
            raise _Invalid(f"{t.name('direction')}: a point light has a position, not a direction")
        vals["direction"] = _vec(t.get("direction"), t.name("direction"))
        _nonzero_direction(vals["direction"], t.name("direction"))
    for key in ("position", "attenuation"):
        if t.has(key):
            if kind != "point":
                raise _Invalid(f"{t.name(key)}: only a point light has a {key}")
            vals[key] = _vec(t.get(key), t.name(key))
    if kind == "point" and not t.has("position"):
        raise _Invalid(f"{t.where} a point light needs a position")
    if "attenuation" in vals:
        att = vals["attenuation"]
        if min(att) < 0.0 or att[0] + att[1] + att[2] <= 0.0:
            raise _Invalid(f"{t.name('attenuation')} must be >= 0 and not all 0, "
                           f"got {_show(att)}")
    if t.has("color"):
        vals["color"] = _color(t.get("color"), t.name("color"))
    if t.has("intensity"):
        vals["intensity"] = _num(t.get("intensity"), t.name("intensity"))
        if vals["intensity"] < 0.0:
            raise _Invalid(f"{t.name('intensity')} must be >= 0, got {vals['intensity']:g}")
    if t.has("shadows"):
        v = t.get("shadows")
        if not isinstance(v, bool):
            raise _Invalid(f"{t.name('shadows')} must be true or false, got {_show(v)}")
        if v and kind != "directional":
            raise _Invalid(f"{t.name('shadows')}: only directional lights cast shadows here")
        vals["shadows"] = v
    ambient = 0.0
    if t.has("ambient"):
        ambient = _num(t.get("ambient"), t.name("ambient"))
        if not 0.0 <= ambient <= 1.0:
            raise _Invalid(f"{t.name('ambient')} must be 0..1, got {ambient:g}")
    return LightSource(**vals), ambient


def _read_lights(data: Any, course: bool = False) -> tuple[Light, tuple[LightSource, ...]]:
    """``[light]`` (one table: today's direction and ambient, or one light of the
    ``[[light]]`` keys) or ``[[light]]`` tables (at most MAX_LIGHTS; the ambient terms
    of the tables add up, to at most 1)."""
    if isinstance(data, dict):
        t = _Table(data, "[light]", _LIGHT_SOURCE_KEYS)
        if not _is_light_source(t):
            return _read_light(data, course), ()
        if course and t.has("shadows") and t.get("shadows") is True:
            raise _Invalid(f"[light] shadows = true has no meaning under {_COURSE} (the labs "
                           "draw no shadows)")
        if course:
            extra = [k for k in _LIGHT_SOURCE_KEYS if k not in _LIGHT_KEYS and t.has(k)]
            raise _Invalid(f"[light] {extra[0]} has no meaning under {_COURSE}: the labs have "
                           "one light, [light] direction (docs/course.md)")
        source, ambient = _read_light_source(data, "[light]")
        return Light(direction=source.direction, ambient=ambient), (source,)
    if not isinstance(data, list) or not all(isinstance(x, dict) for x in data):
        raise _Invalid(f"light must be a [light] table or [[light]] tables, got {_show(data)}")
    if course:
        if any(x.get("shadows") is True for x in data):
            raise _Invalid(f"[[light]] shadows = true has no meaning under {_COURSE} (the "
                           "labs draw no shadows)")
        raise _Invalid(f"[[light]] tables have no meaning under {_COURSE}: the labs have one "
                       "light, [light] direction (docs/course.md)")
    if not 1 <= len(data) <= MAX_LIGHTS:
        raise _Invalid(f"[[light]]: 1 to {MAX_LIGHTS} lights, got {len(data)}")
    read = [_read_light_source(x, f"[[light]] #{i}") for i, x in enumerate(data, start=1)]
    ambient = sum(a for _, a in read)
    if ambient > 1.0:
        raise _Invalid(f"[[light]] ambient terms add up to {ambient:g}, more than 1")
    sources = tuple(src for src, _ in read)
    shadowing = sum(src.shadows for src in sources)
    if shadowing > MAX_SHADOWS:
        raise _Invalid(f"[[light]]: at most {MAX_SHADOWS} lights cast shadows, got {shadowing}")
    first = sources[0].direction if sources[0].type == "directional" else None
    return Light(direction=first, ambient=ambient), sources


def _read_material(t: _Table, base: Path) -> dict[str, Any]:
    """An object's material keys: specular (ks 0..1, or [r, g, b] 0..255), shininess (Ns
    >= 0), specular_map (a file, or "none")."""
    vals: dict[str, Any] = {}
    if t.has("specular"):
        v = t.get("specular")
        if _is_number(v):
            ks = _num(v, t.name("specular"))
            if not 0.0 <= ks <= 1.0:
                raise _Invalid(f"{t.name('specular')} must be 0..1, got {ks:g}")
            vals["specular"] = (ks, ks, ks)
        else:
            c = _color(v, t.name("specular"))
            vals["specular"] = (c[0] / 255.0, c[1] / 255.0, c[2] / 255.0)
    if t.has("shininess"):
        ns = _num(t.get("shininess"), t.name("shininess"))
        if not 0.0 <= ns <= 10000.0:
            raise _Invalid(f"{t.name('shininess')} must be 0..10000, got {ns:g}")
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
        if not 16 <= size <= MAX_SHADOW_MAP:
            raise _Invalid(f"{t.name('shadow_map_size')} must be 16..{MAX_SHADOW_MAP}, got {size}")
        vals["shadow_map_size"] = size
    if vals.get("conventions") == "course":
        _not_in_course(t, ("interpolation", "filter", "wrap"),
                       "the labs interpolate in screen space and read the nearest texel "
                       "tex[int(h v), int(w u)], clamped to the image")
    elif vals.get("mode", "fill") != "fill":
        raise _Invalid(f"{t.name('mode')} = {_show(vals['mode'])} is a mode of {_COURSE_ONLY}")
    return RenderSettings(**vals)


def _read_object(data: Any, index: int, base: Path, course: bool = False) -> SceneObject:
    t = _Table(data, f"[[object]] #{index}", _OBJECT_KEYS)
    if course:
        _not_in_course(t, ("quaternion",), "the labs rotate by rotate = [a, b, c] degrees, "
                       "R = Rx(a) Ry(b) Rz(c)")
        if t.get("normal_map") not in (_MISSING, "none"):
            _not_in_course(t, ("normal_map",), "the labs' normals come from vn or are averaged")
    if not t.has("mesh"):
        raise _Invalid(f"{t.where} is missing the required key 'mesh'")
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
    if t.has("translate"):
        vals["translate"] = _vec(t.get("translate"), t.name("translate"))
    if t.has("rotate") and t.has("quaternion"):
        raise _Invalid(f"{t.where} give either rotate or quaternion, not both")
    if t.has("rotate"):
        vals["rotate"] = _vec(t.get("rotate"), t.name("rotate"))
    if t.has("quaternion"):
        q = _vec(t.get("quaternion"), t.name("quaternion"), 4)
        n = _norm(q)
        if n == 0.0 or not math.isfinite(n):
            raise _Invalid(f"{t.name('quaternion')} must have a non-zero norm, got {_show(q)}")
        vals["quaternion"] = tuple(x / n for x in q)
    if t.has("scale"):
        s = t.get("scale")
        if _is_number(s):
            f = _num(s, t.name("scale"))
            scale: tuple[float, ...] = (f, f, f)
        elif isinstance(s, list):
            scale = _vec(s, t.name("scale"))
        else:
            raise _Invalid(
                f"{t.name('scale')} must be a number or a list of 3 numbers, got {_show(s)}"
            )
        if any(x == 0.0 for x in scale):
            raise _Invalid(f"{t.name('scale')} must be non-zero, got {_show(s)}")
        vals["scale"] = scale
    vals.update(_read_material(t, base))
    return SceneObject(**vals)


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
                raise _Invalid(f"unknown table or key '{key}' (known: {', '.join(_TOP)}){also}")
        image = _read_image(data.get("image", {}))
        render = _read_render(data.get("render", {}))
        course = render.conventions == "course"
        camera = _read_camera(data.get("camera", {}), course)
        light, lights = _read_lights(data.get("light", {}), course)
        objs = data.get("object", [])
        if isinstance(objs, dict):
            raise _Invalid("objects are written [[object]] (an array of tables), not [object]")
        if not isinstance(objs, list) or not all(isinstance(o, dict) for o in objs):
            raise _Invalid(f"object must be [[object]] tables, got {_show(objs)}")
        if not objs:
            raise _Invalid("the scene needs at least one [[object]] (with a mesh)")
        objects = tuple(_read_object(o, i, base, course) for i, o in enumerate(objs, start=1))
    except _Invalid as e:
        raise RasterlabError(str(e), file=path) from None
    return Scene(image, camera, light, render, objects, source=path, lights=lights)


# --------------------------------------------------------------------------------------------
# Bare OBJ
# --------------------------------------------------------------------------------------------


def _frame(center: Vec3, radius: float, width: int, height: int) -> Camera:
    half_v = math.radians(DEFAULT_FOV) / 2.0
    half_h = math.atan(math.tan(half_v) * width / height)
    half = min(half_v, half_h)
    d = radius / math.sin(half) * FRAME_MARGIN
    near = max(d - DEPTH_MARGIN * radius, NEAR_MIN_FRACTION * d)
    far = d + DEPTH_MARGIN * radius
    cx, cy, cz = center
    return Camera(
        eye=(cx, cy, cz + d),
        target=(cx, cy, cz),
        up=(0.0, 1.0, 0.0),
        fov=DEFAULT_FOV,
        near=near,
        far=far,
    )


def default_camera(positions: Any, width: int = 800, height: int = 600) -> Camera:
    """The camera of a bare-OBJ scene: it frames the bounding sphere of ``positions`` from +z.

    positions: (P, 3) array-like of float, P >= 1; width, height: the image size in pixels.

    - center c = the bounding-box center (midpoint of the per-axis min and max),
      radius r = the largest distance of a position from c (1.0 if every position is c);
    - fov = 45 degrees vertical; the half-angle used for the fit is the smaller of the
      vertical one (22.5 degrees) and the horizontal one, atan(tan(22.5 deg) * width / height);
    - target = c, eye = c + (0, 0, d) with d = 1.1 * r / sin(half-angle), up = (0, 1, 0);
    - near = max(d - 1.2 r, 0.01 d), far = d + 1.2 r (the sphere lies between them).
    """
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    if len(pos) == 0:
        raise ValueError("default_camera needs at least one position")
    c = (pos.min(axis=0) + pos.max(axis=0)) / 2.0
    r = float(np.sqrt(((pos - c) ** 2).sum(axis=1)).max())
    if not (r > 0.0 and math.isfinite(r)):
        r = 1.0
    center = (float(c[0]), float(c[1]), float(c[2]))
    return _frame(center, r, width, height)


def _load_bare_obj(path: Path) -> Scene:
    from rasterlab.cache import load_mesh  # late: only bare OBJ input needs the reader

    mesh = load_mesh(path)  # prepare_scene gets it from the cache
    if len(mesh.positions) == 0:
        raise RasterlabError("the OBJ file has no vertices (v lines)", file=path)
    image = Image()
    camera = default_camera(mesh.positions, image.width, image.height)
    obj = SceneObject(mesh=path, shading="phong", normals="auto", texture=None)
    return Scene(image, camera, Light(), RenderSettings(), (obj,), source=path)


# --------------------------------------------------------------------------------------------
# Public entry points
# --------------------------------------------------------------------------------------------


def load_scene(path: str | os.PathLike[str] | None = None) -> Scene:
    """Read a scene.

    - ``None``: the built-in demo scene (``rasterlab.paths.demo_scene_path()``).
    - a ``.toml`` file: the scene format in this module's docstring, fully validated.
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


def apply_overrides(
    scene: Scene,
    *,
    shading: str | None = None,
    texture: str | os.PathLike[str] | None = None,
    normal_map: str | os.PathLike[str] | None = None,
    size: tuple[int, int] | None = None,
    interpolation: str | None = None,
    filter: str | None = None,
    light: tuple[float, float, float] | None = None,
    wrap: str | None = None,
    cull: str | None = None,
    specular: tuple[float, float | None] | None = None,
    shadows: bool = False,
) -> Scene:
    """The command-line flags, applied to every object (docs/contract.md §2). None = not given.

    texture / normal_map: a path (relative to the current directory, must be a file) or
    "none" (texture "none": no texture, not even the MTL's). size: (width, height), checked
    like [image]. light: a light direction (non-zero), keeping the scene's ambient; with
    ``[[light]]`` tables it replaces the first light by a directional one of that direction
    (its color and intensity kept). specular: (ks, ns or None) for every object.
    shadows: every directional light casts shadows (the default headlight becomes one
    shadowing light; its shadows are hidden behind what casts them).
    For a scene loaded from a bare OBJ, a new size re-frames the default camera for the
    new aspect ratio, so the model still fits.
    """
    try:
        if scene.render.conventions == "course":
            for flag, value in (("--interpolation", interpolation), ("--filter", filter),
                                ("--wrap", wrap)):
                if value is not None:
                    raise _Invalid(f"{flag} has no meaning under {_COURSE} (the labs "
                                   "interpolate in screen space and read the nearest texel)")
            if normal_map not in (None, "none"):
                raise _Invalid(f"--normal-map has no meaning under {_COURSE}")
            if shadows:
                raise _Invalid(f"--shadows has no meaning under {_COURSE} (the labs draw no "
                               "shadows)")
        obj_vals: dict[str, Any] = {}
        if shading is not None:
            obj_vals["shading"] = _enum(shading, "--shading", SHADINGS)
        if texture is not None:
            if texture == "none":
                obj_vals["texture"], obj_vals["use_mtl_texture"] = None, False
            else:
                obj_vals["texture"] = _file(texture, "--texture", Path.cwd())
                obj_vals["use_mtl_texture"] = True
        if normal_map is not None:
            obj_vals["normal_map"] = (
                None if normal_map == "none" else _file(normal_map, "--normal-map", Path.cwd())
            )
        render_vals: dict[str, Any] = {}
        for value, flag, key, choices in (
            (interpolation, "--interpolation", "interpolation", INTERPOLATIONS),
            (filter, "--filter", "filter", FILTERS),
            (wrap, "--wrap", "wrap", WRAPS),
            (cull, "--cull", "cull", CULLS),
        ):
            if value is not None:
                render_vals[key] = _enum(value, flag, choices)

        image, camera, new_light = scene.image, scene.camera, scene.light
        if size is not None:
            if not isinstance(size, (tuple, list)) or len(size) != 2:
                raise _Invalid(f"--size must be (width, height), got {_show(size)}")
            w, h = _int(size[0], "--size width"), _int(size[1], "--size height")
            _check_size(w, h, "--size")
            image = dataclasses.replace(image, width=w, height=h)
            from_obj = scene.source is not None and scene.source.suffix.lower() == ".obj"
            resized = (w, h) != (scene.image.width, scene.image.height)
            if from_obj and resized and camera.fov is not None:
                # Our own default camera: recover its sphere (target = c, far = d + 1.2 r).
                d = _norm(_sub(camera.eye, camera.target))
                r = (camera.far - d) / DEPTH_MARGIN
                if r > 0.0:
                    camera = _frame(camera.target, r, w, h)
        if light is not None:
            direction = _vec(light, "--light")
            _nonzero_direction(direction, "--light")
            new_light = dataclasses.replace(new_light, direction=direction)
        lights = _override_lights(scene, light)
        if shadows:
            lights = _with_shadows(
                lights or scene_lights(dataclasses.replace(scene, light=new_light)))
        obj_vals.update(_override_material(specular))
    except _Invalid as e:
        raise RasterlabError(str(e)) from None

    objects = tuple(dataclasses.replace(o, **obj_vals) for o in scene.objects)
    render = dataclasses.replace(scene.render, **render_vals)
    return dataclasses.replace(
        scene, image=image, camera=camera, light=new_light, render=render, objects=objects,
        lights=lights,
    )


def _override_lights(scene: Scene, light: tuple[float, float, float] | None
                     ) -> tuple[LightSource, ...]:
    """The scene's ``lights`` after ``--light``."""
    lights = scene.lights
    if light is not None and lights:
        lights = (dataclasses.replace(lights[0], type="directional", direction=tuple(light),
                                      position=LightSource().position,
                                      attenuation=LightSource().attenuation),) + lights[1:]
    return lights


def _with_shadows(lights: tuple[LightSource, ...]) -> tuple[LightSource, ...]:
    """``--shadows``: every directional light of ``lights`` casts shadows."""
    directional = sum(src.type == "directional" for src in lights)
    if directional == 0:
        raise _Invalid("--shadows: the scene has no directional light (only directional "
                       "lights cast shadows)")
    if directional > MAX_SHADOWS:
        raise _Invalid(f"--shadows: {directional} directional lights, but at most "
                       f"{MAX_SHADOWS} can cast shadows")
    return tuple(dataclasses.replace(src, shadows=True) if src.type == "directional" else src
                 for src in lights)


def _override_material(specular: tuple[float, float | None] | None) -> dict[str, Any]:
    """``--specular KS[,NS]`` as object values."""
    if specular is None:
        return {}
    ks = _num(specular[0], "--specular")
    if not 0.0 <= ks <= 1.0:
        raise _Invalid(f"--specular: ks must be 0..1, got {ks:g}")
    vals: dict[str, Any] = {"specular": (ks, ks, ks)}
    if specular[1] is not None:
        ns = _num(specular[1], "--specular")
        if not 0.0 <= ns <= 10000.0:
            raise _Invalid(f"--specular: the shininess must be 0..10000, got {ns:g}")
        vals["shininess"] = ns
    return vals

