"""What the report's sections are made of: named tables, figures, paragraphs and folded details.

The templates (``templates/*.j2``) turn these into HTML; :class:`Numbering` gives every table
and figure its number, in page order, so the summary and the text can refer to them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

from .images import Picture


def fmt(value: Any, digits: int = 4) -> str:
    """Plain text of a value: numbers to ``digits`` significant digits, None as an em dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}" if math.isfinite(value) else str(value)
    if isinstance(value, (list, tuple)):
        return ", ".join(fmt(v, digits) for v in value)
    return str(value)


@dataclass
class Cell:
    """One table cell: its text, whether it is a number (right-aligned) and a status class."""

    text: str
    numeric: bool = False
    status: str = ""  # "ok", "warn", "fail" or ""


def cell(value: Any, digits: int = 4, status: str = "") -> Cell:
    if isinstance(value, Cell):
        return value
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    return Cell(fmt(value, digits), numeric, status)


@dataclass
class Table:
    """A named table: a caption, column headers and rows of cells."""

    name: str
    header: Sequence[str]
    rows: list[list[Cell]]
    note: str = ""
    row_classes: list[str] = field(default_factory=list)
    number: int = 0
    kind: str = "table"

    @classmethod
    def of(cls, name: str, header: Sequence[str], rows, *, digits: int = 4, note: str = "",
           row_classes: Sequence[str] | None = None) -> "Table":
        body = [[cell(v, digits) for v in row] for row in rows]
        return cls(name, list(header), body, note, list(row_classes or [""] * len(body)))


@dataclass
class Figures:
    """A group of figures shown side by side."""

    pictures: list[Picture]
    kind: str = "figures"


@dataclass
class Text:
    """A paragraph (``cls`` "note" for muted text, "verdict-ok/warn/fail" for a verdict)."""

    text: str
    cls: str = ""
    kind: str = "text"


@dataclass
class Items:
    """A bulleted list."""

    items: list[str]
    kind: str = "items"


@dataclass
class Details:
    """Folded pre-rendered HTML (the raw data of an output folder)."""

    summary: str
    html: str
    kind: str = "details"


@dataclass
class Folded:
    """Blocks folded under a summary line (open with ``is_open``)."""

    summary: str
    blocks: list
    is_open: bool = False
    kind: str = "folded"


@dataclass
class Part:
    """A subsection: a heading and its blocks."""

    title: str
    blocks: list = field(default_factory=list)


@dataclass
class Section:
    """A section of the report: id, title, introduction and parts."""

    ident: str
    title: str
    intro: list[str] = field(default_factory=list)
    parts: list[Part] = field(default_factory=list)


class Numbering:
    """Numbers every table and figure of the sections, in page order."""

    def __init__(self, sections: Sequence[Section]):
        tables = figures = 0
        for section in sections:
            for part in section.parts:
                blocks = [b for block in part.blocks for b in ([block] + (block.blocks if isinstance(block, Folded)
                                                                           else []))]
                for block in blocks:
                    if isinstance(block, Table):
                        tables += 1
                        block.number = tables
                    elif isinstance(block, Figures):
                        for p in block.pictures:
                            figures += 1
                            p.number = figures
        self.tables, self.figures = tables, figures
