"""``rasterlab bench``: the render timings of docs/performance.md (and ``--startup``,
docs/startup.md)."""

from __future__ import annotations

import argparse
import json
import sys

from rasterlab.bench import renders

HELP = "time the CPU renderer"
DESCRIPTION = renders.__doc__.split("\n\n")[1]  # what the bench renders, and how


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("-k", dest="pattern", help="only scenes whose name contains PATTERN")
    p.add_argument("--repeat", type=int, default=5, help="warm renders per scene (5)")
    p.add_argument("--no-cold", action="store_true",
                   help="skip the fresh-process cold renders and peak memory")
    p.add_argument("--no-whole", action="store_true",
                   help="skip the whole renders from OBJ files (parse + prepare + draw)")
    p.add_argument("--no-views", action="store_true",
                   help="skip the views table (render_views against one render per camera)")
    p.add_argument("--startup", action="store_true",
                   help="also the start-up table: whole processes cold, warm and on the GPU "
                        "(rasterlab.bench.startup)")


def run(args: argparse.Namespace) -> int:
    """Print the tables (or JSON); exit 0."""
    def progress(row: dict) -> None:
        print(f"{row['scene']}: cpu {row['cpu_ms']:.1f} ms, gpu {row['gpu_ms']:.1f} ms",
              file=sys.stderr, flush=True)

    result = renders.run(args.pattern, args.repeat, not args.no_cold, progress,
                         not args.no_whole, not args.no_views)
    if args.startup:
        from rasterlab.bench import startup

        result["startup"] = startup.run()
    print(json.dumps(result, indent=2) if args.json else renders.format_table(result))
    if args.startup and not args.json:
        print("\n" + startup.format_table(result["startup"]))
    return 0
