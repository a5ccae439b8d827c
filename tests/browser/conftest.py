"""The browser the page tests open their pages in: Debian's ``chromium``, driven by
Playwright (the ``test`` extra) as the system browser (``executable_path``), so nothing is
downloaded: ``playwright install`` is never needed.

Without Chromium (or without Playwright, or when it will not start) the tests are skipped
with how to get it, unless ``RASTERLAB_REQUIRE_BROWSER=1`` (.ci/run sets it), which turns
the skip into a failure, as ``RASTERLAB_REQUIRE_GPU=1`` does for the GPU tests.
``RASTERLAB_CHROMIUM`` names another Chromium executable.
"""

from __future__ import annotations

import os
import shutil

import pytest

INSTALL = "apt-get install chromium (Debian), then pip install -e '.[test]' (playwright)"


def require_browser() -> bool:
    return os.environ.get("RASTERLAB_REQUIRE_BROWSER", "") == "1"


def no_browser(reason: str):
    """Skip (or fail under RASTERLAB_REQUIRE_BROWSER=1) because no browser can run."""
    if require_browser():
        pytest.fail(f"RASTERLAB_REQUIRE_BROWSER=1 but headless Chromium is unavailable: "
                    f"{reason}")
    pytest.skip(f"headless Chromium unavailable: {reason}; to get it: {INSTALL}")


def chromium_path() -> str | None:
    """``$RASTERLAB_CHROMIUM``, else the first of chromium, chromium-browser on PATH."""
    named = os.environ.get("RASTERLAB_CHROMIUM")
    if named:
        return shutil.which(named)
    return next(filter(None, map(shutil.which, ("chromium", "chromium-browser"))), None)


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium (a Playwright Browser) for a test module. Not for the session:
    while Playwright's sync API runs it marks its asyncio loop as the thread's running
    loop between calls, so ``asyncio.run`` in any later test of the session would fail;
    a module's tests run together (pytest-randomly shuffles modules whole), and the
    browser is stopped when they end."""
    exe = chromium_path()
    if exe is None:
        named = os.environ.get("RASTERLAB_CHROMIUM")
        no_browser(f"RASTERLAB_CHROMIUM={named} is not found" if named
                   else "no chromium (nor chromium-browser) on PATH")
    try:
        from playwright.sync_api import Error, sync_playwright
    except ImportError:
        no_browser("the playwright package is not installed")
    pw = sync_playwright().start()
    try:
        b = pw.chromium.launch(executable_path=exe, headless=True)
    except Error as e:
        pw.stop()
        no_browser(f"{exe} did not start: {str(e).splitlines()[0]}")
    yield b
    b.close()
    pw.stop()
