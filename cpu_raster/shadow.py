"""The CPU's shadow maps (docs/contract.md §8, :mod:`rasterlab.shadow`): each shadowing
light's map drawn by this backend's own setup and rasterizer (the coverage rules of §4,
no culling), keeping the nearest window depth per texel."""

from __future__ import annotations

import numpy as np

from cpu_raster.raster import rasterize_depth, setup_triangles
from cpu_raster.threads import Workers
from rasterlab.prepare import Prepared


def shadow_maps(prep: Prepared, world: np.ndarray | None = None,
                positions: np.ndarray | None = None, corners: np.ndarray | None = None, *,
                workers: Workers | None = None) -> np.ndarray:
    """The shadow maps of the shadowing lights of ``prep``.

    Parameters
    ----------
    prep : Prepared
        The scene's arrays; its ``shadow_view_proj`` (N, 4, 4) float32 are the N lights'
        clip matrices, ``shadow_map_size`` S the texels per side.
    world : (F, 3, 3) float32, optional
        The world corners to draw (default ``prep.world``).
    positions : (V, 3) float32, optional
        With ``corners``: the shared vertices, as
        :func:`~cpu_raster.raster.setup_triangles` takes them.
    corners : (F, 3) int32, optional
        Each triangle's vertex indices into ``positions``.
    workers : Workers, optional
        The threads to use (see :func:`~cpu_raster.threads.run_parts`).

    Returns
    -------
    (N, S, S) float32
        The window depth of the nearest caster per texel of each map, rows from the BOTTOM
        (row 0 is the map's bottom, as GL stores it), 1.0 where nothing was drawn;
        (0, S, S) for a scene without shadows.
    """
    mats = prep.shadow_view_proj
    size = int(prep.shadow_map_size)
    n = 0 if mats is None else len(mats)
    out = np.empty((n, size, size), np.float32)
    for k in range(n):
        setup = setup_triangles(prep.world if world is None else world, mats[k], size, size,
                                False, positions=positions, corners=corners, workers=workers)
        rasterize_depth(setup, out[k], workers=workers)  # rows from the bottom, in place
    return out
