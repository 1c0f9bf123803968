"""Writing study results: atomic netCDF, JSON and CSV files, and the attributes they share."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .._files import replace_into, write_text
from .._netcdf import write_netcdf as _write_cf_netcdf
from ..errors import InputError


def json_default(value: Any) -> Any:
    """``default`` hook of :func:`json.dumps` for NumPy arrays and scalars, tuples and sets."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (tuple, set)):
        return list(value)
    raise TypeError(f"not JSON serialisable: {value!r}")


def to_json(data: Any) -> str:
    """JSON text of ``data`` with NumPy values converted, NaN written as null."""
    return json.dumps(_nan_to_none(data), indent=2, default=json_default, allow_nan=False)


def _nan_to_none(value: Any) -> Any:
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, np.floating) and not np.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _nan_to_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_nan_to_none(v) for v in value]
    return value


def write_json(path: Path, data: Any) -> Path:
    """Write JSON atomically (NaN as null)."""
    return write_text(path, to_json(data) + "\n")


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    """Write a CSV table atomically; floats with full precision, NaN as an empty field."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow(["" if isinstance(v, float) and not np.isfinite(v) else
                         (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for v in row])
    return write_text(path, buffer.getvalue())


def write_netcdf(path: Path, dataset) -> Path:
    """Write an ``xarray.Dataset`` to netCDF-4 (h5netcdf) atomically."""
    return _write_cf_netcdf(path, dataset)  # CF-1.8 attributes, atomic


def read_netcdf(path: str | Path):
    """Read a dataset written by :func:`write_netcdf` fully into memory."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


def json_attr(value: Any) -> str:
    """An attribute value for netCDF: JSON text (netCDF attributes hold no nested data)."""
    return json.dumps(_nan_to_none(value), default=json_default)
