"""rasterlab.distributed: render_views sharded over a dask LocalCluster (docs/distributed.md).

The cluster tests need dask.distributed (the ``dask`` extra); without it they are skipped,
unless ``RASTERLAB_REQUIRE_DASK=1`` (.ci/run), which turns the skip into a failure. The
missing-dask message and the argument checks need no dask.

The cluster (two worker processes of one thread each) is started once for the module; the
workers inherit this session's environment, NUMBA_CACHE_DIR included (tests/conftest.py),
and load the shipped kernels where they are fresh (else they compile, which is slow).
"""

from __future__ import annotations

import builtins
import dataclasses
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cpu_raster
from rasterlab import Camera, Image, Light, Scene, SceneObject, load_scene, shapes
from rasterlab.distributed import INSTALL_HINT, chunk_bounds, render_views_sharded
from rasterlab.errors import RasterlabError
from rasterlab.views import turntable

REPO = Path(__file__).resolve().parents[2]
FIELDS = ("color", "depth", "coverage", "object_id", "normal")
VIEWS = 8


def _distributed():
    """The distributed module; skip (or fail under RASTERLAB_REQUIRE_DASK=1) without it."""
    try:
        return importlib.import_module("distributed")
    except ImportError as e:
        if os.environ.get("RASTERLAB_REQUIRE_DASK", "") == "1":
            pytest.fail(f"RASTERLAB_REQUIRE_DASK=1 but dask.distributed is missing: {e}")
        pytest.skip(f"dask.distributed is not installed ({e}): pip install 'rasterlab[dask]'")


@pytest.fixture(scope="module")
def client():
    """A distributed.Client of a LocalCluster: 2 worker processes, 1 thread each."""
    distributed = _distributed()
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def memory_scene() -> Scene:
    """64 x 48: a uv sphere and a box, both in-memory Meshes, two lights."""
    return Scene(
        image=Image(64, 48, background=(10, 20, 30)),
        camera=Camera(eye=(0.5, 1.2, 3.5), target=(0.2, 0.0, 0.0), fov=50.0),
        lights=(Light(direction=(-0.3, -1.0, -0.5), ambient=0.1),
                Light(type="point", position=(2.0, 2.0, 2.0), color=(255, 200, 160))),
        objects=(SceneObject(mesh=shapes.uv_sphere(10, 16, 0.6), shading="phong",
                             color=(200, 120, 90), specular=(0.4, 0.4, 0.4)),
                 SceneObject(mesh=shapes.box(0.7), shading="gouraud", translate=(0.9, 0, 0),
                             rotate=(0.0, 30.0, 0.0), color=(90, 160, 220))))


def file_scene() -> Scene:
    """The demo scene (meshes and textures read from files by the workers), at 64 x 48."""
    scene = load_scene(None)
    return dataclasses.replace(scene, image=dataclasses.replace(scene.image, width=64,
                                                                height=48))


SCENES = {"memory": memory_scene, "file": file_scene}


@pytest.fixture(scope="module")
def reference():
    """name -> (scene, cameras, cpu_raster.render_views in this process)."""
    out = {}
    for name, make in SCENES.items():
        scene = make()
        cams = turntable(scene.camera, VIEWS)
        out[name] = (scene, cams, cpu_raster.render_views(scene, cams))
    return out


def assert_same_frames(got, want) -> None:
    assert len(got) == len(want)
    for k, (a, b) in enumerate(zip(got, want, strict=True)):
        for field in FIELDS:
            x, y = getattr(a, field), getattr(b, field)
            assert x.dtype == y.dtype and x.shape == y.shape, (k, field)
            assert np.array_equal(x, y), f"view {k}: {field} differs"


@pytest.mark.parametrize("chunks", [None, 1, 3, VIEWS])
@pytest.mark.parametrize("name", list(SCENES))
def test_sharded_frames_equal_one_process(client, reference, name, chunks):
    scene, cams, want = reference[name]
    got = render_views_sharded(client, scene, cams, chunks=chunks)
    assert_same_frames(got, want)


def test_the_gpu_backend_sharded_equals_its_one_process_frames(client, reference):
    """backend="gpu": each chunk in one GL context of its worker (llvmpipe here)."""
    from rasterlab.errors import GpuUnavailableError

    try:
        import gpu_ref

        scene, cams, _ = reference["memory"]
        want = gpu_ref.render_views(scene, cams)
    except (GpuUnavailableError, ImportError) as e:
        if os.environ.get("RASTERLAB_REQUIRE_GPU", "") == "1":
            pytest.fail(f"RASTERLAB_REQUIRE_GPU=1 but the GPU backend is unavailable: {e}")
        pytest.skip(f"GPU backend unavailable: {e}")
    assert_same_frames(render_views_sharded(client, scene, cams, backend="gpu", chunks=3),
                       want)


def test_the_views_differ_so_the_order_is_checked(reference):
    for _, _, frames in reference.values():
        assert frames[0].coverage.any()
        for a, b in zip(frames, frames[1:], strict=False):
            assert not np.array_equal(a.color, b.color)


def test_maps_false_and_a_list_of_cameras(client, reference):
    scene, cams, _ = reference["memory"]
    want = cpu_raster.render_views(scene, cams[:3], maps=False)
    got = render_views_sharded(client, scene, list(cams[:3]), chunks=2, maps=False)
    assert [f.color.tobytes() for f in got] == [f.color.tobytes() for f in want]
    assert [f.object_id is None for f in got] == [f.object_id is None for f in want]


def test_no_cameras_is_no_frames(client, reference):
    scene, _, _ = reference["memory"]
    assert render_views_sharded(client, scene, []) == []


def test_a_workers_error_is_raised_by_the_call(client, tmp_path):
    missing = tmp_path / "missing.obj"
    scene = Scene(image=Image(16, 12), objects=(SceneObject(mesh=missing),))
    with pytest.raises(RasterlabError, match="missing.obj"):
        render_views_sharded(client, scene, turntable(scene.camera, 2))


BAD_CALLS = {
    "one camera, not a sequence": (dict(cameras=Camera()), "sequence of Camera"),
    "not a camera": (dict(cameras=[Camera(), "front"]), r"cameras\[1\] must be a Camera"),
    "eye on target": (dict(cameras=[Camera(), Camera(eye=(0, 0, 0))]), r"cameras\[1\]"),
    "chunks 0": (dict(chunks=0), "chunks must be an integer >= 1"),
    "chunks float": (dict(chunks=2.0), "chunks must be an integer >= 1"),
    "backend": (dict(backend="vulkan"), "backend must be one of cpu, gpu"),
    "scene": (dict(scene="demo.toml"), "scene must be a rasterlab Scene"),
}


@pytest.mark.parametrize("case", list(BAD_CALLS))
def test_bad_arguments_raise_before_anything_is_submitted(client, monkeypatch, case):
    calls = []
    monkeypatch.setattr(client, "submit", lambda *a, **k: calls.append("submit"))
    monkeypatch.setattr(client, "scatter", lambda *a, **k: calls.append("scatter"))
    kwargs, message = BAD_CALLS[case]
    args = dict(scene=memory_scene(), cameras=turntable(Camera(), 2)) | kwargs
    with pytest.raises(RasterlabError, match=message):
        render_views_sharded(client, args.pop("scene"), args.pop("cameras"), **args)
    assert calls == []


def test_a_client_that_is_not_a_client(client):
    del client  # only for the skip: the check needs distributed
    with pytest.raises(RasterlabError, match="client must be a distributed.Client"):
        render_views_sharded("tcp://127.0.0.1:8786", memory_scene(), [Camera()])


def test_without_dask_the_error_says_how_to_install_it(monkeypatch):
    real_import = builtins.__import__

    def no_dask(name, *args, **kwargs):
        if name.split(".")[0] in ("distributed", "dask"):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    with pytest.raises(RasterlabError) as info:
        render_views_sharded(object(), memory_scene(), [Camera()])
    assert INSTALL_HINT == "pip install 'rasterlab[dask]'"
    assert INSTALL_HINT in str(info.value) and "dask.distributed" in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("count", "chunks", "want"), [
    (8, 1, [(0, 8)]),
    (8, 3, [(0, 3), (3, 6), (6, 8)]),
    (8, 8, [(k, k + 1) for k in range(8)]),
    (3, 5, [(0, 1), (1, 2), (2, 3)]),
    (0, 2, []),
])
def test_chunk_bounds_are_contiguous_and_even(count, chunks, want):
    assert chunk_bounds(count, chunks) == want


def test_importing_the_module_loads_neither_dask_nor_a_backend():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p))
    code = ("import json, sys\nimport rasterlab.distributed\n"
            "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120, check=True).stdout
    loaded = set(json.loads(out.splitlines()[-1]))
    assert not loaded & {"dask", "distributed", "numba", "moderngl", "cpu_raster", "gpu_ref"}


def test_the_default_is_one_chunk_per_worker(client, reference, monkeypatch):
    """chunks=None: one task per worker the client sees (2 here), each a contiguous half."""
    scene, cams, want = reference["memory"]
    submitted = []
    real = client.submit

    def counting(fn, *args, **kw):
        submitted.append(len(args[1]))  # the chunk's cameras
        return real(fn, *args, **kw)

    monkeypatch.setattr(client, "submit", counting)
    assert_same_frames(render_views_sharded(client, scene, cams), want)
    assert len(client.nthreads()) == 2 and submitted == [VIEWS // 2, VIEWS // 2]
