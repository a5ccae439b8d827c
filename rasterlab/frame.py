"""The result of a render, the same for both backends (docs/contract.md §5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterlab.transform import linearize_depth


@dataclass(frozen=True, eq=False)
class Frame:
    """color:    (H, W, 3) uint8, row 0 at the top
    depth:    (H, W) float32 distance along the view axis (-z in camera space), 0 where
              nothing was drawn
    coverage: (H, W) bool, True where a triangle was drawn
    object_id: (H, W) int32 the index in ``scene.objects`` of the object drawn at each
              pixel, -1 where nothing was drawn; None when the maps were not asked for
              (``maps=False``) or under the course conventions (docs/contract.md §11)
    normal:   (H, W, 3) float32 the unit world-space shading normal of each drawn pixel
              (flat: the face normal; Gouraud and Phong: the interpolated corner normals,
              renormalised; with a normal map: the mapped normal that lit it), 0 where
              nothing was drawn; None when ``object_id`` is
    """

    color: np.ndarray
    depth: np.ndarray
    coverage: np.ndarray
    object_id: np.ndarray | None = None
    normal: np.ndarray | None = None

    def __repr__(self) -> str:
        h, w = self.color.shape[:2]
        maps = ", object_id, normal" if self.object_id is not None else ""
        return f"Frame({w}x{h}: color, depth, coverage{maps}; {int(self.coverage.sum())} drawn)"

    def _repr_png_(self) -> bytes:
        """The color image as PNG bytes: what Jupyter shows for a Frame."""
        import io

        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(np.ascontiguousarray(self.color), mode="RGB").save(buf, format="PNG")
        return buf.getvalue()


def frame_from_buffers(color: np.ndarray, zbuf: np.ndarray, drawn: np.ndarray,
                       proj: np.ndarray, object_id: np.ndarray | None = None,
                       normal: np.ndarray | None = None) -> Frame:
    """The Frame of read-back color (H, W, 3) uint8 and window-depth (H, W) float32
    buffers (row 0 at the top) and coverage (H, W) bool, as the GPU backend has them. (The
    CPU's shading pass writes the distance and coverage itself, from the same formula,
    :func:`cpu_raster.fragment.window_to_distance`, or from the interpolated w.)
    ``object_id`` (H, W) int32 and ``normal`` (H, W, 3) float32, when drawn, as
    :class:`Frame` has them."""
    return Frame(color=color, depth=linearize_depth(zbuf, proj, drawn),
                 coverage=drawn, object_id=object_id, normal=normal)
