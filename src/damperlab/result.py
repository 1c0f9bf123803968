"""SimulationResult: time and named signals in SI, with units and the parameters behind them."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ._files import replace_into
from .errors import InputError
from .parameters import Parameters, parameter_hash, parameters_from_dict, to_dict


@dataclass
class SimulationResult:
    """Output of :func:`damperlab.simulate`.

    Attributes
    ----------
    time : ndarray
        Sample times [s] of the analysed window (0 at its start).
    signals : dict of str → ndarray
        Named signals in SI (see :data:`damperlab.model.SIGNALS` for names and units).
    units : dict of str → str
        Unit of each signal.
    parameters : Parameters
        The parameter set that produced the result.
    attrs : dict
        Drive description, solver settings, run time [s], parameter hash, package version.
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    parameters: Parameters
    attrs: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; available: {', '.join(self.signals)}") from None

    @property
    def sample_rate(self) -> float:
        """Output sample rate [Hz]."""
        return float(self.attrs.get("output_rate", 1.0 / (self.time[1] - self.time[0])))

    def summary(self) -> dict:
        """Key numbers: rms and peak acceleration [m/s^2], peak forces [N], lowest pressure [Pa],
        run time [s], parameter set and hash."""
        acc = self["rod_acceleration"]
        force = self["damper_force"]
        return {
            "parameter_set": self.parameters.name, "parameter_hash": self.attrs.get("parameter_hash"),
            "drive": self.attrs.get("drive"), "drive_settings": self.attrs.get("drive_settings"),
            "duration_s": float(len(self.time) / self.sample_rate),
            "rod_acceleration_rms_m_s2": float(np.sqrt(np.mean((acc - acc.mean()) ** 2))),
            "rod_acceleration_peak_m_s2": float(np.max(np.abs(acc))),
            "damper_force_max_N": float(force.max()), "damper_force_min_N": float(force.min()),
            "peak_force_N": float(np.max(np.abs(force))),
            "min_chamber_pressure_Pa": float(min(self["rebound_pressure"].min(), self["compression_pressure"].min())),
            "run_time_s": self.attrs.get("run_time"), "damperlab_version": self.attrs.get("damperlab_version"),
        }

    def to_xarray(self):
        """The result as an ``xarray.Dataset``: one variable per signal, units as attributes.

        The parameter set is stored as JSON in the attribute ``parameters``.
        """
        import xarray as xr

        data = {name: ("time", values, {"units": self.units[name]}) for name, values in self.signals.items()}
        attrs = {k: (json.dumps(v) if isinstance(v, (dict, list, tuple)) else v) for k, v in self.attrs.items()}
        attrs["parameters"] = json.dumps(to_dict(self.parameters))
        attrs["parameter_sources"] = json.dumps(dict(self.parameters.sources))
        attrs["parameter_set"] = self.parameters.name
        attrs["parameter_hash"] = parameter_hash(self.parameters)
        return xr.Dataset(data, coords={"time": ("time", self.time, {"units": "s"})}, attrs=attrs)

    def save(self, path: str | Path) -> Path:
        """Write the result to a netCDF-4 file (written to a temporary name, then renamed)."""
        dataset = self.to_xarray()
        return replace_into(path, lambda tmp: dataset.to_netcdf(tmp, engine="h5netcdf"))

    @classmethod
    def load(cls, path: str | Path) -> "SimulationResult":
        """Read a result written by :meth:`save`."""
        import xarray as xr

        path = Path(path)
        if not path.exists():
            raise InputError(f"{path}: no such result file")
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds.load()
            attrs = dict(ds.attrs)
            params = parameters_from_dict(json.loads(attrs.pop("parameters")), origin=f"file {path.name}",
                                          name=attrs.pop("parameter_set", None))
            if "parameter_sources" in attrs:
                params = dataclasses.replace(params, sources=json.loads(attrs.pop("parameter_sources")))
            signals = {name: ds[name].values for name in ds.data_vars}
            units = {name: ds[name].attrs.get("units", "") for name in ds.data_vars}
            return cls(ds["time"].values, signals, units, params, _decode(attrs))


def _decode(attrs: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in attrs.items():
        if isinstance(v, str) and v[:1] in "[{":
            try:
                v = json.loads(v)
            except ValueError:
                pass
        elif isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out
