"""How many threads the project's work is split over: read here, once per call, for every
user of threads (the CPU backend's kernels, the numpy work of preparing a scene, the OBJ
fast path)."""

from __future__ import annotations

import os

from rasterlab.errors import RasterlabError

THREADS_ENV = "RASTERLAB_THREADS"


def thread_count() -> int:
    """``$RASTERLAB_THREADS`` if set (an integer >= 1; anything else is a RasterlabError),
    else the number of CPUs this process may run on."""
    value = os.environ.get(THREADS_ENV, "").strip()
    if value:
        try:
            n = int(value)
        except ValueError:
            n = 0
        if n < 1:
            raise RasterlabError(f"{THREADS_ENV}={value!r} must be an integer >= 1")
        return n
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - platforms without sched_getaffinity
        return max(1, os.cpu_count() or 1)
