"""``python -m forceimpedance.cli``: the ``fic`` command line."""

import sys

from forceimpedance.cli import main

if __name__ == "__main__":
    sys.exit(main())
