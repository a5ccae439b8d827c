"""What a conformance case is: its scene, the tolerance the two backends are held to with
its reason, an exact reference, and the helpers the families of cases share."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rasterlab.io.images import save_png
from rasterlab.paths import models_dir
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene


@dataclass(frozen=True)
class Tolerance:
    """A case passes when, between the CPU and the GPU images, the fraction of pixels whose
    largest channel difference exceeds ``max_diff`` is at most ``max_bad_fraction``, the
    coverage mismatch is at most ``max_coverage_fraction`` of the pixels, and on every pixel
    both drew the two ``Frame.depth`` differ by at most ``max_depth_diff`` view-space units
    (``depth_reason`` says why). Of the maps (docs/contract.md §11): ``Frame.object_id`` is
    the same on every pixel both drew, and the two ``Frame.normal`` differ by more than
    ``max_normal_diff`` (the length of their difference) on at most
    ``max_normal_bad_fraction`` of those pixels (``normal_reason`` says why)."""

    reason: str
    max_diff: int = 2
    max_bad_fraction: float = 0.001
    max_coverage_fraction: float = 0.0001
    max_depth_diff: float = 0.005
    depth_reason: str = (
        "Frame.depth, the distance along the view axis, on the pixels both backends drew, "
        "in view-space units: the CPU takes it from its float64 1/w or window depth, the "
        "GPU from a float32 depth buffer written by llvmpipe's own setup and float32 "
        "interpolation, so a pixel on a steep triangle or next to a depth edge can differ "
        "by its depth gradient times a sub-pixel: at most 0.0024 measured (model-bob, at "
        "distance 2.5), 0.005 allowed; a wrong depth formula is off by far more."
    )
    max_normal_diff: float = 0.01
    max_normal_bad_fraction: float = 0.001
    normal_reason: str = (
        "Frame.normal, made by both from the same corner normals (flat: the same face "
        "normal, bit for bit); the GPU interpolates in float32 from its unsnapped corners, "
        "the CPU in float64 from the 1/256-snapped ones: |difference| at most 0.005 off the "
        "silhouette (about 0.3 degrees; measured on every case), more only on the sliver "
        "triangles of a silhouette, where the barycentrics swing; 0.01 allowed on all but "
        "0.1% of the pixels. A normal-mapped pixel also has llvmpipe's 8-bit bilinear "
        "weights (0.01 at most measured) and, where its uv lands at a texel edge, may read "
        "the neighbouring texel of the map."
    )

    def as_dict(self) -> dict:
        return {"max_diff": self.max_diff, "max_bad_fraction": self.max_bad_fraction,
                "max_coverage_fraction": self.max_coverage_fraction, "reason": self.reason,
                "max_depth_diff": self.max_depth_diff, "depth_reason": self.depth_reason,
                "max_normal_diff": self.max_normal_diff,
                "max_normal_bad_fraction": self.max_normal_bad_fraction,
                "normal_reason": self.normal_reason}


DEFAULT = Tolerance(
    "Same arrays and matrices on both; what differs is float32 rounding in the GPU's "
    "interpolation and 8-bit fixed-point filter weights in llvmpipe's bilinear sampler "
    "(1 LSB), and texel choice where an interpolated uv lands within ~1e-6 of a texel edge."
)

NORMAL_MAP_NEAREST = replace(
    DEFAULT, max_normal_bad_fraction=0.005,
    normal_reason=DEFAULT.normal_reason + " With GL_NEAREST every texel edge of the map is "
    "a jump of the normal (tens of degrees on this map), so a pixel whose uv lands within "
    "float32 rounding of one reads the other texel on the GPU: 0.10% of the pixels of "
    "normalmap-nearest, 0.34% of model-african-head measured; 0.5% allowed.")

EXACT_COVERAGE = Tolerance(
    "Vertices on the 1/256 sub-pixel grid with exact float arithmetic: both backends must "
    "make the same tie decisions (top-left rule) on every pixel.",
    max_coverage_fraction=0.0,
)


@dataclass(frozen=True)
class Reference:
    """An exact expected image that each backend is held to (on ``mask`` pixels)."""

    image: np.ndarray  # (H, W, 3) uint8
    mask: np.ndarray  # (H, W) bool: pixels the reference is exact for
    max_diff: int
    min_fraction: float  # of mask pixels within max_diff
    reason: str


@dataclass(frozen=True)
class Case:
    """name, one-line description, the scene, its tolerance; ``reference`` for analytic
    cases; ``passes`` for coverage-counting cases (scenes whose coverages must sum to
    exactly one per pixel)."""

    name: str
    description: str
    scene: Scene
    tolerance: Tolerance = DEFAULT
    reference: Reference | None = None
    passes: tuple[Scene, ...] = field(default=())


@dataclass(frozen=True)
class Skipped:
    """A case that could not be built here, and why (e.g. a shared model is missing)."""

    name: str
    reason: str


MODELS_HINT = "../shared/models beside the checkout, or RASTERLAB_MODELS"


def model_file(rel: str, case: str, skipped: list[Skipped] | None) -> Path | None:
    """The shared model file ``rel`` (a path below :func:`models_dir`), or None when it is
    not there, after adding ``case`` with the reason to ``skipped`` (if given)."""
    root = models_dir()
    path = None if root is None else root / rel
    if path is not None and path.is_file():
        return path
    if skipped is not None:
        where = f"no models folder ({MODELS_HINT})" if root is None else f"not in {root}"
        skipped.append(Skipped(case, f"needs the shared model {rel}: {where}"))
    return None


def pixel_camera(width: int, height: int) -> Camera:
    """A camera under which the point (x, -y, 0) lands exactly at column x, row y (w = 1):
    intrinsics fx = fy = 1, cx = cy = 0, eye (0, 0, 1). For exact 2D tests."""
    return Camera(eye=(0.0, 0.0, 1.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=None,
                  fx=1.0, fy=1.0, cx=0.0, cy=0.0, near=0.5, far=2.0)


def make_scene(objects, w=320, h=240, camera=None, lights=None, ambient=0.1, render=None,
           bg=(20, 24, 32)):
    lights = with_ambient(lights or (Light(direction=(-0.4, -0.5, -0.75)),), ambient)
    return Scene(Image(w, h, bg), camera or Camera(eye=(0.0, 0.6, 3.2), fov=45.0), lights,
                 render or RenderSettings(), tuple(objects))


def with_ambient(lights, ambient: float) -> tuple[Light, ...]:
    """``lights`` with the scene's ambient term carried by the first one."""
    lights = tuple(lights)
    return (replace(lights[0], ambient=ambient),) + lights[1:]


def checker_texture(path: Path, n: int = 8, size: int = 64) -> Path:
    """An n x n checker PNG (row 0 at the top as stored), red-ish and white, with a blue
    marker in the top-left cell so orientation errors show."""
    cell = size // n
    ij = np.indices((size, size)) // cell
    img = np.where(((ij[0] + ij[1]) % 2 == 0)[..., None], [230, 230, 230], [200, 60, 50])
    img[:cell, :cell] = [40, 80, 220]
    save_png(path, img.astype(np.uint8))
    return path


def pixel_rays(cam: Camera, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """The eye (3,) and, for every pixel center, a direction (H, W, 3) float64 from the
    eye through it (to the far plane; not unit), for exact reference images."""
    from rasterlab.transform import look_at, projection

    inv = np.linalg.inv(projection(cam, w, h) @ look_at(cam.eye, cam.target, cam.up))
    jj, ii = np.mgrid[0:h, 0:w]
    ones = np.ones((h, w))
    ndc = np.stack([(ii + 0.5) / w * 2 - 1, 1 - (jj + 0.5) / h * 2, ones, ones], -1)
    far = ndc @ inv.T
    eye = np.asarray(cam.eye, np.float64)
    return eye, far[..., :3] / far[..., 3:] - eye


def sphere_rays(cam: Camera, w: int, h: int):
    """The pixel centers' rays met with the unit sphere at the origin: (eye (3,), unit
    directions d (H, W, 3), hit (H, W) bool, the discriminant (H, W), the distance t
    (H, W) to the nearer hit where hit)."""
    eye, d = pixel_rays(cam, w, h)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    b = d @ eye
    disc = b * b - (eye @ eye - 1.0)
    hit = disc > 0
    return eye, d, hit, disc, -b - np.sqrt(np.where(hit, disc, 0.0))


def sphere_hits(w: int, h: int, cam: Camera):
    """Ray-traced unit sphere at the origin: (hit (H, W) bool, points (H, W, 3), unit
    normals, unit vectors to the eye, interior mask two pixels inside the silhouette)."""
    eye, d, hit, disc, t = sphere_rays(cam, w, h)
    p = eye + t[..., None] * d
    n = p / np.maximum(np.linalg.norm(p, axis=-1, keepdims=True), 1e-300)
    e = -d
    return hit, p, n, e, hit & (np.sqrt(np.maximum(disc, 0.0)) > 0.03)


CaseFilter = Callable[[Case], bool]
