"""Markdown tables for the result files and the README."""

from __future__ import annotations


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cells) + " |" for cells in rows]
    return "\n".join(lines)


def replace_between(doc, begin: str, end: str, text: str) -> None:
    """Replace what lies between the lines ``begin`` and ``end`` of the file ``doc`` by ``text``; nothing else of it
    changes.  Each marker must be there once, ``begin`` first: otherwise a ValueError naming the file and the counts."""
    from pathlib import Path

    doc = Path(doc)
    page = doc.read_text()
    n_begin, n_end = page.count(begin), page.count(end)
    if n_begin != 1 or n_end != 1 or page.index(begin) > page.index(end):
        raise ValueError(f"{doc} must hold the line {begin} once and, after it, the line {end} once (found {n_begin} "
                         f"and {n_end})")  # fmt: skip
    head, rest = page.split(begin)
    doc.write_text(f"{head}{begin}\n{text.rstrip()}\n{end}{rest.split(end)[1]}")
