"""rasterlab's core, the ground both backends stand on: the scene model and its loader,
OBJ/MTL meshes, transforms, the prepared arrays both backends draw, Frame and the error
types. It imports no backend and neither numba nor moderngl.

>>> from rasterlab import load_scene
>>> from cpu_raster import render          # or: from gpu_ref import render
>>> frame = render(load_scene("scene.toml"))

The checking tools (compare, report, conformance cases, bench, explain) are in
:mod:`rasterlab.check`; the command line is :mod:`rasterlab.cli`.
"""

__version__ = "0.1.0"  # the package version (pyproject.toml reads it from here)

from rasterlab.errors import GpuUnavailableError, RasterlabError
from rasterlab.frame import Frame
from rasterlab.scene import Scene, load_scene

__all__ = ["Frame", "GpuUnavailableError", "RasterlabError", "Scene", "__version__",
           "load_scene"]
