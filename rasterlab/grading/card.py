"""Explain's verdict card: the HTML an explanation shows in a notebook cell
(``Explanation._repr_html_``). One self-contained fragment, the pictures inline as PNG
data URIs (no files, no server): the verdict, the student's picture beside the correct
render and their heat map, each cut to the drawn region of either picture, and what to
mend. It knows nothing of how the verdict was reached: explain hands it the pieces.
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Sequence

import numpy as np

from rasterlab.io.images import to_pil

SHOW_WIDTH = 240  # px: each picture's width on the card (small regions are enlarged)


def png_data_uri(image: np.ndarray) -> str:
    """``data:image/png;base64,...`` of ``image`` ((H, W, 3) uint8, row 0 at the top)."""
    buf = io.BytesIO()
    to_pil(np.ascontiguousarray(image)).save(buf, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _figure(image: np.ndarray, caption: str) -> str:
    """One picture at SHOW_WIDTH px: a small region enlarged pixel by pixel, a large one
    cut down to twice that first (the card stays small)."""
    e = html.escape
    if image.shape[1] > 2 * SHOW_WIDTH:
        pil = to_pil(np.ascontiguousarray(image))
        pil.thumbnail((2 * SHOW_WIDTH, 2 * SHOW_WIDTH * image.shape[0] // image.shape[1] + 1))
        image = np.asarray(pil)
    return (f'<figure style="display:inline-block;margin:0 8px 0 0">'
            f'<img src="{png_data_uri(image)}" width="{SHOW_WIDTH}" alt="{e(caption)}" '
            f'style="image-rendering:pixelated;border:1px solid #888">'
            f"<figcaption style=\"font-size:85%\">{e(caption)}</figcaption></figure>")


def card_html(verdict: str, line: str, pictures: Sequence[tuple[np.ndarray, str]],
              mend: Sequence[dict[str, str]], notes: Sequence[str] = ()) -> str:
    """The card: ``verdict`` ("correct", "mistake", "unknown"), its one ``line``, the
    ``pictures`` (image, caption) side by side, the ``mend`` rows (each a catalogue entry:
    name, description, fix) and ``notes`` (plain sentences: the hint, the region)."""
    e = html.escape
    color = {"correct": "#1a7f37", "mistake": "#b35900"}.get(verdict, "#8250df")
    rows = "".join(f"<tr><td><code>{e(d['name'])}</code></td><td>{e(d['description'])}</td>"
                   f"<td><code>{e(d['fix'])}</code></td></tr>" for d in mend)
    table = ("<table><thead><tr><th>mistake</th><th>the lab formula it breaks</th>"
             f"<th>the line that mends it</th></tr></thead><tbody>{rows}</tbody></table>"
             if mend else "")
    paras = "".join(f"<p>{e(n)}</p>" for n in notes)
    figures = "".join(_figure(image, caption) for image, caption in pictures)
    return (f'<div class="rasterlab-explain"><p><b style="color:{color}">{e(verdict)}</b> '
            f"{e(line)}</p><div>{figures}</div>{table}{paras}</div>")
