"""Writing files atomically: every file rasterlab writes goes through :func:`write_atomic`.

The content goes to a temporary file in the same directory, which then replaces the target
(``os.replace``): a reader never sees half a file, and a failed write leaves any previous
file untouched and no temporary file behind. (No fsync: atomic against other processes,
not against a power cut.)
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from rasterlab.errors import RasterlabError


def write_atomic(path: str | os.PathLike, write: Callable[[IO[bytes]], None],
                 what: str = "file") -> Path:
    """Write through ``write(binary_file)`` into ``path`` atomically; returns the path.

    Raises RasterlabError naming the path when it cannot be written (directory missing or
    not writable, the path is a directory, disk full); other exceptions from ``write``
    propagate after the temporary file is removed.
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:
        raise RasterlabError(f"cannot write {what}: {e.strerror or e}", file=path) from None
    try:
        with os.fdopen(fd, "wb") as f:
            umask = os.umask(0)
            os.umask(umask)
            with contextlib.suppress(AttributeError, OSError):
                os.fchmod(f.fileno(), 0o666 & ~umask)  # mkstemp makes it 0600
            write(f)
        os.replace(tmp, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(e, OSError):
            raise RasterlabError(f"cannot write {what}: {e.strerror or e}", file=path) from None
        raise
    return path


def check_writable_dir(folder: Path, path: str | os.PathLike[str]) -> None:
    """That ``folder`` (where ``path`` is to be written) is an existing directory this
    process may write into; else a RasterlabError naming ``path``."""
    if not folder.is_dir():
        raise RasterlabError(f"cannot write: no such directory {str(folder)!r}", file=path)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise RasterlabError(f"cannot write: directory {str(folder)!r} is not writable",
                             file=path)
