"""Notebook summaries (``_repr_html_``) of result objects: sizes, variables and units, no array dump."""

from __future__ import annotations

import html
from typing import Iterable


def dataset_html(title: str, dataset, lines: Iterable[str] = ()) -> str:
    """HTML summary of an ``xarray.Dataset``: dimensions, each variable with its dims and units.

    Parameters
    ----------
    title : str
        Class or result name shown in bold.
    dataset : xarray.Dataset
        The data to describe.
    lines : iterable of str
        Extra plain-text lines shown under the title (key numbers).
    """
    dims = ", ".join(f"{html.escape(str(k))}: {v}" for k, v in dataset.sizes.items())
    rows = "".join(
        f"<tr><td>{html.escape(str(name))}</td><td>{html.escape(', '.join(map(str, var.dims)))}</td>"
        f"<td>{html.escape(str(var.attrs.get('units', '')))}</td>"
        f"<td>{html.escape(str(var.attrs.get('long_name', '')))}</td></tr>"
        for name, var in dataset.data_vars.items())
    extra = "".join(f"<div>{html.escape(line)}</div>" for line in lines)
    return (f"<div><b>{html.escape(title)}</b> ({dims}){extra}<table><tr><th>variable</th><th>dims</th>"
            f"<th>units</th><th>meaning</th></tr>{rows}</table></div>")
