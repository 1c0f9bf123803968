"""MATLAB ``.mat`` files, version 5 (via SciPy) and 7.3 (HDF5, via h5py).

Layout expected (what ``save('test.mat', ...)`` gives from a MATLAB workspace)::

    rod_acceleration   vector    channel data, one variable per channel (row or column)
    tube_displacement  vector
    time               vector    optional time vector [s] ...
    fs                 scalar    ... or the sample rate [Hz] (also accepted: sample_rate)
    units              struct    optional: units.rod_acceleration = 'g', units.time = 's', ...
    synthetic          logical   optional; other scalars and strings go to metadata

Every numeric variable with more than one element is a candidate channel; scalars and char
arrays become metadata. Units come from the ``units`` struct, overridden or supplied by the
``units`` option of the reader; a channel with no unit is an error (time defaults to s).

Version 7.3 files are HDF5 files behind a 512-byte MATLAB header: variables are root datasets
with a ``MATLAB_class`` attribute, stored transposed (column-major), char arrays as uint16
codes, structs as groups. The version is recognised from the file's first bytes.

Hardening: both versions are parsed in a child process (:mod:`._isolate`: time limit, memory
cap, a crash becomes an InputError); the variables' declared sizes are checked against the
file's real size before they are read (v5: from the variable headers, at most
:data:`~damperlab.measurement.hdf5.MAX_COMPRESSION` times the file; v7.3: per dataset, as
for HDF5); struct nesting is limited to :data:`MAX_DEPTH` levels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ._common import RawRecord, assemble, plain, require_file, text
from ._isolate import parse_isolated
from .hdf5 import MAX_COMPRESSION, check_dataset_size
from .types import Measurement

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_RATE_NAMES = ("fs", "sample_rate")
MAX_DEPTH = 4  # levels of struct nesting read from a v7.3 file
_ITEM_BYTES = {"double": 8, "single": 4, "int8": 1, "uint8": 1, "int16": 2, "uint16": 2, "int32": 4, "uint32": 4,
               "int64": 8, "uint64": 8, "char": 2, "logical": 1}


def read_mat(path, *, channels=None, units=None, rate=None) -> Measurement:
    """Read a MATLAB v5 or v7.3 ``.mat`` file into a Measurement.

    Parameters
    ----------
    path : path-like
        The file.
    channels : mapping or sequence of str, optional
        ``{canonical name: variable name}`` or canonical names to take (default: the
        variables whose names are canonical names).
    units : mapping, optional
        ``{canonical name: unit}``, overriding the file's ``units`` struct.
    rate : float, optional
        Resample to this rate [Hz].

    Returns
    -------
    Measurement
    """
    path = require_file(path)
    version = "7.3" if is_mat_v73(path) else "5"
    raw = parse_isolated(_parse, path, "MAT", version)
    return assemble(path, raw, file_format="mat", channels=channels, units=units, rate=rate)


def is_mat_v73(path: Path) -> bool:
    """True if the file is HDF5-based (MATLAB 7.3 header, or an HDF5 signature at 0 or 512 bytes)."""
    with open(path, "rb") as stream:
        head = stream.read(520)
    return head.startswith(b"MATLAB 7.3") or head.startswith(_HDF5_SIGNATURE) or head[512:520] == _HDF5_SIGNATURE


def _parse(path, version) -> RawRecord:
    variables = _load_v73(path) if version == "7.3" else _load_v5(path)
    raw = record_from_variables(variables, path)
    raw.metadata["mat_version"] = version
    return raw


def record_from_variables(variables: dict, path) -> RawRecord:
    """Sort MATLAB variables into channels, units, sample rate and metadata (see module doc)."""
    columns, metadata, sample_rate = {}, {}, None
    file_units = variables.get("units", {})
    if not isinstance(file_units, dict):
        raise InputError(f"{path}: variable 'units' must be a struct of unit strings, got {type(file_units).__name__}")
    for name, value in variables.items():
        if not isinstance(name, str) or name.startswith("__") or name == "units":
            continue
        if isinstance(value, (str, dict)):
            metadata[name] = value
        elif name in _RATE_NAMES:
            sample_rate = _scalar(value, name, path)
        elif np.size(value) > 1 and np.asarray(value).dtype.kind in "fiub":
            columns[name] = value
        else:
            metadata[name] = _metadata_value(value)
    return RawRecord(columns, {k: text(v) for k, v in file_units.items()}, sample_rate, metadata)


def _metadata_value(value):
    """A non-channel variable as a plain value (cell arrays and odd types as short text)."""
    try:
        return plain(np.asarray(value))
    except (TypeError, ValueError):
        return str(value)[:200]


def _load_v5(path):
    from scipy.io import loadmat, whosmat

    size = path.stat().st_size
    declared = 0
    for name, shape, matlab_class in whosmat(path):
        count = int(np.prod([int(n) for n in shape], dtype=object))
        declared += count * _ITEM_BYTES.get(matlab_class, 8)
        if declared > size * MAX_COMPRESSION:
            raise InputError(f"{path}: variable {name!r} declares shape {tuple(shape)} ({matlab_class}), more "
                             f"than a {size}-byte MAT file can hold")
    return loadmat(path, simplify_cells=True)


def _load_v73(path):
    import h5py

    try:
        file = h5py.File(path, "r")
    except OSError as exc:
        raise InputError(f"{path}: unreadable MAT file (v7.3, HDF5-based): {' '.join(str(exc).split())}") from None
    with file:
        size = path.stat().st_size
        return {name: _h5_value(file.get(name), path, size, name, 0) for name in file if not name.startswith("#")}


def _h5_value(item, path, size, name, depth):
    """A v7.3 variable as a Python value: struct → dict, char → str, numeric → array (untransposed)."""
    import h5py

    if isinstance(item, h5py.Group):
        if depth >= MAX_DEPTH:
            raise InputError(f"{path}: struct {name!r} is nested more than {MAX_DEPTH} levels deep")
        return {member: _h5_value(item.get(member), path, size, f"{name}.{member}", depth + 1) for member in item}
    if not isinstance(item, h5py.Dataset):
        return None
    matlab_class = text(plain(item.attrs.get("MATLAB_class", b"")))
    if np.any(item.attrs.get("MATLAB_empty", 0)):
        return np.zeros(0)
    if item.dtype.kind not in "fiub":
        return None  # references (cell arrays, objects) and compound data are not channels
    check_dataset_size(item, path, size, name)
    value = np.asarray(item[()])
    if matlab_class == "char":
        return np.asarray(value.T, dtype="<u2").reshape(-1).tobytes().decode("utf-16-le", "replace")
    return value.T


def _scalar(value, name, path):
    array = np.asarray(value, dtype=float) if np.asarray(value).dtype.kind in "fiu" else None
    if array is None or array.size != 1 or not np.isfinite(array).all() or array.reshape(-1)[0] <= 0:
        raise InputError(f"{path}: variable {name!r} must be a positive number (sample rate [Hz]), got {value!r}")
    return float(array.reshape(-1)[0])
