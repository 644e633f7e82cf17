"""Every figure of the package. matplotlib is imported here and only here; no backend is
selected at import (the command line selects a non-interactive one before plotting)."""

from __future__ import annotations

from pathlib import Path

#: matplotlib backends that cannot open a window (a direct run only saves there).
NON_INTERACTIVE = ("agg", "pdf", "ps", "svg", "pgf", "cairo")


def save_script_figures(script: str) -> list[Path]:
    """Save every open figure of a script run directly, say where, then show them if a
    window can open (the gallery's examples; sphinx-gallery captures figures itself).

    Parameters
    ----------
    script : str
        The script's path (``__file__``): the figures are ``<stem>.png`` in the current
        folder, or ``<stem>_1.png``, ``<stem>_2.png`` ... when there are several.

    Returns
    -------
    list of Path
        The files written, resolved.
    """
    import matplotlib.pyplot as plt

    nums = plt.get_fignums()
    stem = Path(script).stem
    names = [f"{stem}.png"] if len(nums) == 1 else [f"{stem}_{i}.png"
                                                    for i in range(1, len(nums) + 1)]  # fmt: skip
    for num, name in zip(nums, names, strict=True):
        plt.figure(num).savefig(name)
    paths = [Path(n).resolve() for n in names]
    print("saved the figures in", ", ".join(str(p) for p in paths))
    if plt.get_backend().lower() not in NON_INTERACTIVE:
        plt.show()
    return paths
