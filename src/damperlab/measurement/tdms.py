"""NI TDMS files (``.tdms``, via the optional npTDMS package).

Layout expected: one group; one channel per signal with the waveform properties
``wf_increment`` (sample interval [s], the same for every channel) and ``unit_string``. A
channel named ``time`` is used instead when the channels carry no ``wf_increment``. File and
group properties go to metadata (a ``synthetic`` property marks model-made data). Data may
span several segments and be interleaved (npTDMS reassembles it); a ``time`` channel of
TDMS timestamps becomes seconds from its first sample.

Hardening: the file is parsed in a child process (:mod:`._isolate`: time limit, memory cap);
the channels' declared lengths are checked against the file's real size before their data
are read.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ._common import RawRecord, assemble, plain, require_file, require_module, text
from ._isolate import parse_isolated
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
    require_module(path, "nptdms", "npTDMS", "TDMS")
    path = require_file(path)
    raw = parse_isolated(_parse, path, "TDMS")
    return assemble(path, raw, file_format="tdms", channels=channels, units=units, rate=rate)


def _parse(path) -> RawRecord:
    import logging

    from nptdms import TdmsFile

    _quiet_nptdms(logging.ERROR)  # its warnings about a bad file (printed to stderr) become our one error
    size = path.stat().st_size
    with TdmsFile.open(path) as file:
        groups = file.groups()
        if len(groups) != 1:
            raise InputError(f"{path}: expected one TDMS group, found {len(groups)} "
                             f"({', '.join(group.name for group in groups) or 'none'})")
        group = groups[0]
        columns, file_units = {}, {}
        for channel in group.channels():
            dtype = np.dtype(getattr(channel, "dtype", None) or np.float64)
            declared = len(channel) * max(dtype.itemsize, 1)
            if declared > size:
                raise InputError(f"{path}: channel {channel.name!r} declares {len(channel)} values "
                                 f"({declared} bytes), more than the {size}-byte file holds")
            if dtype.kind not in "fiubM":
                continue
            values = channel[:]
            if np.asarray(values).dtype.kind == "M" and channel.name.lower() == "time":
                stamps = np.asarray(values, dtype="datetime64[ns]")
                values = (stamps - stamps[0]).astype(np.int64) * 1e-9 if stamps.size else stamps.astype(float)
            columns[channel.name] = values
            file_units[channel.name] = text(channel.properties.get("unit_string", "s" if dtype.kind == "M" else ""))
        metadata = {key: _property(value) for key, value in {**file.properties, **group.properties}.items()}
        metadata["tdms_group"] = group.name
        return RawRecord(columns, file_units, _sample_rate(group, path), metadata)


def _quiet_nptdms(level) -> None:
    """Raise the level of npTDMS's own loggers (it sets one per module, with a stderr handler)."""
    import logging

    try:
        from nptdms.log import log_manager

        log_manager.set_level(level)
    except (ImportError, AttributeError):
        pass
    for name, logger in list(logging.Logger.manager.loggerDict.items()):
        if name.startswith("nptdms") and isinstance(logger, logging.Logger):
            logger.setLevel(level)


def _sample_rate(group, path):
    """1 / wf_increment [Hz], common to every channel that has it; None if none has it."""
    increments = {}
    for channel in group.channels():
        if "wf_increment" in channel.properties:
            value = channel.properties["wf_increment"]
            try:
                increments[channel.name] = float(value)
            except (TypeError, ValueError):
                raise InputError(f"{path}: channel {channel.name!r}: wf_increment {value!r} is not a number [s]") \
                    from None
    if not increments:
        return None
    if len(set(increments.values())) > 1:
        listing = ", ".join(f"{name}: {value:g} s" for name, value in increments.items())
        raise InputError(f"{path}: channels have different wf_increment ({listing})")
    increment = next(iter(increments.values()))
    if not (np.isfinite(increment) and increment > 0):
        raise InputError(f"{path}: wf_increment must be positive [s], got {increment}")
    return 1.0 / increment


def _property(value):
    """A TDMS property as a plain value (timestamps as ISO text)."""
    return str(value) if isinstance(value, np.datetime64) else plain(value)
