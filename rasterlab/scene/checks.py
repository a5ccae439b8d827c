"""The Python API's checks of a scene's parts (docs/contract.md §11): a ``SceneObject``, a
``Light`` or a ``Scene`` built in code is held to what the scene file's reader accepts,
and a bad value is a RasterlabError naming it (``SceneObject color: ...``), never a
TypeError or an IndexError from deep in a backend.

Values may be given as numpy arrays or numbers where the file has lists: they are stored
as the tuples of floats (or ints) the reader makes, so ``translate=np.array([0, 0, 1])``
and a scalar ``specular=0.4`` work. These are the checks of single values; the reader's
file-and-line errors come first for a scene file (it checks before it builds).
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from pathlib import Path
from typing import Any

import numpy as np

from rasterlab.errors import RasterlabError
from rasterlab.mesh import Mesh


def _numbers(value: Any, name: str, n: int) -> tuple[float, ...]:
    """``value`` as n finite floats (a list, tuple or array of n real numbers)."""
    if isinstance(value, (str, bytes)):
        raise RasterlabError(f"{name} must be {n} numbers, got {value!r}")
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        raise RasterlabError(f"{name} must be {n} numbers, got {value!r}") from None
    if a.shape != (n,) or a.dtype.kind not in "iuf":
        raise RasterlabError(f"{name} must be {n} numbers, got {value!r}")
    out = tuple(float(x) + 0.0 for x in a)
    if not all(math.isfinite(x) for x in out):
        raise RasterlabError(f"{name} must hold finite numbers, got {value!r}")
    return out


def _number(value: Any, name: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    """``value`` as one finite float in lo..hi."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise RasterlabError(f"{name} must be a number, got {value!r}")
    f = float(value)
    if not math.isfinite(f) or not lo <= f <= hi:
        bounds = f"{lo:g}..{hi:g}" if math.isfinite(hi) else f">= {lo:g}"
        raise RasterlabError(f"{name} must be a finite number {bounds}, got {value!r}")
    return f


def _rgb(value: Any, name: str) -> tuple[int, int, int]:
    """``value`` as 3 integers 0..255."""
    ok = not isinstance(value, (str, bytes))
    try:
        a = np.asarray(value) if ok else None
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (3,) or a.dtype.kind not in "iu":
        raise RasterlabError(f"{name} must be 3 integers 0..255, got {value!r}")
    if not all(0 <= int(x) <= 255 for x in a):
        raise RasterlabError(f"{name} components must be 0..255, got {value!r}")
    return (int(a[0]), int(a[1]), int(a[2]))


def _choice(value: Any, name: str, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise RasterlabError(f"{name} must be one of {', '.join(map(repr, choices))}, "
                             f"got {value!r}")
    return value


def _file_or_none(value: Any, name: str) -> Path | None:
    if value is None:
        return None
    if isinstance(value, (str, Path)) and str(value):
        return Path(value)
    raise RasterlabError(f"{name} must be a file path or None, got {value!r}")


def object_values(obj: Any, shadings: tuple[str, ...], normals: tuple[str, ...],
                  max_shininess: float) -> dict[str, Any]:
    """The checked fields of a SceneObject ``obj``, as the tuples the reader makes (only
    those whose stored form differs are returned, for ``object.__setattr__``)."""
    where = "SceneObject"
    if not isinstance(obj.mesh, (Mesh, str, Path)):
        raise RasterlabError(f"{where} mesh must be a Mesh (Mesh.from_arrays, "
                             f"Mesh.from_trimesh) or a file path, got {type(obj.mesh).__name__}")
    out: dict[str, Any] = {}
    if isinstance(obj.mesh, str):
        out["mesh"] = Path(obj.mesh)
    _choice(obj.shading, f"{where} shading", shadings)
    _choice(obj.normals, f"{where} normals", normals)
    for key in ("texture", "normal_map", "specular_map"):
        value = _file_or_none(getattr(obj, key), f"{where} {key}")
        if value is not getattr(obj, key):
            out[key] = value
    out["color"] = _rgb(obj.color, f"{where} color")
    out["translate"] = _numbers(obj.translate, f"{where} translate", 3)
    out["rotate"] = _numbers(obj.rotate, f"{where} rotate", 3)
    if obj.quaternion is not None:
        q = _numbers(obj.quaternion, f"{where} quaternion", 4)
        if math.sqrt(sum(x * x for x in q)) == 0.0:
            raise RasterlabError(f"{where} quaternion must have a non-zero norm, got {q}")
        out["quaternion"] = q
    scale = obj.scale
    if isinstance(scale, Real) and not isinstance(scale, bool):
        scale = (scale, scale, scale)
    out["scale"] = _numbers(scale, f"{where} scale", 3)
    if any(x == 0.0 for x in out["scale"]):
        raise RasterlabError(f"{where} scale must be non-zero, got {obj.scale!r}")
    if obj.specular is not None:
        ks = obj.specular
        if isinstance(ks, Real) and not isinstance(ks, bool):
            ks = (ks, ks, ks)
        ks = _numbers(ks, f"{where} specular", 3)
        if not all(0.0 <= x <= 1.0 for x in ks):
            raise RasterlabError(f"{where} specular (ks) must be 0..1, got {obj.specular!r}")
        out["specular"] = ks
    if obj.shininess is not None:
        out["shininess"] = _number(obj.shininess, f"{where} shininess", 0.0, max_shininess)
    return out


def light_values(light: Any, types: tuple[str, ...]) -> dict[str, Any]:
    """The checked fields of a Light, as the reader stores them (see :func:`object_values`)."""
    where = "Light"
    _choice(light.type, f"{where} type", types)
    out: dict[str, Any] = {}
    if light.direction is not None:
        d = _numbers(light.direction, f"{where} direction", 3)
        if math.sqrt(sum(x * x for x in d)) == 0.0:
            raise RasterlabError(f"{where} direction must not be the zero vector")
        out["direction"] = d
    out["position"] = _numbers(light.position, f"{where} position", 3)
    out["color"] = _rgb(light.color, f"{where} color")
    out["intensity"] = _number(light.intensity, f"{where} intensity", 0.0)
    att = _numbers(light.attenuation, f"{where} attenuation", 3)
    if min(att) < 0.0 or sum(att) <= 0.0:
        raise RasterlabError(f"{where} attenuation must be >= 0 and not all 0, got {att}")
    out["attenuation"] = att
    out["ambient"] = _number(light.ambient, f"{where} ambient", 0.0, 1.0)
    if not isinstance(light.shadows, (bool, np.bool_)):
        raise RasterlabError(f"{where} shadows must be True or False, got {light.shadows!r}")
    out["shadows"] = bool(light.shadows)
    return out


def image_values(image: Any, max_side: int, max_pixels: int) -> dict[str, Any]:
    """The checked fields of an Image: width, height integers within the limits, the
    background 3 integers 0..255."""
    out: dict[str, Any] = {}
    for key in ("width", "height"):
        v = getattr(image, key)
        if isinstance(v, bool) or not isinstance(v, Integral):
            raise RasterlabError(f"Image {key} must be an integer, got {v!r}")
        out[key] = int(v)
    w, h = out["width"], out["height"]
    if not (1 <= w <= max_side and 1 <= h <= max_side and w * h <= max_pixels):
        raise RasterlabError(f"Image size {w}x{h}: 1 to {max_side} pixels per side and at "
                             f"most {max_pixels} in all")
    out["background"] = _rgb(image.background, "Image background")
    return out
