"""The page checker itself (tests/browser/pagecheck.py) on hand-written pages: a good page
passes, and each broken one (an image that does not decode, a script or an image from the
network, a stylesheet that is not there, a page wider than 1280 px, also once a <details>
is unfolded, a script error) fails with its reason and leaves a screenshot; a wide table
that scrolls inside its own box passes."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from tests.browser.pagecheck import WIDTH, assert_page_works, check_page

GOOD = '<p>a picture:</p><img src="ok.png" width="300" alt="ok">'
BROKEN = {  # name -> (body, what the problem line says)
    "missing-image": ('<img src="nothing-here.png" alt="gone">', "image not decoded"),
    "not-an-image": ('<img src="fake.png" alt="fake">', "image not decoded"),
    "network-script": ('<script src="http://example.com/x.js"></script>',
                       "needs the network: http://example.com/x.js"),
    "network-image": ('<img src="https://example.com/a.png" alt="far">',
                      "needs the network: https://example.com/a.png"),
    "missing-stylesheet": ('<link rel="stylesheet" href="gone.css">',
                           "a local file did not load"),
    "too-wide": ('<div style="width: 2000px">wide</div>', "the page scrolls sideways"),
    "wide-table": ('<table><tr><td style="white-space: nowrap">' + "word " * 400
                   + "</td></tr></table>", "the page scrolls sideways"),
    "wide-in-details": ('<details><summary>more</summary><pre>' + "x" * 400
                        + "</pre></details>", "the page scrolls sideways"),
    "script-error": ("<script>nosuchfunction()</script>", "script error"),
}


def _page(folder, name: str, body: str):
    Image.fromarray(np.full((20, 30, 3), 200, np.uint8)).save(folder / "ok.png")
    (folder / "fake.png").write_bytes(b"\x89PNG\r\n\x1a\n not an image")
    path = folder / f"{name}.html"
    path.write_text(f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
                    f"<title>{name}</title></head><body>{GOOD}{body}</body></html>",
                    encoding="utf-8")
    return path


def test_a_good_page_passes(browser, tmp_path):
    check = check_page(browser, _page(tmp_path, "good", ""), tmp_path / "shot.png")
    assert check.ok, check.problems
    assert check.images == 1 and check.screenshot is None
    assert all(u.startswith("file:") for u in check.requests) and len(check.requests) == 2


def test_a_wide_table_in_its_own_scroll_box_passes(browser, tmp_path):
    body = ('<div style="overflow-x: auto"><table><tr><td style="white-space: nowrap">'
            + "word " * 400 + "</td></tr></table></div>")
    check = check_page(browser, _page(tmp_path, "boxed", body))
    assert check.ok, check.problems


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_each_broken_page_fails_with_a_screenshot(browser, tmp_path, monkeypatch, name):
    monkeypatch.setenv("RASTERLAB_FAILURE_DIR", str(tmp_path / "failures"))
    body, says = BROKEN[name]
    path = _page(tmp_path, name, body)
    with pytest.raises(AssertionError) as info:
        assert_page_works(browser, path, name)
    message = str(info.value)
    assert says in message, message
    assert str(path) in message
    shot = tmp_path / "failures" / "browser" / f"{name}.png"
    assert f"screenshot: {shot}" in message
    with Image.open(shot) as im:
        assert im.width == WIDTH or name.startswith("wide") or name == "too-wide"
    note = (tmp_path / "failures" / "browser" / f"{name}.txt").read_text(encoding="utf-8")
    assert note.startswith(f"page: {path}\n") and says in note
