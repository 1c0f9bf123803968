"""Atomic file writing: a result is written to a temporary file beside its target, then renamed.

So a result on disk is never half-written, whatever interrupts the writer.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import InputError


def replace_into(path: str | Path, write) -> Path:
    """Write through ``write(tmp_path)`` to a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{path.parent}: cannot create folder ({exc.strerror})") from None
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o644)  # mkstemp makes the file private; results are ordinary files
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Write a text file atomically, UTF-8 encoded."""
    return replace_into(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
