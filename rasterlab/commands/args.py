"""The command line's values: argparse types and checks shared by the subcommands, each
error one line (a UsageError or a RasterlabError: exit 2)."""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path
from typing import IO

from rasterlab.atomic import check_writable_dir
from rasterlab.errors import RasterlabError
from rasterlab.scene import Invalid, check_size, show

PROG = "rasterlab"


class UsageError(Exception):
    """A command-line mistake found by argparse or by the checks here (exit 2)."""


_SIZE_RE = re.compile(r"\s*(\d+)\s*(?:[xX]\s*(\d+)\s*)?")


def parse_size(text: str) -> tuple[int, int]:
    """``--size``: "W" (a square W x W) or "WxH", positive integers, within the image limits."""
    m = _SIZE_RE.fullmatch(text) if isinstance(text, str) else None
    if m is None:
        raise RasterlabError(f"--size: expected W or WxH (e.g. 800x600), got {show(text)}")
    w = int(m.group(1))
    h = int(m.group(2)) if m.group(2) is not None else w
    try:
        check_size(w, h, "--size")
    except Invalid as e:
        raise RasterlabError(str(e)) from None
    return (w, h)


def parse_vec3(text: str, flag: str) -> tuple[float, float, float]:
    """``X,Y,Z`` -> three finite floats; errors name ``flag`` (e.g. "--light")."""
    parts = text.split(",") if isinstance(text, str) else []
    try:
        if len(parts) != 3:
            raise ValueError
        x, y, z = (float(s) for s in parts)
    except ValueError:
        raise RasterlabError(
            f"{flag}: expected three numbers X,Y,Z (e.g. 0,0,-1), got {show(text)}"
        ) from None
    if not all(math.isfinite(v) for v in (x, y, z)):
        raise RasterlabError(f"{flag}: the numbers must be finite, got {show(text)}")
    return (x, y, z)


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number 0..1, got {text!r}")
    return value


def rgb(text: str) -> tuple[int, int, int]:
    parts = text.split(",")
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(0 <= v <= 255 for v in values):
        raise argparse.ArgumentTypeError(f"expected R,G,B integers 0..255, got {text!r}")
    return values  # type: ignore[return-value]


def say(stream: IO[str], message: str) -> None:
    print(message, file=stream, flush=True)


def check_output(path: str, flag: str, suffixes: tuple[str, ...]) -> Path:
    """An output file name that can be written: right suffix, folder exists and writable."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        want = " or ".join(suffixes)
        raise UsageError(f"{flag} {path}: the file name must end in {want}")
    if p.is_dir():
        raise RasterlabError("is a directory, not a file to write", file=path)
    check_writable_dir(p.parent, path)
    return p


def parse_specular(text: str) -> tuple[float, float | None]:
    """``--specular KS[,NS]``: ks 0..1 and an optional shininess >= 0 (checked by
    :func:`rasterlab.scene.apply_overrides`)."""
    parts = text.split(",")
    try:
        if not 1 <= len(parts) <= 2:
            raise ValueError
        ks = float(parts[0])
        ns = float(parts[1]) if len(parts) == 2 else None
    except ValueError:
        raise RasterlabError(f"--specular: expected KS or KS,NS (e.g. 0.5,32), got {text!r}"
                             ) from None
    return ks, ns


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1 (``--top``, ``--jobs``, ``--turntable``)."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return n
