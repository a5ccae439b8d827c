"""rasterlab's core, the ground both backends stand on: the scene model and its loader,
OBJ/MTL meshes, transforms, the prepared arrays both backends draw, Frame and the error
types. It imports no backend and neither numba nor moderngl.

>>> from rasterlab import load_scene
>>> from cpu_raster import render          # or: from gpu_ref import render
>>> frame = render(load_scene("scene.toml"))

A scene built in memory (docs/contract.md §11, docs/cameras.md):

>>> from rasterlab import Camera, Mesh, Scene, SceneObject
>>> mesh = Mesh.from_arrays(positions, faces)              # (n, 3) float, (m, 3) int
>>> cam = Camera.from_opencv(K, world_to_camera, 640, 480)
>>> frame = render(Scene(objects=[SceneObject(mesh=mesh)], camera=cam))

The checking tools (compare, report, conformance cases, bench, explain) are in
:mod:`rasterlab.diff`; the command line is :mod:`rasterlab.cli`.
"""

__version__ = "0.1.0"  # the package version (pyproject.toml reads it from here)

from rasterlab.errors import GpuUnavailableError, RasterlabError
from rasterlab.frame import Frame
from rasterlab.mesh import Mesh
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject, load_scene

__all__ = ["Camera", "Frame", "GpuUnavailableError", "Image", "Light", "Mesh",
           "RasterlabError", "RenderSettings", "Scene", "SceneObject", "__version__",
           "explain", "grade", "load_scene", "trace"]

_TOOLS = ("explain", "grade", "trace")  # rasterlab.grading.api's, loaded on first use


def __getattr__(name: str):
    if name in _TOOLS:
        from rasterlab.grading import api

        return getattr(api, name)
    raise AttributeError(f"module 'rasterlab' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_TOOLS))
