"""Image comparison, for the project's own tests and for yours (docs/library.md): the
metrics, heat maps and strips (:mod:`.compare`), the assertion of an image test with its
failure images (:mod:`.image_check`), the HTML/JSON report (:mod:`.report`) and the pytest
plugin (:mod:`.pytest_plugin`: ``image_snapshot``). Importing it loads neither backend.

>>> from rasterlab.diff import assert_images_close, compare_images, load_rgb
"""

from rasterlab.diff.compare import Metrics, compare_images, heatmap
from rasterlab.diff.image_check import assert_images_close, check_images
from rasterlab.io.images import load_rgb, save_png

__all__ = ["Metrics", "assert_images_close", "check_images", "compare_images", "heatmap",
           "load_rgb", "save_png"]
