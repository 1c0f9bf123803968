"""Helpers every figure module uses: a pyplot-free Figure or the caller's axes, several results
with their labels, and saving in several formats."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from .._files import save_figure as save_figure_file


def new_figure(width: float, height: float):
    """A matplotlib Figure of ``width`` × ``height`` inches, constrained layout, no pyplot state."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def figure_axes(ax, width: float, height: float, **subplots):
    """``(figure, axes)``: the caller's ``ax`` and its figure, or a new figure with ``subplots(**subplots)``."""
    if ax is not None:
        return ax.figure, ax
    fig = new_figure(width, height)
    return fig, fig.subplots(**subplots)


def runs(results: Any, labels: Sequence[str] | None = None, name=lambda r: getattr(r, "name", None),
         is_one=lambda r: False) -> list[tuple[str, Any]]:
    """``(label, result)`` pairs of one result, a sequence of results or a mapping label → result.

    ``is_one(results)`` tells a single result that is itself a mapping (a JSON summary) from
    a mapping of results.

    Labels default to ``name(result)`` (e.g. the parameter set's name); repeated labels get
    ``#2``, ``#3``… so every line of an overlay stays distinguishable.
    """
    if isinstance(results, Mapping) and not is_one(results):
        pairs = [(str(k), v) for k, v in results.items()]
    else:
        items = list(results) if isinstance(results, (list, tuple)) else [results]
        if labels is not None and len(labels) != len(items):
            from ..errors import InputError

            raise InputError(f"labels: {len(labels)} given for {len(items)} results")
        pairs = [(labels[i] if labels is not None else (name(r) or f"run {i + 1}"), r) for i, r in enumerate(items)]
    seen: dict[str, int] = {}
    out = []
    for label, result in pairs:
        seen[label] = seen.get(label, 0) + 1
        out.append((label if seen[label] == 1 else f"{label} #{seen[label]}", result))
    return out


def save_figure(fig, stem: str | Path, formats: Sequence[str] = ("png", "svg"), dpi: int = 150) -> list[Path]:
    """Save ``fig`` as ``stem.<format>`` for each format; returns the paths."""
    paths = []
    for fmt in formats:
        path = Path(f"{stem}.{fmt}")
        save_figure_file(fig, path, dpi=dpi)  # atomic (damperlab._files), inside the output folder
        paths.append(path)
    return paths


def write(fig, path: str | Path | None, dpi: int = 110):
    """Save ``fig`` to ``path`` when one is given (format from its suffix); return ``fig``."""
    if path is not None:
        save_figure_file(fig, path, dpi=dpi)  # atomic (damperlab._files), inside the output folder
    return fig
