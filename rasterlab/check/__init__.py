"""The checking tools: image comparison (:mod:`.compare`), the HTML/JSON report
(:mod:`.report`), the conformance cases and their runner (:mod:`.cases`,
:mod:`.conformance`), the benchmark (:mod:`.bench`), ``explain`` (:mod:`.explain`, with
its catalogue :mod:`.catalogue`, the student's file :mod:`.student`, the hints
:mod:`.hints`), ``variants`` (:mod:`.variants`), ``grade`` (:mod:`.grade`), Gradescope's
results (:mod:`.gradescope`) and the confusion table (:mod:`.confusion`).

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
