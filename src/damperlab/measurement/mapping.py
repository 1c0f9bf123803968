"""Channel mapping as typed on a command line, what a reader inferred, and which channel drives a replay.

``canonical=column[:unit]`` (e.g. ``rod_acceleration=acceleration:g``) maps a column of a file
to a canonical channel (:data:`~damperlab.measurement.CHANNELS`), optionally with its unit;
an empty column means the canonical name itself (``rod_acceleration=:g``), and a column whose
name holds ``:`` is written with a trailing ``:`` (``x=a:b:``, unit from the file).
"""

from __future__ import annotations

from collections.abc import Iterable

from ..errors import InputError
from .types import CHANNELS, Measurement

DRIVE_CHANNELS = ("command_displacement", "tube_displacement")  # replayed, in this order (as calibration does)
TUBE_AS_COMMAND = ("{where}: no command_displacement; replaying tube_displacement (the measured actuator motion) as "
                   "the servo command: the model's servo valve and actuator filter it once more, so the simulated "
                   "tube motion lags and is smaller than the measured one. Map the command signal with "
                   "--channel command_displacement=COLUMN, or pass --drive-channel tube_displacement to accept this")


def parse_channel_specs(specs: Iterable[str]) -> tuple[dict[str, str] | None, dict[str, str] | None]:
    """``["canonical=column[:unit]", ...]`` as ``(channels, units)`` for :func:`read_measurement`.

    Returns ``(None, None)`` for no specifications; ``units`` is None when none gives a unit.
    """
    channels, units = {}, {}
    for spec in specs:
        canonical, sep, rest = str(spec).partition("=")
        canonical = canonical.strip()
        if not sep or not canonical:
            raise InputError(f"--channel {spec!r}: expected CANONICAL=COLUMN[:UNIT], e.g. rod_acceleration=acc:g")
        if canonical not in CHANNELS:
            raise InputError(f"--channel {spec!r}: {canonical!r} is not a canonical channel ({', '.join(CHANNELS)})")
        if canonical in channels:
            raise InputError(f"--channel {spec!r}: {canonical} is mapped twice")
        column, colon, unit = rest.rpartition(":") if ":" in rest else (rest, "", "")
        channels[canonical] = column.strip() or canonical
        if unit.strip():
            units[canonical] = unit.strip()
    return (channels or None), (units or None)


def describe(measurement: Measurement) -> str:
    """One line: the file, its rate and length, and which column became which channel (with its unit)."""
    meta = measurement.metadata
    mapping = meta.get("channel_map") or {name: name for name in measurement.channels}
    units = meta.get("file_units", {})
    parts = []
    for name in measurement.channels:
        column = mapping.get(name, name)
        unit = units.get(name) or measurement.units[name]
        parts.append(f"{name} <- {column!r} [{unit}]" if column != name else f"{name} [{unit}]")
    layout = f", {meta['csv_layout']}" if "csv_layout" in meta else ""
    return (f"read {meta.get('source', 'measurement')} ({meta.get('format', '?')}{layout}): "
            f"{measurement.n_samples} samples at {measurement.sample_rate:g} Hz ({measurement.duration:g} s); "
            + ", ".join(parts))


def drive_channel(measurement: Measurement, requested: str | None = None) -> tuple[str, str | None]:
    """The channel replayed as the displacement command, and a warning when it is not a command.

    ``command_displacement`` if present, else ``tube_displacement`` with a warning (the measured
    actuator motion is not the servo command; see :data:`TUBE_AS_COMMAND`) unless ``requested``
    names it explicitly.
    """
    where = str(measurement.metadata.get("source", "measurement"))
    if requested is not None:
        if requested not in measurement:
            raise InputError(f"{where}: no channel {requested!r} to replay as the drive "
                             f"(has {', '.join(measurement.channels)})")
        return requested, None
    for name in DRIVE_CHANNELS:
        if name in measurement:
            return name, (TUBE_AS_COMMAND.format(where=where) if name == "tube_displacement" else None)
    raise InputError(f"{where}: no displacement to replay as the drive (need {' or '.join(DRIVE_CHANNELS)}; "
                     f"has {', '.join(measurement.channels)}); map one with --channel command_displacement=COLUMN")
