"""rasterlab's CPU rasterizer: the lectures' pipeline in numba kernels, exact to the pixel.

>>> from rasterlab import load_scene
>>> from cpu_raster import render
>>> frame = render(load_scene("scene.toml"))   # frame.color (H, W, 3) uint8, row 0 on top

It stands on the core (:mod:`rasterlab`: scene, OBJ, prepared arrays, Frame) and imports no
other backend.
"""

from cpu_raster.backend import CpuBackend
from cpu_raster.render import draw, render, render_views

__all__ = ["CpuBackend", "draw", "render", "render_views"]
