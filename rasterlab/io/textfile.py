"""Reading the text of OBJ and MTL files: bytes to lines, and the numbers on them.

UTF-8 (BOM optional), or UTF-16 / UTF-32 with a BOM, or UTF-16 without one (recognised
by its zero bytes); CRLF, CR and LF line ends; a line ending in ``\\`` continues on the
next. Errors are RasterlabErrors naming the file and line.
"""

from __future__ import annotations

import codecs
import os
import re
from pathlib import Path

from rasterlab.errors import RasterlabError
from rasterlab.limits import MAX_COORDINATE


def read_bytes(path: str | os.PathLike[str]) -> bytes:
    """The bytes of a file; :class:`RasterlabError` for a missing file, a directory, an
    unreadable file."""
    p = Path(path)
    try:
        return p.read_bytes()
    except FileNotFoundError:
        raise RasterlabError("file not found", p) from None
    except IsADirectoryError:
        raise RasterlabError("is a directory, not a file", p) from None
    except OSError as e:
        raise RasterlabError(f"cannot read file: {e.strerror or e}", p) from None
    except ValueError as e:  # e.g. an embedded NUL in the file name
        raise RasterlabError(f"invalid file name: {e}", p) from None


def read_text(path: str | os.PathLike[str]) -> str:
    """Read a text file as OBJ / MTL files are read: UTF-8 (BOM optional), or UTF-16 /
    UTF-32 with a BOM, or UTF-16 without one. Line ends are left as they are.

    Raises :class:`RasterlabError` for a missing file, a directory, an unreadable file, bytes
    that do not decode (naming the line) and NUL characters (naming the line).
    """
    p = Path(path)
    return _decode(read_bytes(p), p)


def _line_number(text_before: str) -> int:
    """1-based number of the line that starts after ``text_before`` (CRLF, CR, LF ends)."""
    return text_before.count("\n") + text_before.count("\r") - text_before.count("\r\n") + 1


def _guess_encoding(data: bytes) -> str:
    if data.startswith((codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE)):
        return "utf-32"
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        return "utf-16"
    if data.startswith(codecs.BOM_UTF8):
        return "utf-8-sig"
    if b"\x00" in data and len(data) % 2 == 0:
        half = len(data) // 2
        if data[1::2].count(0) == half:
            return "utf-16-le"
        if data[0::2].count(0) == half:
            return "utf-16-be"
    return "utf-8"


def _decode(data: bytes, source: Path) -> str:
    encoding = _guess_encoding(data)
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as e:
        before = data[: e.start].decode(encoding, errors="replace")
        raise RasterlabError(
            f"not valid {encoding.upper()} text ({e.reason})", source, _line_number(before)
        ) from None
    nul = text.find("\x00")
    if nul >= 0:
        raise RasterlabError(
            "binary data (NUL character), not a text file", source, _line_number(text[:nul])
        )
    return text


def _normalize(text: str) -> str:
    """Drop BOM characters (U+FEFF anywhere) and turn CRLF and CR line ends into LF."""
    if "\ufeff" in text:
        text = text.replace("\ufeff", "")
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text


def _split_lines(text: str) -> list[str]:
    """Physical lines (LF, CRLF or CR ends) with continuation lines (``\\``) merged into the
    first of them and the others left empty, so list index + 1 stays the line number."""
    text = _normalize(text)
    lines = text.split("\n")
    if "\\" not in text:
        return lines
    n = len(lines)
    i = 0
    while i < n:
        s = lines[i]
        j = i
        while True:
            body = s.split("#", 1)[0].rstrip()
            if not body.endswith("\\"):
                break
            s = body[:-1] + " "
            if j + 1 >= n:
                break
            j += 1
            s += lines[j]
            lines[j] = ""
        lines[i] = s
        i = j + 1
    return lines


_FLOAT_RE = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?", re.ASCII)
_INT_RE = re.compile(r"[-+]?[0-9]+", re.ASCII)
_NONFINITE_WORDS = ("nan", "inf", "infinity")


def _number_error(token: str, what: str) -> str:
    if token.lstrip("+-").lower() in _NONFINITE_WORDS:
        return f"non-finite {what} {token!r}"
    if _FLOAT_RE.fullmatch(token):
        return f"{what} too large: {token!r} (limit {MAX_COORDINATE:g})"
    return f"malformed number {token!r} in {what}"


def _existing(folder: Path, name: str) -> Path | None:
    for variant in dict.fromkeys((name, name.replace("\\", "/"))):
        try:
            p = folder / variant
            if p.is_file():
                return p
        except (OSError, ValueError):
            continue
    return None


def _absolute(p: Path) -> Path:
    return Path(os.path.abspath(p))
