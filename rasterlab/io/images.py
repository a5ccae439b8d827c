"""8-bit RGB pictures on disk: :func:`load_rgb` reads any image Pillow reads as (H, W, 3)
uint8, row 0 at the top; :func:`save_png` writes one atomically. All PNG output of the
project goes through :func:`save_png`."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from rasterlab.atomic import write_atomic
from rasterlab.errors import RasterlabError

__all__ = ["load_rgb", "save_png", "to_pil"]


def load_rgb(path: str | os.PathLike) -> np.ndarray:
    """Read an image file as (H, W, 3) uint8 RGB, row 0 at the top.

    Any Pillow mode is converted to RGB (gray is repeated, a palette is looked up, alpha is
    dropped, not composited: the contract ignores alpha).

    Raises:
        RasterlabError: the file is missing, unreadable or not an image, naming the path.
    """
    try:
        with Image.open(path) as img:
            img.load()
            if img.mode in ("I;16", "I;16B", "I;16L", "I"):
                # 16/32-bit gray: Pillow's RGB conversion clips; scale 16-bit to 8 bits
                arr = np.asarray(img, dtype=np.float64)
                scale = 257.0 if img.mode.startswith("I;16") or arr.max() > 255 else 1.0
                gray = np.clip(np.rint(arr / scale), 0, 255).astype(np.uint8)
                return np.ascontiguousarray(np.repeat(gray[:, :, None], 3, axis=2))
            rgb = img.convert("RGB")
    except FileNotFoundError:
        raise RasterlabError("no such image file", file=path) from None
    except IsADirectoryError:
        raise RasterlabError("is a directory, not an image file", file=path) from None
    except Image.UnidentifiedImageError:
        raise RasterlabError("not an image file Pillow can read", file=path) from None
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError) as e:
        raise RasterlabError(f"cannot read image: {e}", file=path) from None
    return np.ascontiguousarray(np.asarray(rgb, dtype=np.uint8))


def to_pil(image: Any) -> Image.Image:
    """``image`` (see :func:`save_png`) as a Pillow image; TypeError, ValueError otherwise."""
    if not isinstance(image, np.ndarray):
        raise TypeError(f"save_png: expected a numpy array, got {type(image).__name__}")
    if image.dtype == np.bool_:
        image = image.astype(np.uint8) * np.uint8(255)
    if image.dtype != np.uint8:
        raise ValueError(f"save_png: expected uint8 pixels, got {image.dtype}")
    if image.ndim == 2:
        return Image.fromarray(np.ascontiguousarray(image), mode="L")
    if image.ndim == 3 and image.shape[2] in (3, 4):
        mode = "RGB" if image.shape[2] == 3 else "RGBA"
        return Image.fromarray(np.ascontiguousarray(image), mode=mode)
    raise ValueError(f"save_png: expected (H, W), (H, W, 3) or (H, W, 4), got {image.shape}")


def save_png(path: str | os.PathLike, image: np.ndarray) -> Path:
    """Write ``image`` as a PNG at ``path``, atomically; returns the path.

    ``image``: (H, W, 3) uint8 RGB (the usual), (H, W, 4) uint8 RGBA, (H, W) uint8 gray or
    (H, W) bool (0 / 255), row 0 at the top. The PNG goes to a temporary file in the same
    directory, which then replaces ``path`` (``os.replace``): a reader never sees half a
    file, and a failed write leaves any previous file untouched and no temporary file
    behind. (No fsync: atomic against other processes, not against a power cut.) The parent
    directory must exist.

    Raises:
        TypeError, ValueError: ``image`` is not such an array (a bug in the caller).
        RasterlabError: the file cannot be written (directory missing or not writable, the
            path is a directory), naming the path.
    """
    pil = to_pil(image)  # before touching the disk
    # zlib level 3: half the time of the default 6 for files under 1% larger
    return write_atomic(path, lambda f: pil.save(f, format="PNG", compress_level=3), "PNG")
