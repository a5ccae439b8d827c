"""``rasterlab variants SCENE -o VARIANTS.npz``: the catalogue of a scene rendered once.

:class:`VariantSet` holds every variant of explain (docs/explain.md: the correct render,
each mistake, each pair; a scene under "opengl" has only its correct render) as distinct
pictures: ``picture_of[k]`` is the picture of the bit set ``bits[k]``; variants with the
very same bytes share one picture.

VARIANTS.npz (numpy's zip of .npy members, stored uncompressed so that each picture is
memory-mapped, not read, when it is loaded: a batch of any size keeps only the pages
the comparisons touch): ``meta`` (a JSON string: format, scene size and background,
conventions, the digest of the scene and of every file it reads), ``bits``,
``picture_of`` and ``picture_0000`` ... (H, W, 3) uint8, row 0 at the top. Loading it for
a scene recomputes the digest: another scene, or a file changed since, is one
RasterlabError naming what changed (exit 2).
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
import sys
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rasterlab.course.catalogue import MISTAKES, variant_list
from rasterlab.errors import RasterlabError

FORMAT = 1
Progress = Callable[[int, int], None]  # (done, total), e.g. a ProgressBar


# ------------------------------------------------------------------------- digest


def scene_files(scene) -> list[tuple[str, Path]]:
    """(role, path) of every file the scene reads: the scene file, each object's mesh
    and texture (under "opengl" also its normal map, and the MTL files and map_Kd images
    its OBJ names; under "course" no MTL is read)."""
    from rasterlab.mesh import Mesh

    files: list[tuple[str, Path]] = []
    if scene.source is not None:
        files.append(("scene", Path(scene.source)))
    course = scene.render.conventions == "course"
    for k, obj in enumerate(scene.objects, start=1):
        if not isinstance(obj.mesh, Mesh):
            files.append((f"[[object]] #{k} mesh", Path(obj.mesh)))
            if not course:
                from rasterlab.io.obj import load_obj_and_sources

                mesh, mtls = load_obj_and_sources(obj.mesh)
                files += [(f"[[object]] #{k} material library", p) for p in mtls]
                if obj.texture is None and obj.use_mtl_texture and mesh.texture_path:
                    if Path(mesh.texture_path).is_file():
                        files.append((f"[[object]] #{k} map_Kd", Path(mesh.texture_path)))
        if obj.texture is not None:
            files.append((f"[[object]] #{k} texture", Path(obj.texture)))
        normal_map = getattr(obj, "normal_map", None)
        if normal_map is not None and not course:
            files.append((f"[[object]] #{k} normal map", Path(normal_map)))
    return files


def _sha(path: Path) -> str:
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
    except OSError as e:
        raise RasterlabError(f"cannot read: {e.strerror or e}", file=path) from None
    return h.hexdigest()


def scene_digest(scene) -> dict[str, Any]:
    """{"digest": hex, "files": {role: {"name", "sha256"}}} over the catalogue, the
    format and every file of :func:`scene_files` (not their folders: a moved folder
    keeps its variants)."""
    files = {role: {"name": p.name, "sha256": _sha(p)} for role, p in scene_files(scene)}
    whole = json.dumps({"format": FORMAT, "catalogue": MISTAKES, "files": files},
                       sort_keys=True)
    return {"digest": hashlib.sha256(whole.encode()).hexdigest(), "files": files}


# ------------------------------------------------------------------------- the set


@dataclass
class VariantSet:
    """The variants of one scene as distinct pictures (see the module docstring)."""

    width: int
    height: int
    background: tuple[int, int, int]
    conventions: str
    bits: np.ndarray        # (V,) int64, variant_list() order (or [0])
    picture_of: np.ndarray  # (V,) int64
    pictures: list[np.ndarray]  # P (H, W, 3) uint8 arrays (in memory or memory maps)
    digest: dict[str, Any]
    source: Path | None = None  # the VARIANTS.npz it was read from

    def __post_init__(self) -> None:
        self._index = {int(b): int(p) for b, p in zip(self.bits, self.picture_of,
                                                       strict=True)}

    def image(self, bits: int) -> np.ndarray:
        """The picture of one variant (a bit set)."""
        return self.pictures[self._index[int(bits)]]

    def picture_index(self, bits: int) -> int:
        return self._index[int(bits)]

    @property
    def correct(self) -> np.ndarray:
        return self.image(0)

    def members(self) -> list[list[int]]:
        """For each picture, the bit sets of its variants (variant order)."""
        out: list[list[int]] = [[] for _ in self.pictures]
        for b, p in zip(self.bits.tolist(), self.picture_of.tolist(), strict=True):
            out[p].append(b)
        return out


def from_images(scene, images: Iterator[tuple[int, np.ndarray]],
                digest: dict[str, Any] | None = None) -> VariantSet:
    """A VariantSet of (bits, picture) pairs, pictures deduplicated by their bytes."""
    seen: dict[bytes, int] = {}
    pictures: list[np.ndarray] = []
    bits, picture_of = [], []
    for b, image in images:
        key = hashlib.blake2b(np.ascontiguousarray(image).tobytes(), digest_size=16).digest()
        if key not in seen:
            seen[key] = len(pictures)
            pictures.append(np.ascontiguousarray(image, np.uint8))
        bits.append(int(b))
        picture_of.append(seen[key])
    return VariantSet(scene.image.width, scene.image.height,
                      tuple(int(c) for c in scene.image.background),
                      scene.render.conventions, np.asarray(bits, np.int64),
                      np.asarray(picture_of, np.int64), pictures,
                      digest if digest is not None else scene_digest(scene))


def say_if_compiling(scene, who: str) -> None:
    """One line on stderr when rendering ``scene``'s variants will first compile the
    course kernels (a course scene, and the kernels not in the install's or numba's
    cache: pip install leaves them to their first use)."""
    if scene.render.conventions != "course":
        return
    from cpu_raster.warmup import kernels_cached

    if not kernels_cached(course=True):
        print(f"{who}: compiling the course kernels (once, on their first use; about 10 s)",
              file=sys.stderr, flush=True)


def render_variants(scene, progress: Progress | None = None, renderer=None) -> VariantSet:
    """Render every variant of ``scene`` (``renderer``: a CourseVariants-like object
    with ``each(bit_sets)``, made here when None)."""
    if scene.render.conventions != "course":
        from cpu_raster import render

        return from_images(scene, iter([(0, render(scene).color)]))
    if renderer is None:
        from rasterlab.grading.renderer import CourseVariants

        renderer = CourseVariants(scene)
    bit_sets = variant_list()
    n = len(bit_sets)

    def each():
        for k, (b, image) in enumerate(renderer.each(bit_sets), start=1):
            if progress is not None:
                progress(k, n)
            yield b, image

    return from_images(scene, each())


# ------------------------------------------------------------------------- the file


def _write_member(zf: zipfile.ZipFile, name: str, array: np.ndarray) -> None:
    with zf.open(name + ".npy", "w", force_zip64=True) as f:
        np.lib.format.write_array(f, np.ascontiguousarray(array), allow_pickle=False)


def save_variants(vs: VariantSet, path: str | os.PathLike) -> Path:
    """Write VARIANTS.npz (uncompressed, atomically)."""
    from rasterlab.atomic import write_atomic

    meta = {"format": FORMAT, "width": vs.width, "height": vs.height,
            "background": list(vs.background), "conventions": vs.conventions,
            "pictures": len(vs.pictures), "digest": vs.digest["digest"],
            "files": vs.digest["files"]}

    def write(f) -> None:
        with zipfile.ZipFile(f, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
            _write_member(zf, "meta", np.array(json.dumps(meta)))
            _write_member(zf, "bits", vs.bits)
            _write_member(zf, "picture_of", vs.picture_of)
            for k, picture in enumerate(vs.pictures):
                _write_member(zf, f"picture_{k:04d}", picture)

    return write_atomic(path, write, "variants file")


def _member(path: Path, zf: zipfile.ZipFile, name: str, mmap: bool) -> np.ndarray:
    info = zf.getinfo(name + ".npy")
    if info.compress_type != zipfile.ZIP_STORED or not mmap:
        with zf.open(info) as f:
            return np.lib.format.read_array(f, allow_pickle=False)
    with open(path, "rb") as f:
        f.seek(info.header_offset)
        local = f.read(30)
        n, m = struct.unpack("<HH", local[26:30])
        f.seek(info.header_offset + 30 + n + m)
        version = np.lib.format.read_magic(f)
        read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                       else np.lib.format.read_array_header_2_0)
        shape, fortran, dtype = read_header(f)
        offset = f.tell()
    if fortran or dtype.hasobject:
        raise ValueError("unexpected array layout")
    return np.memmap(path, dtype=dtype, mode="r", offset=offset, shape=shape)


def read_variants(path: str | os.PathLike, mmap: bool = True) -> VariantSet:
    """Read VARIANTS.npz (pictures memory-mapped) without checking it against a scene."""
    p = Path(path)
    try:
        with zipfile.ZipFile(p) as zf:
            meta = json.loads(_member(p, zf, "meta", False).item())
            if meta.get("format") != FORMAT:
                raise RasterlabError(
                    f"a variants file of format {meta.get('format')}, this rasterlab reads "
                    f"format {FORMAT}: make it again with rasterlab variants", file=p)
            bits = np.asarray(_member(p, zf, "bits", False), np.int64)
            picture_of = np.asarray(_member(p, zf, "picture_of", False), np.int64)
            pictures = [_member(p, zf, f"picture_{k:04d}", mmap)
                        for k in range(int(meta["pictures"]))]
    except RasterlabError:
        raise
    except FileNotFoundError:
        raise RasterlabError("no such variants file", file=p) from None
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, json.JSONDecodeError) as e:
        raise RasterlabError(f"not a variants file made by rasterlab variants ({e})",
                             file=p) from None
    return VariantSet(int(meta["width"]), int(meta["height"]), tuple(meta["background"]),
                      meta["conventions"], bits, picture_of, pictures,
                      {"digest": meta["digest"], "files": meta["files"]}, source=p)


def load_variants(path: str | os.PathLike, scene, scene_path: str | None = None
                  ) -> VariantSet:
    """VARIANTS.npz checked against ``scene``: a one-line RasterlabError when it was made
    for another scene or a file the scene reads has changed since."""
    vs = read_variants(path)
    now = scene_digest(scene)
    if now["digest"] != vs.digest["digest"]:
        changed = [role for role in sorted(set(now["files"]) | set(vs.digest["files"]))
                   if now["files"].get(role) != vs.digest["files"].get(role)]
        what = ", ".join(f"{role} ({(now['files'].get(role) or vs.digest['files'][role])['name']})"
                         for role in changed[:3]) or "the catalogue"
        raise RasterlabError(
            f"made for another scene, or a file has changed since: {what} differ; make it "
            f"again: rasterlab variants {scene_path or scene.source} -o {path}", file=path)
    return vs


def variants_for(scene, path: str | os.PathLike | None, who: str,
                 scene_path: str | None = None, announce: bool = False) -> VariantSet:
    """``--variants PATH`` checked against the scene, or (``path`` None) the variants
    rendered now, with a progress bar on stderr named after ``who`` (the subcommand) and
    a line first when the course kernels will compile; ``announce``: that line says how
    many variants are rendered and that ``rasterlab variants`` renders them once."""
    if path is not None:
        return load_variants(path, scene, scene_path)
    from rasterlab.progress import ProgressBar

    course = scene.render.conventions == "course"
    if announce and course:
        from cpu_raster.warmup import kernels_cached

        compiling = ("" if kernels_cached(course=True) else
                     "this run also compiles the course kernels, about 15 s; ")
        print(f"{who}: rendering {len(variant_list())} variants of "
              f"{scene_path or scene.source} ({compiling}rasterlab variants renders them "
              "once)", file=sys.stderr, flush=True)
    else:
        say_if_compiling(scene, who)
    bar = ProgressBar(who if who == "variants" else f"{who}: variants",
                      len(variant_list()) if course else 1)
    vs = render_variants(scene, bar)
    bar.done()
    return vs
# ------------------------------------------------------------------------- command
