"""The ``rasterlab`` command line (docs/contract.md §2).

::

    rasterlab --version
    rasterlab [--debug] render [INPUT] [-o OUT.png] [--backend cpu|gpu] [...]
                        [--depth OUT.npy|OUT.png] [--ids OUT.npy|OUT.png]
                        [--normals OUT.npy|OUT.png] [--turntable N]
    rasterlab [--debug] diff A.png B.png [--heatmap OUT.png] [--max-diff N]
                                         [--max-bad-fraction F] [--background R,G,B]
                                         [--json]
    rasterlab [--debug] conformance [...]     (rasterlab.check.conformance.main)
    rasterlab [--debug] bench [...]           (rasterlab.check.bench.main)
    rasterlab [--debug] explain STUDENT.png SCENE.toml [--json] [--out DIR] [--top N]
                        [--variants VARIANTS.npz] [--gradescope FILE]
                                              (rasterlab.check.explain.run)
    rasterlab [--debug] variants SCENE.toml -o VARIANTS.npz  (rasterlab.check.variants.run)
    rasterlab [--debug] grade SUBMISSIONS SCENE.toml [--variants VARIANTS.npz] [--csv FILE]
                        [--json] [--out DIR] [--jobs N]   (rasterlab.check.grade.run)

Exit codes: 0 success; 1 a comparison outside its tolerance; 2 bad input or usage (one
line ``rasterlab: error: ...`` on stderr, never a traceback); 3 the GPU backend cannot run
here (one line ``rasterlab: error: GPU backend unavailable: <why>``); 130 interrupted
(Ctrl-C, quietly). ``--debug`` (before or after the subcommand) prints the traceback of a
user error or of a GPU failure before the one line; the exit code stays the same. Any
other exception is a bug and propagates with its traceback.

Choices made where the contract (docs/contract.md) is silent:

- ``-o`` must end in ``.png`` (the output is always a PNG); ``--depth`` must end in
  ``.npy`` or ``.png``; anything else is a usage error (exit 2), checked before rendering,
  as are a missing or unwritable output folder and an output path that is a folder.
- ``--depth OUT.npy``: the float32 (H, W) ``Frame.depth`` (distance along the view axis,
  0 = nothing drawn), written with ``np.save``. ``--depth OUT.png``: a 16-bit grayscale PNG
  (mode I;16): 0 where nothing was drawn; drawn pixels mapped linearly from the nearest
  drawn depth (65535, bright) to the farthest (1); all drawn pixels are 65535 when the drawn
  depths are all equal. Both are written atomically (temporary file + ``os.replace``).
- ``--ids`` and ``--normals`` (``.npy`` or ``.png``, checked like ``--depth``) write the
  Frame's maps (docs/contract.md §11; the encodings in :mod:`rasterlab.maps_io`); the maps
  are drawn only when one of them is given. A course scene has no maps: exit 2.
- ``--turntable N`` (N >= 1): N views orbiting the camera's target, written as an
  animated GIF (``-o`` default ``turntable.gif``) or as PNG frames in ``-o DIR/``, with a
  progress bar on stderr; refused with ``--depth``/``--ids``/``--normals`` and for a
  course scene (exit 2). The details in :mod:`rasterlab.turntable`.
- ``diff`` passes when ``bad_fraction <= --max-bad-fraction`` (default 0.001, i.e. 0.1% of
  the pixels may differ by more than ``--max-diff``, default 2). ``--background R,G,B``
  (optional) also reports coverage mismatch (not part of pass/fail). ``--json`` prints one
  JSON object: the metrics (``Metrics.to_dict()``) plus ``passed``, ``max_bad_fraction``,
  ``a`` and ``b``. ``--heatmap`` is written whether or not the images pass.
- OBJ warnings are printed once each on stderr as ``rasterlab: warning: ...``.
- The success line on stdout: ``wrote OUT.png (WxH, cpu, 0.41 s)`` (render time only,
  loading included, writing not), with ``, depth DEPTH``, ``, ids IDS``, ``, normals
  NORMALS`` for the extra files written; with ``--turntable``: ``wrote spin.gif (12
  frames, WxH, cpu, 1.20 s)`` or ``wrote DIR/frame_000.png .. frame_011.png (...)``.
- ``pip install`` compiles the numba kernels ahead (:mod:`rasterlab.kernel_cache`); where
  they are neither shipped for these sources nor in numba's cache, one line
  ``rasterlab: compiling render kernels (once; ...)...`` goes to stderr first, and the
  kernels are compiled on two processes (:mod:`cpu_raster.warmup`). The course mode's
  kernels are not compiled by the install: a course scene's first render says
  ``rasterlab: compiling the course kernels (once, ...)...`` and compiles them.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
import traceback
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import IO, NoReturn

import numpy as np

from rasterlab import __version__
from rasterlab.atomic import check_writable_dir, write_atomic
from rasterlab.errors import GpuUnavailableError, RasterlabError
from rasterlab.scene import (
    CULLS,
    FILTERS,
    INTERPOLATIONS,
    SHADINGS,
    WRAPS,
    _check_size,
    _Invalid,
    _show,
)

PROG = "rasterlab"
DEFAULT_MAX_DIFF = 2
DEFAULT_MAX_BAD_FRACTION = 0.001
COMPILING_NOTE = (f"{PROG}: compiling render kernels (once; pip install compiles them ahead, "
                  "but not for these sources or this numba; 10-40 s)...")
COURSE_COMPILING_NOTE = (f"{PROG}: compiling the course kernels (once, on their first use; "
                         "about 10 s)...")


class UsageError(Exception):
    """A command-line mistake found by argparse or by the checks here (exit 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and an exception, not usage text + exit."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


# --------------------------------------------------------------------------- parser

_SIZE_RE = re.compile(r"\s*(\d+)\s*(?:[xX]\s*(\d+)\s*)?")


def parse_size(text: str) -> tuple[int, int]:
    """``--size``: "W" (a square W x W) or "WxH", positive integers, within the image limits."""
    m = _SIZE_RE.fullmatch(text) if isinstance(text, str) else None
    if m is None:
        raise RasterlabError(f"--size: expected W or WxH (e.g. 800x600), got {_show(text)}")
    w = int(m.group(1))
    h = int(m.group(2)) if m.group(2) is not None else w
    try:
        _check_size(w, h, "--size")
    except _Invalid as e:
        raise RasterlabError(str(e)) from None
    return (w, h)


def parse_vec3(text: str, flag: str) -> tuple[float, float, float]:
    """``X,Y,Z`` -> three finite floats; errors name ``flag`` (e.g. "--light")."""
    parts = text.split(",") if isinstance(text, str) else []
    try:
        if len(parts) != 3:
            raise ValueError
        x, y, z = (float(s) for s in parts)
    except ValueError:
        raise RasterlabError(
            f"{flag}: expected three numbers X,Y,Z (e.g. 0,0,-1), got {_show(text)}"
        ) from None
    if not all(math.isfinite(v) for v in (x, y, z)):
        raise RasterlabError(f"{flag}: the numbers must be finite, got {_show(text)}")
    return (x, y, z)



def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number 0..1, got {text!r}")
    return value


def _rgb(text: str) -> tuple[int, int, int]:
    parts = text.split(",")
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(0 <= v <= 255 for v in values):
        raise argparse.ArgumentTypeError(f"expected R,G,B integers 0..255, got {text!r}")
    return values  # type: ignore[return-value]


def _add_debug(parser: argparse.ArgumentParser, *, top: bool) -> None:
    # On the subcommands the default is SUPPRESS, so that "--debug render" is not undone.
    parser.add_argument(
        "--debug",
        action="store_true",
        default=False if top else argparse.SUPPRESS,
        help="show the traceback of an error (the exit code stays the same)",
    )


RENDER_EPILOG = """\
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

DIFF_EPILOG = f"""\
A pixel is bad when its largest channel difference exceeds --max-diff (default
{DEFAULT_MAX_DIFF}). Exit 0 when the fraction of bad pixels is at most --max-bad-fraction
(default {DEFAULT_MAX_BAD_FRACTION:g}), 1 otherwise, 2 for bad input.
"""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="A software rasterizer, a ModernGL reference renderer and an image diff.",
        epilog="Exit codes: 0 ok, 1 outside tolerance, 2 bad input or usage, "
        "3 GPU backend unavailable.",
    )
    _add_debug(parser, top=True)
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    fmt = argparse.RawDescriptionHelpFormatter
    r = sub.add_parser("render", help="render a scene (.toml), a mesh (.obj) or the demo",
                       epilog=RENDER_EPILOG, formatter_class=fmt)
    _add_debug(r, top=False)
    r.add_argument("input", nargs="?", metavar="INPUT",
                   help="scene file (.toml) or mesh (.obj); default: the built-in demo scene")
    r.add_argument("-o", "--output", metavar="OUT.png",
                   help="the 8-bit RGB PNG to write (default: render.png); with --turntable "
                        "an animated .gif or a folder DIR/ of PNG frames (default: "
                        "turntable.gif)")
    r.add_argument("--backend", choices=("cpu", "gpu"), default="cpu",
                   help="cpu (default) or gpu (the ModernGL reference, gpu_ref)")
    r.add_argument("--shading", choices=SHADINGS)
    r.add_argument("--texture", metavar="PATH|none", help="texture for every object, or none")
    r.add_argument("--normal-map", metavar="PATH|none",
                   help="tangent-space normal map for every object, or none")
    r.add_argument("--size", metavar="W[xH]", help="image size in pixels (W alone: square)")
    r.add_argument("--interpolation", choices=INTERPOLATIONS)
    r.add_argument("--filter", choices=FILTERS)
    r.add_argument("--wrap", choices=WRAPS)
    r.add_argument("--cull", choices=CULLS)
    r.add_argument("--light", metavar="X,Y,Z", help="direction the light travels (world space)")
    r.add_argument("--specular", metavar="KS[,NS]",
                   help="highlights on every object: ks 0..1 and optionally the shininess Ns")
    r.add_argument("--shadows", action="store_true",
                   help="every directional light casts shadows (shadow maps, "
                        "[render] shadow_map_size texels per side)")
    r.add_argument("--depth", metavar="OUT.npy|OUT.png", help="also save the depth (see below)")
    r.add_argument("--ids", metavar="OUT.npy|OUT.png",
                   help="also save the object index of each pixel (see below)")
    r.add_argument("--normals", metavar="OUT.npy|OUT.png",
                   help="also save the world-space shading normal of each pixel (see below)")
    from rasterlab.check.explain import positive_int

    r.add_argument("--turntable", type=positive_int, metavar="N",
                   help="orbit the camera about its target around the up axis in N frames "
                        "(see below)")

    d = sub.add_parser("diff", help="compare two images", epilog=DIFF_EPILOG,
                       formatter_class=fmt)
    _add_debug(d, top=False)
    d.add_argument("a", metavar="A.png", help="the image under test")
    d.add_argument("b", metavar="B.png", help="the reference image")
    d.add_argument("--heatmap", metavar="OUT.png", help="write a heat map of the differences")
    d.add_argument("--max-diff", type=_non_negative_int, default=DEFAULT_MAX_DIFF, metavar="N",
                   help=f"per-channel threshold of a bad pixel (default {DEFAULT_MAX_DIFF})")
    d.add_argument("--max-bad-fraction", type=_fraction, default=DEFAULT_MAX_BAD_FRACTION,
                   metavar="F",
                   help=f"allowed fraction of bad pixels (default {DEFAULT_MAX_BAD_FRACTION:g})")
    d.add_argument("--background", type=_rgb, metavar="R,G,B",
                   help="background color: also report the coverage mismatch")
    d.add_argument("--json", action="store_true", help="print one JSON object")

    x = sub.add_parser("explain", help="tell which catalogued mistake made a student's "
                       "picture of a course scene (docs/explain.md)")
    _add_debug(x, top=False)
    from rasterlab.check.explain import add_arguments as _explain_arguments

    _explain_arguments(x)
    _add_grading_commands(sub)

    # These two own their flags: everything after the subcommand is passed through.
    for name, what in (("conformance", "run the CPU-vs-GPU conformance suite"),
                       ("bench", "time the CPU renderer")):
        p = sub.add_parser(name, help=what, add_help=False)
        _add_debug(p, top=False)
    return parser


def _add_grading_commands(sub) -> None:
    """``rasterlab variants`` and ``rasterlab grade`` (docs/explain.md; their flags are
    the modules' own)."""
    from rasterlab.check.grade import add_arguments as grade_arguments
    from rasterlab.check.variants import add_arguments as variants_arguments

    v = sub.add_parser("variants", help="render a course scene's catalogue of mistakes "
                       "once (for explain and grade --variants)")
    _add_debug(v, top=False)
    variants_arguments(v)
    g = sub.add_parser("grade", help="grade a folder of students' pictures of a scene")
    _add_debug(g, top=False)
    grade_arguments(g)


_CHECK_COMMANDS = {"explain": "explain", "variants": "variants", "grade": "grade"}


# --------------------------------------------------------------------------- helpers


def _say(stream: IO[str], message: str) -> None:
    print(message, file=stream, flush=True)


def _check_output(path: str, flag: str, suffixes: tuple[str, ...]) -> Path:
    """An output file name that can be written: right suffix, folder exists and writable."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        want = " or ".join(suffixes)
        raise UsageError(f"{flag} {path}: the file name must end in {want}")
    if p.is_dir():
        raise RasterlabError("is a directory, not a file to write", file=path)
    check_writable_dir(p.parent, path)
    return p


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


# --------------------------------------------------------------------------- commands


_EXTRA_OUTPUTS = (("depth", "--depth"), ("ids", "--ids"), ("normals", "--normals"))
_EXTRA_SUFFIXES = (".npy", ".png")  # rasterlab.maps_io.MAP_SUFFIXES, and --depth's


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
        return _check_output(path, "-o", (".gif",)), {}
    out = _check_output(args.output if args.output is not None else "render.png", "-o",
                        (".png",))
    extras = {name: _check_output(getattr(args, name), flag, _EXTRA_SUFFIXES)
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
        _say(sys.stderr, f"{PROG}: warning: {warning}")
    if args.turntable is None:
        return backend.draw_prepared(prep, maps=bool(args.ids or args.normals))
    from rasterlab.check.progress import ProgressBar
    from rasterlab.turntable import LABEL, draw_turntable

    bar = ProgressBar(LABEL, args.turntable)
    try:
        return draw_turntable(backend, scene, args.turntable, progress=bar, prep=prep)
    finally:
        bar.done()


def _write_render(out: Path, extras: dict[str, Path], frame) -> str:
    """Write a single render's PNG and its extra files; returns the success line's tail
    (", depth D, ids I, normals N")."""
    from rasterlab.check.compare import save_png
    from rasterlab.maps_io import save_ids, save_normals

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


def cmd_render(args: argparse.Namespace) -> int:
    from rasterlab.check.backends import open_backend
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
            backend.warm_up(course=course, note=lambda: _say(sys.stderr, note))
            drawn = _draw(backend, scene, args)
    for w in caught:
        if issubclass(w.category, UserWarning):  # ours: a texture downscaled for the GPU,
            _say(sys.stderr, f"{PROG}: warning: {w.message}")  # a large texture
        else:  # a library's (deprecations and the like): shown the usual way
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    seconds = time.perf_counter() - start

    if args.turntable is not None:
        h, w = drawn[0].shape[:2]
        what = _write_turntable(out, extras, drawn)
        _say(sys.stdout, f"wrote {what} ({len(drawn)} frames, {w}x{h}, {args.backend}, "
                         f"{seconds:.2f} s)")
        return 0
    also = _write_render(out, extras, drawn)
    h, w = drawn.color.shape[:2]
    _say(sys.stdout, f"wrote {out} ({w}x{h}, {args.backend}, {seconds:.2f} s{also})")
    return 0


def cmd_diff(args: argparse.Namespace) -> int:
    from rasterlab.check.compare import compare_images, heatmap, load_rgb, save_png

    heat_path = _check_output(args.heatmap, "--heatmap", (".png",)) if args.heatmap else None
    a = load_rgb(args.a)
    b = load_rgb(args.b)
    if a.shape != b.shape:
        raise RasterlabError(
            f"{args.a} is {a.shape[1]}x{a.shape[0]} but {args.b} is {b.shape[1]}x{b.shape[0]}"
        )
    metrics = compare_images(a, b, max_diff=args.max_diff, background=args.background)
    passed = metrics.within(max_bad_fraction=args.max_bad_fraction)
    if heat_path is not None:
        save_png(heat_path, heatmap(a, b, max_diff=args.max_diff, background=args.background))
    if args.json:
        record = metrics.to_dict()
        record.update(passed=passed, max_bad_fraction=args.max_bad_fraction, a=args.a, b=args.b)
        _say(sys.stdout, json.dumps(record))
    else:
        verdict = "PASS" if passed else "FAIL"
        _say(sys.stdout, metrics.format())
        _say(sys.stdout, f"{verdict}: bad pixel fraction {metrics.bad_fraction:.6g} "
                         f"{'<=' if passed else '>'} {args.max_bad_fraction:g}")
    return 0 if passed else 1


def parse_specular(text: str) -> tuple[float, float | None]:
    """``--specular KS[,NS]``: ks 0..1 and an optional shininess >= 0 (checked by
    :func:`rasterlab.scene.apply_overrides`)."""
    parts = text.split(",")
    try:
        if not 1 <= len(parts) <= 2:
            raise ValueError
        ks = float(parts[0])
        ns = float(parts[1]) if len(parts) == 2 else None
    except ValueError:
        raise RasterlabError(f"--specular: expected KS or KS,NS (e.g. 0.5,32), got {text!r}"
                             ) from None
    return ks, ns


def _delegate(module: str, argv: list[str]) -> int:
    import importlib

    try:
        mod = importlib.import_module(f"rasterlab.check.{module}")
    except ModuleNotFoundError as e:
        if e.name != f"rasterlab.check.{module}":
            raise
        raise RasterlabError(f"'{module}' is not available in this installation") from None
    return int(mod.main(argv))


# --------------------------------------------------------------------------- main


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rasterlab`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = False
    try:
        parser = build_parser()
        try:
            args, rest = parser.parse_known_args(argv)
        except SystemExit as e:  # --help
            return e.code if isinstance(e.code, int) else 0
        debug = bool(getattr(args, "debug", False))
        if args.command in ("conformance", "bench"):
            return _delegate(args.command, rest)
        if rest:
            raise UsageError(f"unrecognized arguments: {' '.join(rest)}")
        if args.command in _CHECK_COMMANDS:  # rasterlab.check.<module>.run(args)
            import importlib

            return int(importlib.import_module(
                f"rasterlab.check.{_CHECK_COMMANDS[args.command]}").run(args))
        return cmd_render(args) if args.command == "render" else cmd_diff(args)
    except KeyboardInterrupt:
        return 130
    except (UsageError, RasterlabError) as e:
        if debug and not isinstance(e, UsageError):
            traceback.print_exc()
        _say(sys.stderr, f"{PROG}: error: {e}")
        return 2
    except GpuUnavailableError as e:
        if debug:
            traceback.print_exc()
        _say(sys.stderr, f"{PROG}: error: GPU backend unavailable: {e}")
        return 3
