"""The checking tools: image comparison (:mod:`.compare`), the HTML/JSON report
(:mod:`.report`), the conformance cases and their runner (:mod:`.cases`,
:mod:`.conformance`), the benchmark (:mod:`.bench`) and ``explain`` (:mod:`.explain`).

Only these tools and the CLI import both backends, and they do so lazily, inside the
functions that render; importing :mod:`rasterlab.check` imports neither.

>>> from rasterlab.check import assert_images_close, compare_images
"""

from rasterlab.check.compare import (
    Metrics,
    assert_images_close,
    compare_images,
    heatmap,
    load_rgb,
    save_png,
)

__all__ = ["Metrics", "assert_images_close", "compare_images", "heatmap", "load_rgb",
           "save_png"]
