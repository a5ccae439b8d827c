"""``python -m rasterlab ...``: the same as the ``rasterlab`` console script."""

import sys

from rasterlab.cli import main

if __name__ == "__main__":
    sys.exit(main())
