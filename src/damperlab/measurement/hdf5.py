"""HDF5 (``.h5``, ``.hdf5``, via h5py) and netCDF (``.nc``, via xarray) files.

Layout expected, the same for both::

    /rod_acceleration   1-D dataset / variable, attribute units = "m/s^2"
    /tube_displacement  1-D, units = "mm"
    /time               optional time vector (netCDF: the coordinate), units = "s" ...
    attribute sample_rate = 2000.0 [Hz] on the file, when there is no time vector
    other file attributes (e.g. synthetic = 1, temperature notes) → metadata

Only datasets at the root (HDF5) or 1-D variables (netCDF) are read; each with a ``units``
attribute. netCDF-4 files are read with h5netcdf, classic (netCDF-3) files with SciPy; times
are not decoded: a CF time (``units = "seconds since 2024-05-01 12:00:00"``, or
milliseconds, microseconds, ..., as xarray writes ``datetime64``/``timedelta64`` data) becomes
seconds, its reference going to ``metadata["time_reference"]``. ``scale_factor``/``_FillValue``
are applied (a fill value becomes NaN and is rejected). A result file written by
:meth:`damperlab.SimulationResult.save` reads as a measurement.

Hardening: the files are parsed in a child process (:mod:`._isolate`: time limit, memory cap,
a crash of the HDF5 library becomes an InputError), and every dataset's declared size is
checked against the file's real size before it is read (:func:`check_dataset_size`).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import InputError
from ._common import RawRecord, assemble, plain, require_file, text
from ._isolate import parse_isolated
from .types import Measurement

MAX_COMPRESSION = 1100  # largest ratio of data to file size for a filtered (compressed) dataset (deflate: 1032)
CF_TIME_UNITS = {"days": 86400.0, "day": 86400.0, "d": 86400.0, "hours": 3600.0, "hour": 3600.0, "h": 3600.0,
                 "minutes": 60.0, "minute": 60.0, "min": 60.0, "seconds": 1.0, "second": 1.0, "s": 1.0,
                 "sec": 1.0, "secs": 1.0, "milliseconds": 1e-3, "millisecond": 1e-3, "ms": 1e-3,
                 "microseconds": 1e-6, "microsecond": 1e-6, "us": 1e-6, "nanoseconds": 1e-9,
                 "nanosecond": 1e-9, "ns": 1e-9}
_CDF_SIGNATURES = (b"CDF\x01", b"CDF\x02", b"CDF\x05")


def read_hdf5(path, *, channels=None, units=None, rate=None) -> Measurement:
    """Read an HDF5 file (one root dataset per channel) into a Measurement.

    Parameters
    ----------
    path : path-like
        The file.
    channels : mapping or sequence of str, optional
        ``{canonical name: dataset name}`` or canonical names to take (default: the datasets
        whose names are canonical names).
    units : mapping, optional
        ``{canonical name: unit}``, overriding the datasets' ``units`` attributes.
    rate : float, optional
        Resample to this rate [Hz].

    Returns
    -------
    Measurement
    """
    path = require_file(path)
    raw = parse_isolated(_parse_hdf5, path, "HDF5")
    return assemble(path, raw, file_format="hdf5", channels=channels, units=units, rate=rate)


def read_netcdf(path, *, channels=None, units=None, rate=None) -> Measurement:
    """Read a netCDF file (one 1-D variable per channel) into a Measurement.

    Parameters
    ----------
    path : path-like
        The file.
    channels : mapping or sequence of str, optional
        ``{canonical name: variable name}`` or canonical names to take (default: the
        variables whose names are canonical names).
    units : mapping, optional
        ``{canonical name: unit}``, overriding the variables' ``units`` attributes.
    rate : float, optional
        Resample to this rate [Hz].

    Returns
    -------
    Measurement
    """
    path = require_file(path)
    raw = parse_isolated(_parse_netcdf, path, "netCDF")
    return assemble(path, raw, file_format="netcdf", channels=channels, units=units, rate=rate)


def check_dataset_size(dataset, path, file_size: int, name: str | None = None) -> None:
    """InputError unless an h5py dataset's declared size fits in the file.

    Unfiltered data cannot be larger than the file; filtered (compressed) data not larger
    than :data:`MAX_COMPRESSION` times it.
    """
    nbytes = int(np.prod(dataset.shape, dtype=object)) * dataset.dtype.itemsize if dataset.shape else 0
    filtered = dataset.id.get_create_plist().get_nfilters() > 0
    limit = file_size * (MAX_COMPRESSION if filtered else 1)
    if nbytes > limit:
        raise InputError(f"{path}: dataset {name or dataset.name!r} declares shape {dataset.shape} "
                         f"({nbytes:.3g} bytes), more than a {file_size}-byte file can hold"
                         + (" even compressed" if filtered else ""))


def check_all_sizes(file, path, file_size: int) -> None:
    """:func:`check_dataset_size` for every dataset in an open h5py file."""
    import h5py

    def visit(name, item):
        if isinstance(item, h5py.Dataset):
            check_dataset_size(item, path, file_size, name)

    file.visititems(visit)


def _parse_hdf5(path: Path) -> RawRecord:
    import h5py

    size = path.stat().st_size
    try:
        file = h5py.File(path, "r")
    except OSError as exc:
        raise InputError(f"{path}: unreadable HDF5 file: {' '.join(str(exc).split())}") from None
    with file:
        columns, file_units = {}, {}
        for name in file:
            item = file.get(name)
            if not (isinstance(item, h5py.Dataset) and item.ndim >= 1 and item.dtype.kind in "fiu"):
                continue
            check_dataset_size(item, path, size, name)
            if item.size > 1:
                columns[name] = item[()]
                file_units[name] = text(plain(item.attrs.get("units", "")))
        attrs = {key: plain(value) for key, value in file.attrs.items()}
    return RawRecord(columns, file_units, _stated_rate(attrs, path), attrs)


def _parse_netcdf(path: Path) -> RawRecord:
    import xarray as xr

    with open(path, "rb") as stream:
        classic = stream.read(4) in _CDF_SIGNATURES
    if not classic:
        import h5py

        try:
            with h5py.File(path, "r") as file:
                check_all_sizes(file, path, path.stat().st_size)
        except OSError as exc:
            raise InputError(f"{path}: unreadable netCDF file (neither netCDF-4/HDF5 nor netCDF-3): "
                             f"({' '.join(str(exc).split())})") from None
    engine = "scipy" if classic else "h5netcdf"
    with xr.open_dataset(path, engine=engine, decode_times=False, decode_timedelta=False,
                         mask_and_scale=True) as dataset:
        variables = {str(name): var for name, var in dataset.variables.items()
                     if var.ndim == 1 and var.size > 1 and var.dtype.kind in "fiu"}
        columns = {name: var.values for name, var in variables.items()}
        file_units = {name: text(plain(var.attrs.get("units", ""))) for name, var in variables.items()}
        attrs = {str(key): plain(value) for key, value in dataset.attrs.items()}
    time_name = next((name for name in columns if name.lower() == "time"), None)
    if time_name is not None:
        columns[time_name], file_units[time_name], reference = cf_time(columns[time_name], file_units[time_name],
                                                                       f"{path}, variable {time_name!r}")
        if reference:
            attrs["time_reference"] = reference
    return RawRecord(columns, file_units, _stated_rate(attrs, path), attrs)


def cf_time(values, unit: str, where: str):
    """A CF time variable as seconds: ``(values [s], "s", reference or "")``.

    ``unit`` is ``"<unit> since <date>"`` or a plain unit (``s``, ``ms``, ``microseconds``,
    ...); other units are passed through for the common checks to accept or refuse.
    """
    match = re.fullmatch(r"\s*([A-Za-z]+)\s*(?:since\s+(.+?))?\s*", unit or "")
    if not match or match.group(1).lower() not in CF_TIME_UNITS:
        if unit and " since " in unit:
            raise InputError(f"{where}: unknown CF time unit {unit!r} (accepted: "
                             f"{', '.join(sorted(set(CF_TIME_UNITS)))} since <date>)")
        return values, unit, ""
    scale = CF_TIME_UNITS[match.group(1).lower()]
    return np.asarray(values, dtype=float) * scale, "s", match.group(2) or ""


def _stated_rate(attrs, path):
    value = attrs.pop("sample_rate", None)
    if value is None:
        return None
    try:
        rate = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{path}: attribute sample_rate {value!r} is not a number [Hz]") from None
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(f"{path}: attribute sample_rate {value!r} must be a positive number [Hz]")
    return rate
