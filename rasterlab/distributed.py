"""Many views over many processes or machines: :func:`render_views` sharded on a dask
cluster (docs/distributed.md).

The cameras are cut into contiguous chunks; each chunk is one task that draws it with a
backend's ``render_views`` (the scene prepared once per chunk) on whichever worker dask
picks, and the frames come back in the cameras' order, identical to one process's
``render_views`` (the backends are deterministic: the result depends on neither the
thread count nor the process).

dask is an optional dependency (``pip install 'rasterlab[dask]'``): it is imported only
inside :func:`render_views_sharded`, and this module imports no backend at module level
(a worker imports the one it is asked for, through :mod:`rasterlab.backends`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rasterlab.errors import RasterlabError
from rasterlab.frame import Frame
from rasterlab.scene import Camera, Scene

#: What to install when dask is missing (the ``dask`` extra of pyproject.toml).
INSTALL_HINT = "pip install 'rasterlab[dask]'"

#: The backends a chunk can be drawn with (rasterlab.backends.BACKENDS).
SHARD_BACKENDS = ("cpu", "gpu")


def render_chunk(scene: Scene, cameras: Sequence[Camera], backend: str = "cpu",
                 maps: bool = True) -> list[Frame]:
    """The worker's task: one Frame per camera of ``cameras``, drawn by ``backend``
    ("cpu": what ``cpu_raster.render_views`` does; "gpu": ``gpu_ref.render_views``, one GL
    context for the chunk). A top-level function, so that dask pickles it by name."""
    from rasterlab.backends import open_backend

    with open_backend(backend) as drawer:
        return drawer.render_views(scene, cameras, maps)


def chunk_bounds(count: int, chunks: int) -> list[tuple[int, int]]:
    """``chunks`` contiguous ``(start, stop)`` ranges covering ``range(count)`` in order,
    their lengths differing by at most one (the longer ones first); fewer when there are
    fewer items than chunks (no empty range)."""
    chunks = max(1, min(int(chunks), int(count)))
    size, extra = divmod(int(count), chunks)
    out, start = [], 0
    for k in range(chunks):
        stop = start + size + (1 if k < extra else 0)
        out.append((start, stop))
        start = stop
    return out if count else []


def _import_distributed() -> Any:
    """The ``distributed`` module, or a RasterlabError saying how to install it."""
    try:
        import distributed
    except ImportError as e:
        raise RasterlabError(
            f"render_views_sharded needs dask.distributed, which is not installed ({e}); "
            f"install it with: {INSTALL_HINT}") from None
    return distributed


def _check_arguments(scene: Scene, backend: str, chunks: int | None) -> None:
    if not isinstance(scene, Scene):
        raise RasterlabError(f"scene must be a rasterlab Scene, got {type(scene).__name__}")
    if backend not in SHARD_BACKENDS:
        raise RasterlabError(f"backend must be one of {', '.join(SHARD_BACKENDS)}, "
                             f"got {backend!r}")
    if chunks is not None and (isinstance(chunks, bool) or not isinstance(chunks, int)
                               or chunks < 1):
        raise RasterlabError(f"chunks must be an integer >= 1 or None, got {chunks!r}")


def render_views_sharded(client: Any, scene: Scene, cameras: Sequence[Camera], *,
                         backend: str = "cpu", chunks: int | None = None,
                         maps: bool = True) -> list[Frame]:
    """One Frame per camera, as ``cpu_raster.render_views(scene, cameras, maps)`` (or
    ``gpu_ref``'s with ``backend="gpu"``) returns them, drawn on the workers of the
    ``distributed.Client`` ``client``.

    The cameras are split into ``chunks`` contiguous chunks (default: one per worker the
    client sees now), each submitted as one :func:`render_chunk` task; the scene is
    scattered to the cluster once. The arguments are checked here, before anything is
    submitted (a bad camera is a RasterlabError naming it, ``cameras[3]: ...``).
    Mesh and texture *files* of ``scene`` are read by the workers, at the same paths:
    on several machines they must see the same files (or give the scene in-memory
    :class:`~rasterlab.mesh.Mesh` objects). A worker's RasterlabError (an unreadable
    file) is raised here by ``gather``. No dask: a RasterlabError with the install hint.
    """
    from rasterlab.scene.camera_checks import check_cameras

    cams = check_cameras(cameras)
    _check_arguments(scene, backend, chunks)
    distributed = _import_distributed()
    if not isinstance(client, distributed.Client):
        raise RasterlabError(f"client must be a distributed.Client, got "
                             f"{type(client).__name__}")
    if not cams:
        return []
    if chunks is None:
        chunks = max(1, len(client.nthreads()))
    scattered = client.scatter(scene, hash=False)
    futures = [client.submit(render_chunk, scattered, cams[start:stop], backend, maps,
                             pure=False)
               for start, stop in chunk_bounds(len(cams), chunks)]
    try:
        parts = client.gather(futures)
    except BaseException:
        client.cancel([*futures, scattered])  # stop the other chunks
        raise
    return [frame for part in parts for frame in part]
