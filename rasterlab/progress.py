"""A progress bar on stderr for the long commands (variants, grade, explain).

On a terminal it redraws one line (``\\r``); otherwise (a pipe, a log file, a test's
captured stderr) it prints a line at every tenth of the way and at the end, so a log
stays short.
"""

from __future__ import annotations

import sys
import time
from typing import IO

WIDTH = 30


class ProgressBar:
    """``bar(done, total)`` draws ``label [#####.....] done/total  12.3 s``."""

    def __init__(self, label: str, total: int, stream: IO[str] | None = None) -> None:
        self.label = label
        self.total = max(int(total), 1)
        self.stream = stream if stream is not None else sys.stderr
        self.start = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_tenth = -1
        self._drawn = False

    def line(self, done: int) -> str:
        fill = int(WIDTH * done / self.total)
        return (f"{self.label} [{'#' * fill}{'.' * (WIDTH - fill)}] {done}/{self.total} "
                f"{time.perf_counter() - self.start:6.1f} s")

    def __call__(self, done: int, total: int | None = None) -> None:
        if total is not None:
            self.total = max(int(total), 1)
        if self.tty:
            self.stream.write("\r" + self.line(done))
            self._drawn = True
        else:
            tenth = 10 * done // self.total
            if tenth == self._last_tenth and done != self.total:
                return
            self._last_tenth = tenth
            self.stream.write(self.line(done) + "\n")
        self.stream.flush()

    def done(self) -> None:
        """End the bar's line (on a terminal)."""
        if self.tty and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False
