"""``build_report``: one self-contained HTML file from the output folders of damperlab commands."""

from __future__ import annotations

from datetime import datetime
from pathlib import Path
from typing import Iterable, Sequence

from .._files import write_text
from ..errors import InputError
from .collect import find_outputs, find_parameter_sets
from .html import page
from .sections import KIND_SECTIONS, SECTION_ORDER, output_section, parameter_section, provenance_section

DEFAULT_TITLE = "damperlab report"


def build_report(dirs: Iterable[str | Path], out_path: str | Path, *, title: str | None = None,
                 command_lines: Sequence[str] | None = None) -> Path:
    """Write one offline HTML report of the outputs found in ``dirs``.

    Each folder may be an output folder of ``damperlab simulate``, ``calibrate``,
    ``sensitivity``, ``fv`` or ``optimize`` (recognised by its JSON file, see
    :data:`damperlab.report.collect.KIND_FILES`) or hold such folders up to two levels
    down. The report has a section per kind found, the parameter sets (from ``*.toml``
    files and ``result.nc``) with their sources and the values changed from the paper's
    set, and a provenance block. Figures (every PNG of an output folder) are embedded as
    base64 data URIs and the style is inline: the file needs nothing else to render.

    Parameters
    ----------
    dirs : iterable of str or Path
        Folders to report on, in the order they should appear.
    out_path : str or Path
        The HTML file to write (written to a temporary file, then renamed).
    title : str, optional
        Title of the page (default ``"damperlab report"``).
    command_lines : sequence of str, optional
        Command lines to list in the provenance block (e.g. the one that built the report).

    Returns
    -------
    Path
        ``out_path``.

    Raises
    ------
    InputError
        If no folder is given, a folder does not exist or holds no recognised output, or a
        JSON file cannot be read.
    """
    dirs = [Path(d) for d in dirs]
    if not dirs:
        raise InputError("no output folder given")
    outputs = sorted(find_outputs(dirs), key=lambda o: SECTION_ORDER.index(o.kind))  # stable: folder order kept
    sets, skipped = find_parameter_sets(dirs, outputs)
    created = datetime.now().astimezone()
    title = title or DEFAULT_TITLE
    body, toc = [], []
    if sets or skipped:
        body.append(parameter_section(sets, skipped))
        toc.append(("sec-parameters", "Parameters"))
    for kind in SECTION_ORDER:
        folders = [o for o in outputs if o.kind == kind]
        if folders:
            body.append(output_section(kind, folders))
            toc.append((f"sec-{kind}", KIND_SECTIONS[kind].title))
    body.append(provenance_section(outputs, sets, list(command_lines or ()), created))
    toc.append(("sec-provenance", "Provenance"))
    subtitle = [f"{len(outputs)} output folder(s): " + ", ".join(o.label for o in outputs),
                f"Written {created:%Y-%m-%d %H:%M} (self-contained: figures embedded, nothing fetched)"]
    return _write_atomically(Path(out_path), page(title, subtitle, toc, "".join(body)))


def _write_atomically(path: Path, text: str) -> Path:
    try:
        return write_text(path, text)
    except OSError as exc:
        raise InputError(f"{path}: cannot write the report ({exc.strerror})") from None
