"""Every figure of the package. matplotlib is imported here and only here; no backend is
selected at import (the command line selects a non-interactive one before plotting)."""
