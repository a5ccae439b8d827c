"""rasterlab.cache: parsed meshes and decoded textures kept per process, keyed by path, size
and mtime; a changed file (or a changed MTL of a mesh) is read again; RASTERLAB_CACHE=0."""

from __future__ import annotations

import os

import numpy as np
import pytest
from PIL import Image

from rasterlab import cache
from rasterlab.prepare import load_texture

TRI = "mtllib m.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


@pytest.fixture(autouse=True)
def _fresh(monkeypatch):
    monkeypatch.delenv("RASTERLAB_CACHE", raising=False)
    cache.clear()
    yield
    cache.clear()


def _touch_later(path, seconds: int = 5) -> None:
    st = os.stat(path)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + seconds * 10**9))


def test_same_file_gives_the_same_mesh(tmp_path):
    p = tmp_path / "t.obj"
    p.write_text(TRI)
    a = cache.load_mesh(p)
    assert cache.load_mesh(p) is a
    assert cache.load_mesh(str(p)) is a


def test_changed_file_is_read_again(tmp_path):
    p = tmp_path / "t.obj"
    p.write_text(TRI)
    a = cache.load_mesh(p)
    p.write_text(TRI.replace("v 1 0 0", "v 2 0 0"))  # same size, new mtime
    _touch_later(p)
    b = cache.load_mesh(p)
    assert b is not a and b.positions[1, 0] == 2.0
    p.write_text(TRI + "v 5 5 5\n")  # another size
    c = cache.load_mesh(p)
    assert c is not b and len(c.positions) == 4
    assert cache.load_mesh(p) is c


def test_changed_mtl_is_read_again(tmp_path):
    p = tmp_path / "t.obj"
    p.write_text(TRI)
    mtl = tmp_path / "m.mtl"
    mtl.write_text("newmtl red\nKd 1 0 0\n")
    a = cache.load_mesh(p)
    assert a.materials[0].kd == (1.0, 0.0, 0.0)
    mtl.write_text("newmtl red\nKd 0 1 0\n")
    _touch_later(mtl)
    b = cache.load_mesh(p)
    assert b is not a and b.materials[0].kd == (0.0, 1.0, 0.0)


def test_cache_off(tmp_path, monkeypatch):
    p = tmp_path / "t.obj"
    p.write_text(TRI)
    monkeypatch.setenv("RASTERLAB_CACHE", "0")
    a = cache.load_mesh(p)
    b = cache.load_mesh(p)
    assert a is not b
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.positions.flags.writeable  # not frozen: nobody else holds it


def test_cached_arrays_are_read_only(tmp_path):
    p = tmp_path / "t.obj"
    p.write_text(TRI)
    mesh = cache.load_mesh(p)
    with pytest.raises(ValueError):
        mesh.positions[0, 0] = 9.0


def test_images_cached_and_invalidated(tmp_path):
    p = tmp_path / "t.png"
    Image.fromarray(np.zeros((2, 3, 3), np.uint8)).save(p)
    a = cache.load_image(p, "texture", load_texture)
    assert cache.load_image(p, "texture", load_texture) is a
    assert not a.flags.writeable
    Image.fromarray(np.full((2, 3, 3), 200, np.uint8)).save(p)
    _touch_later(p)
    b = cache.load_image(p, "texture", load_texture)
    assert b is not a and int(b[0, 0, 0]) == 200


def test_errors_are_not_cached(tmp_path):
    from rasterlab.errors import RasterlabError

    p = tmp_path / "t.obj"
    p.write_text("v 0 0 0\nf 1 2 3\n")
    with pytest.raises(RasterlabError):
        cache.load_mesh(p)
    p.write_text(TRI.replace("mtllib m.mtl\nusemtl red\n", "") + "# fixed\n")
    assert len(cache.load_mesh(p).face_pos) == 1


def test_prepare_scene_twice_reads_the_mesh_once(tmp_path, monkeypatch):
    from rasterlab.io import obj as objlib
    from rasterlab.prepare import prepare_scene
    from rasterlab.scene import load_scene

    p = tmp_path / "t.obj"
    p.write_text(TRI.replace("mtllib m.mtl\nusemtl red\n", ""))
    calls = []
    real = objlib.load_obj_and_sources
    monkeypatch.setattr(objlib, "load_obj_and_sources",
                        lambda *a, **k: calls.append(a) or real(*a, **k))
    first = prepare_scene(load_scene(p))
    second = prepare_scene(load_scene(p))
    assert len(calls) == 1
    assert first.world.tobytes() == second.world.tobytes()


def _textured_scene(tmp_path):
    from rasterlab.scene import load_scene

    obj = tmp_path / "t.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    tex = tmp_path / "t.png"
    Image.fromarray(np.full((2, 2, 3), 10, np.uint8)).save(tex)
    scene_file = tmp_path / "s.toml"
    scene_file.write_text('[[object]]\nmesh = "t.obj"\ntexture = "t.png"\n')
    return load_scene(scene_file), tex


def test_prepared_scene_kept_until_a_file_changes(tmp_path):
    from rasterlab.prepare import prepare_scene

    scene, tex = _textured_scene(tmp_path)
    first = prepare_scene(scene)
    assert prepare_scene(scene) is first  # a second render costs only the draw
    assert not first.world.flags.writeable
    Image.fromarray(np.full((2, 2, 3), 99, np.uint8)).save(tex)
    _touch_later(tex)
    second = prepare_scene(scene)
    assert second is not first
    assert int(second.objects[0].texture[0, 0, 0]) == 99
    assert second.world.tobytes() == first.world.tobytes()


def test_prepared_scene_not_kept_for_in_memory_meshes_or_when_off(tmp_path, monkeypatch):
    import dataclasses

    from rasterlab.prepare import prepare_scene
    from rasterlab.shapes import grid_plane

    scene, _ = _textured_scene(tmp_path)
    in_memory = dataclasses.replace(scene, objects=(
        dataclasses.replace(scene.objects[0], mesh=grid_plane(1, 1)),))
    assert prepare_scene(in_memory) is not prepare_scene(in_memory)  # its arrays may change
    monkeypatch.setenv("RASTERLAB_CACHE", "0")
    a = prepare_scene(scene)
    assert prepare_scene(scene) is not a



def _counting_loader(monkeypatch):
    from rasterlab.io import obj as objlib

    reads: list[str] = []
    real = objlib.load_obj_and_sources
    monkeypatch.setattr(objlib, "load_obj_and_sources",
                        lambda path, *a, **k: reads.append(os.path.basename(path))
                        or real(path, *a, **k))
    return reads


def test_mesh_cache_evicts_the_least_recently_used(tmp_path, monkeypatch):
    """MAX_MESHES + 1 files: the one used longest ago goes (f1: f0 was used again just
    before f8 came), the others stay (no file is read again); f1 is then read again."""
    reads = _counting_loader(monkeypatch)
    n = cache.MAX_MESHES
    paths = [tmp_path / f"f{k}.obj" for k in range(n + 1)]
    for p in paths:
        p.write_text(TRI.replace("mtllib m.mtl\nusemtl red\n", ""))
    first = [cache.load_mesh(p) for p in paths[:n]]
    assert cache.load_mesh(paths[0]) is first[0]  # a hit: f0 is now the newest
    cache.load_mesh(paths[n])
    assert reads == [f"f{k}.obj" for k in range(n + 1)]
    for k in [0] + list(range(2, n)):
        assert cache.load_mesh(paths[k]) is first[k], k
    cache.load_mesh(paths[n])
    assert len(reads) == n + 1  # every one of them a hit
    assert cache.load_mesh(paths[1]) is not first[1]
    assert reads[n + 1:] == ["f1.obj"]


def test_image_cache_evicts_the_least_recently_used(tmp_path):
    """The same for MAX_IMAGES + 1 images, counted by the loader's calls."""
    n = cache.MAX_IMAGES
    reads: list[str] = []

    def loader(path, what):
        reads.append(path.name)
        return load_texture(path, what)

    paths = [tmp_path / f"i{k}.png" for k in range(n + 1)]
    for k, p in enumerate(paths):
        Image.fromarray(np.full((1, 1, 3), k, np.uint8)).save(p)
    first = [cache.load_image(p, "texture", loader) for p in paths[:n]]
    assert cache.load_image(paths[0], "texture", loader) is first[0]
    cache.load_image(paths[n], "texture", loader)
    assert len(reads) == n + 1
    for k in [0] + list(range(2, n)):
        assert cache.load_image(paths[k], "texture", loader) is first[k], k
    cache.load_image(paths[n], "texture", loader)
    assert len(reads) == n + 1
    assert int(cache.load_image(paths[1], "texture", loader)[0, 0, 0]) == 1
    assert reads[n + 1:] == ["i1.png"]


def test_prepared_cache_keeps_the_last_two_used():
    """put a, put b, get a, put c: b (used longest ago) is gone, a and c are kept."""
    assert cache.MAX_PREPARED == 2
    values = {k: object() for k in "abc"}
    cache.put_prepared("a", (), values["a"])
    cache.put_prepared("b", (), values["b"])
    assert cache.get_prepared("a") is values["a"]
    cache.put_prepared("c", (), values["c"])
    assert cache.get_prepared("b") is None
    assert cache.get_prepared("a") is values["a"] and cache.get_prepared("c") is values["c"]


def test_every_prepared_array_is_read_only(tmp_path):
    """Every numpy array of a Prepared and of its objects, cached or not, given writeable
    or not, is read-only; the caller's own arrays keep their flags."""
    import dataclasses

    from rasterlab.prepare import Prepared, PreparedObject, prepare_scene

    scene, _ = _textured_scene(tmp_path)
    prep = prepare_scene(scene)
    mine = np.zeros_like(prep.world)
    colour = np.ones(3, np.float32)
    copy = dataclasses.replace(prep, world=mine, objects=(
        dataclasses.replace(prep.objects[0], color=colour),))
    assert mine.flags.writeable and colour.flags.writeable
    n = 0
    for p, cls in ((prep, Prepared), (copy, Prepared), *((o, PreparedObject)
                                                          for o in copy.objects)):
        for f in dataclasses.fields(cls):
            value = getattr(p, f.name)
            if isinstance(value, np.ndarray):
                n += 1
                assert not value.flags.writeable, f.name
    assert n >= 2 * 12 + 4
    with pytest.raises(ValueError):
        copy.world[0, 0, 0] = 1.0


@pytest.mark.parametrize("before", [None, "1"])
def test_disabled_turns_the_cache_off_and_back_as_it_was(monkeypatch, before):
    if before is None:
        monkeypatch.delenv("RASTERLAB_CACHE", raising=False)
    else:
        monkeypatch.setenv("RASTERLAB_CACHE", before)
    with cache.disabled():
        assert os.environ["RASTERLAB_CACHE"] == "0" and not cache.enabled()
    assert os.environ.get("RASTERLAB_CACHE") == before and cache.enabled()
