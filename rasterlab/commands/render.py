"""``rasterlab render [INPUT] [-o OUT.png] [...]``: draw a scene, a bare OBJ or the demo
on either backend, and write the picture and the maps asked for (docs/contract.md §2)."""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from rasterlab.atomic import write_atomic
from rasterlab.commands.args import (
    PROG,
    UsageError,
    check_output,
    parse_size,
    parse_specular,
    parse_vec3,
    positive_int,
    say,
)
from rasterlab.errors import RasterlabError
from rasterlab.scene import CULLS, FILTERS, INTERPOLATIONS, SHADINGS, WRAPS

HELP = "render a scene (.toml), a mesh (.obj) or the demo"
COMPILING_NOTE = (f"{PROG}: compiling render kernels (once; pip install compiles them ahead, "
                  "but not for these sources or this numba; 10-40 s)...")


COURSE_COMPILING_NOTE = (f"{PROG}: compiling the course kernels (once, on their first use; "
                         "about 10 s)...")


EPILOG = """\
--depth OUT.npy saves the float32 (H, W) depth: distance along the view axis, 0 where
nothing was drawn. --depth OUT.png saves a 16-bit grayscale PNG: 0 where nothing was
drawn, drawn pixels mapped linearly from the nearest (65535, bright) to the farthest (1).
--ids OUT.npy saves the int32 (H, W) object index (-1 where nothing was drawn); --ids
OUT.png color-codes it (black where nothing was drawn, each index its own fixed color).
--normals OUT.npy saves the float32 (H, W, 3) unit world-space normals (0 where nothing
was drawn); --normals OUT.png encodes them as RGB = round((n * 0.5 + 0.5) * 255), black
where nothing was drawn. Not for course scenes (they draw color only).
--turntable N -o spin.gif writes an animated GIF (40 ms a frame, looping forever);
-o DIR/ writes DIR/frame_000.png ...; a progress bar goes to stderr. Color frames only
(no --depth, --ids, --normals); not for course scenes.
Flags override the scene file for every object.
"""


def depth_to_png16(depth: np.ndarray, coverage: np.ndarray | None = None) -> np.ndarray:
    """(H, W) float depth -> (H, W) uint16: 0 not drawn, nearest 65535 .. farthest 1."""
    depth = np.asarray(depth, dtype=np.float64)
    drawn = depth > 0 if coverage is None else np.asarray(coverage, dtype=bool)
    out = np.zeros(depth.shape, np.uint16)
    if drawn.any():
        values = depth[drawn]
        lo, hi = float(values.min()), float(values.max())
        if hi > lo:
            t = (hi - values) / (hi - lo)  # 1 at the nearest, 0 at the farthest
            out[drawn] = (1.0 + np.rint(t * 65534.0)).astype(np.uint16)
        else:
            out[drawn] = 65535
    return out


def save_depth(path: Path, depth: np.ndarray, coverage: np.ndarray | None = None) -> None:
    """``.npy``: the float32 array; ``.png``: :func:`depth_to_png16` as a 16-bit PNG."""
    if path.suffix.lower() == ".npy":
        array = np.ascontiguousarray(depth, dtype=np.float32)
        write_atomic(path, lambda f: np.save(f, array, allow_pickle=False), "depth")
    else:
        from PIL import Image

        image = Image.fromarray(depth_to_png16(depth, coverage))
        write_atomic(path, lambda f: image.save(f, format="PNG"), "depth PNG")


_EXTRA_OUTPUTS = (("depth", "--depth"), ("ids", "--ids"), ("normals", "--normals"))


_EXTRA_SUFFIXES = (".npy", ".png")  # rasterlab.io.maps.MAP_SUFFIXES, and --depth's


def _check_render_outputs(args: argparse.Namespace) -> tuple[Path, dict[str, Path]]:
    """``render``'s output paths, checked before anything is drawn: ``-o`` (a PNG; with
    ``--turntable`` a GIF or a folder, rasterlab.turntable) and {"depth" | "ids" |
    "normals": path} of the extra files asked for ({"frames": folder} for a turntable's
    folder of PNG frames)."""
    if args.turntable is not None:
        from rasterlab.turntable import DEFAULT_OUTPUT, check_folder, is_folder

        given = [flag for name, flag in _EXTRA_OUTPUTS if getattr(args, name)]
        if given:
            raise UsageError(f"--turntable draws color frames only: {', '.join(given)} "
                             "is for a single render")
        path = args.output if args.output is not None else DEFAULT_OUTPUT
        if is_folder(path):
            folder = check_folder(path)
            return folder, {"frames": folder}
        if Path(path).suffix.lower() != ".gif":
            raise UsageError(f"-o {path}: with --turntable the output is an animated .gif "
                             "or a folder (DIR/) of PNG frames")
        return check_output(path, "-o", (".gif",)), {}
    out = check_output(args.output if args.output is not None else "render.png", "-o",
                        (".png",))
    extras = {name: check_output(getattr(args, name), flag, _EXTRA_SUFFIXES)
              for name, flag in _EXTRA_OUTPUTS if getattr(args, name)}
    return out, extras


def _check_conventions(scene, args: argparse.Namespace) -> None:
    """A course scene draws one color picture: no turntable, no maps (RasterlabError)."""
    if scene.render.conventions != "course":
        return
    if args.turntable is not None:
        raise RasterlabError("--turntable: a course scene has one camera (docs/course.md); "
                             "the turntable draws under the OpenGL conventions",
                             file=scene.source)
    maps = [flag for name, flag in _EXTRA_OUTPUTS[1:] if getattr(args, name)]
    if maps:
        raise RasterlabError(f"{' and '.join(maps)}: the course conventions draw color only "
                             "(no object ids, no normals)", file=scene.source)


def _draw(backend, scene, args: argparse.Namespace):
    """Prepare ``scene`` (its mesh warnings on stderr) and draw it: one Frame, with the
    maps when --ids or --normals asks; with --turntable, the list of (H, W, 3) uint8 color
    frames (rasterlab.turntable.draw_turntable) under a progress bar on stderr."""
    from rasterlab.backend import prepare_for_drawing

    prep, mesh_warnings = prepare_for_drawing(scene)  # every file read once
    for warning in mesh_warnings:
        say(sys.stderr, f"{PROG}: warning: {warning}")
    if args.turntable is None:
        return backend.draw_prepared(prep, maps=bool(args.ids or args.normals))
    from rasterlab.progress import ProgressBar
    from rasterlab.turntable import LABEL, draw_turntable

    bar = ProgressBar(LABEL, args.turntable)
    try:
        return draw_turntable(backend, scene, args.turntable, progress=bar, prep=prep)
    finally:
        bar.done()


def _write_render(out: Path, extras: dict[str, Path], frame) -> str:
    """Write a single render's PNG and its extra files; returns the success line's tail
    (", depth D, ids I, normals N")."""
    from rasterlab.io.images import save_png
    from rasterlab.io.maps import save_ids, save_normals

    save_png(out, frame.color)
    if "depth" in extras:
        save_depth(extras["depth"], frame.depth, frame.coverage)
    if "ids" in extras:
        save_ids(extras["ids"], frame.object_id)
    if "normals" in extras:
        save_normals(extras["normals"], frame.normal, frame.coverage)
    return "".join(f", {name} {path}" for name, path in extras.items())


def _write_turntable(out: Path, extras: dict[str, Path], frames: list[np.ndarray]) -> str:
    """Write the turntable's frames: a GIF at ``out``, or PNG frames in the folder
    ``extras["frames"]``; returns what the success line names."""
    from rasterlab.turntable import save_frames, save_gif

    if "frames" not in extras:
        save_gif(out, frames)
        return str(out)
    paths = save_frames(extras["frames"], frames)
    return str(paths[0]) if len(paths) == 1 else f"{paths[0]} .. {paths[-1].name}"


def run(args: argparse.Namespace) -> int:
    """``rasterlab render``: exit 0 when the picture was written."""
    from rasterlab.backends import open_backend
    from rasterlab.scene import apply_overrides, load_scene

    out, extras = _check_render_outputs(args)
    size = parse_size(args.size) if args.size is not None else None
    light = parse_vec3(args.light, "--light") if args.light is not None else None
    specular = parse_specular(args.specular) if args.specular is not None else None

    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = load_scene(args.input)  # a scene file's mistakes are reported before any
        scene = apply_overrides(        # compilation (only a bare OBJ is parsed here)
            scene, shading=args.shading, texture=args.texture, normal_map=args.normal_map,
            size=size, interpolation=args.interpolation, filter=args.filter, light=light,
            wrap=args.wrap, cull=args.cull, specular=specular, shadows=args.shadows,
        )
        _check_conventions(scene, args)
        with open_backend(args.backend) as backend:
            # before preparing: the OBJ reader's fast path compiles with the kernels
            course = scene.render.conventions == "course"
            note = COURSE_COMPILING_NOTE if course else COMPILING_NOTE
            backend.warm_up(course=course, note=lambda: say(sys.stderr, note))
            drawn = _draw(backend, scene, args)
    for w in caught:
        if issubclass(w.category, UserWarning):  # ours: a texture downscaled for the GPU,
            say(sys.stderr, f"{PROG}: warning: {w.message}")  # a large texture
        else:  # a library's (deprecations and the like): shown the usual way
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    seconds = time.perf_counter() - start

    if args.turntable is not None:
        h, w = drawn[0].shape[:2]
        what = _write_turntable(out, extras, drawn)
        say(sys.stdout, f"wrote {what} ({len(drawn)} frames, {w}x{h}, {args.backend}, "
                         f"{seconds:.2f} s)")
        return 0
    also = _write_render(out, extras, drawn)
    h, w = drawn.color.shape[:2]
    say(sys.stdout, f"wrote {out} ({w}x{h}, {args.backend}, {seconds:.2f} s{also})")
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", nargs="?", metavar="INPUT",
                   help="scene file (.toml) or mesh (.obj); default: the built-in demo scene")
    p.add_argument("-o", "--output", metavar="OUT.png",
                   help="the 8-bit RGB PNG to write (default: render.png); with --turntable "
                        "an animated .gif or a folder DIR/ of PNG frames (default: "
                        "turntable.gif)")
    p.add_argument("--backend", choices=("cpu", "gpu"), default="cpu",
                   help="cpu (default) or gpu (the ModernGL reference, gpu_ref)")
    p.add_argument("--shading", choices=SHADINGS)
    p.add_argument("--texture", metavar="PATH|none", help="texture for every object, or none")
    p.add_argument("--normal-map", metavar="PATH|none",
                   help="tangent-space normal map for every object, or none")
    p.add_argument("--size", metavar="W[xH]", help="image size in pixels (W alone: square)")
    p.add_argument("--interpolation", choices=INTERPOLATIONS)
    p.add_argument("--filter", choices=FILTERS)
    p.add_argument("--wrap", choices=WRAPS)
    p.add_argument("--cull", choices=CULLS)
    p.add_argument("--light", metavar="X,Y,Z", help="direction the light travels (world space)")
    p.add_argument("--specular", metavar="KS[,NS]",
                   help="highlights on every object: ks 0..1 and optionally the shininess Ns")
    p.add_argument("--shadows", action="store_true",
                   help="every directional light casts shadows (shadow maps, "
                        "[render] shadow_map_size texels per side)")
    p.add_argument("--depth", metavar="OUT.npy|OUT.png", help="also save the depth (see below)")
    p.add_argument("--ids", metavar="OUT.npy|OUT.png",
                   help="also save the object index of each pixel (see below)")
    p.add_argument("--normals", metavar="OUT.npy|OUT.png",
                   help="also save the world-space shading normal of each pixel (see below)")
    p.add_argument("--turntable", type=positive_int, metavar="N",
                   help="orbit the camera about its target around the up axis in N frames "
                        "(see below)")

