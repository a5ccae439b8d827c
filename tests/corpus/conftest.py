"""The corpus, built once per test session for test_corpus_sanity and
test_corpus_verdicts (see test_corpus_sanity's docstring for the variables)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from tests.corpus.make_corpus import SHARED_MODELS, build_corpus


@pytest.fixture(scope="session")
def corpus(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    given = os.environ.get("RASTERLAB_CORPUS_DIR")
    if given:
        root = Path(given)
        rows = json.loads((root / "manifest.json").read_text(encoding="utf-8"))
        for r in rows:
            r["file"] = str(root / r["file"])
            r["scene"] = str(root / r["scene"])
        return rows
    out = tmp_path_factory.mktemp("corpus")
    if os.environ.get("RASTERLAB_CORPUS_FULL"):
        return build_corpus(out)
    head = (SHARED_MODELS / "african_head" / "african_head.obj").is_file()
    # lab 2 (ties are most frequent there), the small lab 4 (the model covers 6% of the
    # image: a defect of 0.3% of the image is 5% of the model) and a real model
    return build_corpus(out, only={"lab2-flat", "corpus-lab4-small",
                                   "corpus-african-head" if head else "corpus-phong-texture"})
