"""NI TDMS files (``.tdms``, via the optional npTDMS package).

Layout expected: one group; one channel per signal with the waveform properties
``wf_increment`` (sample interval [s], the same for every channel) and ``unit_string``. A
channel named ``time`` is used instead when the channels carry no ``wf_increment``. File and
group properties go to metadata (a ``synthetic`` property marks model-made data).
"""

from __future__ import annotations

import struct

import numpy as np

from ..errors import InputError
from ._common import RawRecord, assemble, plain, require_file, text
from .types import Measurement


def read_tdms(path, *, channels=None, units=None, rate=None) -> Measurement:
    """Read a single-group TDMS file into a Measurement.

    Parameters
    ----------
    path : path-like
        The file.
    channels : mapping or sequence of str, optional
        ``{canonical name: TDMS channel name}`` or canonical names to take (default: the
        channels whose names are canonical names).
    units : mapping, optional
        ``{canonical name: unit}``, overriding the channels' ``unit_string`` properties.
    rate : float, optional
        Resample to this rate [Hz].

    Returns
    -------
    Measurement
    """
    try:
        from nptdms import TdmsFile
    except ImportError:
        raise InputError(f"{path}: reading TDMS needs the optional package npTDMS "
                         "(pip install 'damperlab[formats]')") from None
    path = require_file(path)
    try:
        file = TdmsFile.read(path)
    except (ValueError, OSError, EOFError, struct.error) as exc:
        raise InputError(f"{path}: unreadable TDMS file: {exc}") from None
    groups = file.groups()
    if len(groups) != 1:
        raise InputError(f"{path}: expected one TDMS group, found {len(groups)} "
                         f"({', '.join(group.name for group in groups) or 'none'})")
    group = groups[0]
    columns = {channel.name: channel[:] for channel in group.channels()}
    file_units = {channel.name: text(channel.properties.get("unit_string", "")) for channel in group.channels()}
    metadata = {key: _property(value) for key, value in {**file.properties, **group.properties}.items()}
    metadata["tdms_group"] = group.name
    raw = RawRecord(columns, file_units, _sample_rate(group, path), metadata)
    return assemble(path, raw, file_format="tdms", channels=channels, units=units, rate=rate)


def _sample_rate(group, path):
    """1 / wf_increment [Hz], common to every channel that has it; None if none has it."""
    increments = {channel.name: float(channel.properties["wf_increment"])
                  for channel in group.channels() if "wf_increment" in channel.properties}
    if not increments:
        return None
    if len(set(increments.values())) > 1:
        listing = ", ".join(f"{name}: {value:g} s" for name, value in increments.items())
        raise InputError(f"{path}: channels have different wf_increment ({listing})")
    increment = next(iter(increments.values()))
    if not increment > 0:
        raise InputError(f"{path}: wf_increment must be positive [s], got {increment}")
    return 1.0 / increment


def _property(value):
    """A TDMS property as a plain value (timestamps as ISO text)."""
    return str(value) if isinstance(value, np.datetime64) else plain(value)
