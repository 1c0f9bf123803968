"""ASAM MDF files (``.mf4``, ``.mdf``; version 4, also 3) through the optional ``asammdf`` package.

The file is parsed in a child process (:func:`~damperlab.measurement._isolate.parse_isolated`):
asammdf's compiled helpers can abort the process on a corrupt file (found by fuzzing: a
bit-flipped data block made glibc abort in ``get_master``).

Channels are looked up by name across all channel groups; the selected channels must share
one time base (the master channel of their group, in s), which gives the sample rate. Values
are the physical ones (the file's conversion rules applied by asammdf) with each channel's
``unit``. Before any data is read, every selected group's declared record count and size
are checked against the file's size (allowing for DEFLATE-compressed data blocks).
"""

from __future__ import annotations

import gc
import logging
import os
import sys
import warnings
from contextlib import contextmanager

import numpy as np

from ..errors import InputError
from ._common import RawRecord, assemble, require_file, require_module, select_channels
from ._isolate import parse_isolated
from .types import Measurement

MAX_EXPANSION = 1032  # largest DEFLATE expansion ratio: the most data a compressed block can hold per byte


def read_mdf4(path, *, channels=None, units=None, rate=None) -> Measurement:
    """Read an ASAM MDF file into a Measurement.

    Parameters
    ----------
    path : path-like
        The file.
    channels : mapping or sequence of str, optional
        ``{canonical name: MDF channel name}`` or canonical names to take (default: the
        channels whose names are canonical names).
    units : mapping, optional
        ``{canonical name: unit}``, overriding the channels' units.
    rate : float, optional
        Resample to this rate [Hz].

    Returns
    -------
    Measurement
        ``metadata`` holds ``mdf_version``, ``recorded_at`` (ISO) and the groups read.
    """
    require_module(path, "asammdf", "asammdf", "MDF")
    path = require_file(path)
    raw = parse_isolated(_parse, path, "MDF", channels, os.getpid())  # asammdf's C code can abort on a bad file
    return assemble(path, raw, file_format="mdf4", channels=channels, units=units, rate=rate)


def _parse(path, channels, parent_pid=None) -> RawRecord:
    """The selected channels of an MDF file as a RawRecord (run in a child by :func:`parse_isolated`).

    In the child (a pid other than ``parent_pid``), stderr is closed first, so that a C-level
    abort message (glibc's) does not add to the one-line error the parent reports.
    """
    if parent_pid is not None and os.getpid() != parent_pid:
        quiet = os.open(os.devnull, os.O_WRONLY)
        os.dup2(quiet, 2)
        os.close(quiet)
    from asammdf import MDF

    size = path.stat().st_size
    problem = raw = None
    with _quiet():  # the parser's exceptions are turned into text here, outside any traceback kept later
        try:
            mdf = MDF(path)
        except Exception as exc:  # noqa: BLE001 - any failure of the parser is a bad file
            problem, mdf = f"{path}: unreadable MDF file: {_reason(exc)}", None
        if mdf is not None:
            try:
                raw = _record(mdf, path, size, channels)
            except InputError as exc:
                problem = str(exc)
            except Exception as exc:  # noqa: BLE001
                problem = f"{path}: unreadable MDF file: {_reason(exc)}"
            finally:
                try:
                    mdf.close()
                except Exception:  # noqa: BLE001 - closing a broken file must not mask the error
                    pass
        mdf = None
    if problem is not None:
        raise InputError(problem)
    return raw


def _record(mdf, path, size, channels) -> RawRecord:
    masters = {group: index for group, index in mdf.masters_db.items()}
    places: dict[str, list[tuple[int, int]]] = {}
    for name, entries in mdf.channels_db.items():
        for group, index in entries:
            if masters.get(group) != index:
                places.setdefault(name, []).append((group, index))
    selection = select_channels(list(places), channels, str(path))
    columns, file_units, groups = {}, {}, {}
    time = None
    for column in dict.fromkeys(selection.values()):
        found = places[column]
        if len(found) > 1:
            raise InputError(f"{path}: channel {column!r} is in {len(found)} channel groups "
                             f"({', '.join(str(g) for g, _ in found)}); the name is ambiguous")
        group, index = found[0]
        _check_size(mdf, group, path, size, column)
        signal = mdf.get(column, group, index)
        samples = np.asarray(signal.samples)
        if samples.dtype.kind not in "biuf":
            raise InputError(f"{path}: channel {column!r} is not numeric (MDF data type {samples.dtype})")
        stamps = np.asarray(signal.timestamps, dtype=float)
        if time is None:
            time, first = stamps, column
        elif stamps.shape != time.shape or not np.allclose(stamps, time, rtol=1e-9, atol=1e-12):
            raise InputError(f"{path}: channels {first!r} and {column!r} have different time bases "
                             f"({time.size} and {stamps.size} samples); read them separately")
        columns[column] = samples
        file_units[column] = str(signal.unit or "").strip()
        groups[column] = group
    columns["time"] = time
    file_units["time"] = "s"
    metadata = {"mdf_version": str(mdf.version), "mdf_groups": groups}
    start = getattr(mdf.header, "start_time", None)
    if start is not None:
        metadata["recorded_at"] = start.isoformat()
    return RawRecord(columns, file_units, None, metadata)


def _check_size(mdf, group, path, size, column):
    """InputError if a group declares more records than the file can hold."""
    channel_group = mdf.groups[group].channel_group
    cycles = int(channel_group.cycles_nr)
    record = int(channel_group.samples_byte_nr) + int(getattr(channel_group, "invalidation_bytes_nr", 0) or 0)
    if cycles < 2:
        raise InputError(f"{path}: channel {column!r}: its group {group} holds {cycles} record(s); need 2 or more")
    if cycles * max(record, 1) > MAX_EXPANSION * size:
        raise InputError(f"{path}: channel {column!r}: group {group} declares {cycles} records of {record} bytes, "
                         f"more than a {size}-byte file can hold")


@contextmanager
def _quiet():
    """asammdf's log messages, warnings and the errors of its half-built objects' ``__del__`` silenced.

    A bad file is reported by one InputError; the objects of a failed parse are collected
    before leaving, while the unraisable-exception hook ignores them.
    """
    logger = logging.getLogger("asammdf")
    level, hook = logger.level, sys.unraisablehook
    logger.setLevel(logging.CRITICAL)
    sys.unraisablehook = lambda unraisable: None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        gc.collect()
        sys.unraisablehook = hook
        logger.setLevel(level)


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
