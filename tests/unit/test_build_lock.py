"""rasterlab/build_lock.py: the lock an editable install's kernel compile holds while it runs
beside pip, the wait for pip's install of numba, and what the compile leaves in the lock
file (docs/startup.md, "Kernels compiled at install time")."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from rasterlab import build_lock
from tests.helpers import release_later

pytestmark = pytest.mark.skipif(not build_lock.can_lock(), reason="no flock on this platform")

LOCK_FILE = Path(build_lock.__file__)


def test_take_is_exclusive_and_starts_an_empty_file(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    path.write_text("ok 12.0\n")  # what the last compile left
    fd = build_lock.take(path)
    assert fd is not None
    try:
        assert path.read_text() == ""  # no stale result while this one runs
        assert build_lock.take(path) is None  # a second compile does not start
        assert build_lock.held(path)
    finally:
        os.close(fd)
    assert not build_lock.held(path)
    fd = build_lock.take(path)  # free again once the holder is gone
    assert fd is not None
    os.close(fd)


def test_held_is_false_without_a_file_or_a_holder(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    assert not build_lock.held(path)
    path.write_text("ok 3.0\n")
    assert not build_lock.held(path)


def test_wait_returns_at_once_when_no_compile_runs(tmp_path):
    notes = []
    path = tmp_path / build_lock.LOCK_NAME
    assert build_lock.wait(path, lambda: notes.append(1)) is False
    path.write_text("ok 3.0\n")
    assert build_lock.wait(path, lambda: notes.append(1)) is False
    assert notes == []


def test_wait_says_so_once_and_returns_when_the_compile_ends(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    fd = build_lock.take(path)
    notes = []
    start = time.monotonic()
    timer = release_later(fd, 0.5)
    assert build_lock.wait(path, lambda: notes.append(1)) is True
    waited = time.monotonic() - start
    timer.join()
    assert notes == [1]
    assert waited >= 0.45  # it waited for the release, and returned soon after it
    assert waited < 10


def test_wait_gives_up_after_its_timeout(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    fd = build_lock.take(path)
    try:
        start = time.monotonic()
        assert build_lock.wait(path, None, timeout=0.3) is True
        waited = time.monotonic() - start
    finally:
        os.close(fd)
    assert 0.25 <= waited < 5


def test_result_reads_the_last_line_or_nothing(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    assert build_lock.result(path) == ""
    fd = build_lock.take(path)
    build_lock._write(fd, "failed: a much longer reason than the next one")
    build_lock._write(fd, "ok 2.5")
    os.close(fd)
    assert build_lock.result(path) == "ok 2.5"  # the file rewritten, not appended


def dist(site: Path, folder: str, record: bool = True) -> Path:
    info = site / folder
    info.mkdir(parents=True)
    if record:
        (info / "RECORD").write_text("")
    return info / "RECORD"


def test_records_are_found_by_normalised_distribution_name(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    dist(a, "Pillow-13.0.0.dist-info")
    dist(a, "typing_extensions-4.16.0.dist-info")
    dist(a, "numba-0.68.1.dist-info", record=False)  # pip writes RECORD last: not yet there
    dist(b, "numba-0.68.1.dist-info")
    (a / "numpy").mkdir()  # a package folder is not a distribution
    found = build_lock._records([str(a), str(tmp_path / "missing"), str(b)],
                                ("pillow", "typing-extensions", "numba", "numpy"))
    assert sorted(found) == ["numba", "pillow", "typing-extensions"]


def test_records_take_the_first_site_folder(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    old = dist(a, "numba-0.60.0.dist-info")
    os.utime(old, (1000.0, 1000.0))
    dist(b, "numba-0.68.1.dist-info")
    assert build_lock._records([str(a), str(b)], ("numba",)) == {"numba": 1000.0}


def sleeper(seconds: float) -> subprocess.Popen:
    """A stand-in pip that ends after ``seconds`` and is not reaped until the test waits
    for it (an ended process its parent has not reaped yet has ended all the same)."""
    return subprocess.Popen([sys.executable, "-c", f"import time; time.sleep({seconds})"])


def within(seconds: float, fn, *args):
    """fn(*args) in a daemon thread: its result, or a failure (not a hang) after
    ``seconds``."""
    out = []
    thread = threading.Thread(target=lambda: out.append(fn(*args)), daemon=True)
    thread.start()
    thread.join(seconds)
    assert out, f"{fn.__name__} did not return within {seconds} s"
    return out[0]


def test_wait_for_dists_installed_by_this_pip_starts_at_once(tmp_path):
    since = time.time() - 5
    dist(tmp_path, "numba-0.68.1.dist-info")
    dist(tmp_path, "numpy-2.4.6.dist-info")
    pip = sleeper(30)
    try:
        start = time.monotonic()
        assert build_lock.wait_for_dists(("numba", "numpy"), [str(tmp_path)], pip.pid,
                                         since) == ""
        assert time.monotonic() - start < 5  # pip has not ended: they were new
    finally:
        pip.kill()
        pip.wait()


def test_wait_for_dists_counts_a_record_written_at_the_hooks_instant_as_new(tmp_path):
    since = time.time()
    for name in ("numba-0.68.1.dist-info", "numpy-2.4.6.dist-info"):
        os.utime(dist(tmp_path, name), (since, since))
    pip = sleeper(30)
    try:
        assert within(10, build_lock.wait_for_dists, ("numba", "numpy"), [str(tmp_path)],
                      pip.pid, since) == ""
    finally:
        pip.kill()
        pip.wait()


def test_wait_for_dists_installed_before_waits_for_pip_to_end(tmp_path):
    for name in ("numba-0.68.1.dist-info", "numpy-2.4.6.dist-info"):
        os.utime(dist(tmp_path, name), (1000.0, 1000.0))  # there before this pip began
    pip = sleeper(0.6)
    start = time.monotonic()
    assert within(20, build_lock.wait_for_dists, ("numba", "numpy"), [str(tmp_path)],
                  pip.pid, time.time()) == ""
    assert pip.poll() is not None  # pip may have replaced them: its end was waited for
    assert time.monotonic() - start >= 0.4
    pip.wait()


def test_wait_for_dists_one_old_one_new_waits_for_pip(tmp_path):
    os.utime(dist(tmp_path, "numba-0.60.0.dist-info"), (1000.0, 1000.0))
    dist(tmp_path, "numpy-2.4.6.dist-info")
    pip = sleeper(0.6)
    assert within(20, build_lock.wait_for_dists, ("numba", "numpy"), [str(tmp_path)],
                  pip.pid, time.time() - 5) == ""
    assert pip.poll() is not None
    pip.wait()


def test_wait_for_dists_starts_when_the_last_one_arrives(tmp_path):
    since = time.time() - 5
    dist(tmp_path, "numpy-2.4.6.dist-info")
    pip = sleeper(30)
    timer = threading.Timer(0.4, dist, (tmp_path, "numba-0.68.1.dist-info"))
    try:
        start = time.monotonic()
        timer.start()
        assert build_lock.wait_for_dists(("numba", "numpy"), [str(tmp_path)], pip.pid,
                                         since) == ""
        waited = time.monotonic() - start
    finally:
        timer.join()
        pip.kill()
        pip.wait()
    assert 0.3 <= waited < 5


def test_wait_for_dists_names_what_pip_never_installed(tmp_path):
    dist(tmp_path, "numpy-2.4.6.dist-info")
    pip = sleeper(0.3)
    why = within(20, build_lock.wait_for_dists, ("numba", "numpy", "llvmlite"),
                 [str(tmp_path)], pip.pid, time.time() - 5)
    pip.wait()
    assert why == "not installed: llvmlite, numba"


def test_wait_for_dists_without_an_installer_looks_once(tmp_path):
    os.utime(dist(tmp_path, "numba-0.68.1.dist-info"), (1000.0, 1000.0))
    assert build_lock.wait_for_dists(("numba",), [str(tmp_path)], 0, time.time()) == ""
    assert build_lock.wait_for_dists(("numba", "numpy"), [str(tmp_path)], 0,
                                     time.time()) == "not installed: numpy"


def test_run_writes_ok_removes_its_folders_and_releases(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    scratch = tmp_path / "scratch"
    (scratch / "cache").mkdir(parents=True)
    fd = build_lock.take(path)
    code = build_lock.run(fd, [sys.executable, "-c", "print('compiled')"], dict(os.environ),
                          str(tmp_path), [str(scratch)])
    assert code == 0
    done = build_lock.result(path)
    assert done.startswith("ok ")
    assert float(done.split()[1]) >= 0
    assert not scratch.exists()
    assert not build_lock.held(path)


def test_run_writes_the_failures_last_line(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    fd = build_lock.take(path)
    code = build_lock.run(fd, [sys.executable, "-c",
                               "import sys; print('drew the demo'); "
                               "print('one', file=sys.stderr); "
                               "print('ImportError: no numba', file=sys.stderr); sys.exit(3)"],
                          dict(os.environ), str(tmp_path), [])
    assert code == 3
    assert build_lock.result(path) == "failed: ImportError: no numba"
    assert not build_lock.held(path)


def test_run_of_a_failure_that_printed_only_to_stdout(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    fd = build_lock.take(path)
    code = build_lock.run(fd, [sys.executable, "-c",
                               "import sys; print('first'); print('no kernels'); sys.exit(2)"],
                          dict(os.environ), str(tmp_path), [])
    assert code == 2
    assert build_lock.result(path) == "failed: no kernels"


def test_run_of_a_missing_program_fails_in_words(tmp_path):
    path = tmp_path / build_lock.LOCK_NAME
    fd = build_lock.take(path)
    code = build_lock.run(fd, [str(tmp_path / "no-such-python")], dict(os.environ),
                          str(tmp_path), [])
    assert code == 1
    assert build_lock.result(path).startswith("failed: ")


def run_main(tmp_path, args: list[str], command: list[str]) -> tuple[int, Path]:
    """build_lock.py run as the install starts it, holding a lock this test took."""
    path = tmp_path / build_lock.LOCK_NAME
    fd = build_lock.take(path)
    try:
        proc = subprocess.run([sys.executable, "-I", str(LOCK_FILE), str(fd), str(tmp_path)] + args
                              + ["--"] + command, pass_fds=(fd,), timeout=120)
    finally:
        os.close(fd)
    return proc.returncode, path


def test_main_runs_the_command_once_the_dists_are_there(tmp_path):
    out = tmp_path / "ran"
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    # numpy is installed where this interpreter looks, and no pip is running (installer 0)
    code, path = run_main(tmp_path, [str(scratch), "0", repr(time.time()), "numpy"],
                          [sys.executable, "-c", f"open({str(out)!r}, 'w').write('yes')"])
    assert code == 0
    assert out.read_text() == "yes"
    assert build_lock.result(path).startswith("ok ")
    assert not scratch.exists()


def test_main_does_not_compile_without_numba_installed(tmp_path):
    out = tmp_path / "ran"
    code, path = run_main(tmp_path, ["", "0", repr(time.time()),
                                     "numpy,no-such-dist-of-rasterlab"],
                          [sys.executable, "-c", f"open({str(out)!r}, 'w').write('yes')"])
    assert code == 1
    assert not out.exists()
    assert build_lock.result(path) == "failed: not installed: no-such-dist-of-rasterlab"


def test_main_without_dists_runs_at_once(tmp_path):
    out = tmp_path / "ran"
    code, path = run_main(tmp_path, ["", "0", "0", ""],
                          [sys.executable, "-c", f"open({str(out)!r}, 'w').write('yes')"])
    assert code == 0
    assert out.exists()


#: a stand-in warm-up: releases the render's lock as the real one does after the kernels
#: of a render with nothing to clip, then compiles on ("the clipper's") until told to end
RELEASING = """
import importlib.util, os, sys, time
spec = importlib.util.spec_from_file_location("bl", sys.argv[1])
bl = importlib.util.module_from_spec(spec); spec.loader.exec_module(bl)
open(sys.argv[2], "w").write(os.environ.get(bl.RENDER_FD_ENV, ""))
assert bl.release_render() is True
assert bl.release_render() is False  # once: the variable is gone
end = time.monotonic() + 60
while not os.path.exists(sys.argv[3]) and time.monotonic() < end:
    time.sleep(0.05)
"""


def test_run_lets_renders_go_on_before_the_last_kernels(tmp_path):
    """The warm-up releases the lock renders wait for (release_render, through the
    descriptor run passes it) while the whole compile's lock stays held until it ends."""
    path = tmp_path / build_lock.LOCK_NAME
    whole = tmp_path / build_lock.WHOLE_NAME
    seen, go = tmp_path / "fd", tmp_path / "go"
    fd = build_lock.take(path)
    command = [sys.executable, "-c", RELEASING, str(LOCK_FILE), str(seen), str(go)]
    codes = []
    runner = threading.Thread(target=lambda: codes.append(build_lock.run(
        fd, command, dict(os.environ), str(tmp_path), [], whole)))
    runner.start()
    try:
        end = time.monotonic() + 60
        while (not seen.exists() or build_lock.held(path)) and time.monotonic() < end:
            time.sleep(0.05)
        assert seen.read_text() == str(fd)
        assert not build_lock.held(path)  # a render goes on
        assert build_lock.held(whole)  # another compile does not start yet
        assert build_lock.result(path) == ""  # no result before the end
    finally:
        go.write_text("")
        runner.join(60)
    assert codes == [0]
    assert build_lock.result(path).startswith("ok ")
    assert not build_lock.held(whole)


def test_release_render_without_a_runner_does_nothing(monkeypatch, tmp_path):
    monkeypatch.delenv(build_lock.RENDER_FD_ENV, raising=False)
    assert build_lock.release_render() is False
    monkeypatch.setenv(build_lock.RENDER_FD_ENV, "not-a-number")
    assert build_lock.release_render() is False


def test_a_lock_that_cannot_be_made_is_not_taken(tmp_path):
    assert build_lock.take(tmp_path / "no-such-folder" / build_lock.LOCK_NAME) is None


def test_release_render_unlocks_closes_and_forgets_the_descriptor(tmp_path, monkeypatch):
    """In the warm-up: the lock is free at once, the runner's descriptor is closed (not
    left open in a process that compiles on for seconds) and its variable gone, so no
    process the warm-up starts afterwards is told a descriptor number it does not hold."""
    path = tmp_path / build_lock.LOCK_NAME
    fd = build_lock.take(path)
    monkeypatch.setenv(build_lock.RENDER_FD_ENV, str(fd))
    released = build_lock.release_render()
    if not released:
        os.close(fd)
    assert released is True
    assert build_lock.RENDER_FD_ENV not in os.environ
    assert not build_lock.held(path)
    with pytest.raises(OSError):
        os.fstat(fd)
