"""Wavefront OBJ / MTL reading, as the lectures use it.

``load_obj(path) -> Mesh``: positions, texture coordinates and normals each with their own
index arrays (``f v/vt/vn`` may use different indices per stream), polygons triangulated as
fans, relative (negative) indices resolved, materials from ``mtllib`` / ``usemtl``.
``parse_obj_text(text, source) -> Mesh`` does the same for text already in memory (``source``
names the file in messages, and MTL files are looked up beside it).

Two parsers give the same :class:`Mesh` or the same error for every file: the general one
here (one Python step per line; every message below) and the compiled fast path of
:mod:`rasterlab.io.obj_fast` (numba, over the file's bytes), which reads the common case and
hands everything else, every error included, to the general one. ``parser=`` chooses
(:data:`PARSERS`); the default uses the fast path for files of at least ``FAST_MIN_BYTES``
or when numba is already loaded. Files are read into memory whole (not memory-mapped: a
map of a file that another process truncates meanwhile ends the process with SIGBUS).
:mod:`rasterlab.cache` keeps what was read per process.

What is read
------------
- ``v x y z [w]`` and ``v x y z r g b [a]``: the position; a w component is dropped (not
  divided by: rational OBJ geometry is not supported), vertex colors are dropped.
- ``vt u [v [w]]``: (u, v); a missing v is 0, a third value is dropped.
- ``vn x y z``: kept as written, not normalised.
- ``f`` (and the old ``fo``) in the four forms ``v``, ``v/vt``, ``v//vn``, ``v/vt/vn``, with
  separate position / texture / normal indices. Negative indices count back from the
  elements read so far (``-1`` is the last ``v`` above the face); positive ones may refer to
  elements further down the file. Polygons become fans (v0, vi, vi+1). An empty texture or
  normal field (``1/``, ``1//``, ``1/2/``) is read as absent.
- ``mtllib`` (any number, anywhere in the file; the rest of the line is the file name, or,
  when no file of that name exists, a list of names) and ``usemtl`` (the rest of the
  line); the MTL files are read by :mod:`rasterlab.io.mtl` (which says what it reads).
- ``o``, ``g``, ``s`` are ignored silently. Comments run from ``#`` to the end of the line.
  A line ending in ``\\`` continues on the next one. CRLF, CR, tabs, repeated spaces, a last
  line without a newline, UTF-8 with or without a BOM and UTF-16 / UTF-32 with a BOM (or
  UTF-16 without one, recognised by its zero bytes) are all read.

What happens with bad input
---------------------------
Errors are :class:`~rasterlab.errors.RasterlabError` naming the file and, where there is
one, the 1-based line (the first offending line of the file). No other exception escapes
for any file contents.

- Missing file, a directory, an unreadable file: error (no line).
- Bytes that are not valid UTF-8 / UTF-16, or a NUL character: error at that line.
- A number that is not a plain decimal (``1,5``, ``1_0``, ``0x10``, ``1.#QNAN``): error.
- ``nan`` / ``inf``: error "non-finite"; a magnitude above 1e30: error "coordinate too large".
- ``v`` or ``vn`` with fewer than 3 numbers, ``vt`` with none, or more numbers than the forms
  above allow: error.
- Face index 0, a non-integer index, an index out of range (positive indices are checked
  against the file's final counts, negative ones against the counts read so far), more than
  two ``/`` in a face vertex: error at the face's line.
- A face where some vertices have a texture (or normal) index and others do not: error.
  Different faces may differ: a face without ``vt`` gets -1 in ``face_uv``.
- A file with no faces (empty, only comments, only vertices): error "no faces".
- In an MTL: the errors of :mod:`rasterlab.io.mtl`, naming the MTL file and line. A missing or
  unreadable-as-file (directory) MTL is only a warning.

Warnings (kept in ``Mesh.warnings``, not raised or printed here; the CLI prints them):

- Faces with fewer than 3 vertices: skipped, one warning with their count.
- ``l`` and ``p`` elements: ignored, one warning per kind with the count.
- Any other unknown keyword: ignored, one warning per keyword.
- A missing MTL file, a ``usemtl`` name defined in no MTL (the faces get a plain white
  ``Material`` of that name), a material defined twice (the first wins), a ``map_Kd`` whose
  image does not exist (the path is kept; the renderer then draws the object untextured).

Degenerate triangles (repeated indices, collinear or coincident corners) are kept: the
rasterizer draws nothing for a zero-area triangle, and dropping them here would change the
face numbering.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rasterlab.errors import RasterlabError
from rasterlab.io.mtl import Material, parse_mtl
from rasterlab.io.textfile import (
    _FLOAT_RE,
    _INT_RE,
    _decode,
    _existing,
    _number_error,
    _split_lines,
    read_bytes,
    read_text,
)
from rasterlab.limits import MAX_COORDINATE
from rasterlab.mesh import Mesh

__all__ = ["FAST_MIN_BYTES", "PARSERS", "Material", "Mesh", "face_lines", "load_obj",
           "load_obj_and_sources", "parse_obj_bytes", "parse_obj_text", "read_bytes",
           "read_text"]


# ------------------------------------------------------------------------------------------
# Public entry points
# ------------------------------------------------------------------------------------------


#: The parsers ``load_obj`` and ``parse_obj_text`` may use (``parser=``): "general" reads
#: every line in Python; "fast" tries the compiled fast path (:mod:`rasterlab.io.obj_fast`)
#: first, which hands every file it does not fully understand to the general parser; "auto"
#: is "fast" when numba is already loaded or the file has at least ``FAST_MIN_BYTES``
#: (where the fast path pays for importing numba), else "general", and "general" while
#: ``pip install`` is still compiling the fast path
#: (:func:`rasterlab.kernel_cache.install_compiling`).
#: All three give the same mesh, or the same error, for every file.
PARSERS = ("auto", "fast", "general")
FAST_MIN_BYTES = 1 << 20


def load_obj(path: str | os.PathLike[str], *, parser: str = "auto",
             materials: bool = True) -> Mesh:
    """Read an OBJ file (and the MTL files it names) into a :class:`Mesh`.

    Raises :class:`RasterlabError` (file, line, reason) for anything wrong with the file;
    see the module docstring for what counts as an error and what only as a warning.
    ``parser``: one of :data:`PARSERS`. ``materials=False``: ``mtllib`` and ``usemtl`` are
    skipped silently (no MTL is read, no material warning; the course's labs read none).
    """
    return load_obj_and_sources(path, parser=parser, materials=materials)[0]


def load_obj_and_sources(path: str | os.PathLike[str], *, parser: str = "auto",
                         materials: bool = True) -> tuple[Mesh, tuple[Path, ...]]:
    """:func:`load_obj`, and the MTL files it read (for :mod:`rasterlab.cache`)."""
    source = Path(path)
    mtl_paths: list[Path] = []
    mesh = parse_obj_bytes(read_bytes(source), source, parser=parser, _mtl_paths=mtl_paths,
                           materials=materials)
    return mesh, tuple(mtl_paths)


def face_lines(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """Where each triangle of ``load_obj(path)`` comes from: (F,) int64 the 0-based index of
    its ``f`` line among the file's faces (a polygon's fan triangles share one), and (F,)
    int64 the 1-based line number of that ``f`` line in the file. Reads the file's lines
    again (one Python step per line); for a file :func:`load_obj` has read."""
    sc = _scan_lines(_split_lines(read_text(Path(path))))
    _, f_lens, f_lines = sc.f
    owner = np.repeat(np.arange(len(f_lens), dtype=np.int64),
                      np.asarray(f_lens, np.int64) - 2)
    return owner, np.asarray(f_lines, np.int64)[owner]


def parse_obj_text(text: str, source: str | os.PathLike[str], *, parser: str = "auto") -> Mesh:
    """Parse OBJ text already in memory. ``source`` names it in messages; MTL files named by
    ``mtllib`` are looked up in ``source``'s folder."""
    src = Path(source)
    if parser != "general":
        try:
            data = text.encode("utf-8")
        except UnicodeEncodeError:  # lone surrogates
            pass
        else:
            return parse_obj_bytes(data, src, parser=parser, _text=text)
    return _ObjParser(src).parse(text)


def parse_obj_bytes(data: bytes, source: str | os.PathLike[str], *,
                    parser: str = "auto", _mtl_paths: list[Path] | None = None,
                    _text: str | None = None, materials: bool = True) -> Mesh:
    """Parse the bytes of an OBJ file (decoded as :func:`read_text` does): ``bytes``, or a
    read-only memory map of the file (which must stay open until this returns)."""
    src = Path(source)
    if parser not in PARSERS:
        raise ValueError(f"parser must be one of {PARSERS}, got {parser!r}")
    reader = _ObjParser(src, materials)
    if _mtl_paths is not None:
        reader.mtl_paths = _mtl_paths
    if _fast_path_wanted(len(data), parser):
        from rasterlab import kernel_cache
        from rasterlab.io import obj_fast  # numba, imported only here (CONTRIBUTING.md "Layout")

        # "auto" while the install compiles the fast path: the general parser, not a compile
        compiling = parser == "auto" and kernel_cache.install_compiling(obj_fast._parse_chunk)
        fast = None if compiling else obj_fast.scan_bytes(data)
        mesh = reader.from_fast(fast) if fast is not None else None
        if mesh is not None:
            return mesh
        reader = _ObjParser(src, materials)  # afresh: from_fast may have begun warnings
        if _mtl_paths is not None:
            reader.mtl_paths = _mtl_paths
    if _text is None and not isinstance(data, bytes):
        data = bytes(data)  # a memory map: the general parser reads a copy
    return reader.parse(_text if _text is not None else _decode(data, src))


def _fast_path_wanted(nbytes: int, parser: str) -> bool:
    if parser == "general" or nbytes == 0:
        return False
    if parser == "auto" and "numba" not in sys.modules and nbytes < FAST_MIN_BYTES:
        return False
    return importlib.util.find_spec("numba") is not None


# ------------------------------------------------------------------------------------------
# Numbers
# ------------------------------------------------------------------------------------------

def _floats(flat: list[str], lens: np.ndarray, lines: list[int], what: str, source: Path):
    """All tokens as float64, checked: plain decimals, finite, at most MAX_COORDINATE."""
    ok = False
    vals = None
    joined = "".join(flat)
    if joined.isascii() and "_" not in joined:
        try:
            vals = np.fromiter(map(float, flat), dtype=np.float64, count=len(flat))
            ok = True
        except ValueError:
            ok = False
    if not ok:
        # Slow path: find the first token that is not a plain decimal number.
        owner = np.repeat(np.arange(len(lens)), lens)
        for k, tok in enumerate(flat):
            if not _FLOAT_RE.fullmatch(tok):
                raise RasterlabError(_number_error(tok, what), source, lines[owner[k]])
        raise AssertionError("unreachable: every token matched")  # pragma: no cover
    bad = ~(np.abs(vals) <= MAX_COORDINATE)  # catches nan too
    if bad.any():
        k = int(np.argmax(bad))
        owner = int(np.searchsorted(np.cumsum(lens), k, side="right"))
        raise RasterlabError(_number_error(flat[k], what), source, lines[owner])
    return vals


def _vectors(
    flat: list[str],
    lens_list: list[int],
    lines: list[int],
    keyword: str,
    nmin: int,
    nmax: int,
    keep: int,
    what: str,
    source: Path,
) -> np.ndarray:
    """Rows of ``keep`` floats from lines of ``nmin..nmax`` numbers (missing columns 0)."""
    if not lens_list:
        return np.zeros((0, keep), dtype=np.float64)
    lens = np.asarray(lens_list, dtype=np.int64)
    bad = (lens < nmin) | (lens > nmax)
    if bad.any():
        j = int(np.argmax(bad))
        expect = f"{nmin}" if nmin == nmax else f"{nmin} to {nmax}"
        raise RasterlabError(
            f"'{keyword}' needs {expect} numbers, got {int(lens[j])}", source, lines[j]
        )
    vals = _floats(flat, lens, lines, what, source)
    if (lens == keep).all():
        return vals.reshape(-1, keep)
    starts = np.cumsum(lens) - lens
    out = np.zeros((len(lens), keep), dtype=np.float64)
    for c in range(keep):
        has = lens > c
        out[has, c] = vals[starts[has] + c]
    return out


# ------------------------------------------------------------------------------------------
# Face vertices
# ------------------------------------------------------------------------------------------

_INDEX_CLAMP = 1 << 62  # larger indices are out of range anyway; keeps int64 arithmetic safe


def _parse_index(field_text: str) -> int | None:
    if not _INT_RE.fullmatch(field_text):
        return None
    v = int(field_text) if len(field_text) <= 20 else (1 << 63)
    return max(-_INDEX_CLAMP, min(_INDEX_CLAMP, v))


def _face_vertices(
    tokens: list[str], lens: list[int], lines: list[int], source: Path
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Token by token, with exact errors. Returns raw (n, 3) int64, has_uv (n,), has_nrm (n,)."""
    raw: list[tuple[int, int, int]] = []
    has_t: list[bool] = []
    has_n: list[bool] = []
    k = 0
    for nverts, line in zip(lens, lines, strict=True):
        face_t = face_n = None
        for tok in tokens[k : k + nverts]:
            parts = tok.split("/")
            if len(parts) > 3:
                raise RasterlabError(
                    f"malformed face vertex {tok!r} (more than three fields)", source, line
                )
            vals = [0, 0, 0]
            present = [False, False, False]
            for c, part in enumerate(parts):
                if part == "" and c > 0:
                    continue
                v = _parse_index(part)
                if v is None:
                    what = ("position", "texture", "normal")[c]
                    raise RasterlabError(
                        f"malformed {what} index {part!r} in face vertex {tok!r}", source, line
                    )
                vals[c] = v
                present[c] = True
            if face_t is None:
                face_t, face_n = present[1], present[2]
            elif present[1] != face_t:
                raise RasterlabError(
                    "face mixes vertices with and without texture coordinates", source, line
                )
            elif present[2] != face_n:
                raise RasterlabError("face mixes vertices with and without normals", source, line)
            raw.append((vals[0], vals[1], vals[2]))
            has_t.append(present[1])
            has_n.append(present[2])
        k += nverts
    return (
        np.array(raw, dtype=np.int64).reshape(-1, 3),
        np.array(has_t, dtype=bool),
        np.array(has_n, dtype=bool),
    )


# ------------------------------------------------------------------------------------------
# OBJ
# ------------------------------------------------------------------------------------------

_SILENT = frozenset(("o", "g", "s"))
_ELEMENT_NAMES = {"l": "line elements (l)", "p": "point elements (p)"}
_STREAM_NAMES = ("position", "texture", "normal")
_STREAM_PLURAL = ("positions (v)", "texture coordinates (vt)", "normals (vn)")


@dataclass
class _Scan:
    """What one pass over the lines collects: per stream (tokens, tokens per line, line
    numbers), skipped short faces, mtllib / usemtl (rest of line, line) and ignored keywords."""

    v: tuple[list[str], list[int], list[int]]
    t: tuple[list[str], list[int], list[int]]
    n: tuple[list[str], list[int], list[int]]
    f: tuple[list[str], list[int], list[int]]
    short_faces: list[int] = field(default_factory=list)
    mtllibs: list[tuple[str, int]] = field(default_factory=list)
    usemtl: list[tuple[str, int]] = field(default_factory=list)
    ignored: dict[str, list[int]] = field(default_factory=dict)  # keyword -> [count, first line]

    def other_line(self, lineno: int, line: str) -> bool:
        """Handle a line that is not v / vt / vn / f. False if it is one of those."""
        if "#" in line:
            line = line[: line.index("#")]
        toks = line.split()
        if not toks:
            return True
        kw = toks[0]
        if kw in _STREAM_KEYWORDS:
            return False
        if kw in _SILENT:
            pass
        elif kw == "usemtl":
            self.usemtl.append((_rest_of_line(line, kw), lineno))
        elif kw == "mtllib":
            self.mtllibs.append((_rest_of_line(line, kw), lineno))
        else:
            entry = self.ignored.setdefault(kw, [0, lineno])
            entry[0] += 1
        return True


_STREAM_KEYWORDS = frozenset(("v", "vt", "vn", "f", "fo"))


def _scan_lines(lines: list[str]) -> _Scan:
    """One Python step per line: the tokens of each stream, and the other lines handled."""
    sc = _Scan(([], [], []), ([], [], []), ([], [], []), ([], [], []))
    streams = {"v": sc.v, "vt": sc.t, "vn": sc.n}
    f_flat, f_lens, f_lines = sc.f
    for lineno, line in enumerate(lines, 1):
        if "#" in line:
            line = line[: line.index("#")]
        toks = line.split()
        if not toks:
            continue
        kw = toks[0]
        stream = streams.get(kw)
        if stream is not None:
            stream[0].extend(toks[1:])
            stream[1].append(len(toks) - 1)
            stream[2].append(lineno)
        elif kw == "f" or kw == "fo":
            if len(toks) < 4:
                sc.short_faces.append(lineno)
                continue
            f_flat.extend(toks[1:])
            f_lens.append(len(toks) - 1)
            f_lines.append(lineno)
        else:
            sc.other_line(lineno, line)
    return sc


class _ObjParser:
    """The general parser: one Python step per line collecting tokens per keyword, then the
    conversion of each stream with its errors; or, given the fast path's arrays, only the
    other lines, the warnings and the materials (:meth:`from_fast`)."""

    def __init__(self, source: Path, materials: bool = True) -> None:
        self.source = source
        self.read_materials = materials  # False: mtllib / usemtl skipped silently
        self.warnings: list[str] = []
        self.mtl_paths: list[Path] = []  # the MTL files read, in order

    def parse(self, text: str) -> Mesh:
        source = self.source
        sc = _scan_lines(_split_lines(text))
        v_flat, v_lens, v_lines = sc.v
        t_flat, t_lens, t_lines = sc.t
        n_flat, n_lens, n_lines = sc.n
        f_flat, f_lens, f_lines = sc.f
        short_faces, ignored = sc.short_faces, sc.ignored
        f_line_arr = np.asarray(f_lines, dtype=np.int64)
        mat_events = [
            (int(np.searchsorted(f_line_arr, lineno)), name, lineno) for name, lineno in sc.usemtl
        ]

        positions = _vectors(v_flat, v_lens, v_lines, "v", 3, 7, 3, "coordinate", source)
        uvs = _vectors(t_flat, t_lens, t_lines, "vt", 1, 3, 2, "texture coordinate", source)
        normals = _vectors(n_flat, n_lens, n_lines, "vn", 3, 3, 3, "normal", source)

        self._warn_ignored(ignored, short_faces)
        if not f_lines:
            extra = (
                f" ({len(short_faces)} with fewer than 3 vertices skipped)" if short_faces else ""
            )
            raise RasterlabError(f"no faces{extra}", source)

        stream_lines = (v_lines, t_lines, n_lines)
        counts = (len(positions), len(uvs), len(normals))
        resolved = self._face_indices(f_flat, f_lens, f_lines, stream_lines, counts)
        face_pos, face_uv, face_nrm, tri_owner = _fans(resolved, f_lens)
        return self._mesh(positions, uvs, normals, face_pos, face_uv, face_nrm, tri_owner,
                          len(f_lines), sc.mtllibs, mat_events)

    def from_fast(self, fast) -> Mesh | None:
        """The mesh from :func:`rasterlab.io.obj_fast.scan_bytes`'s arrays: its other lines go
        through the general line handler, then warnings and materials. None when one of
        those lines is a v / vt / vn / f line after all (behind a Unicode space)."""
        sc = _Scan(([], [], []), ([], [], []), ([], [], []), ([], [], []))
        polygons_before: dict[int, int] = {}
        for s0, s1, lineno, npoly in fast.other.tolist():
            if not sc.other_line(lineno, fast.data[s0:s1].decode("utf-8")):
                return None
            polygons_before[lineno] = npoly
        mat_events = [(polygons_before[lineno], name, lineno) for name, lineno in sc.usemtl]
        self._warn_ignored(sc.ignored, fast.short_faces.tolist())
        npoly = int(fast.tri_owner[-1]) + 1
        return self._mesh(fast.positions, fast.uvs, fast.normals, fast.face_pos, fast.face_uv,
                          fast.face_nrm, fast.tri_owner, npoly, sc.mtllibs, mat_events)

    def _mesh(self, positions, uvs, normals, face_pos, face_uv, face_nrm, tri_owner, npoly,
              mtllibs, mat_events) -> Mesh:
        materials, face_line_mat = self._materials(mtllibs, mat_events, npoly)
        face_mat = face_line_mat[tri_owner].astype(np.int32)
        return Mesh(
            positions=positions,
            uvs=uvs,
            normals=normals,
            face_pos=face_pos,
            face_uv=face_uv,
            face_nrm=face_nrm,
            face_mat=face_mat,
            materials=materials,
            source=self.source,
            warnings=tuple(self.warnings),
        )

    # -- faces ------------------------------------------------------------------------------

    def _face_indices(self, f_flat, f_lens, f_lines, stream_lines, counts):
        """0-based (position, texture, normal) index per face vertex, (n, 3) int64, -1 absent."""
        source = self.source
        nfl = len(f_lines)
        raw, ht_tok, hn_tok = _face_vertices(f_flat, f_lens, f_lines, source)
        has = np.column_stack((np.ones(len(raw), dtype=bool), ht_tok, hn_tok))

        owner = np.repeat(np.arange(nfl), f_lens)
        resolved = np.full(raw.shape, -1, dtype=np.int64)
        first_bad = len(raw)
        bad_stream = -1
        for c in range(3):
            col = raw[:, c]
            neg = col < 0
            idx = col - 1
            if neg.any():
                so_far = np.searchsorted(
                    np.asarray(stream_lines[c], dtype=np.int64), np.asarray(f_lines)
                )
                idx = np.where(neg, col + so_far[owner], idx)
            bad = has[:, c] & ((col == 0) | (idx < 0) | (idx >= counts[c]))
            if bad.any():
                k = int(np.argmax(bad))
                if k < first_bad:
                    first_bad, bad_stream = k, c
            resolved[:, c] = np.where(has[:, c], idx, -1)
        if bad_stream >= 0:
            k, c = first_bad, bad_stream
            line = f_lines[int(owner[k])]
            tok = f_flat[k]
            if raw[k, c] == 0:
                reason = (
                    f"{_STREAM_NAMES[c]} index 0 in face vertex {tok!r} "
                    "(OBJ indices start at 1; negative ones count back)"
                )
            else:
                reason = (
                    f"{_STREAM_NAMES[c]} index out of range in face vertex {tok!r} "
                    f"(the file has {counts[c]} {_STREAM_PLURAL[c]}"
                    + (
                        f", {int(_so_far_at(stream_lines[c], line))} before this line)"
                        if raw[k, c] < 0
                        else ")"
                    )
                )
            raise RasterlabError(reason, source, line)
        return resolved

    # -- materials --------------------------------------------------------------------------

    def _materials(self, mtllibs, mat_events, nfl):
        if not self.read_materials:
            return (), np.full(nfl, -1, dtype=np.int64)
        source = self.source
        folder = source.parent
        library: dict[str, Material] = {}
        seen: set[str] = set()
        for rest, lineno in mtllibs:
            if not rest:
                self.warnings.append(f"{source}:{lineno}: 'mtllib' without a file name")
                continue
            whole = _existing(folder, rest)
            if whole is not None:
                names = [(rest, whole)]
            else:
                parts = rest.split()
                hits = [(p, _existing(folder, p)) for p in parts]
                names = hits if len(parts) > 1 and any(h for _, h in hits) else [(rest, None)]
            for name, path in names:
                if path is None:
                    self.warnings.append(f"{source}:{lineno}: material library {name!r} not found")
                    continue
                key = os.path.abspath(path)
                if key in seen:
                    continue
                seen.add(key)
                self.mtl_paths.append(Path(key))
                for mname, mat in parse_mtl(read_text(path), path, self.warnings).items():
                    if mname in library:
                        self.warnings.append(
                            f"{path}: material {mname!r} also defined in an earlier "
                            "library; the first one is used"
                        )
                    else:
                        library[mname] = mat

        face_line_mat = np.full(nfl, -1, dtype=np.int64)
        materials: list[Material] = []
        index_of: dict[str, int] = {}
        for e, (start, name, lineno) in enumerate(mat_events):
            stop = mat_events[e + 1][0] if e + 1 < len(mat_events) else nfl
            if stop <= start or not name:
                continue  # no faces use it, or an empty usemtl (no material)
            if name not in index_of:
                if name in library:
                    mat = library[name]
                else:
                    mat = Material(name=name)
                    self.warnings.append(
                        f"{source}:{lineno}: material {name!r} not found in any material "
                        "library; plain white used"
                    )
                index_of[name] = len(materials)
                materials.append(mat)
            face_line_mat[start:stop] = index_of[name]
        return tuple(materials), face_line_mat

    # -- warnings ---------------------------------------------------------------------------

    def _warn_ignored(self, ignored: dict[str, list[int]], short_faces: list[int]) -> None:
        source = self.source
        if short_faces:
            n = len(short_faces)
            self.warnings.append(
                f"{source}:{short_faces[0]}: {n} face{'s' if n != 1 else ''} with fewer "
                "than 3 vertices skipped"
            )
        for kw, (count, first) in ignored.items():
            if kw in _ELEMENT_NAMES:
                self.warnings.append(f"{source}:{first}: {count} {_ELEMENT_NAMES[kw]} ignored")
            else:
                self.warnings.append(
                    f"{source}:{first}: unknown keyword {kw!r} ignored "
                    f"({count} line{'s' if count != 1 else ''})"
                )


def _so_far_at(lines: list[int], line: int) -> int:
    """How many elements whose line numbers are ``lines`` come before ``line``."""
    return int(np.searchsorted(np.asarray(lines, dtype=np.int64), line))


def _rest_of_line(line: str, keyword: str) -> str:
    s = line.strip()
    return s[len(keyword) :].strip()


def _fans(resolved: np.ndarray, f_lens: list[int]):
    """Fan-triangulate polygons: (v0, vi, vi+1). Returns face_pos, face_uv, face_nrm (F, 3)
    int32 and the polygon each triangle came from (F,)."""
    lens = np.asarray(f_lens, dtype=np.int64)
    ntri = lens - 2
    starts = np.cumsum(lens) - lens
    owner = np.repeat(np.arange(len(lens)), ntri)
    first_tri = np.cumsum(ntri) - ntri
    k = np.arange(int(ntri.sum()), dtype=np.int64) - first_tri[owner] + 1
    a = starts[owner]
    corners = np.stack((a, a + k, a + k + 1), axis=1)
    face_pos = resolved[corners, 0].astype(np.int32)
    face_uv = resolved[corners, 1].astype(np.int32)
    face_nrm = resolved[corners, 2].astype(np.int32)
    return face_pos, face_uv, face_nrm, owner
