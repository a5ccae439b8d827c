"""Running a compiled kernel on several threads: the CPU backend's one kind of parallelism.

The kernels that do the heavy work are numba functions compiled with ``nogil=True``. Each
takes its share of the work as two leading integers ``(part, parts)`` and writes only the
output elements of that share (rows of a band, a range of triangles), so the result does
not depend on how many threads ran the parts, or in which order they finished.

Threads rather than numba's ``parallel=True``: as fast on these loops (whose helpers take
no arrays, see :func:`~cpu_raster.raster._raster_band`), and each ``parallel=True`` kernel
costs about 4 s more to compile, which the first render pays.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

from rasterlab.threads import THREADS_ENV, thread_count

__all__ = ["THREADS_ENV", "Workers", "parts_for", "run_parts", "thread_count"]

class Workers:
    """The threads of one draw: made once, used by every stage's :func:`run_parts` (a new
    thread costs ~0.2 ms on a small VM), and joined when the ``with`` block ends."""

    def __init__(self, threads: int | None = None) -> None:
        self.threads = thread_count() if threads is None else max(1, int(threads))
        self._pool = ThreadPoolExecutor(self.threads - 1) if self.threads > 1 else None

    def __enter__(self) -> Workers:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)

    def run(self, kernel: Callable[..., object], parts: int, *args: object) -> None:
        """Call ``kernel(part, parts, *args)`` for every part; see :func:`run_parts`."""
        parts = max(1, int(parts))
        threads = min(parts, self.threads)
        if threads == 1 or self._pool is None:
            for part in range(parts):
                kernel(part, parts, *args)
            return
        counter = itertools.count()  # next() on it is atomic under the GIL

        def work() -> None:
            while (part := next(counter)) < parts:
                kernel(part, parts, *args)

        futures = [self._pool.submit(work) for _ in range(threads - 1)]
        work()
        for f in futures:
            f.result()


def run_parts(kernel: Callable[..., object], parts: int, *args: object,
              workers: Workers | None = None) -> None:
    """Call ``kernel(part, parts, *args)`` for every part in ``range(parts)``, on up to
    :func:`thread_count` threads (the calling thread is one of them), those of ``workers``
    if given, else threads made for this call.

    The parts are handed out one at a time, in order, to whichever thread is free: a thread
    that runs slower (a busy core, a shared VM's neighbour) takes fewer of them, so giving a
    kernel more parts than threads (see :func:`parts_for`) balances the load. ``kernel``
    must release the GIL (numba ``nogil=True``) for the threads to overlap, and write only
    its own part's outputs. An exception in any part is raised here.
    """
    if workers is not None:
        workers.run(kernel, parts, *args)
        return
    with Workers(min(max(1, int(parts)), thread_count())) as own:
        own.run(kernel, parts, *args)


def parts_for(threads: int, per_thread: int) -> int:
    """How many parts to cut a kernel's work into for ``threads`` threads: ``per_thread``
    parts each (enough that a slow thread's share can move to a fast one), 1 for 1."""
    return 1 if threads <= 1 else threads * per_thread
