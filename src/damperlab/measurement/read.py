"""One entry point for every measurement format: :func:`read_measurement`."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ._common import require_file
from .csvfile import read_csv
from .dyno import TIMESTAMP, read_dyno_csv
from .hdf5 import read_hdf5, read_netcdf
from .lvm import read_lvm
from .matlab import read_mat
from .mdf4 import read_mdf4
from .rpc3 import read_rpc3
from .tdms import read_tdms
from .uff58 import read_uff58
from .types import Measurement

READERS = {"csv": read_csv, "mat": read_mat, "hdf5": read_hdf5, "netcdf": read_netcdf, "tdms": read_tdms,
           "rpc3": read_rpc3, "lvm": read_lvm, "mdf4": read_mdf4, "uff58": read_uff58}
EXTENSIONS = {".csv": "csv", ".txt": "csv", ".mat": "mat", ".h5": "hdf5", ".hdf5": "hdf5", ".nc": "netcdf",
              ".tdms": "tdms", ".rsp": "rpc3", ".drv": "rpc3", ".tim": "rpc3", ".rpc": "rpc3", ".rpc3": "rpc3",
              ".lvm": "lvm", ".mf4": "mdf4", ".mdf": "mdf4", ".uff": "uff58", ".unv": "uff58"}
FORMATS = (*READERS, "dyno")


def read_measurement(path, *, channels=None, units=None, rate=None, format=None, csv_delimiter=None,
                     csv_decimal=None) -> Measurement:
    """Read a measurement file of any supported format into a Measurement (SI units).

    Parameters
    ----------
    path : path-like
        The file.
    channels : mapping or sequence of str, optional
        ``{canonical name: name in file}`` selecting and renaming channels, or canonical names
        to take; default: every channel whose name in the file is a canonical name (see
        :data:`damperlab.measurement.CHANNELS`). Not accepted for dyno files.
    units : mapping, optional
        ``{canonical name: unit}`` supplying or overriding the units written in the file.
        Not accepted for dyno files.
    rate : float, optional
        Resample to this rate [Hz] (anti-aliased, :meth:`Measurement.resample`).
    format : str, optional
        One of ``csv``, ``mat``, ``hdf5``, ``netcdf``, ``tdms``, ``rpc3``, ``lvm``, ``mdf4``,
        ``uff58``, ``dyno``; default from the extension (``.csv``/``.txt``, ``.mat``,
        ``.h5``/``.hdf5``, ``.nc``, ``.tdms``, ``.rsp``/``.drv``/``.tim``/``.rpc``, ``.lvm``,
        ``.mf4``/``.mdf``, ``.uff``/``.unv``). A ``.csv`` whose header starts with
        ``Timestamp`` is read as a dyno file, a ``.txt``/``.csv`` starting ``LabVIEW Measurement``
        as LVM.
    csv_delimiter, csv_decimal : str, optional
        Force the CSV delimiter (``,``, ``;``, tab) and decimal separator (``.``, ``,``)
        instead of detecting them (see :func:`damperlab.measurement.read_csv`); CSV only.

    Returns
    -------
    Measurement

    Raises
    ------
    InputError
        For an unknown format or a bad file; the message names the file, the channel or field
        and the problem.
    """
    path = require_file(path)
    file_format = format or _format_from_path(path)
    if file_format == "dyno":
        if channels is not None or units is not None:
            raise InputError(f"{path}: the dyno reader maps its own columns; channels= and units= do not apply")
        return read_dyno_csv(path, rate=rate)
    if file_format not in READERS:
        raise InputError(f"{path}: unknown format {file_format!r} (known: {', '.join(FORMATS)})")
    if file_format == "csv":
        return read_csv(path, channels=channels, units=units, rate=rate, delimiter=csv_delimiter,
                        decimal=csv_decimal)
    if csv_delimiter is not None or csv_decimal is not None:
        raise InputError(f"{path}: a CSV delimiter or decimal separator was given, but this is a "
                         f"{file_format} file")
    return READERS[file_format](path, channels=channels, units=units, rate=rate)


def _format_from_path(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in EXTENSIONS:
        raise InputError(f"{path}: unknown file extension {suffix!r} (known: {', '.join(EXTENSIONS)}); "
                         "pass format=")
    if EXTENSIONS[suffix] == "csv" and _first_line(path).startswith(TIMESTAMP + ","):
        return "dyno"
    if EXTENSIONS[suffix] == "csv" and _first_line(path).startswith("LabVIEW Measurement"):
        return "lvm"  # LabVIEW text saved as .txt or .csv
    return EXTENSIONS[suffix]


def _first_line(path: Path) -> str:
    with open(path, "rb") as stream:
        return stream.readline(4096).decode("utf-8", "replace").lstrip("\ufeff").strip()
