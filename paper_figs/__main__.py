"""``python -m paper_figs [--out DIR] [--results DIR] [--rerun-3d [NAME ...]] [--with-3d MINUTES]``:
see :mod:`paper_figs.make`."""
import sys

from .make import main

if __name__ == "__main__":
    sys.exit(main())
