"""The ``rasterlab`` command line (docs/contract.md §2): the parser, the exit codes and the
one-line errors. Each subcommand is a module of :mod:`rasterlab.commands` with ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int`` (and optionally ``EPILOG`` and
``DESCRIPTION``), listed in :data:`COMMANDS`.

::

    rasterlab --version
    rasterlab [--debug] render [INPUT] [-o OUT.png] [--backend cpu|gpu] [...]
                        [--depth OUT.npy|OUT.png] [--ids OUT.npy|OUT.png]
                        [--normals OUT.npy|OUT.png] [--turntable N]
    rasterlab [--debug] diff A.png B.png [--heatmap OUT.png] [--max-diff N]
                                         [--max-bad-fraction F] [--background R,G,B]
                                         [--json]
    rasterlab [--debug] conformance [--out DIR] [-k PATTERN]
    rasterlab [--debug] bench [--json] [-k PATTERN] [--repeat N] [--no-cold] [...]
    rasterlab [--debug] explain STUDENT.png SCENE.toml [--json] [--out DIR] [--top N]
                        [--variants VARIANTS.npz] [--gradescope FILE]
    rasterlab [--debug] trace SCENE.toml --pixel X,Y [--json]
    rasterlab [--debug] variants SCENE.toml -o VARIANTS.npz
    rasterlab [--debug] grade SUBMISSIONS SCENE.toml [--variants VARIANTS.npz] [--csv FILE]
                        [--json] [--out DIR] [--jobs N]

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
  Frame's maps (docs/contract.md §11; the encodings in :mod:`rasterlab.io.maps`); the maps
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
import importlib
import sys
import traceback
from collections.abc import Sequence
from typing import NoReturn

from rasterlab import __version__
from rasterlab.commands.args import PROG, UsageError, say
from rasterlab.errors import GpuUnavailableError, RasterlabError

# the subcommands in the order of --help: each a module of rasterlab.commands
COMMANDS = ("render", "diff", "explain", "trace", "variants", "grade", "conformance",
            "bench")


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and an exception, not usage text + exit."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def _add_debug(parser: argparse.ArgumentParser, *, top: bool) -> None:
    # On the subcommands the default is SUPPRESS, so that "--debug render" is not undone.
    parser.add_argument(
        "--debug",
        action="store_true",
        default=False if top else argparse.SUPPRESS,
        help="show the traceback of an error (the exit code stays the same)",
    )


def command(name: str):
    """The module of subcommand ``name`` (rasterlab.commands.<name>)."""
    return importlib.import_module(f"rasterlab.commands.{name}")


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
    for name in COMMANDS:
        mod = command(name)
        p = sub.add_parser(name, help=mod.HELP, description=getattr(mod, "DESCRIPTION", None),
                           epilog=getattr(mod, "EPILOG", None),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        _add_debug(p, top=False)
        mod.add_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rasterlab`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = False
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as e:  # --help
            return e.code if isinstance(e.code, int) else 0
        debug = bool(getattr(args, "debug", False))
        return int(command(args.command).run(args))
    except KeyboardInterrupt:
        return 130
    except (UsageError, RasterlabError) as e:
        if debug and not isinstance(e, UsageError):
            traceback.print_exc()
        say(sys.stderr, f"{PROG}: error: {e}")
        return 2
    except GpuUnavailableError as e:
        if debug:
            traceback.print_exc()
        say(sys.stderr, f"{PROG}: error: GPU backend unavailable: {e}")
        return 3
