"""The backends by name, for the tools and the CLI (the only places that import both)."""

from __future__ import annotations

from rasterlab.backend import Backend
from rasterlab.errors import GpuUnavailableError

BACKENDS = ("cpu", "gpu")


def open_backend(name: str) -> Backend:
    """A new :class:`~rasterlab.backend.Backend`: "cpu" (cpu_raster) or "gpu" (gpu_ref;
    GpuUnavailableError when it is not installed or cannot run here). Close it when done
    (it is a context manager)."""
    if name == "cpu":
        from cpu_raster import CpuBackend

        return CpuBackend()
    if name == "gpu":
        try:
            from gpu_ref import GpuBackend
        except ImportError as e:
            raise GpuUnavailableError(f"the GPU backend is not installed ({e})") from e
        return GpuBackend()
    raise ValueError(f"unknown backend {name!r} (known: {', '.join(BACKENDS)})")
