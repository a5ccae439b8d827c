"""Image comparison: metrics, heat maps, side-by-side strips (the assertion of image
tests, :func:`~rasterlab.diff.image_check.assert_images_close`, is
:mod:`rasterlab.diff.image_check`).

Everything here works on 8-bit RGB images as numpy arrays of shape (H, W, 3), dtype uint8,
row 0 at the top (the layout of ``Frame.color`` and of :func:`load_rgb`). The metrics are
those of docs/contract.md §6; the pass/fail rule (a per-channel threshold plus an allowed
fraction of outlier pixels, and an allowed coverage mismatch) follows dEQP's threshold
compare, and :func:`assert_images_close` writes the failing images and a heat map next to
each other as matplotlib's ``check_figures_equal`` / pytest-mpl do.

Conventions:

- ``a`` / ``actual`` is the image under test, ``b`` / ``expected`` the reference. All metrics
  except FLIP are symmetric.
- Differences are absolute per-channel differences ``|a - b|`` in 0..255.
- A pixel is *bad* when its largest channel difference exceeds ``max_diff``.
- Coverage: a boolean (H, W) mask per image, True where something was drawn. Either given
  explicitly (the renderers know exactly which pixels they drew) or derived from a known
  background color as ``pixel != background`` (any channel differs).

Heat map legend (:func:`heatmap`), by the pixel's largest channel difference ``d``:

- ``d == 0``: black ``(0, 0, 0)``;
- ``1 <= d <= max_diff``: dim gray-blue ``(56, 64, 96)`` (within tolerance, but not equal);
- ``d > max_diff``: a ramp from yellow ``(255, 255, 0)`` (just above the threshold) to red
  ``(255, 0, 0)`` (the largest difference in the image, coverage mismatches not counted);
- coverage mismatch (drawn in one image, not in the other): magenta ``(255, 0, 255)``,
  over everything else.

Pictures are read and written by :mod:`rasterlab.io.images`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from PIL import Image

__all__ = [
    "HEAT_COVERAGE",
    "HEAT_EQUAL",
    "HEAT_HIGH",
    "HEAT_LOW",
    "HEAT_WITHIN",
    "Metrics",
    "compare_images",
    "coverage_from_background",
    "heatmap",
    "side_by_side",
]

ImageLike = np.ndarray | str | os.PathLike

#: Heat map colors (RGB), see the module docstring.
HEAT_EQUAL = (0, 0, 0)
HEAT_WITHIN = (56, 64, 96)
HEAT_LOW = (255, 255, 0)
HEAT_HIGH = (255, 0, 0)
HEAT_COVERAGE = (255, 0, 255)



# --------------------------------------------------------------------------- metrics


@dataclass(frozen=True)
class Metrics:
    """The comparison of two RGB images of one size (docs/contract.md §6).

    Attributes:
        max_abs: largest absolute channel difference, 0..255.
        mean_abs: mean absolute channel difference over all H*W*3 channel values.
        rms: root of the mean squared channel difference over all H*W*3 values.
        psnr: ``10 * log10(255**2 / mse)`` in dB; ``math.inf`` when the images are equal.
        bad_fraction: fraction of the H*W pixels whose largest channel difference exceeds
            ``max_diff``.
        bad_pixels: the number of such pixels.
        max_diff: the threshold used.
        coverage_mismatch: pixels drawn in one image and not in the other; None when the
            coverage is unknown (no background and no masks).
        coverage_fraction: ``coverage_mismatch / (H*W)``, or None.
        flip_mean: mean FLIP error (``flip_evaluator``, LDR) of a against b, or None when
            not asked for or the package is not installed.
        width, height: the image size in pixels.
    """

    max_abs: int
    mean_abs: float
    rms: float
    psnr: float
    bad_fraction: float
    bad_pixels: int
    max_diff: int
    coverage_mismatch: int | None
    coverage_fraction: float | None
    flip_mean: float | None
    width: int
    height: int

    @property
    def identical(self) -> bool:
        """True when every channel of every pixel is equal."""
        return self.max_abs == 0

    def within(
        self,
        *,
        max_bad_fraction: float,
        max_coverage_mismatch: int | None = None,
        max_coverage_fraction: float | None = None,
    ) -> bool:
        """Whether these metrics are inside a tolerance.

        A coverage limit that is given while the coverage is unknown (``coverage_mismatch``
        is None) is not met: an unknown coverage cannot be shown to be within it.
        """
        if self.bad_fraction > max_bad_fraction:
            return False
        for limit, value in (
            (max_coverage_mismatch, self.coverage_mismatch),
            (max_coverage_fraction, self.coverage_fraction),
        ):
            if limit is not None and (value is None or value > limit):
                return False
        return True

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly dict of the fields.

        ``psnr`` (infinite for identical images) is written as the *string* ``"inf"`` so that
        the output is strict JSON (no ``Infinity`` token) and still says what it is;
        :meth:`from_dict` reads it back as ``math.inf``. None stays None (null).
        """
        return {
            "max_abs": self.max_abs,
            "mean_abs": self.mean_abs,
            "rms": self.rms,
            "psnr": _json_float(self.psnr),
            "bad_fraction": self.bad_fraction,
            "bad_pixels": self.bad_pixels,
            "max_diff": self.max_diff,
            "coverage_mismatch": self.coverage_mismatch,
            "coverage_fraction": self.coverage_fraction,
            "flip_mean": None if self.flip_mean is None else _json_float(self.flip_mean),
            "width": self.width,
            "height": self.height,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Metrics:
        """The inverse of :meth:`to_dict`."""
        flip = d.get("flip_mean")
        return cls(
            max_abs=int(d["max_abs"]),
            mean_abs=float(d["mean_abs"]),
            rms=float(d["rms"]),
            psnr=float(d["psnr"]),
            bad_fraction=float(d["bad_fraction"]),
            bad_pixels=int(d["bad_pixels"]),
            max_diff=int(d["max_diff"]),
            coverage_mismatch=(
                None if d.get("coverage_mismatch") is None else int(d["coverage_mismatch"])
            ),
            coverage_fraction=(
                None if d.get("coverage_fraction") is None else float(d["coverage_fraction"])
            ),
            flip_mean=None if flip is None else float(flip),
            width=int(d["width"]),
            height=int(d["height"]),
        )

    def format(self) -> str:
        """A few aligned lines for people (``rasterlab diff``, assertion messages)."""
        psnr = "inf (identical)" if math.isinf(self.psnr) else f"{self.psnr:.2f} dB"
        if self.coverage_mismatch is None:
            coverage = "unknown (no background given)"
        else:
            coverage = f"{self.coverage_mismatch} pixels ({percent(self.coverage_fraction)})"
        flip = "not computed" if self.flip_mean is None else f"{self.flip_mean:.6f}"
        lines = [
            ("size", f"{self.width}x{self.height}"),
            ("max abs diff", str(self.max_abs)),
            ("mean abs diff", f"{self.mean_abs:.6f}"),
            ("rms", f"{self.rms:.6f}"),
            ("psnr", psnr),
            (
                f"bad pixels (> {self.max_diff})",
                f"{self.bad_pixels} ({percent(self.bad_fraction)})",
            ),
            ("coverage mismatch", coverage),
            ("flip mean", flip),
        ]
        width = max(len(k) for k, _ in lines)
        return "\n".join(f"{k:<{width}}  {v}" for k, v in lines)


def _json_float(x: float) -> float | str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def percent(f: float | None) -> str:
    return "n/a" if f is None else f"{100.0 * f:.4g}%"


def check_rgb(name: str, x: Any) -> np.ndarray:
    if not isinstance(x, np.ndarray):
        raise TypeError(f"{name}: expected a numpy array, got {type(x).__name__}")
    if x.dtype != np.uint8 or x.ndim != 3 or x.shape[2] != 3:
        raise ValueError(f"{name}: expected an (H, W, 3) uint8 array, got {x.shape} {x.dtype}")
    return x


def _check_mask(name: str, m: Any, shape: tuple[int, int]) -> np.ndarray:
    m = np.asarray(m)
    if m.dtype != np.bool_ or m.shape != shape:
        raise ValueError(f"{name}: expected a boolean {shape} mask, got {m.shape} {m.dtype}")
    return m


def _check_same_size(a: np.ndarray, b: np.ndarray) -> None:
    if a.shape != b.shape:
        raise ValueError(
            f"images differ in size: {a.shape[1]}x{a.shape[0]} and {b.shape[1]}x{b.shape[0]}"
        )


def coverage_from_background(image: np.ndarray, background: Sequence[int]) -> np.ndarray:
    """Where ``image`` (H, W, 3) uint8 is not the ``background`` RGB color: (H, W) bool."""
    image = check_rgb("image", image)
    bg = np.asarray(background, dtype=np.int64).reshape(-1)
    if bg.shape != (3,) or np.any(bg < 0) or np.any(bg > 255):
        raise ValueError(f"background must be three integers 0..255, got {background!r}")
    return np.any(image != bg.astype(np.uint8), axis=2)


def _coverages(
    a: np.ndarray,
    b: np.ndarray,
    background: Sequence[int] | None,
    coverage_a: np.ndarray | None,
    coverage_b: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Both coverage masks (H, W) bool, explicit ones first, else from the background."""
    shape = a.shape[:2]
    masks = []
    for name, img, mask in (("coverage_a", a, coverage_a), ("coverage_b", b, coverage_b)):
        if mask is not None:
            masks.append(_check_mask(name, mask, shape))
        elif background is not None:
            masks.append(coverage_from_background(img, background))
        else:
            masks.append(None)
    if masks[0] is None and masks[1] is None:
        return None
    if masks[0] is None or masks[1] is None:
        raise ValueError("give both coverage masks, or a background to derive the missing one")
    return masks[0], masks[1]


def _abs_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| per channel: (H, W, 3) int16."""
    return np.abs(a.astype(np.int16) - b.astype(np.int16))


def _flip_mean(test: np.ndarray, reference: np.ndarray) -> float | None:
    """Mean LDR FLIP error with ``flip_evaluator``, or None if it is missing or differs."""
    try:
        import flip_evaluator as flip  # optional dependency (extra "flip")
    except Exception:
        return None
    try:
        ref = reference.astype(np.float32) / np.float32(255.0)
        tst = test.astype(np.float32) / np.float32(255.0)
        result = flip.evaluate(ref, tst, "LDR")
        mean = float(result[1])
    except Exception:  # an API other than the one we know: leave it out
        return None
    return mean if math.isfinite(mean) else None


def compare_images(
    a: np.ndarray,
    b: np.ndarray,
    *,
    max_diff: int = 2,
    background: Sequence[int] | None = None,
    coverage_a: np.ndarray | None = None,
    coverage_b: np.ndarray | None = None,
    flip: bool = False,
) -> Metrics:
    """Compare two RGB images of one size.

    Args:
        a: the image under test, (H, W, 3) uint8.
        b: the reference, (H, W, 3) uint8.
        max_diff: a pixel is bad when its largest channel difference exceeds this (>= 0).
        background: RGB of the background; derives a coverage mask ``pixel != background``
            for each image that has no explicit mask.
        coverage_a, coverage_b: explicit (H, W) bool masks, True where drawn.
        flip: also compute the mean FLIP error (slow; needs the optional ``flip_evaluator``,
            else ``flip_mean`` stays None).

    Raises:
        ValueError: sizes differ, wrong shapes or dtypes, a negative ``max_diff``, or only one
            coverage mask with no background.
    """
    a = check_rgb("a", a)
    b = check_rgb("b", b)
    _check_same_size(a, b)
    max_diff = _check_max_diff(max_diff)
    height, width = a.shape[:2]
    n = height * width

    d = _abs_diff(a, b)
    per_pixel = d.max(axis=2) if n else np.zeros((height, width), np.int16)
    bad_pixels = int(np.count_nonzero(per_pixel > max_diff))
    if n:
        mse = float(np.mean(np.square(d, dtype=np.float64)))
        mean_abs = float(np.mean(d, dtype=np.float64))
    else:
        mse = mean_abs = 0.0
    psnr = math.inf if mse == 0.0 else 10.0 * math.log10(255.0**2 / mse)

    masks = _coverages(a, b, background, coverage_a, coverage_b)
    if masks is None:
        cov, cov_fraction = None, None
    else:
        cov = int(np.count_nonzero(masks[0] != masks[1]))
        cov_fraction = cov / n if n else 0.0

    return Metrics(
        max_abs=int(per_pixel.max()) if n else 0,
        mean_abs=mean_abs,
        rms=math.sqrt(mse),
        psnr=psnr,
        bad_fraction=bad_pixels / n if n else 0.0,
        bad_pixels=bad_pixels,
        max_diff=max_diff,
        coverage_mismatch=cov,
        coverage_fraction=cov_fraction,
        flip_mean=_flip_mean(a, b) if flip else None,
        width=width,
        height=height,
    )


def _check_max_diff(max_diff: int) -> int:
    if isinstance(max_diff, bool) or int(max_diff) != max_diff or max_diff < 0:
        raise ValueError(f"max_diff must be an integer >= 0, got {max_diff!r}")
    return int(max_diff)


# --------------------------------------------------------------------------- pictures


def heatmap(
    a: np.ndarray,
    b: np.ndarray,
    *,
    max_diff: int = 2,
    background: Sequence[int] | None = None,
    coverage_a: np.ndarray | None = None,
    coverage_b: np.ndarray | None = None,
) -> np.ndarray:
    """A heat map of where two (H, W, 3) uint8 images differ: (H, W, 3) uint8.

    By each pixel's largest channel difference ``d``: black when 0, dim gray-blue
    ``HEAT_WITHIN`` for ``1..max_diff``, and above ``max_diff`` a ramp from yellow to red,
    ``t = (d - max_diff) / (dmax - max_diff)`` where ``dmax`` is the largest difference among
    the pixels that are not coverage mismatches, color ``(255, round(255 * (1 - t)), 0)`` (so
    the worst pixels are pure red). Coverage mismatches (masks, or derived from
    ``background``, as in :func:`compare_images`) are magenta over everything else.
    """
    a = check_rgb("a", a)
    b = check_rgb("b", b)
    _check_same_size(a, b)
    max_diff = _check_max_diff(max_diff)
    height, width = a.shape[:2]
    out = np.zeros((height, width, 3), np.uint8)
    if height * width == 0:
        return out
    per_pixel = _abs_diff(a, b).max(axis=2)

    masks = _coverages(a, b, background, coverage_a, coverage_b)
    mismatch = None if masks is None else masks[0] != masks[1]

    out[(per_pixel > 0) & (per_pixel <= max_diff)] = HEAT_WITHIN
    bad = per_pixel > max_diff
    if mismatch is not None:
        bad &= ~mismatch  # magenta anyway: they do not set the ramp's scale
    if bad.any():
        dmax = int(per_pixel[bad].max())
        t = (per_pixel[bad].astype(np.float64) - max_diff) / (dmax - max_diff)
        ramp = np.empty((t.size, 3), np.uint8)
        ramp[:, 0] = 255
        ramp[:, 1] = np.rint(255.0 * (1.0 - t)).astype(np.uint8)
        ramp[:, 2] = 0
        out[bad] = ramp
    if mismatch is not None:
        out[mismatch] = HEAT_COVERAGE
    return out


def _as_rgb_for_display(name: str, x: Any) -> np.ndarray:
    x = np.asarray(x)
    if x.dtype == np.bool_:
        x = x.astype(np.uint8) * np.uint8(255)
    if x.dtype != np.uint8:
        raise ValueError(f"{name}: expected uint8 (or bool) pixels, got {x.dtype}")
    if x.ndim == 2:
        x = np.repeat(x[:, :, None], 3, axis=2)
    if x.ndim != 3 or x.shape[2] not in (3, 4):
        raise ValueError(f"{name}: expected (H, W), (H, W, 3) or (H, W, 4), got {x.shape}")
    return x[:, :, :3]


def _draw_label(strip: np.ndarray, text: str) -> np.ndarray:
    """Write ``text`` into a (h, w, 3) uint8 strip; leave it blank if no font is usable."""
    try:
        from PIL import ImageDraw, ImageFont

        img = Image.fromarray(strip)
        draw = ImageDraw.Draw(img)
        draw.text((3, 2), text, fill=(235, 235, 235), font=ImageFont.load_default())
        return np.asarray(img)
    except Exception:  # no font here: a label is a nicety, never an error
        return strip


def side_by_side(
    images: Sequence[np.ndarray],
    labels: Sequence[str] | None = None,
    *,
    gap: int = 4,
    gap_color: Sequence[int] = (96, 96, 96),
) -> np.ndarray:
    """Put images next to each other, left to right, ``gap`` pixels apart: (H, W, 3) uint8.

    ``images`` are (H, W, 3) / (H, W, 4) uint8, (H, W) uint8 gray or (H, W) bool masks
    (white where True); they may differ in size (shorter ones are padded at the bottom with
    ``gap_color``). With ``labels`` (one per image) a dark strip with the label is drawn
    above each, when Pillow has a font (else the strip stays blank). Typical use:
    ``side_by_side([actual, expected, heatmap(actual, expected)], ["actual", ...])``.
    """
    if len(images) == 0:
        raise ValueError("side_by_side needs at least one image")
    if labels is not None and len(labels) != len(images):
        raise ValueError(f"{len(labels)} labels for {len(images)} images")
    imgs = [_as_rgb_for_display(f"images[{i}]", im) for i, im in enumerate(images)]
    label_h = 16 if labels is not None else 0
    height = max(im.shape[0] for im in imgs) + label_h
    width = sum(im.shape[1] for im in imgs) + gap * (len(imgs) - 1)
    out = np.empty((height, width, 3), np.uint8)
    out[:] = np.asarray(gap_color, dtype=np.uint8)
    x = 0
    for i, im in enumerate(imgs):
        h, w = im.shape[:2]
        if labels is not None and w > 0:
            strip = np.full((label_h, w, 3), 24, np.uint8)
            out[:label_h, x : x + w] = _draw_label(strip, str(labels[i]))
        out[label_h : label_h + h, x : x + w] = im
        x += w + gap
    return out
