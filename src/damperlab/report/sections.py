"""The report's sections: parameters, one per kind of output, and provenance.

Each kind of output folder is shown by topics (:data:`KIND_SECTIONS`): a topic collects the
entries of the folder's JSON file whose top-level key, the other JSON files whose name, and
the figures whose file name match its patterns; what no topic claims is shown under
"Settings and results" (JSON entries), "Other JSON files" (folded) and "Further figures"
(PNG), so nothing a command writes is left out of the report.
"""

from __future__ import annotations

import math
import platform
import re
from dataclasses import dataclass
from datetime import datetime
from typing import Any, Iterable, Mapping, Sequence

from ..errors import ParameterError
from ..parameters import default_parameters, field_info, flatten
from ..simulation import package_version
from .collect import OutputFolder, ParameterSet
from .html import esc, figures, format_value, heading, is_scalar_list, note, table
from .jsonview import view


@dataclass(frozen=True)
class Topic:
    """A subsection: JSON keys and figure names (regular expressions, case-insensitive)."""

    title: str
    keys: str = r"(?!)"
    figures: str = r"(?!)"


@dataclass(frozen=True)
class KindSection:
    """How one kind of output folder is shown."""

    title: str
    topics: tuple[Topic, ...] = ()


KIND_SECTIONS = {
    "simulate": KindSection("Simulation", (Topic("Time signals and spectra", figures=r"."),)),
    "calibrate": KindSection("Calibration", (
        Topic("Measured vs model PSD before and after calibration", r"psd|spectr|before|after", r"psd|spectr"),
        Topic("Time-domain overlay", r"time|overlay", r"time|overlay"),
        Topic("Method comparison and convergence", r"method|compar|converg|histor|optimi[sz]|evaluation|start",
              r"method|compar|converg"),
        Topic("Confidence intervals and correlation", r"confiden|interval|uncertain|correl|covarian|std",
              r"correl|confiden|covarian|interval"),
    )),
    "sensitivity": KindSection("Sensitivity", (
        Topic("Pareto charts and contributor map", r"ranges|bands|contributor|ranking", r"pareto|map"),
        Topic("Spectra and tornado charts", figures=r"psd|tornado"),
        Topic("Global indices", r"indices", r"global|indices"),
    )),
    "fv": KindSection("Force–velocity characterisation", (
        Topic("Work diagrams", r"work|energy|loop", r"work|energy|displacement"),
        Topic("F–v curves and peak forces", r"variables|peak|point|velocit|table|fit|target|toleran", r"."),
    )),
    "optimize": KindSection("Design optimisation", (
        Topic("Improvement per band", r"improv|band|objective|db", r"improv|band|objective|psd"),
        Topic("F–v margin", r"margin|fv|constraint", r"margin|fv"),
        Topic("Changed design values", r"design|change|factor|value|best", r"design|factor"),
        Topic("Pareto front", r"pareto|front", r"pareto|front"),
    )),
}
SECTION_ORDER = ("simulate", "calibrate", "sensitivity", "fv", "optimize")
PARAMETER_DIGITS = 6  # significant digits of parameter values


def _match(pattern: str, text: str) -> bool:
    return re.search(pattern, text, re.IGNORECASE) is not None


def _topic_of(topics: Sequence[Topic], text: str, attribute: str) -> Topic | None:
    return next((t for t in topics if _match(getattr(t, attribute), text)), None)


def _split(folder: OutputFolder, topics: Sequence[Topic]) -> tuple[dict, dict, list, dict[str, tuple]]:
    """What of ``folder`` each topic shows, and what no topic claims.

    Returns ``(entries, files, figures)`` left over and, per topic title, the same triple.
    """
    data = folder.data if isinstance(folder.data, Mapping) else {folder.json_name: folder.data}
    per_topic: dict[str, tuple[dict, dict, list]] = {t.title: ({}, {}, []) for t in topics}
    rest: tuple[dict, dict, list] = ({}, {}, [])
    for key, value in data.items():
        topic = _topic_of(topics, key, "keys")
        (per_topic[topic.title] if topic else rest)[0][key] = value
    for name, value in folder.extra.items():
        topic = _topic_of(topics, name.rsplit(".", 1)[0], "keys")
        (per_topic[topic.title] if topic else rest)[1][name] = value
    for path in folder.figures:
        topic = _topic_of(topics, path.stem, "figures")
        (per_topic[topic.title] if topic else rest)[2].append(path)
    return (*rest, per_topic)


def _files(files: Mapping[str, Any], level: int) -> str:
    return "".join(heading(level, f"From {name}") + view(data, level + 1) for name, data in files.items())


def _captions(folder: OutputFolder, paths: Iterable) -> list:
    return [(p, f"{folder.label}/{p.name}") for p in paths]


def output_section(kind: str, folders: Sequence[OutputFolder]) -> str:
    """The section of all output folders of one kind."""
    spec = KIND_SECTIONS[kind]
    parts = [heading(2, spec.title)]
    for folder in folders:
        entries, files, loose, per_topic = _split(folder, spec.topics)
        parts.append(heading(3, folder.label))
        parts.append(note(f"From {folder.json_name}, written {folder.written:%Y-%m-%d %H:%M} UTC, "
                          f"{len(folder.figures)} figure(s)."))
        if entries:
            parts.append(heading(4, "Settings and results") + view(entries, 5))
        for topic in spec.topics:
            topic_entries, topic_files, paths = per_topic[topic.title]
            if topic_entries or topic_files or paths:
                parts.append(heading(4, topic.title) + (view(topic_entries, 5) if topic_entries else "")
                             + _files(topic_files, 5) + figures(_captions(folder, paths)))
        if files:
            parts.append(f"<details><summary>Other JSON files: {esc(', '.join(files))}</summary>{_files(files, 5)}</details>")
        if loose:
            parts.append(heading(4, "Further figures") + figures(_captions(folder, loose)))
    return f'<section id="sec-{kind}">{"".join(parts)}</section>'


# --------------------------------------------------------------------------- parameters

def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    return a == b


def _unit(path: str) -> str:
    try:
        return field_info(path)["unit"]
    except ParameterError:
        return ""


def parameter_rows(entry: ParameterSet) -> list[dict[str, Any]]:
    """Every parameter of a set: path, value, unit, source, paper's value, changed flag.

    An unchanged value shows the source given in the paper's set (the value is the paper's
    own); a changed one shows where the set says it came from.
    """
    paper = default_parameters()
    reference = flatten(paper)
    rows = []
    for path, value in flatten(entry.parameters).items():
        changed = path not in reference or not _same(value, reference[path])
        source = entry.parameters.sources.get(path, "") if changed else paper.sources.get(path, "")
        rows.append({"path": path, "value": value, "unit": _unit(path), "source": source,
                     "paper": reference.get(path), "changed": changed})
    return rows


def parameter_section(sets: Sequence[ParameterSet], skipped: Sequence[str]) -> str:
    """Parameter sets with their sources; values changed from the paper's set highlighted."""
    paper = default_parameters().name
    parts = [heading(2, "Parameters")]
    for i, entry in enumerate(sets):
        rows = parameter_rows(entry)
        changed = [r for r in rows if r["changed"]]
        parts.append(heading(3, f"Parameter set {entry.parameters.name!r} (hash {entry.hash})"))
        parts.append(note("Found in " + ", ".join(entry.found_in) + "."))
        if changed:
            parts.append(heading(4, f"Changed relative to the paper's set {paper!r} ({len(changed)})"))
            parts.append(table(("path", "value", "paper's value", "unit", "source"),
                               [(r["path"], r["value"], r["paper"], r["unit"], r["source"]) for r in changed],
                               ["changed"] * len(changed), digits=PARAMETER_DIGITS))
        else:
            parts.append(note(f"No value differs from the paper's set {paper!r}."))
        full = table(("path", "value", "unit", "source"), [(r["path"], r["value"], r["unit"], r["source"]) for r in rows],
                     ["changed" if r["changed"] else "" for r in rows], digits=PARAMETER_DIGITS)
        parts.append(f"<details{' open' if i == 0 else ''}><summary>All {len(rows)} parameters "
                     f"(changed values highlighted)</summary>{full}</details>")
    if skipped:
        parts.append(note("Not read as parameter sets: " + "; ".join(skipped)))
    return f'<section id="sec-parameters">{"".join(parts)}</section>'


# --------------------------------------------------------------------------- provenance

def find_keys(data: Any, pattern: str, prefix: str = "") -> list[tuple[str, Any]]:
    """``(dotted path, value)`` of every scalar or scalar list whose key matches ``pattern``."""
    found: list[tuple[str, Any]] = []
    items = data.items() if isinstance(data, Mapping) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        path = f"{prefix}.{key}" if prefix else str(key)
        leaf = not isinstance(value, (Mapping, list)) or is_scalar_list(value)
        if leaf and isinstance(key, str) and _match(pattern, key):
            found.append((path, value))
        elif not leaf:
            found += find_keys(value, pattern, path)
    return found


def _search(folder: OutputFolder, pattern: str) -> list[tuple[str, Any]]:
    """:func:`find_keys` in all JSON files of a folder; entries of other files named ``file: path``."""
    return find_keys(folder.data, pattern) + [(f"{name}: {path}", value) for name, data in folder.extra.items()
                                              for path, value in find_keys(data, pattern)]


def provenance_section(outputs: Sequence[OutputFolder], sets: Sequence[ParameterSet],
                       command_lines: Sequence[str], created: datetime) -> str:
    """Versions, parameter hashes, command lines, seeds and dates behind the report."""
    general = {"report written": f"{created:%Y-%m-%d %H:%M:%S %z}".strip(),
               "damperlab version (report)": package_version(),
               "Python": f"{platform.python_version()} on {platform.system()} {platform.machine()}"}
    rows = []
    for o in outputs:
        versions = sorted({str(v) for _, v in _search(o, r"^damperlab_version$")})
        hashes = sorted({str(v) for _, v in _search(o, r"parameter_hash")})
        rows.append((o.label, o.kind, f"{o.written:%Y-%m-%d %H:%M:%S} UTC", ", ".join(versions) or "—",
                     ", ".join(hashes) or "—"))
    seeds = [(o.label, path, value) for o in outputs for path, value in _search(o, r"seed")]
    seeds += [(f"parameter set {s.hash}", path, value) for s in sets
              for path, value in flatten(s.parameters).items() if _match(r"seed", path.rsplit(".", 1)[-1])]
    commands = [("report", c) for c in command_lines]
    commands += [(o.label, format_value(v)) for o in outputs for _, v in _search(o, r"^(command|argv)")]
    parts = [heading(2, "Provenance"), table(("item", "value"), general.items()),
             heading(3, "Outputs"), table(("folder", "kind", "written", "damperlab version", "parameter hash"), rows),
             heading(3, "Parameter sets"),
             table(("hash", "name", "found in"), [(s.hash, s.parameters.name, ", ".join(s.found_in)) for s in sets])
             if sets else note("No parameter set found.")]
    parts.append(heading(3, "Command lines"))
    parts.append(table(("from", "command line"), commands) if commands else note("No command line recorded."))
    parts.append(heading(3, "Seeds"))
    parts.append(table(("folder", "entry", "seed"), seeds) if seeds else note("No seed recorded in the outputs."))
    return f'<section id="sec-provenance">{"".join(parts)}</section>'

