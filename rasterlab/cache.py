"""The per-process cache of parsed meshes and decoded textures.

A second ``prepare_scene`` of a scene (a second render in one process, the bench, a
notebook) reads no file again: :func:`load_mesh` and :func:`load_image` return what an
earlier call returned for the same file, as long as the file is unchanged. A file is
unchanged when its absolute path, size and modification time (``st_mtime_ns``) are the
same; for a mesh, the MTL files it read must be unchanged too. A changed file is read
again and replaces its entry. (An MTL file created after the OBJ was read, where there was
none, is not noticed; nor is a ``map_Kd`` image that appears later.)

``prepare_scene`` also keeps the arrays of the last ``MAX_PREPARED`` scenes whose meshes
are all files (:func:`get_prepared` / :func:`put_prepared`), so that a second render of an
unchanged scene costs only the draw: an entry holds only while every mesh and image it was
made from is still what :func:`load_mesh` / :func:`load_image` return (the same objects,
so the same unchanged files).

``RASTERLAB_CACHE=0`` in the environment turns the cache off (every call reads the file).
The cache keeps the last ``MAX_MESHES`` meshes and ``MAX_IMAGES`` images (least recently
used go first); :func:`clear` empties it. Cached arrays are read-only, so that no caller
can change what the next one gets.

This module's two dictionaries are the project's one deliberate module-level state: a
cache is state by nature; it is keyed so that it can never return what a fresh read would
not.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from rasterlab.mesh import Mesh

MAX_MESHES = 8
MAX_IMAGES = 32
MAX_PREPARED = 2

_Signature = tuple[str, int, int]  # absolute path, size, mtime_ns

_lock = threading.Lock()
_meshes: OrderedDict[tuple[str, str], tuple[tuple[_Signature, ...], Mesh]] = OrderedDict()
_images: OrderedDict[tuple[str, str], tuple[_Signature, np.ndarray]] = OrderedDict()
_prepared: OrderedDict[object, tuple[tuple, object]] = OrderedDict()


def enabled() -> bool:
    """False when ``RASTERLAB_CACHE=0`` (read at every call, so tests can flip it)."""
    return os.environ.get("RASTERLAB_CACHE", "1").strip() != "0"


@contextlib.contextmanager
def disabled() -> Iterator[None]:
    """The cache off (``RASTERLAB_CACHE=0``) inside the ``with`` block, as it was after
    it: what the bench uses to time first renders."""
    saved = os.environ.get("RASTERLAB_CACHE")
    os.environ["RASTERLAB_CACHE"] = "0"
    try:
        yield
    finally:
        if saved is None:
            del os.environ["RASTERLAB_CACHE"]
        else:
            os.environ["RASTERLAB_CACHE"] = saved


def clear() -> None:
    """Forget every cached mesh and image."""
    with _lock:
        _meshes.clear()
        _images.clear()
        _prepared.clear()


def _signature(path: str | os.PathLike[str]) -> _Signature | None:
    p = os.path.abspath(path)
    try:
        st = os.stat(p)
    except (OSError, ValueError):
        return None
    return (p, st.st_size, st.st_mtime_ns)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def load_mesh(path: str | os.PathLike[str], parser: str = "auto") -> Mesh:
    """:func:`rasterlab.io.obj.load_obj` through the cache."""
    from rasterlab.io import obj as objlib

    if not enabled():
        return objlib.load_obj(path, parser=parser)
    sig = _signature(path)
    if sig is None:  # missing or unreadable: the loader gives the error
        return objlib.load_obj(path, parser=parser)
    key = (sig[0], parser)
    with _lock:
        hit = _meshes.get(key)
    if hit is not None and hit[0][0] == sig and all(_signature(s[0]) == s for s in hit[0][1:]):
        with _lock:
            if key in _meshes:
                _meshes.move_to_end(key)
        return hit[1]
    mesh, mtl_paths = objlib.load_obj_and_sources(path, parser=parser)
    for a in (mesh.positions, mesh.uvs, mesh.normals, mesh.face_pos, mesh.face_uv,
              mesh.face_nrm, mesh.face_mat):
        _frozen(a)
    sigs = (sig, *(s for s in map(_signature, mtl_paths) if s is not None))
    _remember(_meshes, key, (sigs, mesh), MAX_MESHES)
    return mesh


def _remember(table: OrderedDict, key, value, limit: int) -> None:
    """``table[key] = value`` as its newest entry, the oldest dropped past ``limit``."""
    with _lock:
        table[key] = value
        table.move_to_end(key)
        while len(table) > limit:
            table.popitem(last=False)


def load_image(path: str | os.PathLike[str], what: str,
               loader: Callable[[Path, str], np.ndarray]) -> np.ndarray:
    """``loader(path, what)`` (an image reader such as ``prepare.load_texture``) through
    the cache, keyed by the file and ``what``."""
    if not enabled():
        return loader(Path(path), what)
    sig = _signature(path)
    if sig is None:
        return loader(Path(path), what)
    key = (sig[0], what)
    with _lock:
        hit = _images.get(key)
        if hit is not None and hit[0] == sig:
            _images.move_to_end(key)
            return hit[1]
    image = _frozen(loader(Path(path), what))
    _remember(_images, key, (sig, image), MAX_IMAGES)
    return image


def get_prepared(key: object):
    """What :func:`put_prepared` stored for ``key`` (a hashable scene), or None when there is
    none or one of the files it was made from has changed."""
    if not enabled():
        return None
    try:
        hash(key)
    except TypeError:
        return None
    with _lock:
        hit = _prepared.get(key)
    if hit is None:
        return None
    deps, value = hit
    try:
        valid = all(current() is made_from for current, made_from in deps)
    except Exception:  # a file gone or broken: prepare again, which reports it
        valid = False
    if not valid:
        with _lock:
            _prepared.pop(key, None)
        return None
    with _lock:
        if key in _prepared:
            _prepared.move_to_end(key)
    return value


def put_prepared(key: object, deps: tuple, value: object) -> None:
    """Keep ``value`` for ``key``; ``deps``: (current, made_from) pairs, ``current()``
    returning (through this cache) what ``made_from`` was read as."""
    if not enabled():
        return
    try:
        hash(key)
    except TypeError:
        return
    _remember(_prepared, key, (deps, value), MAX_PREPARED)
