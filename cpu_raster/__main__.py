"""``python -m cpu_raster ...``: the same as the ``rasterlab`` console script."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
