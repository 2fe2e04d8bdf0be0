"""Markdown pieces of report.md: user text shown literally, numbers with units, tables."""

from __future__ import annotations

import re
from collections.abc import Sequence
from urllib.parse import quote

_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|~&])")


def md(text: object) -> str:
    """User text (a description, a path, a failure reason) as literal Markdown on one line.

    Line breaks become spaces; every character that starts emphasis, code, a link or image
    (``[``), HTML (``<``, ``&``) or a table cell is backslash-escaped, and so is a first
    character that would make the line a heading, list or quote.
    """
    text = _MD_SPECIAL.sub(r"\\\1", " ".join(str(text).split()))
    return "\\" + text if text[:1] in ("#", "+", "-", "=") else text


def code(text: object) -> str:
    """User text (a path, a command) as a Markdown code span: shown literally, whatever it
    holds (the fence is longer than any run of backticks inside)."""
    text = " ".join(str(text).split())
    fence = "`" * (max((len(r) for r in re.findall(r"`+", text)), default=0) + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def fmt(v: float, unit: str = "") -> str:
    """A value to 4 significant digits, with its unit (none for ``-``)."""
    return f"{v:.4g}{(' ' + unit) if unit and unit != '-' else ''}"


def change(new: float, old: float) -> str:
    """The change from ``old`` to ``new`` in percent, signed."""
    return f"{100 * (new - old) / old:+.1f} %"


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    """A Markdown table's lines."""
    return [
        "| " + " | ".join(map(str, header)) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(map(str, r)) + " |" for r in rows),
    ]


def figure(path: str, caption: str) -> str:
    """An embedded figure: a relative link to the PNG (report.md sits in the run folder)."""
    return f"![{md(caption)}]({quote(path)})"
