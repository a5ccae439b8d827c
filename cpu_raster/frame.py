"""The result of a render, the same for both backends (SPEC section 5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Frame:
    """color:    (H, W, 3) uint8, row 0 at the top
    depth:    (H, W) float32 distance along the view axis (-z in camera space), 0 where
              nothing was drawn
    coverage: (H, W) bool, True where a triangle was drawn
    """

    color: np.ndarray
    depth: np.ndarray
    coverage: np.ndarray
