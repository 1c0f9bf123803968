"""Valve sections at the edge: ``pressure_unit`` / ``flow_unit`` and ``csv`` files turned into SI values."""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from pathlib import Path
from typing import Any

from .. import units
from ..errors import InputError, ParameterError
from .quantities import as_float
from .schema import DiscValve, ParametricValve, ValveTable

VALVE_KINDS = {"table": ValveTable, "parametric": ParametricValve, "disc": DiscValve}
VALVE_EDGE_KEYS = {"pressure_unit", "flow_unit", "csv"}
MAX_CSV_BYTES = 4 * 2 ** 20  # 10,000 points (MAX_VALVE_POINTS) of two numbers are well under 1 MB


def convert_valve_units(section: dict[str, Any], path: str, origin: str, base_dir: Path | None,
                         with_unit: set[str]) -> None:
    """Turn edge-only keys of a valve section (units, csv file) into SI values, in place.

    ``pressure_unit`` applies to the section's pressures (and per-pascal gradients), ``flow_unit``
    to its flows; a unit that applies to no value given, or to a value with a unit of its own,
    is refused, and so are units beside a ``csv`` file (its header states them).
    """
    where = f"{origin}: {path}"
    given = {key: section.pop(key) for key in ("pressure_unit", "flow_unit") if key in section}
    if "csv" in section:
        csv_file = section.pop("csv")
        if given:
            raise ParameterError(f"{where}csv: the CSV header states the units; remove {' and '.join(given)}")
        if "delta_p" in section or "flow" in section:
            raise ParameterError(f"{where}csv: give either a csv file or delta_p and flow, not both")
        if not isinstance(csv_file, str) or not csv_file.strip():
            raise ParameterError(f"{where}csv: expected a file name, got {csv_file!r:.60}")
        csv_path = Path(csv_file)
        if base_dir is not None and not csv_path.is_absolute():
            csv_path = base_dir / csv_path
        dp, q = read_valve_csv(csv_path)
        section["delta_p"], section["flow"] = dp, q
    kind = section.get("kind", "table")
    cls = VALVE_KINDS.get(kind) if isinstance(kind, str) else None
    if not given or cls is None:
        return  # nothing to convert (a bad kind is reported by _build_valve)
    factors = {key: units.factor("pressure" if key == "pressure_unit" else "flow", unit, where + key)
               for key, unit in given.items()}
    used = dict.fromkeys(given, 0)
    for f in dataclasses.fields(cls):
        si = f.metadata.get("unit", f.metadata.get("unit_array"))
        key, power = {"Pa": ("pressure_unit", 1), "m^2/Pa": ("pressure_unit", -1), "m^3/s": ("flow_unit", 1)}.get(
            si, (None, 0))
        if key not in given or f.name not in section:
            continue
        if path + f.name in with_unit:
            raise ParameterError(f"{where}{f.name} has a unit of its own; remove it or {key}")
        fac = factors[key] ** power
        value = section[f.name]
        if isinstance(value, list):
            section[f.name] = [as_float(v, f"{where}{f.name}[{i}]", si) * fac for i, v in enumerate(value)]
        else:
            section[f.name] = as_float(value, where + f.name, si) * fac
        used[key] += 1
    for key, count in used.items():
        if not count:
            names = [f.name for f in dataclasses.fields(cls)
                     if f.metadata.get("unit", f.metadata.get("unit_array")) in
                     (("Pa", "m^2/Pa") if key == "pressure_unit" else ("m^3/s",))]
            raise ParameterError(f"{where}{key} = {given[key]!r:.40} applies to no value given here (a {kind} valve's "
                                 f"{key.split('_')[0]} values: {', '.join(names) or 'none'})")


def read_valve_csv(path: str | Path) -> tuple[list[float], list[float]]:
    """Read a valve characteristic from CSV, converting to SI.

    The file has a header row with two columns ``delta_p [unit]`` and ``flow [unit]``
    (e.g. ``delta_p [bar],flow [l/min]``); further rows are the points.

    Returns
    -------
    delta_p, flow : list of float
        Pressure drop [Pa] and flow [m^3/s].
    """
    path = Path(path)
    try:
        if not path.is_file():
            raise InputError(f"{path}: no such valve table" if not path.exists() else f"{path}: not a regular file")
        if path.stat().st_size > MAX_CSV_BYTES:
            raise InputError(f"{path}: {path.stat().st_size} bytes; a valve table may hold at most {MAX_CSV_BYTES}")
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read valve table ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8").removeprefix("\ufeff")
        rows = [r for r in csv.reader(io.StringIO(text, newline="")) if r and any(c.strip() for c in r)]
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start}); save the valve table as UTF-8") from None
    except csv.Error as exc:
        raise InputError(f"{path}: not a valid CSV file ({exc})") from None
    if len(rows) < 3:
        raise InputError(f"{path}: a valve table needs a header and at least 2 rows, got {len(rows)} rows")
    header = [h.strip() for h in rows[0]]
    factors = []
    for name, kind in zip(("delta_p", "flow"), ("pressure", "flow")):
        match = [h for h in header if h.split("[")[0].strip() == name]
        if not match:
            raise InputError(f"{path}: missing column {name!r} (header: {header})")
        h = match[0]
        if "[" not in h or not h.endswith("]"):
            raise InputError(f"{path}: column {h!r} must state its unit as '{name} [unit]'")
        factors.append((header.index(h), units.factor(kind, h.split("[", 1)[1][:-1], f"{path}: column {h!r}")))
    columns: list[list[float]] = [[], []]
    for line, row in enumerate(rows[1:], start=2):
        for j, (col, fac) in enumerate(factors):
            try:
                value = float(row[col])
            except (ValueError, IndexError):
                raise InputError(f"{path}: line {line}, column {header[col]!r}: not a number: {row[col:col + 1]}") from None
            if not math.isfinite(value):
                raise InputError(f"{path}: line {line}, column {header[col]!r}: value {value!r} is not finite")
            columns[j].append(value * fac)
    return columns[0], columns[1]
