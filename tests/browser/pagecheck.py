"""The checker of the page tests: one HTML file opened by its file:// URL in headless
Chromium at a 1280 x 900 window, and what a reader of it would miss.

The rules (:func:`check_page`), each a line of ``PageCheck.problems`` when broken:

- **loaded**: the ``load`` event fired within ``TIMEOUT_MS`` and ``document.readyState``
  is ``complete``; no script error was thrown.
- **every image decoded**: each ``<img>`` has ``complete && naturalWidth > 0`` (a missing,
  truncated or non-image file has naturalWidth 0).
- **no network**: every request the page made went to a ``file:`` URL (or an inline
  ``data:`` one); any other is aborted before it leaves the machine, and named. A local
  file that failed to load (a missing stylesheet, say) is named too.
- **usable at 1280 px wide**: the window is 1280 px wide and the page itself does not
  scroll sideways there: ``document.documentElement.scrollWidth <=
  document.documentElement.clientWidth`` (the window less a vertical scroll bar), with
  every ``<details>`` opened (what a reader may unfold counts too). A wide
  table may scroll inside its own container (``overflow-x: auto``): that does not widen
  the page, so it passes; anything that makes the whole page scroll sideways fails, and
  the outermost elements that stick out past the right edge are named.

On failure :func:`assert_page_works` saves a full-page screenshot and a note with the
page's path and the problems, ``<name>.png`` and ``<name>.txt``, under
``failure_dir()/browser`` (``$RASTERLAB_FAILURE_DIR`` or ./image-failures, as the image
tests do), and its message names them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rasterlab.diff.image_check import failure_dir

WIDTH, HEIGHT = 1280, 900
TIMEOUT_MS = 20_000
LOCAL_SCHEMES = ("file:", "data:")

# what the page shows once loaded (its <details> opened): its state, its images, how wide
_FACTS_JS = """() => {
  document.querySelectorAll('details').forEach(d => { d.open = true; });
  const root = document.documentElement;
  const edge = root.clientWidth;
  const out = [];  // outermost elements whose right edge is past the window's
  for (const el of document.body ? document.body.querySelectorAll('*') : []) {
    if (el.getBoundingClientRect().right <= edge + 0.5) continue;
    if (out.some(o => o.contains(el))) continue;
    out.push(el);
    if (out.length >= 3) break;
  }
  return {
    ready: document.readyState,
    innerWidth: window.innerWidth,
    clientWidth: edge,
    scrollWidth: root.scrollWidth,
    images: [...document.images].map(i => ({src: i.getAttribute('src') || '',
                                            complete: i.complete, width: i.naturalWidth})),
    wide: out.map(e => ({tag: e.tagName.toLowerCase(), cls: e.className || '',
                         right: Math.round(e.getBoundingClientRect().right)})),
  };
}"""


@dataclass
class PageCheck:
    """What :func:`check_page` found on one page."""

    path: Path
    problems: list[str] = field(default_factory=list)
    images: int = 0  # <img> elements on the page
    requests: list[str] = field(default_factory=list)  # every URL the page asked for
    screenshot: Path | None = None

    @property
    def ok(self) -> bool:
        return not self.problems


def _wide_text(facts: dict) -> str:
    parts = [f"<{w['tag']}{' class=' + repr(w['cls']) if w['cls'] else ''}> to {w['right']} px"
             for w in facts["wide"]]
    return "; ".join(parts) or "no single element"


def _judge(facts: dict, check: PageCheck) -> None:
    p = check.problems
    if facts["ready"] != "complete":
        p.append(f"document.readyState is {facts['ready']!r} after load")
    if facts["innerWidth"] != WIDTH:
        p.append(f"the window is {facts['innerWidth']} px wide, not {WIDTH}")
    check.images = len(facts["images"])
    for im in facts["images"]:
        if not (im["complete"] and im["width"] > 0):
            p.append(f"image not decoded: <img src={im['src']!r}> (complete={im['complete']}, "
                     f"naturalWidth={im['width']})")
    if facts["scrollWidth"] > facts["clientWidth"]:
        p.append(f"the page scrolls sideways at {WIDTH} px: scrollWidth "
                 f"{facts['scrollWidth']} > clientWidth {facts['clientWidth']} "
                 f"(past the edge: {_wide_text(facts)})")


def check_page(browser, path: Path, shot: Path | None = None) -> PageCheck:
    """Open ``path`` in a fresh ``WIDTH`` x ``HEIGHT`` page of ``browser`` (a Playwright
    Browser) and judge it by the module's rules; on a problem, save a full-page screenshot
    to ``shot`` (when given)."""
    from playwright.sync_api import Error

    path = Path(path).absolute()
    check = PageCheck(path)
    page = browser.new_page(viewport={"width": WIDTH, "height": HEIGHT})
    loaded: list[bool] = []
    failed: list[str] = []
    errors: list[str] = []

    def route(r) -> None:  # nothing but local files leaves the page
        if r.request.url.startswith(LOCAL_SCHEMES):
            r.continue_()
        else:
            r.abort()

    page.route("**/*", route)
    page.on("request", lambda r: check.requests.append(r.url))
    page.on("requestfailed", lambda r: failed.append(f"{r.url} ({r.failure})"))
    page.on("load", lambda *_: loaded.append(True))
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        try:
            page.goto(path.as_uri(), wait_until="load", timeout=TIMEOUT_MS)
        except Error as e:
            check.problems.append(f"did not load: {str(e).splitlines()[0]}")
        if not loaded:
            check.problems.append(f"the load event did not fire within {TIMEOUT_MS} ms")
        outside = [u for u in check.requests if not u.startswith(LOCAL_SCHEMES)]
        check.problems += [f"needs the network: {u}" for u in outside]
        check.problems += [f"a local file did not load: {f}" for f in failed
                           if f.startswith(LOCAL_SCHEMES)]
        check.problems += [f"script error: {e}" for e in errors]
        if loaded:
            _judge(page.evaluate(_FACTS_JS), check)
        if check.problems and shot is not None:
            shot.parent.mkdir(parents=True, exist_ok=True)
            try:
                page.screenshot(path=str(shot), full_page=True, timeout=TIMEOUT_MS)
                check.screenshot = shot
            except Error as e:
                check.problems.append(f"(no screenshot: {str(e).splitlines()[0]})")
    finally:
        page.close()
    return check


def assert_page_works(browser, path: Path, name: str) -> PageCheck:
    """:func:`check_page`; on a problem save ``<name>.png`` (the screenshot) and
    ``<name>.txt`` (the page's path, the problems) under ``failure_dir()/browser`` and
    fail naming them."""
    folder = failure_dir() / "browser"
    check = check_page(browser, path, folder / f"{name}.png")
    if check.ok:
        return check
    note = folder / f"{name}.txt"
    folder.mkdir(parents=True, exist_ok=True)
    note.write_text(f"page: {check.path}\n" + "".join(f"- {p}\n" for p in check.problems),
                    encoding="utf-8")
    shot = check.screenshot or "(none)"
    raise AssertionError(f"{name}: {check.path} in Chromium at {WIDTH}x{HEIGHT}:\n"
                         + "\n".join(f"  - {p}" for p in check.problems)
                         + f"\nscreenshot: {shot}; note: {note}")
