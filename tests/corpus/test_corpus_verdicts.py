"""explain on the acceptance corpus (tests/corpus/README.md): pictures of course scenes
drawn by a student-style solution written without reading explain's code, correct, with
harmless choices, with defects outside the catalogue and with catalogue mistakes, saved
as PNG, BMP, TIFF, JPEG from two encoders (Pillow's libjpeg, and a numpy one), saved
twice, WebP. docs/contract.md §9 and docs/explain.md say what must hold:

- no false "correct" on any file, at any quality (the worst error explain can make);
- no wrong name: a mistake is named only when it made the file;
- correct work is "correct" when lossless, and lossy from quality 75 up.

On failure the table and every wrong verdict are written to image-failures/corpus.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from tests.corpus.verdicts import judge, judged_quality, table

FAILURES = Path(__file__).resolve().parents[2] / "image-failures" / "corpus.md"


@pytest.fixture(scope="module")
def results(corpus: list[dict[str, Any]]):
    return judge(corpus)


def _report(results, wrong) -> str:
    from rasterlab.grading.explain import verdict_line

    text = table(results) + "\n\n" + "\n".join(
        f"- {kind}: {row['file']}: {verdict_line(ex)}" for row, ex, kind in wrong)
    FAILURES.parent.mkdir(exist_ok=True)
    FAILURES.write_text(text + "\n", encoding="utf-8")
    return text


def test_no_false_correct_and_no_wrong_name(results) -> None:
    wrong = [(row, ex, kind) for row, ex, kind, _ in results
             if kind in ("false-correct", "wrong-name")]
    assert not wrong, _report(results, wrong)


def test_correct_work_is_correct(results) -> None:
    """Lossless, or lossy of quality 75 and up (as explain estimates it); below that
    "unknown: too lossy to be called correct" is the contract's answer."""
    missed = [(row, ex, kind) for row, ex, kind, _ in results
              if kind == "missed" and judged_quality(row, ex) >= 75]
    assert not missed, _report(results, missed)


def test_the_corpus_has_every_kind_of_file(results) -> None:
    """The verdict tests above mean something only on a corpus with each truth in
    lossless and lossy files (and with defects the catalogue cannot name)."""
    kinds = {(row["truth"], row["lossy"]) for row, *_ in results}
    assert {("correct", False), ("correct", True), ("outside", False),
            ("outside", True), ("catalogue", False), ("catalogue", True)} <= kinds
