"""The Markdown pieces the sections of ``docs/stability.md`` share: a table and the 4-digit
number format."""

from __future__ import annotations


def table(rows, header) -> list[str]:
    """A Markdown table's lines: the header, its rule and one line per row (each cell
    ``str()``-ed)."""
    out = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def g(x) -> str:
    """``x`` to 4 significant digits (``{:.4g}``)."""
    return f"{x:.4g}"
