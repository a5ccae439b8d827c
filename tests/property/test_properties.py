"""Property tests (hypothesis) over both backends: random triangle soups render without
crashing and with matching coverage, random tilings cover every pixel exactly once, and
renders are deterministic (the same bytes twice, and for every band split).

Every test is ``@settings(max_examples=N, derandomize=True, deadline=None)``: the examples
are the same on every run of the same session, and N keeps the whole file well under ~90 s
on 2 cores (numba's first compile excluded). Images are small (64 x 64 and below). "The
same session": Hypothesis (6.13x and later) also draws numbers from the literal constants
of the project's modules that are imported when it generates, so a test run alone gets
other examples than the same test after others have imported more of rasterlab (seen:
test_grid_soup_coverage_matches_gpu_exactly diverged from its third example on). A test
here must hold for any example, not just for the ones one order of runs happens to draw.

The GPU side uses one module-scoped :class:`gpu_ref.GpuRenderer`; where no EGL / OpenGL 3.3
context can be made, its tests are skipped, unless ``RASTERLAB_REQUIRE_GPU=1`` (then they
fail). Each GPU draw makes the renderer's context current first (``with renderer.ctx``),
since other tests in the session may create contexts of their own.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cpu_raster.render import draw
from rasterlab import shapes
from rasterlab.conformance.cases import pixel_camera
from rasterlab.errors import GpuUnavailableError
from rasterlab.mesh import Mesh
from rasterlab.prepare import Prepared, prepare_scene
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject

W = H = 64  # power-of-two sizes: the pixel-exact arithmetic is exact
PIXELS = W * H
SLOW_OK = [HealthCheck.too_slow, HealthCheck.data_too_large]


# ----------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def gpu():
    """One GpuRenderer for this module; skip (or fail under RASTERLAB_REQUIRE_GPU=1)."""
    from gpu_ref import GpuRenderer

    try:
        renderer = GpuRenderer()
    except GpuUnavailableError as e:
        if os.environ.get("RASTERLAB_REQUIRE_GPU", "") == "1":
            pytest.fail(f"RASTERLAB_REQUIRE_GPU=1 but the GPU backend is unavailable: {e}")
        pytest.skip(f"GPU backend unavailable: {e}")
    yield renderer
    renderer.release()


def gpu_draw(renderer, prep: Prepared):
    with renderer.ctx:
        frame = renderer.draw(prep)
        assert renderer.ctx.error == "GL_NO_ERROR"
    return frame


def _mismatch(a: np.ndarray, b: np.ndarray) -> int:
    return int(np.count_nonzero(a != b))


# In 1/256 pixel: how close to an edge's line llvmpipe may misjudge a pixel center. Seen
# first: 0.004 for a sliver, 0.063 for an exactly collinear triangle (which it drew); then,
# in the whole suite's examples, 0.332 (SOUP_LONG_EDGE). Measured against the exact answer
# (integer edge functions, no rasterizer's code) on 80,000 random single triangles of this
# grid and view, half of them slivers (llvmpipe, Mesa 22.3, LLVM 15): 2,424 centers
# misjudged, in ~3% of the triangles, every one within 0.45 of an edge's line, none
# beyond (counts per band: < 0.1: 1,426; 0.1-0.2: 664; 0.2-0.3: 267; 0.3-0.45: 67). The
# corners reach it exactly on the grid (the pixel camera's matrix is powers of two), so
# this is its rasterizer's precision. 0.5 sub-pixel units = 2e-3 px; and only on the GPU
# side: where a pixel is excused, the CPU must still give the exact answer (see the test).
NEAR_EDGE = 0.5


def _near_an_edge(pix: np.ndarray, idx: np.ndarray, rows: np.ndarray, cols: np.ndarray
                  ) -> np.ndarray:
    """For each pixel (rows[k], cols[k]): is its center within NEAR_EDGE sub-pixel units
    of an edge (as a segment's line, between its end rows) of one of the triangles, with
    corners snapped to 1/256 as both backends do? Exact integer arithmetic."""
    q = np.rint(np.asarray(pix, np.float64) * 256.0).astype(np.int64)
    cx = cols.astype(np.int64) * 256 + 128
    cy = rows.astype(np.int64) * 256 + 128
    near = np.zeros(len(rows), bool)
    for tri in np.asarray(idx):
        for i in range(3):
            (ax, ay), (bx, by) = q[tri[i]], q[tri[(i + 1) % 3]]
            length = float(np.hypot(bx - ax, by - ay))
            if length == 0.0:
                continue
            e = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)  # exact int64
            within = (np.minimum(ay, by) <= cy) & (cy <= np.maximum(ay, by))
            near |= within & (np.abs(e) <= NEAR_EDGE * length)
    return near


def _exact_answer(pix: np.ndarray, idx: np.ndarray, rows: np.ndarray, cols: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """For each pixel (rows[k], cols[k]), with no culling: (decided, inside): inside = its
    center lies strictly inside one of the triangles (corners snapped to 1/256; exact
    integers); decided = no center lies exactly on an edge's line of a triangle of nonzero
    area (there the top-left rule decides, which this does not model)."""
    q = np.rint(np.asarray(pix, np.float64) * 256.0).astype(np.int64)
    cx = cols.astype(np.int64) * 256 + 128
    cy = rows.astype(np.int64) * 256 + 128
    inside = np.zeros(len(rows), bool)
    decided = np.ones(len(rows), bool)
    for tri in np.asarray(idx):
        a, b, c = q[tri]
        area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
        if area == 0:  # zero area: covers no center (test_zero_area_triangle_draws_nothing)
            continue
        e = [(v[0] - u[0]) * (cy - u[1]) - (v[1] - u[1]) * (cx - u[0])
             for u, v in ((a, b), (b, c), (c, a))]
        decided &= ~np.any([x == 0 for x in e], axis=0)
        inside |= np.all([(x > 0) == (area > 0) for x in e], axis=0)
    return decided, inside


# ----------------------------------------------------------------------------- scenes


def _tri_mesh(positions: np.ndarray) -> Mesh:
    """Independent triangles from (F, 3, 3) world corners (no vt, no vn)."""
    f = np.arange(positions.shape[0] * 3, dtype=np.int32).reshape(-1, 3)
    return shapes.indexed_mesh(positions.reshape(-1, 3), np.zeros((0, 2)), np.zeros((0, 3)), f)


def pixel_scene(pixels: np.ndarray, tris: np.ndarray, cull: str, w: int = W,
                h: int = H) -> Scene:
    """One white flat object of triangles given in pixels, under the pixel camera (what
    matters here is coverage; the colors are whatever flat lighting gives)."""
    mesh = shapes.pixel_plane_mesh(np.asarray(pixels, np.float64), np.asarray(tris, np.int32),
                                   w, h)
    return Scene(Image(w, h, (0, 0, 0)), pixel_camera(w, h), (Light((0.0, 0.0, -1.0), 1.0),),
                 RenderSettings(cull=cull), (SceneObject(mesh=mesh, shading="flat"),))


PERSPECTIVE = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
                     fov=50.0, near=0.5, far=20.0)


def soup_scene(corners: np.ndarray, cull: str, shading: str = "flat", w: int = W,
               h: int = H) -> Scene:
    mesh = _tri_mesh(np.asarray(corners, np.float64))
    return Scene(Image(w, h, (0, 0, 0)), PERSPECTIVE, (Light((-0.3, -0.4, -0.8), 0.2),),
                 RenderSettings(cull=cull), (SceneObject(mesh=mesh, shading=shading),))


# Pixel-exact soups: vertex positions on the 1/256 grid, in and around the 64 x 64 view.
grid_coord = st.integers(-16 * 256, 80 * 256).map(lambda k: k / 256.0)
grid_point = st.tuples(grid_coord, grid_coord)


@st.composite
def grid_triangle(draw) -> list[tuple[float, float]]:
    a = draw(grid_point)
    kind = draw(st.sampled_from(["free", "free", "free", "small", "repeat", "collinear"]))
    if kind == "small":  # a tiny triangle near a: often covers no pixel center, or one
        d = st.integers(-512, 512).map(lambda k: k / 256.0)
        return [a, (a[0] + draw(d), a[1] + draw(d)), (a[0] + draw(d), a[1] + draw(d))]
    b = draw(grid_point)
    if kind == "repeat":  # two corners the same: zero area
        return [a, b, a]
    if kind == "collinear":  # zero area, three distinct corners, still on the grid
        return [a, b, (2.0 * b[0] - a[0], 2.0 * b[1] - a[1])]
    return [a, b, draw(grid_point)]


# General 3D soups: in and around the view frustum, some behind the camera (eye at z = 3),
# some crossing the near plane (z = 2.5); random windings.
coord3 = st.floats(-2.5, 2.5, allow_nan=False, width=32)
depth3 = st.floats(-6.0, 4.5, allow_nan=False, width=32)
point3 = st.tuples(coord3, coord3, depth3)


@st.composite
def triangle3(draw) -> list[tuple[float, float, float]]:
    kind = draw(st.sampled_from(["free", "free", "free", "front", "degenerate"]))
    if kind == "front":  # comfortably in front of the camera
        z = st.floats(-3.0, 1.5, allow_nan=False, width=32)
        return [(draw(coord3), draw(coord3), draw(z)) for _ in range(3)]
    a, b = draw(point3), draw(point3)
    if kind == "degenerate":
        return [a, b, a]
    return [a, b, draw(point3)]


# ----------------------------------------------------------------------------- (a) soups


@settings(max_examples=100, derandomize=True, deadline=None, suppress_health_check=SLOW_OK)
@given(tris=st.lists(grid_triangle(), min_size=1, max_size=50),
       cull=st.sampled_from(["none", "back"]))
def test_grid_soup_cpu_renders(tris, cull):
    pix = np.asarray(tris, np.float64).reshape(-1, 2)
    idx = np.arange(len(pix), dtype=np.int32).reshape(-1, 3)
    frame = draw(prepare_scene(pixel_scene(pix, idx, cull)))
    assert frame.color.shape == (H, W, 3) and frame.color.dtype == np.uint8
    assert frame.coverage.shape == (H, W)
    assert np.isfinite(frame.depth).all()
    # nothing drawn where coverage is False
    assert (frame.color[~frame.coverage] == 0).all()


@settings(max_examples=150, derandomize=True, deadline=None, suppress_health_check=SLOW_OK)
@given(tris=st.lists(grid_triangle(), min_size=1, max_size=50),
       cull=st.sampled_from(["none", "back"]))
def test_grid_soup_coverage_matches_gpu_exactly(gpu, tris, cull):
    """Vertices on the 1/256 grid, pixel camera, 64 x 64: both backends make the same
    top-left-rule decision on every pixel."""
    pix = np.asarray(tris, np.float64).reshape(-1, 2)
    idx = np.arange(len(pix), dtype=np.int32).reshape(-1, 3)
    prep = prepare_scene(pixel_scene(pix, idx, cull))
    cpu = draw(prep)
    gpu_frame = gpu_draw(gpu, prep)
    rows, cols = np.nonzero(cpu.coverage != gpu_frame.coverage)
    # Exact, except for one limitation of llvmpipe found by this test: a pixel center
    # within 2e-3 px (NEAR_EDGE) of an edge's line (of a long edge, a near-degenerate
    # sliver, or even an exactly collinear zero-area triangle, which it may draw) can be
    # misjudged by it, while the CPU's exact integer edge functions get it right (see
    # test_llvmpipe_misjudges_a_center_very_close_to_a_long_edge and
    # test_llvmpipe_long_edge_miss_is_within_the_soup_allowance). Only such pixels may
    # differ, and (without culling) only where the CPU gives the exact answer; any other
    # mismatch fails.
    unexplained = ~_near_an_edge(pix, idx, rows, cols)
    if cull == "none":  # the allowance is the GPU's: the CPU must be exact where excused
        decided, inside = _exact_answer(pix, idx, rows, cols)
        unexplained |= decided & (cpu.coverage[rows, cols] != inside)
    assert not unexplained.any(), (
        f"{int(unexplained.sum())} pixels differ in coverage (cull {cull}, {len(tris)} "
        f"triangles) at (row, col) {np.c_[rows, cols][unexplained][:5].tolist()}")


@settings(max_examples=120, derandomize=True, deadline=None, suppress_health_check=SLOW_OK)
@given(tris=st.lists(triangle3(), min_size=1, max_size=50),
       cull=st.sampled_from(["none", "back"]))
def test_3d_soup_coverage_matches_gpu(gpu, tris, cull):
    """Random 3D soups through a perspective camera, some behind it or crossing the near
    plane: both render, and coverage differs on at most 0.1% of the pixels (float32
    rounding of projected vertices may move a tie by a pixel)."""
    prep = prepare_scene(soup_scene(np.asarray(tris, np.float64), cull))
    cpu = draw(prep)
    gpu_frame = gpu_draw(gpu, prep)
    assert np.isfinite(cpu.depth).all() and np.isfinite(gpu_frame.depth).all()
    bad = _mismatch(cpu.coverage, gpu_frame.coverage)
    assert bad <= 0.001 * PIXELS, f"{bad} of {PIXELS} pixels differ in coverage"


# ----------------------------------------------------------------------------- (b) tilings


def _tiling_passes(w: int, h: int, cell: int, seed: int, flip_seed: int):
    pix, tris, classes = shapes.lattice_tiling(w, h, cell, seed)
    flip = np.random.default_rng(flip_seed).random(len(tris)) < 0.5
    tris = np.where(flip[:, None], tris[:, [0, 2, 1]], tris)  # both windings
    return [prepare_scene(pixel_scene(pix, tris[classes == k], "none", w, h))
            for k in np.unique(classes)]


tilings = st.tuples(
    st.sampled_from([(64, 64), (32, 32), (64, 32), (16, 16)]),
    # every cell size, 2 included: see test_lattice_tiling_is_a_tiling_for_small_cells
    st.sampled_from([2, 4, 8, 16]),
    st.integers(0, 2**31 - 1),
    st.integers(0, 2**31 - 1),
)


@settings(max_examples=40, derandomize=True, deadline=None, suppress_health_check=SLOW_OK)
@given(tilings)
def test_tiling_covers_each_pixel_once_cpu(params):
    (w, h), cell, seed, flip_seed = params
    count = np.zeros((h, w), np.int64)
    for prep in _tiling_passes(w, h, cell, seed, flip_seed):
        count += draw(prep).coverage
    assert count.min() == 1 and count.max() == 1, (
        f"{int((count == 0).sum())} pixels never covered, {int((count > 1).sum())} twice")


@settings(max_examples=25, derandomize=True, deadline=None, suppress_health_check=SLOW_OK)
@given(tilings)
def test_tiling_covers_each_pixel_once_gpu(gpu, params):
    (w, h), cell, seed, flip_seed = params
    count = np.zeros((h, w), np.int64)
    for prep in _tiling_passes(w, h, cell, seed, flip_seed):
        count += gpu_draw(gpu, prep).coverage
    assert count.min() == 1 and count.max() == 1, (
        f"{int((count == 0).sum())} pixels never covered, {int((count > 1).sum())} twice")


# ----------------------------------------------------------------------------- (c) determinism


def _signed_areas(pix: np.ndarray, tris: np.ndarray) -> np.ndarray:
    a = pix[tris]
    return ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1])
            - (a[:, 2, 0] - a[:, 0, 0]) * (a[:, 1, 1] - a[:, 0, 1])) / 2.0


@pytest.mark.parametrize("cell", [2, 3, 4, 5, 8, 16])
@pytest.mark.parametrize("seed", range(8))
def test_lattice_tiling_is_a_tiling_for_small_cells(cell, seed):
    """lattice_tiling must give a true tiling for every cell size: no triangle folded
    over, areas summing to the rectangle. Found by the tiling property test: it used to
    jitter inner vertices by up to 1.5 px whatever the cell, so for cell 2 and 4 quads
    folded (64x64, seed 0: cell 2 -> 399 flipped triangles, sum |area| 4763 > 4096; cell 4
    -> 5 flipped, 4102.75). shapes.py now limits the jitter for small cells."""
    pix, tris, _ = shapes.lattice_tiling(64, 64, cell, seed=seed)
    areas = _signed_areas(pix, tris)
    assert np.all(np.sign(areas) == np.sign(areas[0])), "some triangles are folded over"
    assert np.isclose(np.abs(areas).sum(), 64 * 64, rtol=1e-12, atol=0.0)


def _bytes(frame) -> tuple[bytes, bytes, bytes]:
    return frame.color.tobytes(), frame.depth.tobytes(), frame.coverage.tobytes()


scenes3 = st.tuples(st.lists(triangle3(), min_size=1, max_size=50),
                    st.sampled_from(["none", "back"]),
                    st.sampled_from(["flat", "gouraud", "phong"]))


@settings(max_examples=50, derandomize=True, deadline=None, suppress_health_check=SLOW_OK)
@given(scenes3)
def test_cpu_deterministic_and_band_independent(params):
    tris, cull, shading = params
    scene = soup_scene(np.asarray(tris, np.float64), cull, shading)
    first = _bytes(draw(prepare_scene(scene)))
    assert _bytes(draw(prepare_scene(scene))) == first
    prep = prepare_scene(scene)
    for k in range(1, 5):
        assert _bytes(draw(prep, nbands=k)) == first, f"nbands={k} changed the bytes"


@settings(max_examples=40, derandomize=True, deadline=None, suppress_health_check=SLOW_OK)
@given(scenes3)
def test_gpu_deterministic(gpu, params):
    tris, cull, shading = params
    scene = soup_scene(np.asarray(tris, np.float64), cull, shading)
    first = _bytes(gpu_draw(gpu, prepare_scene(scene)))
    again = prepare_scene(scene)
    assert _bytes(gpu_draw(gpu, again)) == first
    assert _bytes(gpu_draw(gpu, again)) == first  # drawn again from the uploaded buffers


# ----------------------------------------------------------------------------- found by (a)


SLIVER = [(0.0, 79.7421875), (0.97265625, -0.484375), (124 / 256, 39.62890625)]


def exact_coverage(corners, w: int = W, h: int = H) -> list[list[int]]:
    """[row, col] of the pixels whose centers lie strictly inside the triangle ``corners``
    (pixel coordinates, on the 1/256 grid), in Python integers: the exact answer, with no
    code of the rasterizers. Asserts that no center lies exactly on an edge (so the tie
    rule does not enter)."""
    q = [(round(x * 256), round(y * 256)) for x, y in corners]
    assert all(x * 256 == qx and y * 256 == qy
               for (x, y), (qx, qy) in zip(corners, q, strict=True)), "not on the grid"
    area = (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (q[1][1] - q[0][1])
    inside = []
    for row in range(h):
        for col in range(w):
            cx, cy = col * 256 + 128, row * 256 + 128
            e = [(q[(k + 1) % 3][0] - q[k][0]) * (cy - q[k][1])
                 - (q[(k + 1) % 3][1] - q[k][1]) * (cx - q[k][0]) for k in range(3)]
            assert 0 not in e, f"center of pixel ({row}, {col}) lies on an edge"
            if all((x > 0) == (area > 0) for x in e):
                inside.append([row, col])
    return inside


def _sliver_prep(corners):
    return prepare_scene(pixel_scene(np.array(corners), np.array([[0, 1, 2]], np.int32),
                                     "none"))


# the third corner moved one sub-pixel right, and the whole sliver moved 16 rows up
SLIVER_RIGHT = [SLIVER[0], SLIVER[1], (SLIVER[2][0] + 1 / 256, SLIVER[2][1])]
SLIVER_UP = [(x, y - 16.0) for x, y in SLIVER]


def test_sliver_exact_answers():
    """The exact answers the tests below hold the backends to: the sliver covers pixel
    (38, 0) alone (strictly inside, 0.004 sub-pixel units from the long edge); moved one
    sub-pixel right it covers nothing; moved 16 rows up it covers (22, 0)."""
    assert exact_coverage(SLIVER) == [[38, 0]]
    assert exact_coverage(SLIVER_RIGHT) == []
    assert exact_coverage(SLIVER_UP) == [[22, 0]]


@pytest.mark.parametrize("corners", [SLIVER, SLIVER_RIGHT, SLIVER_UP],
                         ids=["sliver", "right", "up"])
def test_sliver_center_decided_by_exact_edge_functions_cpu(corners):
    """A long sliver on the 1/256 grid (found by test_grid_soup_coverage_matches_gpu_exactly):
    the CPU's integer edge functions give the exact answer."""
    assert np.argwhere(draw(_sliver_prep(corners)).coverage).tolist() == exact_coverage(corners)


def test_zero_area_triangle_draws_nothing_cpu():
    """Exactly collinear corners on the grid (found by the soup test: llvmpipe drew pixel
    (15, 0) of this one): the CPU draws nothing."""
    pix = np.array([(0.0, -4.6484375), (0.46875, 14.25), (0.9375, 33.1484375)])
    prep = prepare_scene(pixel_scene(pix, np.array([[0, 1, 2]], np.int32), "none"))
    assert not draw(prep).coverage.any()


def test_llvmpipe_misjudges_a_center_very_close_to_a_long_edge(gpu):
    """The same slivers on the GPU backend, against the exact answer. A GPU with exact edge
    functions must give it. llvmpipe (Mesa 22.3, seen here) gets exactly the center 0.004
    sub-pixel units from the long edge wrong, both ways: it leaves (38, 0) empty, and
    covers it when the third corner moves one sub-pixel right; 16 rows up it is right
    again, so this is llvmpipe's precision, not a rule. Recorded so that a change shows."""
    got = {name: np.argwhere(gpu_draw(gpu, _sliver_prep(c)).coverage).tolist()
           for name, c in (("sliver", SLIVER), ("right", SLIVER_RIGHT), ("up", SLIVER_UP))}
    exact = {"sliver": exact_coverage(SLIVER), "right": exact_coverage(SLIVER_RIGHT),
             "up": exact_coverage(SLIVER_UP)}
    if "llvmpipe" not in gpu.renderer:
        assert got == exact
        return
    assert got["up"] == exact["up"]
    # wrong on the one pixel, and only there: the exact answer with (38, 0) toggled
    assert got["sliver"] == [p for p in exact["sliver"] if p != [38, 0]]
    assert got["right"] == sorted(exact["right"] + [[38, 0]])


# The example the soup test shrank to in the whole suite's order (and never drew alone:
# see the module's docstring): five zero-area triangles at the origin and this one, whose
# long edge (84 px) passes 0.332 sub-pixel units (1.3e-3 px) right of the center of pixel
# (16, 59), inside. The zero-area ones change nothing: this triangle alone is the case.
SOUP_LONG_EDGE = [(0.0, 0.0), (13.01171875, 51.56640625), (80.0, 1.0390625)]


def test_long_edge_center_decided_exactly_cpu():
    """The CPU's integer edge functions give the exact answer, (16, 59) included."""
    exact = exact_coverage(SOUP_LONG_EDGE)
    assert [16, 59] in exact
    assert np.argwhere(draw(_sliver_prep(SOUP_LONG_EDGE)).coverage).tolist() == exact


def test_llvmpipe_long_edge_miss_is_within_the_soup_allowance(gpu):
    """The same triangle on the GPU backend, in a fresh renderer and whatever ran before (it
    is not GL state: the same pixels after course renders, in new contexts, with
    RASTERLAB_THREADS=1). llvmpipe (Mesa 22.3) leaves (16, 59) empty, and that pixel only;
    the soup test's allowance (NEAR_EDGE) must excuse it, and nothing farther. A GPU with
    exact edge functions must give the exact answer."""
    got = np.argwhere(gpu_draw(gpu, _sliver_prep(SOUP_LONG_EDGE)).coverage).tolist()
    exact = exact_coverage(SOUP_LONG_EDGE)
    if "llvmpipe" not in gpu.renderer:
        assert got == exact
        return
    assert got == [p for p in exact if p != [16, 59]]
    pix, idx = np.asarray(SOUP_LONG_EDGE), np.array([[0, 1, 2]], np.int32)
    assert _near_an_edge(pix, idx, np.array([16]), np.array([59])).all()
