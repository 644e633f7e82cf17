"""``python -m forceimpedance.cli``: the ``fic`` command line."""

import sys

from forceimpedance.cli import main

sys.exit(main())
