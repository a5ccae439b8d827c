"""rasterlab's reference renderer: headless OpenGL 3.3 (ModernGL on EGL) with the GLSL of
``shaders/``, drawing the very arrays the CPU rasterizer draws.

>>> from gpu_ref import render
>>> frame = render(scene)   # same Frame as cpu_raster.render; GpuUnavailableError if no EGL
"""

from rasterlab.errors import GpuUnavailableError

from .backend import GpuBackend, render, render_views
from .render import GpuRenderer
from .shaders import ShaderError

__all__ = ["GpuBackend", "GpuRenderer", "GpuUnavailableError", "ShaderError", "render",
           "render_views"]
