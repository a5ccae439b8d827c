"""``rasterlab conformance [--out DIR] [-k PATTERN]``: every conformance case drawn on
both backends and compared, with the report (docs/conformance.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "run the CPU-vs-GPU conformance suite"
DESCRIPTION = "Render every conformance case on the CPU and GPU backends and compare them."


def _progress(k: int, n: int, res) -> None:
    m = res.metrics
    detail = res.error.strip() if res.error else (
        f"bad {m.bad_fraction:.4%}, coverage {m.coverage_mismatch}, max {m.max_abs}")
    status = "FAIL" if res.failed else "ok"
    print(f"[{k:3d}/{n}] {status:4s} {res.name}: {detail}", file=sys.stderr, flush=True)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="conformance-out", type=Path,
                   help="report folder (default: conformance-out)")
    p.add_argument("-k", dest="pattern", default=None,
                   help="only cases whose name contains PATTERN (or matches the glob)")


def run(args: argparse.Namespace) -> int:
    """Exit 0 when every case passed, 1 otherwise."""
    from rasterlab.conformance import runner
    from rasterlab.conformance.cases import Skipped

    skipped: list[Skipped] = []
    results = runner.run(args.out, args.pattern, progress=_progress, skipped=skipped)
    failed = [r for r in results if r.failed]
    also = ""
    if skipped:
        also = f", {len(skipped)} skipped ({', '.join(s.name for s in skipped)}: see above)"
    print(f"{len(results) - len(failed)} passed, {len(failed)} failed{also}; report: "
          f"{args.out / 'report.html'}")
    return 1 if failed else 0
