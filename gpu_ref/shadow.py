"""The GPU's shadow maps (docs/contract.md §8, :mod:`rasterlab.shadow`): each shadowing
light's map drawn by OpenGL's own rasterizer (shadow.vert / shadow.frag, no culling,
depth test LESS), the N maps stacked in one float32 texture of S x N S texels (map j in
rows j S .. j S + S - 1, row 0 at the bottom) that mesh.frag reads with texelFetch."""

from __future__ import annotations

import numpy as np

from rasterlab.errors import RasterlabError
from rasterlab.prepare import Prepared

from .context import DepthTarget, create_depth_target


def shadow_target(ctx, prep: Prepared, max_texture_size: int) -> DepthTarget | None:
    """The framebuffer for ``prep``'s shadow maps (None without shadows). Raises
    RasterlabError when the stacked maps exceed the GPU's GL_MAX_TEXTURE_SIZE."""
    n = 0 if prep.shadow_view_proj is None else len(prep.shadow_view_proj)
    if n == 0:
        return None
    size = int(prep.shadow_map_size)
    if n * size > max_texture_size:
        raise RasterlabError(
            f"{n} shadow maps of {size} texels need a {size}x{n * size} texture, more than "
            f"this GPU's GL_MAX_TEXTURE_SIZE {max_texture_size}: use a smaller "
            "[render] shadow_map_size")
    return create_depth_target(ctx, size, n * size)


def draw_shadow_maps(ctx, prog, vao, prep: Prepared, target: DepthTarget,
                     vertices: int) -> None:
    """Draw every shadow map of ``prep`` into ``target`` with ``prog`` (shadow.vert /
    shadow.frag) and ``vao`` (its world corners, ``vertices`` of them)."""
    import moderngl

    size = int(prep.shadow_map_size)
    target.fbo.use()
    ctx.disable(moderngl.BLEND)
    ctx.disable(moderngl.CULL_FACE)  # both sides of a face cast
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_func = "<"
    target.fbo.clear(red=1.0, green=0.0, blue=0.0, alpha=1.0, depth=1.0)
    for j, m in enumerate(prep.shadow_view_proj):
        ctx.viewport = (0, j * size, size, size)
        ctx.scissor = (0, j * size, size, size)
        prog["u_light_view_proj"].write(np.ascontiguousarray(np.asarray(m, np.float32).T)
                                        .tobytes())
        if vertices:
            vao.render(moderngl.TRIANGLES, vertices=vertices)
    ctx.scissor = None


def read_shadow_maps(target: DepthTarget, n: int, size: int) -> np.ndarray:
    """(n, size, size) float32 the stored depths, rows from the bottom (as
    :func:`cpu_raster.shadow.shadow_maps` returns them)."""
    raw = target.texture.read(alignment=1)
    return np.frombuffer(raw, np.float32).reshape(n, size, size).copy()
