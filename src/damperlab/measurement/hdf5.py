"""HDF5 (``.h5``, ``.hdf5``, via h5py) and netCDF-4 (``.nc``, via xarray with h5netcdf) files.

Layout expected, the same for both::

    /rod_acceleration   1-D dataset / variable, attribute units = "m/s^2"
    /tube_displacement  1-D, units = "mm"
    /time               optional time vector (netCDF: the coordinate), units = "s" ...
    attribute sample_rate = 2000.0 [Hz] on the file, when there is no time vector
    other file attributes (e.g. synthetic = 1, temperature notes) → metadata

Only datasets at the root (HDF5) or 1-D variables (netCDF) are read; each with a ``units``
attribute. netCDF is opened without decoding times, so a ``time`` in seconds stays a number;
``scale_factor``/``_FillValue`` are applied (a fill value becomes NaN and is rejected). A result
file written by :meth:`damperlab.SimulationResult.save` reads as a measurement.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ._common import RawRecord, assemble, plain, require_file, text
from .types import Measurement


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
    import h5py

    path = require_file(path)
    try:
        with h5py.File(path, "r") as file:
            datasets = {name: item for name, item in file.items() if isinstance(item, h5py.Dataset)
                        and item.ndim >= 1 and item.size > 1 and item.dtype.kind in "fiu"}
            columns = {name: item[()] for name, item in datasets.items()}
            file_units = {name: text(plain(item.attrs.get("units", ""))) for name, item in datasets.items()}
            attrs = {key: plain(value) for key, value in file.attrs.items()}
    except OSError as exc:
        raise InputError(f"{path}: unreadable HDF5 file: {exc}") from None
    raw = RawRecord(columns, file_units, _stated_rate(attrs, path), attrs)
    return assemble(path, raw, file_format="hdf5", channels=channels, units=units, rate=rate)


def read_netcdf(path, *, channels=None, units=None, rate=None) -> Measurement:
    """Read a netCDF-4 file (one 1-D variable per channel) into a Measurement.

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
    import xarray as xr

    path = require_file(path)
    try:
        with xr.open_dataset(path, engine="h5netcdf", decode_times=False, decode_timedelta=False) as dataset:
            variables = {name: var for name, var in dataset.variables.items()
                         if var.ndim == 1 and var.size > 1 and var.dtype.kind in "fiu"}
            columns = {name: var.values for name, var in variables.items()}
            file_units = {name: text(var.attrs.get("units", "")) for name, var in variables.items()}
            attrs = {key: plain(value) for key, value in dataset.attrs.items()}
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: unreadable netCDF file: {exc}") from None
    raw = RawRecord(columns, file_units, _stated_rate(attrs, path), attrs)
    return assemble(path, raw, file_format="netcdf", channels=channels, units=units, rate=rate)


def _stated_rate(attrs, path):
    value = attrs.pop("sample_rate", None)
    if value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(f"{path}: attribute sample_rate {value!r} is not a number [Hz]") from None
