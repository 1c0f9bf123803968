"""Delimited text files (``.csv``, ``.txt``): one header row of names with units, numbers below.

Layout::

    # synthetic: true          (optional "# key: value" lines before the header → metadata)
    time [s], rod_acceleration [g], tube_displacement [mm]
    0.0000, 0.013, -0.21
    ...

The unit follows the name in square brackets or parentheses (``Name [unit]`` or
``Name (unit)``). The delimiter is taken from the header: tab, else semicolon, else comma. A
``time`` column gives the sample rate (it must be regular, see
:data:`~damperlab.measurement._common.TIME_TOLERANCE`); without one, the rate comes from a
``# sample_rate: 2000`` line [Hz].
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import InputError
from ._common import RawRecord, assemble, require_file
from .types import Measurement

_HEADER_FIELD = re.compile(r"^(?P<name>[^\[\(]*?)\s*(?:[\[\(]\s*(?P<unit>[^\]\)]*?)\s*[\]\)])?$")


def read_csv(path, *, channels=None, units=None, rate=None) -> Measurement:
    """Read a delimited text file with a ``name [unit]`` header into a Measurement.

    Parameters
    ----------
    path : path-like
        The file.
    channels : mapping or sequence of str, optional
        ``{canonical name: column name}`` or canonical names to take (default: the columns
        whose names are canonical names).
    units : mapping, optional
        ``{canonical name: unit}`` for columns whose header has no unit (or to override it).
    rate : float, optional
        Resample to this rate [Hz].

    Returns
    -------
    Measurement
    """
    return assemble(path, parse_csv(path), file_format="csv", channels=channels, units=units, rate=rate)


def parse_csv(path) -> RawRecord:
    """The columns, units and ``# key: value`` metadata of a delimited text file."""
    path = require_file(path)
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except UnicodeDecodeError:
        raise InputError(f"{path}: unreadable: not a UTF-8 text file") from None
    metadata, header_index = _leading_comments(lines)
    if header_index is None:
        raise InputError(f"{path}: empty file (no header row)")
    header = lines[header_index]
    delimiter = "\t" if "\t" in header else ";" if ";" in header else ","
    names, units = _parse_header(header, delimiter, path)
    body = lines[header_index + 1:]
    if not any(line.strip() and not line.lstrip().startswith("#") for line in body):
        raise InputError(f"{path}: no data rows below the header")
    try:
        table = np.loadtxt(body, delimiter=delimiter, comments="#", ndmin=2)
    except ValueError as exc:
        raise InputError(f"{path}: unreadable data below the header (row 0 is the first line after it): "
                         f"{exc}") from None
    if table.shape[1] != len(names):
        raise InputError(f"{path}: the header has {len(names)} columns but the data {table.shape[1]}")
    sample_rate = metadata.pop("sample_rate", None)
    return RawRecord(dict(zip(names, table.T)), dict(zip(names, units)),
                     None if sample_rate is None else _number(sample_rate, "sample_rate", path), metadata)


def _leading_comments(lines):
    """``# key: value`` lines before the header as a dict, and the index of the header line."""
    metadata = {}
    for index, line in enumerate(lines):
        stripped = line.strip()
        if not stripped:
            continue
        if not stripped.startswith("#"):
            return metadata, index
        key, sep, value = stripped.lstrip("#").partition(":")
        if sep:
            metadata[key.strip()] = value.strip()
    return metadata, None


def _parse_header(header, delimiter, path):
    names, units = [], []
    for field in header.split(delimiter):
        match = _HEADER_FIELD.match(field.strip().strip('"').strip())
        if match is None or not match["name"]:
            raise InputError(f"{path}: cannot read header field {field.strip()!r}; write it as 'name [unit]'")
        names.append(match["name"])
        units.append(match["unit"] or "")
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise InputError(f"{path}: duplicate column name(s) in the header: {', '.join(duplicates)}")
    return names, units


def _number(value, key, path):
    try:
        return float(value)
    except ValueError:
        raise InputError(f"{path}: {key} {value!r} is not a number") from None
