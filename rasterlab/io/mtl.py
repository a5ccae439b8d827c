"""MTL materials: :class:`Material` and the reader of an MTL file, one statement table.

Read: ``newmtl NAME`` (the rest of the line) starts a material; in it ``Kd``, ``Ks``,
``Ka`` (1 or 3 numbers; ``spectral`` / ``xyz`` forms are warned about and ignored),
``Ns`` (one number, clamped to 0..10000 with a warning), ``map_Kd`` and ``map_Ks`` (a
file name after optional ``-s 1 1 1``-style options, resolved relative to the MTL's
folder and stored absolute). Every other statement is ignored silently. Errors
(malformed numbers, a statement without its argument, undecodable bytes) are
RasterlabErrors naming the MTL file and line; a statement before any ``newmtl``, a
material defined twice (the first wins) and a map whose file does not exist are
warnings (a missing ``map_Kd`` keeps its path: the renderer draws the object untextured;
a missing ``map_Ks`` is dropped).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from rasterlab.errors import RasterlabError
from rasterlab.io.textfile import _FLOAT_RE, _absolute, _existing, _number_error, _split_lines
from rasterlab.limits import MAX_COORDINATE, MAX_SHININESS


@dataclass(frozen=True)
class Material:
    """One ``newmtl`` block: diffuse color ``Kd`` (0..1 floats, default white), ``map_Kd``
    (absolute path or None), specular ``Ks``, ``Ns``, ``map_Ks`` and ambient ``Ka``, None
    where the block has none."""

    name: str
    kd: tuple[float, float, float] = (1.0, 1.0, 1.0)
    map_kd: Path | None = None
    ks: tuple[float, float, float] | None = None
    ns: float | None = None
    map_ks: Path | None = None
    ka: tuple[float, float, float] | None = None


# map_* options and how many arguments each takes (min, max); numbers unless noted.
_MAP_OPTIONS = {
    "-blendu": (1, 1),
    "-blendv": (1, 1),
    "-boost": (1, 1),
    "-cc": (1, 1),
    "-clamp": (1, 1),
    "-imfchan": (1, 1),
    "-mm": (1, 2),
    "-o": (1, 3),
    "-s": (1, 3),
    "-t": (1, 3),
    "-texres": (1, 1),
    "-bm": (1, 1),
    "-type": (1, 1),
}


def _strip_map_options(rest: str) -> str | None:
    """The part of a ``map_Kd`` argument after its leading options (original spacing kept),
    or None when an option is not understood."""
    spans = [(m.start(), m.group()) for m in re.finditer(r"\S+", rest)]
    i = 0
    while i < len(spans) and spans[i][1].startswith("-") and not _FLOAT_RE.fullmatch(spans[i][1]):
        opt = spans[i][1].lower()
        if opt not in _MAP_OPTIONS:
            return None
        lo, hi = _MAP_OPTIONS[opt]
        i += 1
        taken = 0
        while taken < hi and i < len(spans) - 1:  # never eat the last token (the file)
            arg = spans[i][1]
            if taken >= lo and not _FLOAT_RE.fullmatch(arg):
                break
            i += 1
            taken += 1
        if taken < lo:
            return None
    if i >= len(spans):
        return None
    return rest[spans[i][0] :].strip()


def _resolve_map(rest: str, folder: Path) -> tuple[Path, bool]:
    """(absolute path, exists) for a ``map_Kd`` argument: the whole rest of the line if such
    a file exists, else the name after the options, else the last token."""
    rest = rest.strip()
    stripped = _strip_map_options(rest)
    last = rest.split()[-1]
    for cand in (rest, stripped, last):
        if cand:
            hit = _existing(folder, cand)
            if hit is not None:
                return _absolute(hit), True
    name = stripped if stripped else last
    return _absolute(folder / name.replace("\\", "/")), False


@dataclass
class _Block:
    """The MTL being read: its file, the warnings, and the material being filled."""

    source: Path
    warn: list[str]
    name: str | None = None
    values: dict[str, object] | None = None


def _color(label: str, rest: str, lineno: int, block: _Block
           ) -> tuple[float, float, float] | None:
    """The 1 or 3 numbers of a Kd / Ks / Ka line; None (warned) for spectral / xyz."""
    toks = rest.split()
    if toks and toks[0].lower() in ("spectral", "xyz"):
        block.warn.append(f"{block.source}:{lineno}: '{label} {toks[0]}' not supported, ignored")
        return None
    if len(toks) not in (1, 3):
        raise RasterlabError(f"'{label}' needs 1 or 3 numbers, got {len(toks)}", block.source,
                             lineno)
    for tok in toks:
        if not _FLOAT_RE.fullmatch(tok) or not abs(float(tok)) <= MAX_COORDINATE:
            raise RasterlabError(_number_error(tok, f"'{label}' color"), block.source, lineno)
    v = [float(t) for t in toks]
    return (v[0], v[0], v[0]) if len(v) == 1 else (v[0], v[1], v[2])


def _shininess(label: str, rest: str, lineno: int, block: _Block) -> float:
    """``Ns``: one number, clamped to 0..MAX_SHININESS (warned)."""
    toks = rest.split()
    if len(toks) != 1 or not _FLOAT_RE.fullmatch(toks[0]):
        raise RasterlabError(f"'{label}' needs one number, got {rest!r}", block.source, lineno)
    ns = float(toks[0])
    if not 0.0 <= ns <= MAX_SHININESS:
        block.warn.append(f"{block.source}:{lineno}: '{label} {toks[0]}' outside "
                          f"0..{MAX_SHININESS:g}, clamped")
    return min(max(ns, 0.0), MAX_SHININESS)


def _map(what: str, keep_missing: bool) -> Callable[[str, str, int, _Block], Path | None]:
    """A ``map_*`` statement's reader: the image's absolute path; a missing image is
    warned about (as ``what``) and kept when ``keep_missing``, else dropped."""

    def read(label: str, rest: str, lineno: int, block: _Block) -> Path | None:
        if not rest:
            raise RasterlabError(f"'{label}' without a file name", block.source, lineno)
        path, exists = _resolve_map(rest, block.source.parent)
        if not exists:
            block.warn.append(f"{block.source}:{lineno}: {what} {str(path)!r} ({label} of "
                              f"material {block.name!r}) not found")
        return path if exists or keep_missing else None

    return read


#: The statements read, by lower-case keyword: (the spelling in messages, the Material
#: field, the reader of the rest of the line).
_STATEMENTS: dict[str, tuple[str, str, Callable[[str, str, int, _Block], object]]] = {
    "kd": ("Kd", "kd", _color),
    "ks": ("Ks", "ks", _color),
    "ka": ("Ka", "ka", _color),
    "ns": ("Ns", "ns", _shininess),
    "map_kd": ("map_Kd", "map_kd", _map("texture", keep_missing=True)),
    "map_ks": ("map_Ks", "map_ks", _map("specular map", keep_missing=False)),
}


def parse_mtl(text: str, source: Path, warn: list[str]) -> dict[str, Material]:
    """The materials of one MTL file's ``text`` by name (``source`` names it in messages
    and is where map files are looked up); warnings are appended to ``warn``."""
    found: dict[str, Material] = {}
    block = _Block(source, warn)

    def finish() -> None:
        if block.name is None:
            return
        if block.name in found:
            warn.append(f"{source}: material {block.name!r} defined twice; the first one is "
                        "used")
            return
        found[block.name] = Material(name=block.name, **block.values)  # type: ignore[arg-type]

    for lineno, line in enumerate(_split_lines(text), 1):
        if "#" in line:
            line = line[: line.index("#")]
        parts = line.split(None, 1)
        if not parts:
            continue
        kw = parts[0].lower()
        rest = parts[1].strip() if len(parts) > 1 else ""
        if kw == "newmtl":
            finish()
            if not rest:
                raise RasterlabError("'newmtl' without a material name", source, lineno)
            block.name, block.values = rest, {}
            continue
        statement = _STATEMENTS.get(kw)
        if statement is None:
            continue  # another statement: ignored
        label, fieldname, read = statement
        if block.name is None:
            warn.append(f"{source}:{lineno}: '{label}' before any 'newmtl' ignored")
            continue
        value = read(label, rest, lineno, block)
        if value is not None:
            block.values[fieldname] = value
    finish()
    return found
