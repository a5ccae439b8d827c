"""The one error type for mistakes a user can make (bad files, bad flags, bad values).

The CLI turns it into a single line ``rasterlab: error: FILE:LINE: reason`` and exit 2.
Anything else that escapes is a bug and may traceback.
"""

from __future__ import annotations

import os


class RasterlabError(Exception):
    """A user error: carries the file (if any), the 1-based line (if any) and the reason."""

    def __init__(
        self, reason: str, file: str | os.PathLike[str] | None = None, line: int | None = None
    ) -> None:
        self.reason = reason
        self.file = None if file is None else os.fspath(file)
        self.line = line
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = self.file if self.line is None else f"{self.file}:{self.line}"
            where += ": "
        return f"{where}{self.reason}"


class GpuUnavailableError(Exception):
    """The GPU backend cannot run here (no EGL, no OpenGL 3.3). The CLI exits 3."""
