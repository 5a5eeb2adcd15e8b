"""Tables of text for the terminal and for markdown (benchmarks, `geoslope chart`)."""

from __future__ import annotations

__all__ = ["text_table"]


def text_table(cells: list[list[str]], markdown: bool = False, rule: bool = False) -> str:
    """Rows of cells, the first the header, as aligned plain text or as a markdown table.

    ``rule`` puts a line of dashes under the plain-text header.
    """
    if markdown:
        lines = ["| " + " | ".join(c) + " |" for c in cells]
        lines.insert(1, "|" + "---|" * len(cells[0]))
        return "\n".join(lines)
    widths = [max(len(c[i]) for c in cells) for i in range(len(cells[0]))]
    lines = ["  ".join(c[i].ljust(widths[i]) for i in range(len(c))).rstrip() for c in cells]
    if rule:
        lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
