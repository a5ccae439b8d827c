"""rasterlab's CPU rasterizer: the lectures' pipeline, exact to the pixel.

>>> from cpu_raster import load_scene, render
>>> frame = render(load_scene("scene.toml"))   # frame.color (H, W, 3) uint8, row 0 on top
"""

from .errors import GpuUnavailableError, RasterlabError
from .frame import Frame
from .render import draw, render
from .scene import Scene, load_scene

__all__ = ["Frame", "GpuUnavailableError", "RasterlabError", "Scene", "draw", "load_scene",
           "render"]
