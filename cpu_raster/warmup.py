"""Compiling the render kernels ahead of the first render, on both cores.

numba compiles each kernel the first time it is called and keeps the machine code in its
cache (``cache=True``), so only the first render on a machine pays for compilation. That
first compilation is split in two here: a second process compiles the shading kernel
while this one compiles the geometry kernels (setup, clipping, rasterization), and then
this process loads the shading kernel from the cache the other one wrote.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

KERNEL_INDEX_GLOB = "fragment.shade_part-*.nbi"
COURSE_INDEX_GLOB = "course._shade-*.nbi"


def _numba_cache_dirs(source: Path) -> list[Path]:
    """Where numba keeps the cache of functions defined in ``source`` (its locator order)."""
    subdir = source.parent
    subpath = f"{subdir.name}_{hashlib.sha1(str(subdir).encode()).hexdigest()}"
    user_dir = os.environ.get("NUMBA_CACHE_DIR")
    if user_dir:
        return [Path(user_dir) / subpath]
    dirs = [subdir / "__pycache__"]
    try:
        from numba.misc.appdirs import AppDirs

        dirs.append(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / subpath)
    except ImportError:  # pragma: no cover - a numba without appdirs
        pass
    return dirs


def shipped_kernels_fresh() -> bool:
    """Whether the build's kernels (:mod:`rasterlab.kernel_cache`) are here and were made
    from these sources by this numba (their ``STAMP`` file)."""
    from rasterlab import kernel_cache

    if os.environ.get(kernel_cache.OFF_ENV, "") not in ("", "0"):
        return False
    from cpu_raster import fragment

    stamp = Path(fragment.__file__).resolve().parent / kernel_cache.KERNELS_DIR / "STAMP"
    try:
        return stamp.read_text().strip() == _stamp_text()
    except OSError:
        return False


def _stamp_text() -> str:
    import numba

    from rasterlab.sources import installed_stamp

    return f"{installed_stamp()} numba {numba.__version__}"


def kernels_cached(course: bool = False) -> bool:
    """Whether the render kernels need not be compiled: the build's shipped kernels are
    fresh, or numba has the shading kernel on disk, newer than its source. A heuristic: it
    looks for ``shade_part``'s index file (``course=True``: the course kernels',
    ``cpu_raster.course._shade``)."""
    if shipped_kernels_fresh():
        return True
    if course:
        from cpu_raster import course as module
    else:
        from cpu_raster import fragment as module
    pattern = COURSE_INDEX_GLOB if course else KERNEL_INDEX_GLOB

    source = Path(os.path.abspath(module.__file__))
    try:
        source_mtime = source.stat().st_mtime
    except OSError:
        return False
    for directory in _numba_cache_dirs(source):
        with contextlib.suppress(OSError):
            for index in directory.glob(pattern):
                if index.stat().st_mtime >= source_mtime:
                    return True
    return False


def compile_course() -> None:
    """Compile (or load) the course-mode kernels (docs/contract.md §7: fill and shading,
    Bresenham lines, points, and explain's image distance) on a 16x16 textured quad."""
    from dataclasses import replace

    from cpu_raster.course import draw_course, image_distance
    from rasterlab import shapes
    from rasterlab.course import load_course_inputs, prepare_course
    from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject

    mesh = shapes.grid_plane(1, 1, (1.0, 1.0))
    texture = np.zeros((2, 2, 3), np.uint8)
    scene = Scene(Image(16, 16, (0, 0, 0)), Camera(fx=8.0, fy=8.0, cx=8.0, cy=8.0),
                  (Light(),), RenderSettings(conventions="course", cull="none"),
                  (SceneObject(mesh, shading="gouraud", translate=(0.0, 0.0, 2.0)),))
    inputs = load_course_inputs(scene)
    inputs = replace(inputs, textures=(texture,))
    for mode in ("fill", "wireframe", "points"):
        frame = draw_course(prepare_course(replace(
            inputs, scene=replace(scene, render=replace(scene.render, mode=mode)))))
    image_distance(frame.color, frame.color, np.zeros(3, np.uint8), 2)
    from cpu_raster import distance

    distance.image_distance(frame.color, frame.color, np.zeros(3, np.uint8), 2)
    distance.rows_distance(frame.color, frame.color, np.zeros(3, np.uint8), 2, 4)
    distance.agreement_counts(frame.color, frame.color, np.zeros(3, np.uint8), 2)


def _tiny_prepared():
    """A 16x16 scene: a Gouraud quad facing the camera, given a texture and a normal map.
    It meets every kernel but the clipper's (about 2 s more), which compiles when a scene
    first needs it, so that the first demo render (nothing to clip) does not wait for it."""
    from dataclasses import replace

    from rasterlab import shapes
    from rasterlab.prepare import prepare_scene
    from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject

    quad = SceneObject(mesh=shapes.grid_plane(1, 1), shading="gouraud", scale=(4.0, 4.0, 4.0))
    scene = Scene(Image(16, 16), Camera(eye=(0.0, 0.0, 1.0), near=0.5), (Light(),),
                  RenderSettings(cull="none"), (quad,))
    prep = prepare_scene(scene)
    texel = np.full((2, 2, 3), 128, np.uint8)
    textured = replace(prep.objects[0], texture=texel, normal_map=texel)
    return replace(prep, objects=(textured,))


def compile_geometry() -> None:
    """Compile (or load) the setup and rasterization kernels, and the OBJ fast path."""
    from cpu_raster.raster import rasterize, setup_triangles
    from rasterlab.obj_fast import scan_bytes

    scan_bytes(b"v 0 0 0\nf 1 1 1\n")

    from cpu_raster.render import _read_only

    prep = _tiny_prepared()
    setup = setup_triangles(_read_only(prep.world), _read_only(prep.view_proj), prep.width,
                            prep.height, False, positions=_read_only(prep.positions),
                            corners=_read_only(prep.corner_index))  # as draw() passes them
    rasterize(setup, prep.width, prep.height)


def compile_shading() -> None:
    """Compile (or load) the shading kernels (Gouraud's vertex stage, the fragment stage,
    the maps), without drawing anything."""
    from cpu_raster.fragment import corner_terms
    from cpu_raster.raster import empty_setup
    from cpu_raster.render import _read_only, lighting, shade

    prep = _tiny_prepared()
    lig = lighting(prep)
    ro = _read_only  # as render.shade passes them (one compiled version)
    corner_terms(ro(prep.normals), ro(prep.world), ro(prep.tri_object),
                 ro(np.zeros(1, np.int64)), ro(np.ones(1)), False, prep.lights, lig.model,
                 lig.eye, lig.n_shadows)
    shape = (prep.height, prep.width)
    shade(prep, empty_setup(), np.full(shape, -1, np.int32), np.ones(shape, np.float32),
          object_maps=True)  # and the maps' kernel (cpu_raster.maps)


def compile_kernels() -> None:
    """Compile every render kernel: the shading kernel in a second process, the rest here.

    Falls back to compiling everything here if the second process cannot run.
    """
    cmd = [sys.executable, "-c", "from cpu_raster.warmup import compile_shading as c; c()"]
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    try:
        helper = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
    except OSError:
        helper = None
    compile_geometry()
    if helper is not None:
        helper.wait()
    compile_shading()  # loads what the helper cached, or compiles it here


def _render_demo() -> None:
    """The demo scene, drawn once: the OBJ fast path on real files, textures, a normal
    map, a point light and a shadow map."""
    from cpu_raster.render import render
    from rasterlab.paths import demo_scene_path
    from rasterlab.scene import load_scene

    render(load_scene(demo_scene_path()))


def _render_clipped() -> None:
    """A quad that crosses the near plane: the clipper's kernels."""
    from cpu_raster.render import render
    from rasterlab import shapes
    from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject

    quad = SceneObject(mesh=shapes.grid_plane(1, 1), scale=(8.0, 8.0, 8.0),
                       rotate=(-80.0, 0.0, 0.0))
    render(Scene(Image(16, 16), Camera(eye=(0.0, 0.2, 0.0), target=(0.0, 0.2, -1.0),
                                       near=0.5), (Light(),), RenderSettings(cull="none"),
                 (quad,)))


def compile_all() -> None:
    """Every kernel the render, course and explain paths call, with the argument types
    they pass, compiled (or loaded): what the build step ships
    (:mod:`rasterlab.kernel_cache`). Writes the shipped folders' ``STAMP`` files when
    building."""
    from rasterlab import kernel_cache

    if kernel_cache.building() and not shipped_kernels_fresh():
        import shutil

        from cpu_raster import fragment
        from rasterlab import obj_fast

        for module in (fragment, obj_fast):  # what an older build left
            shutil.rmtree(Path(module.__file__).resolve().parent / kernel_cache.KERNELS_DIR,
                          ignore_errors=True)
    compile_kernels()
    compile_course()
    _render_demo()
    _render_clipped()
    if kernel_cache.building():
        from cpu_raster import fragment
        from rasterlab import obj_fast

        for module in (fragment, obj_fast):
            folder = Path(module.__file__).resolve().parent / kernel_cache.KERNELS_DIR
            folder.mkdir(exist_ok=True)
            (folder / "STAMP").write_text(_stamp_text() + "\n")


if __name__ == "__main__":
    compile_all()
