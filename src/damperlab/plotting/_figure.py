"""The two helpers every figure module uses: a pyplot-free Figure and saving in several formats."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from .._files import save_figure as save_figure_file


def new_figure(width: float, height: float):
    """A matplotlib Figure of ``width`` × ``height`` inches, constrained layout, no pyplot state."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def save_figure(fig, stem: str | Path, formats: Sequence[str] = ("png", "svg"), dpi: int = 150) -> list[Path]:
    """Save ``fig`` as ``stem.<format>`` for each format; returns the paths."""
    paths = []
    for fmt in formats:
        path = Path(f"{stem}.{fmt}")
        save_figure_file(fig, path, dpi=dpi)  # atomic, inside the output folder
        paths.append(path)
    return paths
