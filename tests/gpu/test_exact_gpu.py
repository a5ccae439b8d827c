"""The GPU backend held to the independent references of tests/unit/test_exact_references.py
(the same scenes): normal-map handedness on mirrored and rotated UV layouts, depth against
ray-plane distances, and affine / perspective interpolation of clipped triangles."""

from __future__ import annotations

import numpy as np
import pytest

from rasterlab.prepare import prepare_scene
from tests.helpers import save_on_failure
from tests.unit.test_exact_references import (
    FAR_Z,
    FF,
    FLOORS,
    FW,
    NM_CASES,
    U_TOLERANCE,
    depth_tolerance,
    floor_affine_u,
    floor_perspective_u,
    floor_scene,
    floor_view_distance,
    interior,
    nm_expected_image,
    nm_scene,
    pixel_centers,
    red_u,
)


@pytest.mark.parametrize("layouts", NM_CASES, ids=["+".join(c) for c in NM_CASES])
def test_normal_map_handedness_on_mirrored_uvs_gpu(renderer, tmp_path, layouts):
    frame = renderer.draw(prepare_scene(nm_scene(tmp_path, layouts)))
    red, mask = nm_expected_image(layouts)
    diff = np.abs(frame.color[..., 0].astype(np.int64) - red)
    ok = bool(diff[mask].max() <= 1)
    save_on_failure(ok, "gpu-normal-map-" + "+".join(layouts), {"gpu": frame.color})
    assert ok, f"{layouts}: red off by up to {diff[mask].max()}"


# llvmpipe reads the noperspective varyings of a triangle cut by the guard band's side
# planes as 0 (README, conformance case affine-offscreen-vertices), so that one is left out
@pytest.mark.parametrize("interpolation", ["perspective", "affine"])
@pytest.mark.parametrize("kind", ["unclipped", "near-plane"])
def test_interpolation_of_clipped_triangles_gpu(renderer, tmp_path, kind, interpolation):
    expected = (floor_affine_u if interpolation == "affine" else floor_perspective_u)(kind)
    frame = renderer.draw(prepare_scene(floor_scene(tmp_path, kind, interpolation)))
    valid = interior(expected, frame.coverage)
    assert valid.sum() > 2000
    err = np.abs(red_u(frame.color) - expected)
    if (kind, interpolation) == ("near-plane", "affine") and "llvmpipe" in renderer.renderer:
        # Recorded so that a change shows: llvmpipe (Mesa 22.3, seen here) does not keep
        # noperspective attributes screen-linear on a triangle cut by the near plane (u off
        # by up to 0.19 on this floor); the CPU does (tests/unit/test_exact_references.py).
        assert err[valid].max() > 0.1, "llvmpipe now follows the screen-space formula"
        return
    assert err[valid].max() <= U_TOLERANCE, f"{kind} {interpolation}: {err[valid].max():.4f}"


@pytest.mark.parametrize("interpolation", ["perspective", "affine"])
@pytest.mark.parametrize("kind", list(FLOORS))
def test_depth_is_the_distance_to_the_plane_gpu(renderer, tmp_path, kind, interpolation):
    t, hit = floor_view_distance()
    frame = renderer.draw(prepare_scene(floor_scene(tmp_path, kind, interpolation)))
    z0, _ = FLOORS[kind]
    x, _ = pixel_centers()
    valid = frame.coverage & hit & (t >= max(0.5, -z0) * 1.001) & (t <= -FAR_Z * 0.999)
    valid &= np.abs((x - FW / 2) / FF * t) < 2.9
    assert valid.sum() > 1000
    err = np.abs(frame.depth.astype(np.float64) - t)
    # the float32 depth buffer adds its quantum, mapped to view space: ~2^-23 d^2 / near
    tol = depth_tolerance(t) + 2.0**-22 * t * t / 0.5
    assert np.all(err[valid] <= tol[valid]), f"max excess {np.max((err - tol)[valid]):.2e}"
