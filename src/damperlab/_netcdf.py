"""netCDF outputs in CF-1.8 form, written atomically.

Every netCDF file damperlab writes passes :func:`cf_conventions`: the global attribute
``Conventions = "CF-1.8"``, a ``long_name`` on every variable and coordinate, and ``units``
in UDUNITS syntax on every numeric one (``"1"`` for dimensionless, never ``"-"``).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ._files import replace_into

CONVENTIONS = "CF-1.8"
_DIMENSIONLESS = {"", "-", "1", "none", "dimensionless", "ratio", "fraction"}
_POWER = re.compile(r"\^\((-?\d+)\)")


def udunits(unit: str | None) -> str:
    """``unit`` in UDUNITS-2 syntax: ``"1"`` for dimensionless; squared groups expanded.

    E.g. ``"-"`` → ``"1"``, ``"(m/s^2)^2/Hz"`` → ``"m2 s-4 Hz-1"``, ``"m/s^2"`` unchanged.
    """
    text = "" if unit is None else str(unit).strip()
    if text.lower() in _DIMENSIONLESS:
        return "1"
    special = {"(m/s^2)^2/Hz": "m2 s-4 Hz-1", "(m/s^2)^2": "m2 s-4",
               "1/Hz": "Hz-1", "(m/s)^2/Hz": "m2 s-2 Hz-1", "N^2/Hz": "N2 Hz-1"}
    return special.get(text, _POWER.sub(r"^\1", text))


def _long_name(name: str) -> str:
    return str(name).replace("_", " ")


def cf_conventions(dataset, title: str | None = None):
    """A shallow copy of ``dataset`` with CF-1.8 attributes (see the module docstring)."""
    ds = dataset.copy()
    ds.attrs["Conventions"] = CONVENTIONS
    if title and "title" not in ds.attrs:
        ds.attrs["title"] = title
    for name, var in ds.variables.items():
        attrs = dict(var.attrs)
        attrs.setdefault("long_name", _long_name(name))
        if not attrs["long_name"]:
            attrs["long_name"] = _long_name(name)
        if np.issubdtype(var.dtype, np.number) or var.dtype == bool:
            attrs["units"] = udunits(attrs.get("units"))
        else:
            attrs.pop("units", None)  # text labels carry no unit
        var.attrs.clear()
        var.attrs.update(attrs)
    return ds


def write_netcdf(path: str | Path, dataset, title: str | None = None) -> Path:
    """Write ``dataset`` to a netCDF-4 file (h5netcdf) in CF-1.8 form, atomically."""
    ds = cf_conventions(dataset, title)
    return replace_into(path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf"))
