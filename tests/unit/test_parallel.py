"""Parallel rendering gives the same bytes for any split of the work and any number of
threads (raster.rasterize: interleaved row bands, each walking the triangles in submission
order; fragment.shade_pixels: interleaved bands of rows; threads.run_parts runs them)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from cpu_raster.render import draw
from cpu_raster.threads import THREADS_ENV, run_parts, thread_count
from rasterlab.errors import RasterlabError
from rasterlab.prepare import prepare_scene
from rasterlab.scene import Camera, Light, RenderSettings, SceneObject
from rasterlab.shapes import grid_plane, uv_sphere
from tests.helpers import make_scene, texture_file, visibility


@pytest.fixture(scope="module")
def busy_prepared(tmp_path_factory):
    """Many overlapping triangles: spheres in each other, a textured floor reaching behind
    the camera (near clipping), two coplanar walls (depth ties), odd image size."""
    tmp = tmp_path_factory.mktemp("tex")
    rng = np.random.default_rng(4)
    tex = texture_file(tmp, rng.integers(0, 256, (8, 8, 3), dtype=np.uint8))
    objs = [
        SceneObject(mesh=uv_sphere(32, 64), shading="phong", color=(250, 200, 150)),
        SceneObject(
            mesh=uv_sphere(16, 32),
            shading="gouraud",
            translate=(0.6, 0.2, 0.3),
            scale=(0.7, 0.7, 0.7),
            texture=tex,
        ),
        SceneObject(
            mesh=uv_sphere(12, 24),
            shading="flat",
            translate=(-0.7, -0.2, 0.5),
            scale=(0.6, 0.9, 0.6),
            rotate=(10.0, 20.0, 30.0),
        ),
        SceneObject(
            mesh=grid_plane(8, 8, (14.0, 14.0), uv_repeat=3.0),
            shading="phong",
            translate=(0.0, -0.8, 0.0),
            rotate=(-90.0, 0.0, 0.0),
            texture=tex,
        ),
        SceneObject(
            mesh=grid_plane(4, 4, (5.0, 3.0)),
            translate=(0.0, 0.5, -1.5),
            color=(0, 0, 255),
            shading="flat",
        ),
        SceneObject(
            mesh=grid_plane(4, 4, (5.0, 3.0)),
            translate=(0.0, 0.5, -1.5),
            color=(255, 0, 0),
            shading="flat",
        ),
    ]
    scene = make_scene(
        objs,
        101,
        75,
        camera=Camera(eye=(0.3, 0.4, 4.0), fov=60.0, near=0.5, far=30.0),
        light=Light(direction=(-0.4, -1.0, -0.6), ambient=0.15),
        render=RenderSettings(filter="bilinear", cull="back"),
    )
    return prepare_scene(scene)


def test_scene_is_busy(busy_prepared):
    prep = busy_prepared
    owner, _, n_cut = visibility(prep, nbands=1)
    assert len(prep.world) > 5000
    assert n_cut > 0, "some triangles must be cut by the near plane"
    drawn = owner >= 0
    assert drawn.mean() > 0.5
    # several objects are visible
    assert len(np.unique(prep.tri_object[owner[drawn]])) >= 4


@pytest.mark.parametrize("nbands", [2, 3, 7, 50])
def test_bands_give_identical_bytes(busy_prepared, nbands):
    ref = draw(busy_prepared, nbands=1)
    got = draw(busy_prepared, nbands=nbands)
    np.testing.assert_array_equal(got.color, ref.color)
    np.testing.assert_array_equal(got.depth.view(np.uint32), ref.depth.view(np.uint32))
    np.testing.assert_array_equal(got.coverage, ref.coverage)
    ids1, z1, _ = visibility(busy_prepared, nbands=1)
    idsn, zn, _ = visibility(busy_prepared, nbands=nbands)
    np.testing.assert_array_equal(idsn, ids1)
    np.testing.assert_array_equal(zn.view(np.uint32), z1.view(np.uint32))


@pytest.mark.parametrize("threads", ["2", "3", "4"])
def test_thread_count_does_not_change_the_bytes(busy_prepared, monkeypatch, threads):
    """One thread against 2, 3 and 4, set explicitly (the default is the number of CPUs,
    which may be any of them, so it is not the reference)."""
    from cpu_raster.threads import Workers

    monkeypatch.setenv(THREADS_ENV, "1")
    assert thread_count() == 1
    single = draw(busy_prepared)
    monkeypatch.setenv(THREADS_ENV, threads)
    assert thread_count() == int(threads)
    with Workers() as workers:
        assert workers.threads == int(threads)
    other = draw(busy_prepared)
    np.testing.assert_array_equal(other.color, single.color)
    np.testing.assert_array_equal(other.depth.view(np.uint32), single.depth.view(np.uint32))
    np.testing.assert_array_equal(other.coverage, single.coverage)


def test_parts_run_on_several_threads(monkeypatch):
    monkeypatch.setenv(THREADS_ENV, "3")
    seen: dict[int, int] = {}
    barrier = threading.Barrier(3, timeout=10)

    def kernel(part, parts, out):
        assert parts == 6
        if part < 3:
            barrier.wait()  # only passes if three parts run at once
        seen[part] = threading.get_ident()
        out[part] = part * 10

    out = np.zeros(6, np.int64)
    run_parts(kernel, 6, out)
    assert out.tolist() == [0, 10, 20, 30, 40, 50]
    assert len(set(seen.values())) == 3


def test_a_failing_part_raises(monkeypatch):
    monkeypatch.setenv(THREADS_ENV, "2")

    def kernel(part, parts):
        if part == 1:
            raise ZeroDivisionError("part 1")

    with pytest.raises(ZeroDivisionError, match="part 1"):
        run_parts(kernel, 2)


@pytest.mark.parametrize("value", ["0", "-2", "two", "1.5"])
def test_bad_thread_count_is_a_user_error(monkeypatch, value):
    monkeypatch.setenv(THREADS_ENV, value)
    with pytest.raises(RasterlabError, match=THREADS_ENV):
        thread_count()
    # the core's numpy work and the OBJ fast path read the same variable the same way
    from rasterlab import mesh as meshlib
    from rasterlab.io import obj_fast

    with pytest.raises(RasterlabError, match=THREADS_ENV):
        meshlib.face_normals_indexed(np.zeros((3, 3)), np.zeros((1, 3), np.int64))
    with pytest.raises(RasterlabError, match=THREADS_ENV):
        obj_fast.scan_bytes(b"v 0 0 0\n" * (obj_fast.SERIAL_BYTES // 8 + 1) + b"f 1 1 1\n")


def test_coplanar_tie_is_decided_by_submission_order(busy_prepared):
    # the blue wall comes first; where the walls are the visible surface, blue stays
    frame = draw(busy_prepared, nbands=3)
    r, g, b = (frame.color[..., k].astype(int) for k in range(3))
    blue = (r == 0) & (g == 0) & (b > 0)
    red_only = (r > 0) & (g == 0) & (b == 0)
    assert blue.sum() > 50
    assert red_only.sum() == 0


def test_sub_triangles_past_the_reserve_give_the_same_bytes(busy_prepared, monkeypatch):
    """More sub-triangles than SUB_RESERVE rows: the arrays are grown by a copy instead."""
    from cpu_raster import raster

    ref = draw(busy_prepared)
    setup = raster.setup_triangles(busy_prepared.world, busy_prepared.view_proj,
                                   busy_prepared.width, busy_prepared.height, True)
    n_sub = len(setup.tri) - setup.n_main
    assert 0 < n_sub
    monkeypatch.setattr(raster, "SUB_RESERVE", n_sub - 1)
    got = draw(busy_prepared)
    np.testing.assert_array_equal(got.color, ref.color)
    np.testing.assert_array_equal(got.depth.view(np.uint32), ref.depth.view(np.uint32))


def test_setup_keeps_only_rows_that_can_cover_a_pixel(busy_prepared):
    """Culled, dropped and empty triangles get no row; every row knows its triangle."""
    from cpu_raster import raster

    prep = busy_prepared
    setup = raster.setup_triangles(prep.world, prep.view_proj, prep.width, prep.height, True)
    f = setup.n_main
    rows = np.concatenate([np.arange(s, s + c) for s, c in
                           zip(setup.run_start, setup.run_count, strict=True)])
    assert 0 < len(rows) < f  # the spheres' back faces are culled
    tri = setup.tri[rows]
    assert np.all(np.diff(tri) > 0), "rows keep submission order"
    stand_in = setup.area[rows] == 0
    np.testing.assert_array_equal(np.sort(tri[stand_in]), np.flatnonzero(setup.status == 2))
    drawn = rows[~stand_in]
    box = setup.bbox[drawn]
    assert np.all((box[:, 0] <= box[:, 1]) & (box[:, 2] <= box[:, 3]))
    assert np.all(setup.status[setup.tri[drawn]] == 0)
    # sub-triangle rows point back at the cut triangles
    assert np.all(setup.status[setup.tri[f:]] == 2)


@pytest.mark.parametrize("cull_back", [True, False])
def test_setup_from_shared_vertices_is_the_setup_from_corners(busy_prepared, cull_back):
    """Setting up each shared vertex once (positions + corner_index) gives exactly the
    rows, statuses and sub-triangles of setting up every corner of every triangle: here
    with near-plane cuts, several objects, culling on and off."""
    from cpu_raster import raster

    prep = busy_prepared
    assert np.array_equal(prep.positions[prep.corner_index], prep.world)
    args = (prep.world, prep.view_proj, prep.width, prep.height, cull_back)
    a = raster.setup_triangles(*args)
    b = raster.setup_triangles(*args, positions=prep.positions, corners=prep.corner_index)
    assert np.any(a.status == 2)  # the floor is cut by the near plane
    for name in ("status", "run_start", "run_count", "sub_first", "sub_count", "bary"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)
    runs = zip(a.run_start, a.run_count, strict=True)
    rows = np.concatenate([np.arange(s, s + c) for s, c in runs]
                          + [np.arange(a.n_main, len(a.tri))])
    for name in ("area", "tri"):
        np.testing.assert_array_equal(getattr(b, name)[rows], getattr(a, name)[rows],
                                      err_msg=name)
    drawn = rows[a.area[rows] != 0]  # a stand-in row (area 0) has nothing else written
    for name in ("x", "y", "z", "invw", "bbox", "flip"):
        np.testing.assert_array_equal(getattr(b, name)[drawn], getattr(a, name)[drawn],
                                      err_msg=name)


def test_a_copy_with_other_corners_is_drawn_from_its_corners(busy_prepared):
    """``with_world`` makes a Prepared of the same triangles moved, drawn from its new
    corners; a copy whose corner_index does not fit its corners cannot be made."""
    import dataclasses

    from tests.helpers import subset

    prep = busy_prepared
    keep = np.arange(0, len(prep.world), 2)
    proper = subset(prep, keep)
    with pytest.raises(ValueError, match="with_world"):
        dataclasses.replace(proper, corner_index=prep.corner_index)  # other length
    with pytest.raises(ValueError, match="together"):
        dataclasses.replace(proper, positions=None)
    moved = prep.with_world(prep.world + np.float32(0.25))
    assert moved.positions is None and moved.corner_index is None
    assert moved.objects is prep.objects and moved.normals is prep.normals
    ref_moved = draw(dataclasses.replace(moved, world=np.ascontiguousarray(
        prep.positions[prep.corner_index] + np.float32(0.25)))).color
    np.testing.assert_array_equal(draw(moved).color, ref_moved)
    assert not np.array_equal(ref_moved, draw(prep).color)
    with pytest.raises(ValueError, match="expected"):
        prep.with_world(prep.world[:3])


def test_workers_are_reused_across_stages(monkeypatch):
    """One Workers object serves several run_parts calls (a draw's three stages) with the
    same threads, and its parts still cover every index exactly once."""
    from cpu_raster.threads import Workers

    monkeypatch.setenv(THREADS_ENV, "2")
    barrier = threading.Barrier(2, timeout=10)
    used: list[set[threading.Thread]] = []
    with Workers() as workers:
        for _ in range(3):
            seen: set[threading.Thread] = set()
            out = np.zeros(16, np.int64)

            def kernel(part, parts, out, seen=seen):
                if part < 2:
                    barrier.wait()  # parts 0 and 1 run at once: both threads take part
                seen.add(threading.current_thread())
                out[part] += 1

            run_parts(kernel, 16, out, workers=workers)
            assert out.tolist() == [1] * 16
            used.append(seen - {threading.current_thread()})
    # the same worker thread (the same Thread object, kept alive here) every time
    assert len(used[0]) == 1
    assert used[0] == used[1] == used[2]
