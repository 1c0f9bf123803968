"""HTML building blocks of the report: escaped text, tables, embedded figures and the page.

Everything is produced with the standard library (:func:`html.escape`, :mod:`base64`); the
page carries its style inline and references nothing outside itself, so it renders offline.
"""

from __future__ import annotations

import base64
import html
import math
import struct
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
LONG_LIST = 12  # lists longer than this are summarised rather than printed in full
WIDE_FIGURE = 1400  # [px] figures at least this wide take a whole row of the grid

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0;color:#1d232a;
  background:#fff;line-height:1.45;font-size:15px}
header{background:#1f3b57;color:#fff;padding:1.2rem 2rem}
header h1{margin:0 0 .3rem 0;font-size:1.6rem}
header p{margin:.1rem 0;color:#d7e2ec}
main{padding:0 2rem 2rem 2rem;max-width:1600px}
nav ol{margin:.4rem 0 0 0;padding-left:1.2rem;columns:2}
nav a{color:#fff}
section{border-top:3px solid #1f3b57;margin-top:1.6rem}
h2{font-size:1.35rem;margin:.8rem 0 .4rem 0;color:#1f3b57}
h3{font-size:1.12rem;margin:1.1rem 0 .3rem 0}
h4{font-size:1rem;margin:.9rem 0 .3rem 0;color:#34495e}
h5{font-size:.95rem;margin:.7rem 0 .2rem 0;color:#4a5b6c}
h6{font-size:.9rem;font-weight:600;font-style:italic;margin:.6rem 0 .2rem 0;color:#4a5b6c}
p.note{color:#5b6670;margin:.3rem 0}
table{border-collapse:collapse;margin:.3rem 0 .8rem 0;font-size:.88rem}
th,td{border:1px solid #c9d2da;padding:.2rem .5rem;text-align:left;vertical-align:top}
th{background:#eef2f6}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.changed td{background:#fff1b8}
code{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.85em}
details{margin:.3rem 0 .8rem 0}
summary{cursor:pointer;color:#1f3b57;font-weight:600}
.figures{display:grid;grid-template-columns:repeat(auto-fill,minmax(540px,1fr));gap:1rem;margin:.5rem 0;
  align-items:start}
figure{margin:0;border:1px solid #dde3e8;padding:.4rem;background:#fff}
figure.wide{grid-column:1/-1}
figure img{max-width:100%;height:auto;display:block;margin:0 auto}
figcaption{font-size:.8rem;color:#5b6670;margin-top:.2rem}
"""


def esc(text: Any) -> str:
    """``text`` as escaped HTML (quotes included)."""
    return html.escape(str(text), quote=True)


def heading(level: int, text: str, ident: str | None = None) -> str:
    """An ``<h1>``–``<h6>`` element (levels beyond 6 are clamped)."""
    level = min(max(level, 1), 6)
    attr = f' id="{esc(ident)}"' if ident else ""
    return f"<h{level}{attr}>{esc(text)}</h{level}>"


def note(text: str) -> str:
    """A muted explanatory paragraph."""
    return f'<p class="note">{esc(text)}</p>'


def is_scalar(value: Any) -> bool:
    """True for JSON scalars (numbers, strings, booleans, null)."""
    return value is None or isinstance(value, (str, int, float, bool))


def is_scalar_list(value: Any) -> bool:
    """True for a list of JSON scalars."""
    return isinstance(value, list) and all(is_scalar(v) for v in value)


def format_value(value: Any, digits: int = 4) -> str:
    """Plain text of a JSON value: numbers to ``digits`` significant digits, long lists summarised."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.{digits}g}" if math.isfinite(value) else str(value)
    if isinstance(value, (list, tuple)):
        if len(value) > LONG_LIST and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return f"{len(value)} values, {format_value(min(value), digits)} … {format_value(max(value), digits)}"
        shown = [format_value(v, digits) for v in value[:LONG_LIST]]
        more = f", … ({len(value)} in all)" if len(value) > LONG_LIST else ""
        return "[" + ", ".join(shown) + more + "]"
    if isinstance(value, Mapping):
        return ", ".join(f"{k}: {format_value(v, digits)}" for k, v in value.items())
    return str(value)


def cell(value: Any, tag: str = "td", digits: int = 4) -> str:
    """One table cell; numbers right-aligned, to ``digits`` significant digits."""
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    cls = ' class="num"' if numeric and tag == "td" else ""
    return f"<{tag}{cls}>{esc(format_value(value, digits))}</{tag}>"


def table(header: Sequence[Any], rows: Iterable[Sequence[Any]], row_classes: Iterable[str] | None = None,
          digits: int = 4) -> str:
    """A table with a header row; ``row_classes`` gives each body row a CSS class (or "")."""
    rows = list(rows)
    classes = list(row_classes) if row_classes is not None else [""] * len(rows)
    head = "<tr>" + "".join(cell(h, "th") for h in header) + "</tr>"
    body = "".join((f'<tr class="{esc(c)}">' if c else "<tr>") + "".join(cell(v, digits=digits) for v in row) + "</tr>"
                   for row, c in zip(rows, classes))
    return f"<table><thead>{head}</thead><tbody>{body}</tbody></table>"


def key_value_table(items: Mapping[str, Any]) -> str:
    """A two-column table of names and values."""
    return table(("name", "value"), items.items())


def png_size(data: bytes) -> tuple[int, int] | None:
    """Width and height [px] of PNG bytes, or ``None`` if the bytes are not a PNG."""
    if len(data) < 24 or not data.startswith(PNG_SIGNATURE) or data[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", data[16:24])


def figure(path: Path, caption: str) -> str:
    """A ``<figure>`` holding the PNG at ``path`` as a base64 data URI, or a note if it is no PNG.

    Figures at least :data:`WIDE_FIGURE` pixels wide (multi-panel charts) span the whole row.
    """
    data = path.read_bytes()
    size = png_size(data)
    if size is None:
        return note(f"{caption}: not a PNG file, left out")
    uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    wide = ' class="wide"' if size[0] >= WIDE_FIGURE else ""
    return (f'<figure{wide}><img src="{uri}" alt="{esc(caption)}" width="{size[0]}" height="{size[1]}">'
            f"<figcaption>{esc(caption)}</figcaption></figure>")


def figures(items: Iterable[tuple[Path, str]]) -> str:
    """A grid of figures from ``(path, caption)`` pairs (empty string if there are none)."""
    parts = [figure(path, caption) for path, caption in items]
    return f'<div class="figures">{"".join(parts)}</div>' if parts else ""


def page(title: str, subtitle: Sequence[str], toc: Sequence[tuple[str, str]], body: str) -> str:
    """The whole document: inline style, a header with a table of contents, then ``body``."""
    links = "".join(f'<li><a href="#{esc(ident)}">{esc(text)}</a></li>' for ident, text in toc)
    lines = "".join(f"<p>{esc(s)}</p>" for s in subtitle)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{esc(title)}</title><style>{CSS}</style></head><body>"
            f"<header><h1>{esc(title)}</h1>{lines}<nav><ol>{links}</ol></nav></header>"
            f"<main>{body}</main></body></html>\n")
