#!/usr/bin/env python3
"""A mutation check of the test suite: deliberate one-line bugs that the tests must catch.

Each mutant is (file, exact original text, mutated text, the pytest arguments that should
kill it, a one-line reason). For each, this script copies the repository's files (tracked
and untracked-but-not-ignored, as ``git ls-files`` lists them) into a temporary folder,
replaces the original text (which must occur exactly once) by the mutated one, and runs
those tests there with ``PYTHONPATH`` pointing at the copy and a fresh, empty
``NUMBA_CACHE_DIR`` (so no kernel comes from a cache). A mutant is *killed* when pytest
fails, *survived* when it passes, *stale* when its original text is not found once (the
code moved on: update the list). A baseline run of every named test file on the
unmutated copy comes first (``--no-baseline`` skips it): a failing baseline would make
every mutant look killed.

    python tools/mutants.py              # all, one at a time (slow: minutes)
    python tools/mutants.py --list       # the list
    python tools/mutants.py -k clip --jobs 2

The lists live beside this file: tools/mutants_curated.py (written beside the tests) and
tools/mutants_independent.py (written from the contract and the code without reading
the tests; names start with "I-"; with tools/mutants_grader.py, the fresh sets of round 2,
tools/mutants_round2.py and tools/mutants_round2_kernels.py, names "I2-" and "I2k-", and
issue 26's tools/mutants_round3_kernels.py, names "I3k-", and b96f7e9's
tools/mutants_round4_kernels.py, names "I4k-", and the install's background compile's
tools/mutants_round5_build.py, names "I5b-", and the compile's two locks'
tools/mutants_round6_build.py, names "I6b-", and the fragment kernel's helpers'
tools/mutants_round7_build.py, names "I7b-", each round reported apart);
tools/mutant_kinds.py has the Mutant type and the test files they name.

Exit status 0 only when every selected mutant was killed (and the baseline passed).
Not part of CI; run it after changing kernels, shaders, prepare, clip, obj or compare.
"""

from __future__ import annotations

import argparse
import fnmatch
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the lists beside this file
from mutant_kinds import INDEPENDENT_PREFIX, Mutant  # noqa: E402
from mutants_curated import CURATED  # noqa: E402
from mutants_independent import INDEPENDENT  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MUTANTS: list[Mutant] = CURATED + INDEPENDENT


def select(mutants: list[Mutant], pattern: str | None) -> list[Mutant]:
    """Mutants whose name or file contains ``pattern`` or matches it as a glob."""
    if not pattern:
        return mutants
    return [m for m in mutants if pattern in m.name or pattern in m.file
            or fnmatch.fnmatch(m.name, pattern)]


def repo_files(root: Path) -> list[str]:
    """Tracked and untracked-but-not-ignored files of the checkout that exist."""
    out = subprocess.run(["git", "-C", str(root), "ls-files", "-z", "--cached", "--others",
                          "--exclude-standard"], check=True, capture_output=True).stdout
    names = sorted({n for n in out.decode().split("\0") if n})
    return [n for n in names if (root / n).is_file()]


def make_copy(root: Path, files: list[str], dest: Path) -> None:
    for name in files:
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / name, target)


def apply(copy: Path, m: Mutant) -> str | None:
    """Apply the mutant in ``copy``; None, or why it is stale."""
    path = copy / m.file
    if not path.is_file():
        return f"{m.file} does not exist"
    text = path.read_text(encoding="utf-8")
    n = text.count(m.original)
    if n != 1:
        return f"original text found {n} times in {m.file}"
    path.write_text(text.replace(m.original, m.mutated), encoding="utf-8")
    return None


def test_env(copy: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy) + (os.pathsep + env["PYTHONPATH"]
                                     if env.get("PYTHONPATH") else "")
    env["NUMBA_CACHE_DIR"] = str(copy / ".numba-cache-mutant")  # fresh: the copy is new
    env["RASTERLAB_FAILURE_DIR"] = str(copy / "image-failures")
    env.setdefault("PYTHONHASHSEED", "0")
    if "RASTERLAB_MODELS" not in env:  # the copy is elsewhere: point at the checkout's
        models = ROOT.parent / "shared" / "models"
        if models.is_dir():
            env["RASTERLAB_MODELS"] = str(models)
    return env


def run_tests(copy: Path, tests: tuple[str, ...], timeout: float) -> tuple[int, str]:
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests]
    try:
        proc = subprocess.run(cmd, cwd=copy, env=test_env(copy), capture_output=True,
                              text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return -1, "timed out"
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip()]
    return proc.returncode, lines[-1] if lines else proc.stderr.strip()[-200:]


@dataclass
class Outcome:
    mutant: Mutant
    result: str  # killed | survived | stale | timeout
    seconds: float
    detail: str


def run_one(m: Mutant, source: Path, files: list[str], timeout: float,
            keep: bool) -> Outcome:
    t0 = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix=f"mutant-{m.name}-"))
    try:
        make_copy(source, files, work)
        missing = [t for t in m.tests if t.startswith("tests/") and
                   not (work / t.split("::")[0]).exists()]
        if missing:
            return Outcome(m, "stale", time.perf_counter() - t0, f"no test file {missing}")
        why = apply(work, m)
        if why is not None:
            return Outcome(m, "stale", time.perf_counter() - t0, why)
        rc, last = run_tests(work, m.tests, timeout)
        result = "timeout" if rc == -1 else ("survived" if rc == 0 else "killed")
        return Outcome(m, result, time.perf_counter() - t0, f"rc {rc}: {last}")
    finally:
        if not keep:
            shutil.rmtree(work, ignore_errors=True)


def imports_from(copy: Path) -> bool:
    """Whether Python started as the tests are imports the packages from ``copy`` (and not
    from the checkout an editable install points at)."""
    code = ("import cpu_raster, gpu_ref, rasterlab, rasterlab.paths as p; "
            "print(cpu_raster.__file__, gpu_ref.__file__, rasterlab.__file__, p.shaders_dir())")
    out = subprocess.run([sys.executable, "-c", code], cwd=copy, env=test_env(copy),
                         capture_output=True, text=True).stdout.split()
    return len(out) == 4 and all(Path(f).resolve().is_relative_to(copy.resolve()) for f in out)


def baseline(mutants: list[Mutant], source: Path, files: list[str],
             timeout: float) -> tuple[bool, str]:
    """Run every test file the mutants name on an unmutated copy; True if all pass."""
    tests = sorted({t for m in mutants for t in m.tests if t.startswith("tests/")})
    work = Path(tempfile.mkdtemp(prefix="mutant-baseline-"))
    try:
        make_copy(source, files, work)
        if not imports_from(work):
            return False, "the copy's packages are not the ones imported (PYTHONPATH?)"
        rc, last = run_tests(work, tuple(tests), timeout * 4)
        return rc == 0, f"rc {rc}: {last}"
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="print the mutants and exit")
    parser.add_argument("-k", dest="pattern", help="only mutants whose name or file "
                        "contains PATTERN (or whose name matches the glob)")
    parser.add_argument("--jobs", type=int, default=1, help="mutants run at once (default 1)")
    parser.add_argument("--timeout", type=float, default=900.0,
                        help="seconds per mutant's test run (default 900)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip the run of the named tests on the unmutated code")
    parser.add_argument("--keep", action="store_true", help="keep the temporary copies")
    parser.add_argument("--independent", action="store_true",
                        help=f"only the independent mutants (names {INDEPENDENT_PREFIX}*, I2*, "
                        "I3*, I4*, written without reading the tests); their score is always "
                        "reported apart")
    args = parser.parse_args(argv)
    mutants = select(MUTANTS, args.pattern)
    if args.independent:
        mutants = [m for m in mutants if m.independent]
    if args.list:
        for m in mutants:
            path = ROOT / m.file
            found = path.read_text(encoding="utf-8").count(m.original) if path.is_file() else 0
            state = "" if found == 1 else f"  [stale: original found {found} times]"
            print(f"{m.name:32s} {m.file:32s} {' '.join(m.tests)}{state}\n    {m.reason}")
        stale = sum(1 for m in mutants if not (ROOT / m.file).is_file()
                    or (ROOT / m.file).read_text(encoding="utf-8").count(m.original) != 1)
        n_ind = sum(m.independent for m in mutants)
        print(f"{len(mutants)} mutants ({n_ind} independent, {len(mutants) - n_ind} curated), "
              f"{stale} stale")
        return 1 if stale else 0
    if not mutants:
        print(f"no mutant matches {args.pattern!r}", file=sys.stderr)
        return 2
    files = repo_files(ROOT)
    # one snapshot of the working tree, so that edits made during the run change nothing
    snapshot = Path(tempfile.mkdtemp(prefix="mutant-snapshot-"))
    try:
        make_copy(ROOT, files, snapshot)
        return _run_all(mutants, snapshot, files, args)
    finally:
        shutil.rmtree(snapshot, ignore_errors=True)


def _run_all(mutants: list[Mutant], snapshot: Path, files: list[str],
             args: argparse.Namespace) -> int:
    if not args.no_baseline:
        t0 = time.perf_counter()
        passed, detail = baseline(mutants, snapshot, files, args.timeout)
        print(f"baseline: {'passed' if passed else 'FAILED'} in "
              f"{time.perf_counter() - t0:.0f} s ({detail})", flush=True)
        if not passed:
            return 1
    outcomes: list[Outcome] = []
    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        futures = [pool.submit(run_one, m, snapshot, files, args.timeout, args.keep)
                   for m in mutants]
        for k, fut in enumerate(futures, 1):
            o = fut.result()
            outcomes.append(o)
            print(f"[{k:2d}/{len(mutants)}] {o.result:8s} {o.seconds:6.1f} s  "
                  f"{o.mutant.name}: {o.detail}", flush=True)
    print()
    print("| mutant | file | result | seconds |")
    print("|---|---|---|---:|")
    for o in outcomes:
        print(f"| {o.mutant.name} | {o.mutant.file} | {o.result} | {o.seconds:.0f} |")
    counts = {r: sum(o.result == r for o in outcomes)
              for r in ("killed", "survived", "stale", "timeout")}
    print("\n" + ", ".join(f"{v} {k}" for k, v in counts.items()))
    for label, group in (("independent", [o for o in outcomes if o.mutant.independent]),
                         ("  of them round 2's (I2*)",
                          [o for o in outcomes if o.mutant.round2]),
                         ("  of them round 3's (I3*)",
                          [o for o in outcomes if o.mutant.round3]),
                         ("  of them round 4's (I4*)",
                          [o for o in outcomes if o.mutant.round4]),
                         ("  of them round 5's (I5*)",
                          [o for o in outcomes if o.mutant.round5]),
                         ("  of them round 6's (I6*)",
                          [o for o in outcomes if o.mutant.round6]),
                         ("  of them round 7's (I7*)",
                          [o for o in outcomes if o.mutant.round7]),
                         ("curated", [o for o in outcomes if not o.mutant.independent])):
        if group:
            killed = sum(o.result == "killed" for o in group)
            print(f"{label}: {killed}/{len(group)} killed")
    return 0 if counts["killed"] == len(outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
