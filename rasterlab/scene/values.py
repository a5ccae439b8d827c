"""The checks of a scene's values, shared by the TOML reader and the command-line
overrides. ``name`` is how a value is called in messages: "[camera] fov", "--light"; a
check raises :class:`Invalid`, which its caller turns into a RasterlabError naming the
file and line (or the flag)."""

from __future__ import annotations

import difflib
import math
import os
import re
from pathlib import Path
from typing import Any

from rasterlab.limits import MAX_PIXELS, MAX_SIDE
from rasterlab.scene.model import Color

_MISSING = object()


class Invalid(Exception):
    """A bad value; turned into a RasterlabError with the right file (and line) by the
    caller. ``at`` is where in the file: (table, index, key) as
    :func:`rasterlab.scene.reader.key_line` takes it, None where unknown (a flag)."""

    def __init__(self, message: str, at: tuple[str | None, int | None, str | None] | None = None
                 ) -> None:
        super().__init__(message)
        self.at = at


class _Name(str):
    """A value's name in messages ("[camera] fov") that also knows where it is written:
    ``at`` = (table, index, key) for :func:`~rasterlab.scene.reader.key_line`."""

    at: tuple[str | None, int | None, str | None] | None = None


def _at(name: str) -> tuple[str | None, int | None, str | None] | None:
    return getattr(name, "at", None)


def show(v: Any) -> str:
    """A value as the user wrote it (TOML-ish), for messages."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(show(x) for x in v) + "]"
    return str(v)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _int(v: Any, name: str) -> int:
    if not isinstance(v, int) or isinstance(v, bool):
        raise Invalid(f"{name} must be an integer, got {show(v)}", _at(name))
    return int(v)


def _num(v: Any, name: str) -> float:
    if not _is_number(v):
        raise Invalid(f"{name} must be a number, got {show(v)}", _at(name))
    f = float(v)
    if not math.isfinite(f):
        raise Invalid(f"{name} must be a finite number, got {show(v)}", _at(name))
    return f


def _vec(v: Any, name: str, n: int = 3) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or len(v) != n or not all(_is_number(x) for x in v):
        raise Invalid(f"{name} must be a list of {n} numbers, got {show(v)}", _at(name))
    out = tuple(float(x) for x in v)
    if not all(math.isfinite(x) for x in out):
        raise Invalid(f"{name} must hold finite numbers, got {show(v)}", _at(name))
    return out


def _color(v: Any, name: str) -> Color:
    ok = isinstance(v, (list, tuple)) and len(v) == 3
    ok = ok and all(isinstance(x, int) and not isinstance(x, bool) for x in v)
    if not ok:
        raise Invalid(f"{name} must be a list of 3 integers 0..255, got {show(v)}", _at(name))
    if not all(0 <= x <= 255 for x in v):
        raise Invalid(f"{name} components must be 0..255, got {show(v)}", _at(name))
    return (int(v[0]), int(v[1]), int(v[2]))


def _enum(v: Any, name: str, choices: tuple[str, ...]) -> str:
    if not isinstance(v, str) or v not in choices:
        raise Invalid(f"{name} must be one of {', '.join(map(repr, choices))}, got {show(v)}",
                       _at(name))
    return v


def _file(v: Any, name: str, base: Path) -> Path:
    """A path to an existing file, relative to ``base``, made absolute."""
    if isinstance(v, os.PathLike):
        v = os.fspath(v)
    if not isinstance(v, str) or not v:
        raise Invalid(f"{name} must be a file path (a string), got {show(v)}", _at(name))
    p = Path(v).expanduser()
    p = (p if p.is_absolute() else base / p).resolve()
    if p.is_dir():
        raise Invalid(f"{name}: is a directory, not a file: {p}", _at(name))
    if not p.is_file():
        raise Invalid(f"{name}: no such file: {p}", _at(name))
    return p


def check_size(width: int, height: int, name: str) -> None:
    if width < 1 or height < 1:
        raise Invalid(f"{name}: image size {width}x{height} must be at least 1x1")
    if width > MAX_SIDE or height > MAX_SIDE or width * height > MAX_PIXELS:
        raise Invalid(
            f"{name}: image size {width}x{height} is too large "
            f"(max {MAX_SIDE} per side and {MAX_PIXELS} pixels in all)"
        )


def _nonzero_direction(v: tuple[float, ...], name: str) -> None:
    if math.sqrt(sum(x * x for x in v)) == 0.0:
        raise Invalid(f"{name} must not be the zero vector", _at(name))


def _sub(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(x - y for x, y in zip(a, b, strict=True))


def _norm(a: tuple[float, ...]) -> float:
    return math.sqrt(sum(x * x for x in a))


def _cross(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class _Table:
    """A TOML table being read: take keys one by one, then complain about the rest."""

    def __init__(self, data: Any, where: str, known: tuple[str, ...]) -> None:
        # where: "[camera]" or "[[object]] #2", as messages name the table
        m = re.fullmatch(r"\[\[?(\w+)\]\]?(?: #(\d+))?", where)
        self.table = m.group(1) if m else None
        self.index = int(m.group(2)) if m and m.group(2) else None
        if not isinstance(data, dict):
            raise Invalid(f"{where} must be a table, got {show(data)}", self.at())
        self.data = data
        self.where = where
        self.known = known
        for key in data:
            if key not in known:
                hint = difflib.get_close_matches(key, known, n=1)
                also = f"; did you mean '{hint[0]}'?" if hint else ""
                raise Invalid(f"{where} unknown key '{key}' (known: {', '.join(known)}){also}",
                               self.at(key))

    def at(self, key: str | None = None) -> tuple[str | None, int | None, str | None]:
        """Where ``key`` of this table is written (None: the table's header)."""
        return (self.table, self.index, key if key is None or key in self.data else None)

    def name(self, key: str) -> str:
        name = _Name(f"{self.where} {key}")
        name.at = self.at(key)
        return name

    def get(self, key: str) -> Any:
        return self.data.get(key, _MISSING)

    def has(self, key: str) -> bool:
        return key in self.data


def check_camera_fields(cam, where: str) -> None:
    """The checks of a :class:`~rasterlab.scene.model.Camera` that involve several of its
    fields: eye != target, an up not parallel to the view (Invalid, naming ``where``)."""
    forward = _sub(cam.target, cam.eye)
    if _norm(forward) == 0.0:
        raise Invalid(f"{where} eye and target must differ, both are {show(cam.eye)}")
    up_len = _norm(cam.up)
    if up_len == 0.0:
        raise Invalid(f"{where} up must not be the zero vector")
    if _norm(_cross(forward, cam.up)) <= 1e-9 * _norm(forward) * up_len:
        raise Invalid(
            f"{where} up {show(cam.up)} is parallel to the viewing direction "
            f"target - eye {show(forward)}"
        )
    if not cam.far > cam.near:
        raise Invalid(f"{where} far ({cam.far:g}) must be greater than near ({cam.near:g})")
