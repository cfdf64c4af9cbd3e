"""``python -m lubrication``: see :mod:`lubrication.cli`."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
