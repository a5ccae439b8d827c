"""examples/course/lab4.ipynb runs as a student meets it: every cell in a fresh kernel
(nbclient, of the test extra), in the notebook's own folder, and shows what it says it
shows (the picture, the comparison, the verdict card); it is committed without outputs.
"""

from __future__ import annotations

import os
from pathlib import Path

import nbformat
from nbclient import NotebookClient

REPO = Path(__file__).resolve().parents[2]
NOTEBOOK = REPO / "examples" / "course" / "lab4.ipynb"
CELL_SECONDS = 900  # a cold kernel compiles the course kernels in its first render


def _outputs(cell) -> tuple[str, set[str]]:
    """(the text and HTML the cell showed, the MIME types it showed)."""
    text, kinds = [], set()
    for out in cell.get("outputs", []):
        if out.get("output_type") == "stream":
            text.append(out.get("text", ""))
            kinds.add("text/plain")
        for kind, value in out.get("data", {}).items():
            kinds.add(kind)
            if kind in ("text/plain", "text/html"):
                text.append(value if isinstance(value, str) else "".join(value))
    return "".join(text), kinds


def test_the_notebook_is_committed_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)


def test_the_lab4_notebook_runs(monkeypatch):
    # the kernel imports this checkout's rasterlab, whatever is installed
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=CELL_SECONDS, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    shown = [_outputs(c) for c in nb.cells if c.cell_type == "code"]
    assert not any("Traceback" in text for text, _ in shown)
    assert any("image/png" in kinds for _, kinds in shown)  # the Frame shows its picture
    compared = next(text for text, _ in shown if "bad pixels" in text or "no GPU" in text)
    assert "no GPU backend here" not in compared or os.environ.get("RASTERLAB_REQUIRE_GPU") != "1"
    card = next(text for text, kinds in shown if "text/html" in kinds)
    assert "no-final-flip" in card and "data:image/png;base64," in card
    assert "mistake ('no-final-flip',)" in shown[-1][0]
