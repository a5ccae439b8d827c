"""Coverage: pixel centers, the top-left rule and sub-pixel snapping (docs/contract.md §4).

Every test uses the exact camera of tests.helpers (world (x, y, 0) = pixel column x, row
H - y), so vertices sit at exact pixel positions and the expected coverage is known.
"""

from __future__ import annotations

import numpy as np
import pytest

from rasterlab.prepare import prepare_scene
from rasterlab.scene import RenderSettings
from tests.helpers import (
    coverage_count,
    make_scene,
    px,
    render_frame,
    save_on_failure,
    triangles_mesh,
    unlit,
    visibility,
)

W = H = 32


def _front_area(t: np.ndarray) -> np.ndarray:
    """Twice the area of pixel-space triangles (F, 3, 2), rows down, signed so that > 0 is
    counter-clockwise as a person sees the image = counter-clockwise in GL window space
    (front). (With rows down, the usual cross product is > 0 for clockwise.)"""
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    return -((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1]))


def _lattice_tiling(seed: int, cell: int = 4) -> np.ndarray:
    """Triangles (F, 3, 2) in pixel coordinates tiling [0, W] x [0, H] exactly: a grid of
    vertices jittered on the half-pixel lattice (boundary vertices slide along the border),
    each cell cut along a random diagonal. All front-facing (GL counter-clockwise)."""
    rng = np.random.default_rng(seed)
    n = W // cell
    g = np.stack(
        np.meshgrid(np.arange(n + 1) * cell, np.arange(n + 1) * cell, indexing="xy"), -1
    ).astype(np.float64)
    amp = cell // 2  # in half pixels: cells stay convex
    jit = rng.integers(-amp, amp + 1, size=g.shape) * 0.5
    jit[0, :, 1] = jit[-1, :, 1] = 0.0  # top / bottom rows stay on the border
    jit[:, 0, 0] = jit[:, -1, 0] = 0.0  # left / right columns too
    jit[0, 0] = jit[0, -1] = jit[-1, 0] = jit[-1, -1] = 0.0
    g = g + jit
    tris = []
    for r in range(n):
        for c in range(n):
            a, b, d, e = g[r, c], g[r, c + 1], g[r + 1, c + 1], g[r + 1, c]
            # a -> b -> d (right, then down) is clockwise as seen: reversed to be front
            cuts = [[(a, d, b), (a, e, d)], [(a, e, b), (b, e, d)]]
            if rng.integers(2):
                cuts.reverse()
            # the random diagonal, or the other one where the jitter made it degenerate
            good = [cut for cut in cuts if np.all(_front_area(np.asarray(cut)) > 0)]
            tris += good[0] if good else cuts[0]
    t = np.asarray(tris)
    assert np.all(_front_area(t) > 0), "test tiling must be non-degenerate"
    return t


def _fan_tiling(center=(13.5, 17.5), step=2.5) -> np.ndarray:
    """A fan of thin triangles from an interior half-pixel vertex to points every ``step``
    pixels around the border (edges through many pixel centers). Front-facing."""
    s = np.arange(0.0, W, step)
    border = np.concatenate(
        [
            np.c_[s, np.zeros_like(s)],  # top, left to right
            np.c_[np.full_like(s, W), s],  # right, downwards
            np.c_[W - s, np.full_like(s, H)],  # bottom, right to left
            np.c_[np.zeros_like(s), H - s],  # left, upwards
        ]
    )
    nxt = np.roll(border, -1, axis=0)
    c = np.broadcast_to(np.asarray(center, float), border.shape)
    t = np.stack([c, nxt, border], 1)  # the border runs clockwise as seen: reversed
    assert np.all(_front_area(t) > 0)
    return t


def _prep(tris_px: np.ndarray, cull: str):
    corners = px(tris_px.reshape(-1, 2), H).reshape(-1, 3, 3)
    scene = make_scene(
        [triangles_mesh(corners)], W, H, light=unlit(), render=RenderSettings(cull=cull)
    )
    return prepare_scene(scene)


def _flip_some(tris: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Reverse the winding of a random half of the triangles; returns (tris, flipped)."""
    flipped = np.random.default_rng(seed).integers(0, 2, len(tris)).astype(bool)
    out = tris.copy()
    out[flipped] = out[flipped][:, [0, 2, 1]]
    return out, flipped


TILINGS = {
    "lattice0": lambda: _lattice_tiling(0),
    "lattice1": lambda: _lattice_tiling(1),
    "lattice2-cell2": lambda: _lattice_tiling(2, cell=2),
    "fan": _fan_tiling,
}


@pytest.mark.parametrize("name", list(TILINGS))
def test_tiling_covers_every_pixel_exactly_once(name):
    tris, _ = _flip_some(TILINGS[name](), seed=5)
    count = coverage_count(_prep(tris, "none"))
    ok = bool(np.all(count == 1))
    save_on_failure(ok, f"tiling-{name}", {"count": (count * 100).clip(0, 255).astype(np.uint8)})
    assert ok, (
        f"pixels covered 0 times: {np.argwhere(count == 0)[:10].tolist()}, "
        f"2+ times: {np.argwhere(count > 1)[:10].tolist()} (row, col)"
    )


@pytest.mark.parametrize("name", list(TILINGS))
def test_tiling_cull_back_draws_exactly_the_front_triangles(name):
    tris, flipped = _flip_some(TILINGS[name](), seed=9)
    assert 0 < flipped.sum() < len(flipped)
    # who owns each pixel, from the cull-none rasterization
    owner, _, _ = visibility(_prep(tris, "none"))
    assert np.all(owner >= 0)
    count_back = coverage_count(_prep(tris, "back"))
    expected = (~flipped[owner]).astype(np.int64)
    np.testing.assert_array_equal(count_back, expected)
    # and the full render agrees with the per-triangle counts
    frame = render_frame(
        make_scene(
            [triangles_mesh(px(tris.reshape(-1, 2), H).reshape(-1, 3, 3))],
            W,
            H,
            light=unlit(),
            render=RenderSettings(cull="back"),
        )
    )
    np.testing.assert_array_equal(frame.coverage, expected.astype(bool))


# ---------------------------------------------------------------------- single-triangle ties
# The tie rule (README "Conventions"; a deviation from docs/contract.md §4's wording): a center
# exactly on an edge is covered when that edge is a LEFT edge, or a horizontal edge with the
# triangle above it in the picture (row 0 at the top): the top-left rule applied in OpenGL's
# bottom-up framebuffer rows, which is what llvmpipe does (tests/gpu and the conformance
# cases "tie-*" check the GPU makes the same decisions). Left edges are inclusive under
# every variant of the rule; which horizontal edges are inclusive is what this names.
INCLUSIVE_HORIZONTAL = "bottom"

# Square [0.5, 8.5] x [2.5, 10.5] (pixel coordinates, rows down) split along the diagonal
# x + y = 11: every edge passes exactly through pixel centers.
#   A = (0.5, 2.5), (8.5, 2.5), (0.5, 10.5): top edge y = 2.5, left edge x = 0.5, and the
#       diagonal as its right edge.
#   B = (8.5, 2.5), (8.5, 10.5), (0.5, 10.5): the diagonal as its left edge, right edge
#       x = 8.5, bottom edge y = 10.5.
TRI_A = np.array([(0.5, 2.5), (8.5, 2.5), (0.5, 10.5)])
TRI_B = np.array([(8.5, 2.5), (8.5, 10.5), (0.5, 10.5)])
HS = 16  # image size for these tests


def _centers(dx: float = 0.0, dy: float = 0.0):
    """Pixel centers (x, y), in the frame of a triangle moved by (dx, dy)."""
    j, i = np.mgrid[0:HS, 0:HS]
    return i + 0.5 - dx, j + 0.5 - dy


def _expected_a(dx: float = 0.0, dy: float = 0.0) -> np.ndarray:
    x, y = _centers(dx, dy)
    top = (y >= 2.5) if INCLUSIVE_HORIZONTAL == "top" else (y > 2.5)
    # left edge x = 0.5 inclusive; the diagonal (a right edge) exclusive
    return (x >= 0.5) & top & (x + y < 11.0)


def _expected_b(dx: float = 0.0, dy: float = 0.0) -> np.ndarray:
    x, y = _centers(dx, dy)
    bottom = (y <= 10.5) if INCLUSIVE_HORIZONTAL == "bottom" else (y < 10.5)
    # the diagonal (a left edge) inclusive; right edge x = 8.5 exclusive
    return (x + y >= 11.0) & (x < 8.5) & bottom


def _cover(tri_px, cull="none", winding=(0, 1, 2)) -> np.ndarray:
    corners = px(np.asarray(tri_px)[list(winding)], HS).reshape(1, 3, 3)
    scene = make_scene(
        [triangles_mesh(corners)], HS, HS, light=unlit(), render=RenderSettings(cull=cull)
    )
    return render_frame(scene).coverage


@pytest.mark.parametrize("winding", [(0, 1, 2), (0, 2, 1)])
def test_top_left_rule_exact_pixels(winding):
    a = _cover(TRI_A, winding=winding)
    b = _cover(TRI_B, winding=winding)
    np.testing.assert_array_equal(a, _expected_a())
    np.testing.assert_array_equal(b, _expected_b())
    # spelled out: the left edge (column 0) is drawn by A, and (contract) its top edge (row 2)
    assert a[5, 0] and a[9, 0]
    assert bool(a[2, 0] and a[2, 7]) == (INCLUSIVE_HORIZONTAL == "top")
    # the pixel centered on A's diagonal is not drawn by A; B, whose left edge it is, draws it
    assert not a[2, 8] and not a[5, 5] and b[5, 5] and not b[2, 8]  # (2, 8): a corner
    # B's right edge (column 8) is not drawn; its bottom edge (row 10) not either (contract)
    assert not b[9, 8] and b[9, 7]
    assert bool(b[10, 1]) == (INCLUSIVE_HORIZONTAL == "bottom")
    # together: the square (shifted a row by the horizontal rule), once
    assert not np.any(a & b)
    sq = np.zeros((HS, HS), bool)
    if INCLUSIVE_HORIZONTAL == "top":
        sq[2:10, 0:8] = True
    else:
        sq[3:11, 0:8] = True
    np.testing.assert_array_equal(a | b, sq)


def test_front_winding_is_counter_clockwise_in_gl_window_space():
    # TRI_A as listed (right, then down-left) is clockwise as a person sees the image, and
    # so in GL window space (y up, same picture): a back face
    assert _cover(TRI_A, cull="back").sum() == 0
    assert _cover(TRI_A, cull="back", winding=(0, 2, 1)).sum() > 20
    np.testing.assert_array_equal(_cover(TRI_A, cull="back", winding=(0, 2, 1)), _expected_a())
    np.testing.assert_array_equal(_cover(TRI_B, cull="back", winding=(2, 1, 0)), _expected_b())


@pytest.mark.parametrize("tri, expected", [(TRI_A, _expected_a), (TRI_B, _expected_b)])
def test_snapping_a_vertex_off_a_tie_by_1_1024_px_is_the_tie(tri, expected):
    rng = np.random.default_rng(3)
    for _ in range(4):
        off = rng.choice([-1.0, 1.0], size=tri.shape) / 1024.0
        np.testing.assert_array_equal(_cover(tri + off), expected())


@pytest.mark.parametrize(
    "dx, dy", [(0.0, 1.0 / 256.0), (1.0 / 256.0, 0.0), (0.0, -1.0 / 256.0), (-1.0 / 256.0, 0.0)]
)
def test_moving_by_one_snap_unit_breaks_the_ties(dx, dy):
    # one snap unit is a real move: the edges it moves leave the pixel centers, so those
    # edges are decided by the plain inside test of the moved triangle
    cov = _cover(TRI_A + (dx, dy))
    np.testing.assert_array_equal(cov, _expected_a(dx, dy))
    # down or right: the diagonal moves off its centers, which A now covers
    assert bool(cov[5, 5]) == (dx > 0 or dy > 0)
    if dy > 0:  # top edge moved below row 2's centers
        assert not cov[2].any()
    if dy < 0:  # top edge moved above row 2's centers
        assert cov[2, :8].all()
    if dx > 0:  # left edge moved right of column 0's centers
        assert not cov[:, 0].any()
    if dx < 0:  # left edge moved left of column 0's centers
        assert cov[3:10, 0].all()
