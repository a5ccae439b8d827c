"""Compiling the render kernels ahead of the first render, on both cores.

numba compiles each kernel the first time it is called and keeps the machine code in its
cache (``cache=True``), so only the first render on a machine pays for compilation. That
first compilation is split in two here: a second process compiles the fragment kernel
while this one compiles the others (the OBJ reader, setup, rasterization, Gouraud's vertex
stage), and then this process loads the fragment kernel from the cache the other one
wrote. The build (tools/build_backend.py) runs :func:`compile_all`, which has this
process compile the fragment kernel's helpers first instead of the OBJ reader (the other
process then loads them), and compiles the OBJ reader's and the clipper's kernels last,
after a render's wait for it has ended; the course mode's kernels (:func:`compile_course`)
compile on their first use instead.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

#: the niceness the build's compile adds once renders no longer wait for it
RELEASED_NICENESS = 10
#: and once the fragment kernel's helpers are compiled (:func:`compile_kernels`)
HELPED_NICENESS = 5


def shipped_kernels_fresh() -> bool:
    """Whether the build's kernels (:mod:`rasterlab.kernel_cache`) are here and were made
    from these sources by this numba (their ``STAMP`` file)."""
    from rasterlab import kernel_cache

    if os.environ.get(kernel_cache.OFF_ENV, "") not in ("", "0"):
        return False
    kernel_cache.wait_for_build()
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
    """Whether the render kernels need not be compiled: the shading kernel
    (``fragment.shade_part``; ``course=True``: the course kernels', ``course.shade_course``) is
    held, fresh, by the shipped folder or numba's cache, for this CPU or as the shipped
    generic kernel (:func:`rasterlab.kernel_cache.holds`: what the caches' index files
    hold, not their dates). A heuristic: it looks at that one kernel."""
    from rasterlab.kernel_cache import holds

    if course:
        from cpu_raster.course import shade_course as kernel
    else:
        from cpu_raster.fragment import shade_part as kernel
    return holds(kernel)


def compile_course() -> None:
    """Compile (or load) the course-mode kernels (docs/contract.md §7: fill and shading,
    Bresenham lines, points, and explain's image distance) on a 16x16 textured quad."""
    from dataclasses import replace

    from cpu_raster.course import draw_course, image_distance
    from rasterlab import shapes
    from rasterlab.course.conventions import load_course_inputs, prepare_course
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


def compile_reader() -> None:
    """Compile (or load) the OBJ reader's fast path (:mod:`rasterlab.io.obj_fast`)."""
    from rasterlab.io.obj_fast import scan_bytes

    scan_bytes(b"v 0 0 0\nf 1 1 1\n")


def compile_geometry() -> None:
    """Compile (or load) the setup and rasterization kernels (the shadow maps' too)."""
    from cpu_raster.raster import rasterize, setup_triangles
    from cpu_raster.render import read_only

    prep = _tiny_prepared()
    setup = setup_triangles(read_only(prep.world), read_only(prep.view_proj), prep.width,
                            prep.height, False, positions=read_only(prep.positions),
                            corners=read_only(prep.corner_index))  # as draw() passes them
    rasterize(setup, prep.width, prep.height)


def _bundles(shading: str | None = None):
    """The fragment stage's bundles (:func:`cpu_raster.render.bundles`) of
    :func:`_tiny_prepared` with nothing drawn, its quad's shading replaced by ``shading``
    (a Gouraud quad also compiles Gouraud's corner terms; the bundles' types do not
    depend on the shading), and the Target to shade into (with the maps)."""
    from dataclasses import replace

    from cpu_raster.bundles import Target
    from cpu_raster.raster import empty_setup
    from cpu_raster.render import bundles
    from rasterlab.enums import Shading

    prep = _tiny_prepared()
    if shading is not None:
        prep = replace(prep, objects=tuple(replace(o, shading=Shading[shading.upper()])
                                           for o in prep.objects))
    shape = (prep.height, prep.width)
    zbuf = np.ones(shape, np.float32)
    out = Target(color=np.empty(shape + (3,), np.uint8), depth=zbuf,
                 cover=np.empty(shape, np.bool_), object_id=np.empty(shape, np.int32),
                 normal=np.empty(shape + (3,), np.float32), maps=True)
    return bundles(prep, empty_setup(), np.full(shape, -1, np.int32), zbuf), out


def compile_fragment_helpers() -> None:
    """Compile (or load) the kernels the fragment kernel calls without inlining them (the
    table's light sums of :mod:`cpu_raster.row_lights`, the per-pixel helpers of
    :mod:`cpu_raster.shading`), each with the argument types the fragment kernel passes
    it. :func:`compile_kernels` runs this first, beside the fragment kernel's compile in
    the second process: numba looks in its cache when a call first needs a kernel, so
    that compile loads these instead of compiling them itself (about a quarter of its
    CPU time; the test that it compiles none of them: tests/unit/test_warmup.py)."""
    from cpu_raster import fragment, row_lights, shading
    from rasterlab.limits import MAX_LIGHTS
    from rasterlab.prepare import LIGHT_FIELDS

    lane = np.zeros((row_lights.ROW_CHUNK, row_lights.ENTRY_FIELDS), np.float64)
    lane_i = np.zeros((row_lights.ROW_CHUNK, row_lights.ENTRY_INTS), np.int64)
    rows = np.zeros((MAX_LIGHTS, LIGHT_FIELDS), np.float64)
    ambient = np.zeros((1, 3), np.float64)
    ambient.flags.writeable = False  # Materials' arrays are read-only (render.read_only)
    v = (0.0, 0.0, 1.0)
    # in about the order the fragment kernel's compile meets them: the samplers first
    texels = np.zeros((1, 3), np.uint8)
    texels.flags.writeable = False
    shading.sample_bilinear(texels, 0, 1, 1, 0.5, 0.5, 0)  # blend, wrap_index, ifloor
    shading.perturb_normal(v, v, 1.0, v)
    shading.decode_normal(v)
    shading.shadow_coords((0.0,) * 16, v, 1.0)
    shading.shadow_bias(v, v, 1.0)
    shading.shadow_visible(0.0, 0.0, np.float32(1.0))
    shading.specular_term(0, v, v, v, 1.0)  # and blinn, phong_specular: its callees
    shading.specular_power(0.5, 1.0)
    shading.shade_lit(v, v, v, v)
    shading.normalize3(v)
    shading.lambert(v, v)
    shading.lambert_normalized(v, v)
    shading.light_direction(0, v, v, v)
    shading.light_distance(0, v, v)
    shading.attenuation(v, 1.0)
    fragment.window_to_distance(np.float32(0.5), 0.0, 1.0)
    # last: the fragment kernel's compile meets them last (the table's, at a row's end)
    row_lights.row_light_sums(lane, lane_i, 0, rows, 0, 0, v, 0)
    row_lights.add_light(lane, lane_i, 0, (0.0,) * LIGHT_FIELDS, 0, 0, 0)
    row_lights.row_colors(0, lane, lane_i, 0, ambient, np.zeros((1, 1, 3), np.uint8))


def compile_shading() -> None:
    """Compile (or load) the fragment kernel (``fragment.shade_part``, the maps' too),
    alone: the build's longest compile, given a process of its own
    (:func:`compile_kernels`)."""
    from cpu_raster.fragment import shade_pixels

    (ras, geo, mat, lig), out = _bundles("phong")
    shade_pixels(ras, geo, mat, lig, out)


def compile_shading_extras() -> None:
    """Compile (or load) Gouraud's vertex stage (:mod:`cpu_raster.gouraud`)."""
    _bundles()


def compile_kernels(reader: bool = True) -> None:
    """Compile the kernels of a render with nothing to clip: the fragment kernel in a
    second process, the rest here meanwhile (the geometry kernels, Gouraud's vertex
    stage and, with ``reader``, the OBJ reader's fast path: about as long). Without the
    reader (the build's first phase, :func:`compile_all`) this process compiles the
    fragment kernel's helpers first instead (:func:`compile_fragment_helpers`), which
    that compile then loads, and the rest at a lower priority (``HELPED_NICENESS``): it
    has time to spare, the fragment kernel's compile none. The clipper's
    compile when a scene first needs them (:func:`compile_clipper`; the build compiles
    them last).

    Falls back to compiling everything here if the second process cannot run.
    """
    cmd = [sys.executable, "-c", "from cpu_raster.warmup import compile_shading as c; c()"]
    from rasterlab.build_lock import RENDER_FD_ENV

    env = dict(os.environ)
    env.pop(RENDER_FD_ENV, None)  # the lock's descriptor is this process's, not the helper's
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    try:
        helper = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
    except OSError:
        helper = None
    if not reader:
        compile_fragment_helpers()
        # the rest here has time to spare and the helper has none: where pip is still
        # installing beside them (an editable install), the helper gets the processor first
        with contextlib.suppress(OSError):
            os.nice(HELPED_NICENESS)
    compile_geometry()
    compile_shading_extras()
    if reader:
        compile_reader()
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


def _clipped_scene():
    """A 16x16 scene whose quad crosses the near plane: the clipper's kernels."""
    from rasterlab import shapes
    from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject

    quad = SceneObject(mesh=shapes.grid_plane(1, 1), scale=(8.0, 8.0, 8.0),
                       rotate=(-80.0, 0.0, 0.0))
    return Scene(Image(16, 16), Camera(eye=(0.0, 0.2, 0.0), target=(0.0, 0.2, -1.0),
                                       near=0.5), (Light(),), RenderSettings(cull="none"),
                 (quad,))


def compile_clipper() -> None:
    """Compile (or load) the clipper's kernels: the setup and rasterization of
    :func:`_clipped_scene`, as draw() passes its arrays (no shading)."""
    from cpu_raster.raster import rasterize, setup_triangles
    from cpu_raster.render import read_only
    from rasterlab.prepare import prepare_scene

    prep = prepare_scene(_clipped_scene())
    setup = setup_triangles(read_only(prep.world), read_only(prep.view_proj), prep.width,
                            prep.height, False, positions=read_only(prep.positions),
                            corners=read_only(prep.corner_index))
    rasterize(setup, prep.width, prep.height)


def _render_clipped() -> None:
    """:func:`_clipped_scene` drawn whole: the shading of sub-triangles' arrays."""
    from cpu_raster.render import render

    render(_clipped_scene())


def compile_all() -> None:
    """Every kernel the render path calls, with the argument types it passes, compiled
    (or loaded): what the build step ships (:mod:`rasterlab.kernel_cache`). The course
    mode's and explain's kernels are not among them: they compile on first use (the CLI
    and explain say so). Writes the shipped folders' ``STAMP`` files when building, after
    the kernels of a render with nothing to clip; then releases the lock renders wait for
    (:func:`rasterlab.build_lock.release_render`) and compiles the OBJ reader's fast path
    and the clipper's last, at a lower priority (``RELEASED_NICENESS``) where a render may
    be running beside it."""
    from rasterlab import build_lock, kernel_cache

    if kernel_cache.building() and not shipped_kernels_fresh():
        import shutil

        from cpu_raster import fragment
        from rasterlab.io import obj_fast

        for module in (fragment, obj_fast):  # what an older build left
            shutil.rmtree(Path(module.__file__).resolve().parent / kernel_cache.KERNELS_DIR,
                          ignore_errors=True)
    compile_kernels(reader=False)
    if kernel_cache.building():
        from cpu_raster import fragment
        from rasterlab.io import obj_fast

        for module in (fragment, obj_fast):
            folder = Path(module.__file__).resolve().parent / kernel_cache.KERNELS_DIR
            folder.mkdir(exist_ok=True)
            (folder / "STAMP").write_text(_stamp_text() + "\n")
    # a render with nothing to clip has its kernels now: the renders waiting for this
    # compile go on (rasterlab.build_lock), and the rest compiles beside them, giving
    # them the processor first
    if build_lock.release_render():
        with contextlib.suppress(OSError):
            os.nice(RELEASED_NICENESS)
    compile_reader()
    _render_demo()
    compile_clipper()
    _render_clipped()


if __name__ == "__main__":
    compile_all()
