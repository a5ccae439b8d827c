"""The grader's HTML pages: explain's page of one picture (:func:`write_html`) and grade's
gallery of a class (:func:`write_gallery`). Each page carries its text itself and links
only to the PNGs written beside it."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from rasterlab.atomic import write_atomic
from rasterlab.course.catalogue import DESCRIPTION, FIX, MISTAKES, SUMMARY, names_text
from rasterlab.diff.compare import heatmap
from rasterlab.diff.report import CSS
from rasterlab.grading.explain import (
    Explanation,
    details,
    pictures,
    trace_section,
    verdict_line,
)
from rasterlab.grading.judge import MAX_DIFF, crop_box, drawn_mask
from rasterlab.io.images import save_png

VERDICTS = ("correct", "mistake", "unknown", "error")  # grade's verdicts: the gallery's groups
THUMB = 160  # px: the gallery's thumbnails
# a long file name (an LMS's "Name_12345_assignsubmission_file_...png") or the path in an
# error wraps inside its cell instead of widening the table past the window
GALLERY_CSS = "td.name, td.feedback { overflow-wrap: anywhere; }"


def _catalogue_html(names) -> str:
    e = html.escape
    rows = "".join(f"<tr><td class=\"name\">{e(d['name'])}</td><td>{e(d['description'])}"
                   f"</td><td><code>{e(d['fix'])}</code></td></tr>" for d in details(names))
    return ("<table><thead><tr><th>mistake</th><th>the lab formula it breaks</th>"
            f"<th>the line that mends it</th></tr></thead><tbody>{rows}</tbody></table>")


def write_html(out_dir: Path, ex: Explanation, student: np.ndarray, correct: np.ndarray,
               best: np.ndarray, top: int, student_name: str, scene_name: str,
               background=None, page_name: str = "explain.html") -> Path:
    """``out_dir/explain.html`` with the student's image, the correct render, the best
    variant, the heat maps of the student's image against both (PNGs beside it), the
    ranking, and the catalogue's descriptions and fixes (the page carries them itself)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {"student.png": student, "correct.png": correct, "best.png": best,
             "heat-correct.png": heatmap(student, correct, max_diff=MAX_DIFF,
                                         background=background),
             "heat-best.png": heatmap(student, best, max_diff=MAX_DIFF, background=background)}
    if ex.region is not None:  # where the picture differs, enlarged on the page
        x0, y0, x1, y1 = ex.region.box
        cut = (slice(max(0, y0 - 8), y1 + 9), slice(max(0, x0 - 8), x1 + 9))
        files["region-student.png"] = np.ascontiguousarray(student[cut])
        files["region-correct.png"] = np.ascontiguousarray(correct[cut])
    for name, image in files.items():
        save_png(out_dir / name, image)
    e = html.escape

    def fig(name: str, caption: str) -> str:
        return (f'<figure><a href="{name}"><img src="{name}" width="300" alt="{e(caption)}">'
                f"</a><figcaption>{e(caption)}</figcaption></figure>")

    verdict = verdict_line(ex).removeprefix("verdict: ").removeprefix(f"{ex.verdict}: ")
    cls = "pass" if ex.verdict == "correct" else "fail"
    rows = []
    for k, group in enumerate(pictures(ex)[:top], start=1):
        first = group[0]
        desc = "; ".join(SUMMARY[m] for m in first.mistakes) or "the labs' formulas, no mistake"
        also = "".join(f"<br>= {e(names_text(x.mistakes))}" for x in group[1:])
        rows.append(f"<tr><td>{k}</td><td class=\"name\">{e(names_text(first.mistakes))}{also}"
                    f"</td><td>{e(desc)}</td><td>{100 * first.bad_fraction:.3f}%</td>"
                    f"<td>{first.mean_abs:.3f}</td><td>{first.coverage_mismatch}</td></tr>")
    notes = []
    if ex.note:
        notes.append(f"<p class=\"desc\">Note: {e(ex.note)}.</p>")
    if ex.named:
        notes.append("<h2>What to mend</h2>" + _catalogue_html(ex.named))
    if ex.verdict == "unknown":
        notes.append(f"<p class=\"desc\">Hint: {e(ex.hint or 'none')}.</p>")
    if ex.region is not None:
        notes.append(f"<p class=\"desc\">The picture {e(ex.region.text())}, enlarged:</p>"
                     '<p class="thumbs"><img src="region-student.png" width="300" '
                     'style="image-rendering: pixelated" alt="the region, student">'
                     '<img src="region-correct.png" width="300" '
                     'style="image-rendering: pixelated" alt="the region, correct"></p>')
    section = trace_section(ex)
    if section:
        notes.append("<h2>The numbers behind one pixel</h2>" + section)
    if ex.indistinguishable:
        notes.append("<p class=\"desc\">These mistakes cannot change this scene's picture, "
                     "so explain cannot tell them apart here: "
                     f"{e(', '.join(ex.indistinguishable))}.</p>")
    best_caption = f"best: {names_text(ex.best.mistakes)}"
    page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>rasterlab explain: {e(student_name)}</title>
<style>{CSS}</style>
</head>
<body>
<h1>rasterlab explain</h1>
<p class="env"><code>{e(student_name)}</code> against <code>{e(scene_name)}</code>,
{ex.width}x{ex.height}, {len(ex.ranking)} variants in {ex.seconds:.1f} s</p>
<p class="summary"><span class="status {cls}">{e(ex.verdict)}</span> {e(verdict)}</p>
{chr(10).join(notes)}
<p class="thumbs">{fig("student.png", "the student's image")}{fig("correct.png", "correct render")}
{fig("best.png", best_caption)}</p>
<p class="thumbs">{fig("heat-correct.png", "student vs correct")}
{fig("heat-best.png", "student vs " + names_text(ex.best.mistakes))}</p>
<p class="desc">Heat maps: black where equal, gray-blue within {MAX_DIFF}, yellow to red
above it, magenta where only one of the two drew (background {tuple(background or ())}).</p>
<table>
<thead><tr><th>#</th><th>variant</th><th>what it does</th><th>bad pixels (&gt; {ex.max_diff})</th>
<th>mean abs</th><th>coverage mismatch (px)</th></tr></thead>
<tbody>
{chr(10).join(rows)}
</tbody>
</table>
<details><summary>The catalogue of mistakes</summary>
{_catalogue_html(MISTAKES)}
</details>
</body>
</html>
"""
    path = out_dir / page_name
    write_atomic(path, lambda f: f.write(page.encode("utf-8")), "HTML")
    return path


def rows_html(rows: list, pictures: bool = False) -> str:
    """grade's ``rows`` as the gallery's tables, one per verdict (correct, mistake,
    unknown, error), each row the submission, its verdict, score and feedback; with
    ``pictures`` also its thumbnail and heat map (the files beside its explain page)."""
    e = html.escape
    parts = []
    for verdict in VERDICTS:
        group = [r for r in rows if r.verdict == verdict]
        if not group:
            continue
        lines = []
        for r in group:
            imgs = ""
            if pictures and r.page:
                folder = r.page.rsplit("/", 1)[0]
                imgs = (f'<td><a href="{e(r.page)}"><img src="{e(folder)}/thumb.png" '
                        f'alt="{e(r.name)}"></a></td><td><img src="{e(folder)}/thumb-heat.png" '
                        f'alt="heat map"></td>')
            elif pictures:
                imgs = "<td></td><td></td>"
            feedback = (" ".join(f"{m}: {DESCRIPTION[m]} Fix: {FIX[m]}" for m in r.mistakes)
                        or (f"Hint: {r.hint}" if r.hint else "") or r.message or "")
            lines.append(f"<tr>{imgs}<td class=\"name\">{e(r.name)}</td>"
                         f"<td>{e(r.verdict)} {e(' + '.join(r.mistakes))}</td>"
                         f"<td>{r.score:g}/{r.max_score:g}</td>"
                         f"<td class=\"feedback\">{e(feedback)}</td></tr>")
        heads = ("<th>picture</th><th>against the correct render</th>" if pictures else "")
        parts.append(f"<h2>{e(verdict)} ({len(group)})</h2><table><thead><tr>{heads}"
                     "<th>submission</th><th>verdict</th><th>score</th><th>feedback</th>"
                     "</tr></thead><tbody>" + "\n".join(lines) + "</tbody></table>")
    return "\n".join(parts)


def write_gallery(out: Path, rows: list, scene_name: str) -> Path:
    """``out/index.html``: one line per submission of ``rows`` (grade's Rows: thumbnail,
    heat map against the correct render, verdict, feedback, a link to its explain page),
    grouped by verdict (:func:`rows_html`)."""
    e = html.escape
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>rasterlab grade: {e(scene_name)}</title>
<style>{CSS}{GALLERY_CSS}</style></head><body>
<h1>rasterlab grade</h1>
<p class="env">{len(rows)} submissions against <code>{e(scene_name)}</code>. Heat maps:
black where equal to the correct render, gray-blue within 2, yellow to red above it,
magenta where only one of the two drew.</p>
{rows_html(rows, pictures=True)}
</body></html>
"""
    path = out / "index.html"
    write_atomic(path, lambda f: f.write(page.encode("utf-8")), "HTML")
    return path


def write_submission_page(folder: Path, ex: Explanation, pixels: np.ndarray, vs,
                          reference: np.ndarray, name: str, scene_name: str) -> Path:
    """One submission's explain page in ``folder`` (:func:`write_html`) and the gallery's
    two thumbnails beside it: the picture and its heat map against ``reference`` (the
    correct render), both cut to the drawn region of either. Returns the page's path."""
    from PIL import Image

    page = write_html(folder, ex, pixels, np.asarray(vs.correct),
                      np.asarray(vs.image(ex.best.bits)), 5, name, scene_name, vs.background)
    heat = heatmap(pixels, reference, max_diff=MAX_DIFF, background=vs.background)
    # the thumbnails show the drawn region (either picture's), not the whole image
    box = crop_box([drawn_mask(pixels, np.asarray(vs.correct), vs.background)], margin=8)
    for file, image in (("thumb.png", pixels), ("thumb-heat.png", heat)):
        im = Image.fromarray(np.ascontiguousarray(image[box]))
        im.thumbnail((THUMB, THUMB))
        save_png(folder / file, np.asarray(im))
    return page
