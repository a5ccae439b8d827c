"""Writing a Frame's maps to files: ``rasterlab render --ids`` and ``--normals``
(docs/contract.md §11).

By the file name's suffix:

- ``.npy``: the raw array, written with ``np.save``: ``Frame.object_id`` as (H, W) int32
  (-1 where nothing was drawn), ``Frame.normal`` as (H, W, 3) float32 (unit world-space
  normals, 0 where nothing was drawn).
- ``.png``, ids (:func:`ids_to_rgb`): an 8-bit RGB PNG, black where nothing was drawn and
  each object index k its own color, the same in every picture: the bits of k + 1 are
  dealt to red, green, blue in turn, from each channel's top bit down (the PASCAL VOC
  color map), giving three 7-bit levels L, shown as 64 + floor(L · 191 / 127). Distinct
  indices below 2**21 get distinct colors, none black or near it (every channel
  >= 64); the first objects get the most different ones: k = 0, 1, 2, 3 are
  (160, 64, 64), (64, 160, 64), (160, 160, 64), (64, 64, 160).
- ``.png``, normals (:func:`normals_to_rgb`): the usual normal-map encoding, RGB =
  floor((n · 0.5 + 0.5) · 255 + 0.5) per component (x red, y green, z blue: (0, 0, 1) is
  (128, 128, 255)), and black (0, 0, 0) where nothing was drawn. A drawn normal of
  exactly (-1, -1, -1) would be black too (impossible for a unit normal); ``.npy`` keeps
  the exact floats.

Every file is written atomically (:func:`rasterlab.atomic.write_atomic`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from rasterlab.atomic import write_atomic

#: The suffixes ``--ids`` and ``--normals`` accept.
MAP_SUFFIXES = (".npy", ".png")
#: Object indices below ``2**ID_BITS`` get distinct colors in an ids PNG.
ID_BITS = 21
_MASK = (1 << ID_BITS) - 1
_LOW = 64  # the darkest channel level of an id's color


def _interleave(x: np.ndarray) -> np.ndarray:
    """(..., ) uint64 integers 0 .. 2**ID_BITS - 1 -> (..., 3) int64 levels 0..127: bit i
    of x goes to channel i mod 3 (red, green, blue) at bit 6 - i // 3 (the PASCAL VOC color
    map's interleaving). A bijection: x is rebuilt from the three levels."""
    levels = np.zeros(x.shape + (3,), np.int64)
    for i in range(ID_BITS):
        bit = ((x >> np.uint64(i)) & np.uint64(1)).astype(np.int64)
        levels[..., i % 3] |= bit << (6 - i // 3)
    return levels


def id_colors(ids: np.ndarray) -> np.ndarray:
    """The RGB color of each object index: ``ids`` any shape, integers -> ``ids.shape +
    (3,)`` uint8; negative indices (-1: nothing drawn) are black (0, 0, 0), others as the
    module docstring says (distinct for indices below 2**ID_BITS, channels >= 64)."""
    ids = np.asarray(ids)
    x = (ids.astype(np.int64) + 1).astype(np.uint64) & np.uint64(_MASK)
    rgb = (_LOW + _interleave(x) * (255 - _LOW) // 127).astype(np.uint8)  # -> 64..255
    rgb[ids < 0] = 0
    return rgb


def ids_to_rgb(object_id: np.ndarray) -> np.ndarray:
    """(H, W) int32 ``Frame.object_id`` -> (H, W, 3) uint8: :func:`id_colors`."""
    object_id = np.asarray(object_id)
    if object_id.ndim != 2:
        raise ValueError(f"ids_to_rgb: expected an (H, W) array, got {object_id.shape}")
    return id_colors(object_id)


def normals_to_rgb(normal: np.ndarray, coverage: np.ndarray | None = None) -> np.ndarray:
    """(H, W, 3) float ``Frame.normal`` -> (H, W, 3) uint8, floor((n · 0.5 + 0.5) · 255 +
    0.5) clipped to 0..255, and black where nothing was drawn: where ``coverage`` (H, W)
    bool is False, or, without it, where the normal is (0, 0, 0)."""
    n = np.asarray(normal, dtype=np.float64)
    if n.ndim != 3 or n.shape[2] != 3:
        raise ValueError(f"normals_to_rgb: expected an (H, W, 3) array, got {n.shape}")
    drawn = np.any(n != 0.0, axis=2) if coverage is None else np.asarray(coverage, bool)
    rgb = np.clip(np.floor((n * 0.5 + 0.5) * 255.0 + 0.5), 0, 255).astype(np.uint8)
    rgb[~drawn] = 0
    return rgb


def save_rgb_png(path: str | os.PathLike, rgb: np.ndarray, what: str = "PNG") -> Path:
    """(H, W, 3) uint8 ``rgb`` as an 8-bit RGB PNG at ``path``, atomically (as
    :func:`rasterlab.diff.compare.save_png`). Returns the path."""
    from PIL import Image

    image = Image.fromarray(np.ascontiguousarray(rgb), mode="RGB")
    return write_atomic(path, lambda f: image.save(f, format="PNG", compress_level=3), what)


def _save_npy(path: Path, array: np.ndarray, what: str) -> Path:
    return write_atomic(path, lambda f: np.save(f, array, allow_pickle=False), what)


def save_ids(path: str | os.PathLike, object_id: np.ndarray) -> Path:
    """``--ids``: ``.npy`` the (H, W) int32 array, ``.png`` :func:`ids_to_rgb`; atomically.
    Returns the path; RasterlabError naming it when it cannot be written."""
    path = Path(path)
    if path.suffix.lower() == ".npy":
        return _save_npy(path, np.ascontiguousarray(object_id, dtype=np.int32), "ids")
    return save_rgb_png(path, ids_to_rgb(object_id), "ids PNG")


def save_normals(path: str | os.PathLike, normal: np.ndarray,
                 coverage: np.ndarray | None = None) -> Path:
    """``--normals``: ``.npy`` the (H, W, 3) float32 array, ``.png`` :func:`normals_to_rgb`
    (black where ``coverage`` (H, W) bool is False); atomically. Returns the path."""
    path = Path(path)
    if path.suffix.lower() == ".npy":
        return _save_npy(path, np.ascontiguousarray(normal, dtype=np.float32), "normals")
    return save_rgb_png(path, normals_to_rgb(normal, coverage), "normals PNG")
