"""The inverse problem of the paper's section 3: free parameters, the measured drive replayed, eq. 19.

A :class:`CalibrationProblem` owns everything that defines the fit and nothing about how it is
solved: the measurement, the a-priori parameter set, the free parameters with bounds and
transforms, the spectral settings and the solver settings of the model runs. The optimisers
see only the *unit coordinates* ``u`` in [0, 1] of each free parameter,

    u = (T(θ) − T(lower)) / (T(upper) − T(lower)),    T = identity or log10,

so that one finite-difference step and one stopping tolerance mean the same fraction of every
parameter's range.

Residual (Czop & Wszołek eq. 19), one entry per frequency bin of the band:

    ε(f_k; θ) = log10 y(f_k) − log10 g(f_k; θ),

y the Welch PSD of the measured rod acceleration, g that of the model driven by the measured
displacement (replayed by :class:`damperlab.ReplayDrive`). The cost is Σ_k ε² [-].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..drives import ReplayDrive
from ..errors import InputError, ParameterError
from ..measurement import Measurement
from ..parameters import Parameters, default_parameters, field_info, flatten, replace
from ..simulation import simulate
from ..spectra import log_psd, welch_psd

TRANSFORMS = ("linear", "log10")
DRIVE_CHANNELS = ("command_displacement", "tube_displacement")  # replayed, in this order of preference
WELCH_DEFAULTS = {"nperseg": 512, "window": "hamming", "overlap": 0.5, "detrend": "constant"}  # the paper's preset


@dataclass(frozen=True)
class FreeParameter:
    """One parameter of the set adjusted by the calibration.

    Parameters
    ----------
    path : str
        Dotted path in the parameter set, e.g. ``"damper.topmount.damping"``.
    lower, upper : float
        Bounds [unit of the parameter], ``lower < upper`` (``lower > 0`` for ``log10``).
    transform : {"linear", "log10"}
        Coordinate in which the optimiser moves and in which the uncertainty is linearised:
        the value itself or its common logarithm (for parameters spanning decades).
    """

    path: str
    lower: float
    upper: float
    transform: str = "linear"

    def __post_init__(self):
        try:
            info = field_info(self.path)
        except ParameterError as exc:
            raise InputError(f"free parameter: {exc}") from None
        if self.transform not in TRANSFORMS:
            raise InputError(f"free parameter {self.path}: transform {self.transform!r} is not one of "
                             f"{', '.join(TRANSFORMS)}")
        lower, upper = float(self.lower), float(self.upper)
        if not (math.isfinite(lower) and math.isfinite(upper) and lower < upper):
            raise InputError(f"free parameter {self.path}: need finite bounds lower < upper, got {lower!r}, {upper!r}")
        if self.transform == "log10" and lower <= 0:
            raise InputError(f"free parameter {self.path}: a log10 transform needs lower > 0, got {lower!r}")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "_unit", info["unit"])
        object.__setattr__(self, "_doc", info["doc"])

    @classmethod
    def parse(cls, spec: str) -> "FreeParameter":
        """A free parameter from ``"path:lower:upper"`` or ``"path:lower:upper:log"``.

        A bare ``"path"`` takes its Table 3 bounds and transform (only for the four Table 3
        parameters, see :data:`TABLE3`).
        """
        parts = [part.strip() for part in str(spec).split(":")]
        if len(parts) == 1:
            return table3_parameter(parts[0])
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("log", "log10", "linear", "lin")):
            raise InputError(f"--free {spec!r}: expected PATH:LOWER:UPPER or PATH:LOWER:UPPER:log, "
                             "e.g. damper.topmount.damping:0.5:50 or rig.actuator.leakage_area:1e-13:1e-9:log")
        try:
            lower, upper = float(parts[1]), float(parts[2])
        except ValueError:
            raise InputError(f"--free {spec!r}: bounds {parts[1]!r}, {parts[2]!r} are not numbers") from None
        transform = "log10" if len(parts) == 4 and parts[3].startswith("log") else "linear"
        return cls(parts[0], lower, upper, transform)

    @property
    def unit(self) -> str:
        """SI unit of the parameter (from the parameter schema)."""
        return self._unit

    @property
    def doc(self) -> str:
        """One-line meaning of the parameter (from the parameter schema)."""
        return self._doc

    @property
    def name(self) -> str:
        """Last component of the path, e.g. ``damping``."""
        return self.path.rsplit(".", 1)[-1]

    def transformed(self, value):
        """T(value): the value itself or its log10 [unit or log10(unit)]."""
        value = np.asarray(value, dtype=float)
        return np.log10(value) if self.transform == "log10" else value

    def untransformed(self, t):
        """Inverse of :meth:`transformed`."""
        t = np.asarray(t, dtype=float)
        return 10.0 ** t if self.transform == "log10" else t

    @property
    def span(self) -> float:
        """T(upper) − T(lower): the transformed range that one unit coordinate covers."""
        return float(self.transformed(self.upper) - self.transformed(self.lower))

    def to_unit(self, value):
        """Unit coordinate u in [0, 1] of a value [unit]."""
        return (self.transformed(value) - float(self.transformed(self.lower))) / self.span

    def from_unit(self, u):
        """Value [unit] at unit coordinate ``u``."""
        return self.untransformed(float(self.transformed(self.lower)) + np.asarray(u, dtype=float) * self.span)

    def describe(self) -> dict[str, Any]:
        """Path, bounds, transform, unit and meaning, for reports."""
        return {"path": self.path, "lower": self.lower, "upper": self.upper, "transform": self.transform,
                "unit": self.unit, "doc": self.doc}


# Table 3 of the paper: adjustable parameters and their bounds (c_TM printed "[N/s]", read as N s/m).
TABLE3 = (FreeParameter("damper.topmount.damping", 0.5, 50.0),
          FreeParameter("rig.servo_valve.discharge_coefficient", 0.1, 0.6),
          FreeParameter("rig.servo_valve.damping_ratio", 0.5, 5.0),
          FreeParameter("rig.actuator.leakage_area", 1e-13, 1e-9, "log10"))


def table3_parameter(path: str) -> FreeParameter:
    """The Table 3 free parameter at ``path``; InputError naming the four if it is not one of them."""
    for free in TABLE3:
        if free.path == path:
            return free
    field_info_or_error(path)
    raise InputError(f"free parameter {path!r} has no default bounds (only the Table 3 parameters do: "
                     f"{', '.join(f.path for f in TABLE3)}); give them as PATH:LOWER:UPPER[:log]")


def field_info_or_error(path: str) -> None:
    """InputError (with the nearest name) if ``path`` is not a parameter."""
    try:
        field_info(path)
    except ParameterError as exc:
        raise InputError(f"free parameter: {exc}") from None


def free_parameters(free=None) -> tuple[FreeParameter, ...]:
    """Normalise a ``free=`` argument: None → Table 3; items FreeParameter, spec string or tuple.

    A string is a path (Table 3 bounds) or ``"path:lower:upper[:log]"``; a tuple is
    ``(path, lower, upper[, transform])``.
    """
    if free is None:
        return TABLE3
    if isinstance(free, (str, FreeParameter)):
        free = [free]
    items = []
    for item in free:
        if isinstance(item, FreeParameter):
            items.append(item)
        elif isinstance(item, str):
            items.append(FreeParameter.parse(item))
        elif isinstance(item, Sequence) and len(item) in (3, 4):
            items.append(FreeParameter(*item))
        else:
            raise InputError(f"free parameter {item!r}: expected a FreeParameter, 'path:lower:upper[:log]' "
                             "or (path, lower, upper[, transform])")
    if not items:
        raise InputError("no free parameter given")
    paths = [item.path for item in items]
    duplicates = sorted({p for p in paths if paths.count(p) > 1})
    if duplicates:
        raise InputError(f"free parameter(s) given twice: {', '.join(duplicates)}")
    return tuple(items)


@dataclass(frozen=True)
class ModelSpectrum:
    """The model's log10 rod-acceleration PSD over the band for given free values (picklable).

    This is what each worker process evaluates: one simulation of the replayed drive, Welch
    PSD, log10 over the band bins.

    Parameters
    ----------
    parameters : Parameters
        The a-priori set; the free values are laid over it.
    drive : ReplayDrive
        The measured displacement.
    rate : float
        Output sample rate [Hz].
    bins : ndarray of bool
        Frequency bins of the band.
    first_sample : int
        Samples discarded at the start of the window (replay start transient).
    welch : dict
        Settings of :func:`damperlab.spectra.welch_psd`.
    substeps : int
        Solver steps per output sample.
    newton_tol : float
        Newton tolerance of the implicit stages.
    """

    parameters: Parameters
    drive: ReplayDrive
    rate: float
    bins: np.ndarray
    first_sample: int
    welch: dict
    substeps: int
    newton_tol: float

    def simulate(self, updates: Mapping[str, float]):
        """The SimulationResult of the replayed drive with ``updates`` ({path: value})."""
        params = replace(self.parameters, dict(updates), source="calibration trial") if updates else self.parameters
        return simulate(params, self.drive, output_rate=self.rate, substeps=self.substeps,
                        newton_tol=self.newton_tol)

    def log_psd_of(self, acceleration: np.ndarray) -> np.ndarray:
        """log10 PSD [log10((m/s^2)^2/Hz)] of an acceleration [m/s^2] over the band bins."""
        _, psd = welch_psd(acceleration[self.first_sample:], self.rate, **self.welch)
        return log_psd(psd[self.bins])

    def __call__(self, updates: Mapping[str, float], full: bool = False):
        """log10 PSD over the band (and, with ``full``, the rod acceleration [m/s^2])."""
        acceleration = self.simulate(updates)["rod_acceleration"]
        spectrum = self.log_psd_of(acceleration)
        return (spectrum, acceleration) if full else spectrum


class CalibrationProblem:
    """The calibration of free parameters to a measured rod-acceleration spectrum (eq. 19).

    Parameters
    ----------
    measurement : Measurement
        Needs ``rod_acceleration`` and a displacement to replay (``command_displacement``,
        else ``tube_displacement``, or ``drive_channel``). Resampled to the parameter set's
        output rate if it differs.
    parameters : Parameters, optional
        The a-priori set; its free values are the default starting point. Default: the paper's.
    free : sequence, optional
        Free parameters (see :func:`free_parameters`); default the four of Table 3.
    band : tuple of float
        Frequency band of the residual [Hz], both edges included; the 0 Hz bin is always left
        out (after the constant detrend it holds no information and its log is noise).
    discard : float
        Time discarded at the start of the record before the PSDs [s]: the replayed model
        starts from rest (joined to the record by a cubic) and needs this long to forget it.
    welch : mapping, optional
        Overrides of the Welch settings ``nperseg``, ``window``, ``overlap``, ``detrend``
        (default the paper's: 512-sample Hamming, 50 % overlap, constant detrend).
    drive_channel : str, optional
        Channel replayed as the displacement command.
    substeps : int
        Solver steps per output sample of each model run.
    newton_tol : float
        Newton tolerance of each model run; tight (1e-7) so that finite differences of the
        residual are smooth (``solver-notes.md``).
    """

    def __init__(self, measurement: Measurement, parameters: Parameters | None = None, free=None, *,
                 band=(0.0, 500.0), discard: float = 0.5, welch: Mapping[str, Any] | None = None,
                 drive_channel: str | None = None, substeps: int = 4, newton_tol: float = 1e-7):
        self.parameters = parameters if parameters is not None else default_parameters()
        self.free = free_parameters(free)
        self.rate = float(self.parameters.test.output_rate)
        where = str(measurement.metadata.get("source", "measurement"))
        if "rod_acceleration" not in measurement:
            raise InputError(f"{where}: calibration needs a rod_acceleration channel; it has "
                             f"{', '.join(measurement.channels)}")
        if abs(measurement.sample_rate - self.rate) > 1e-9 * self.rate:
            measurement = measurement.resample(self.rate)
        self.measurement = measurement
        self.drive_channel = drive_channel or next((c for c in DRIVE_CHANNELS if c in measurement), None)
        if self.drive_channel is None or self.drive_channel not in measurement:
            raise InputError(f"{where}: no displacement to replay (need {' or '.join(DRIVE_CHANNELS)}"
                             + (f", or {drive_channel!r}" if drive_channel else "") + ")")
        unknown = set(welch or {}) - set(WELCH_DEFAULTS)
        if unknown:
            raise InputError(f"unknown Welch setting(s) {', '.join(sorted(unknown))} "
                             f"(known: {', '.join(WELCH_DEFAULTS)})")
        self.welch = dict(WELCH_DEFAULTS, **(welch or {}))
        self.band = (float(band[0]), float(band[1]))
        self.discard = float(discard)
        self._check_free_values()
        drive = ReplayDrive(time=measurement.time, displacement=measurement[self.drive_channel])
        n_model = int(round(drive.duration * self.rate))  # samples simulate() returns for this drive
        first = int(round(self.discard * self.rate))
        nperseg = int(self.welch["nperseg"])
        if self.discard < 0 or n_model - first < nperseg:
            raise InputError(f"{where}: after discarding {self.discard:g} s, {max(n_model - first, 0)} samples "
                             f"remain, fewer than one Welch segment ({nperseg}); use a longer record or less discard")
        f, measured_psd = welch_psd(measurement["rod_acceleration"][first:n_model], self.rate, **self.welch)
        bins = (f > 0) & (f >= self.band[0]) & (f <= self.band[1])
        if np.count_nonzero(bins) <= len(self.free):
            raise InputError(f"band {self.band} Hz holds {np.count_nonzero(bins)} frequency bins; need more than "
                             f"the {len(self.free)} free parameters")
        self.frequencies = f[bins]
        self.measured_psd = measured_psd[bins]
        self.measured_log_psd = log_psd(self.measured_psd)
        self.n_samples = n_model
        self.model = ModelSpectrum(self.parameters, drive, self.rate, bins, first, self.welch, int(substeps),
                                   float(newton_tol))

    def _check_free_values(self):
        flat = flatten(self.parameters)
        for free in self.free:
            value = flat.get(free.path)
            if isinstance(value, bool) or not isinstance(value, float):
                raise InputError(f"free parameter {free.path}: not a real-valued parameter (value {value!r})")

    # ------------------------------------------------------------------ coordinates

    @property
    def paths(self) -> list[str]:
        """Dotted paths of the free parameters."""
        return [free.path for free in self.free]

    def start_values(self, start: Mapping[str, float] | None = None) -> np.ndarray:
        """Free values of the a-priori set [units], with ``start`` overrides; InputError if outside the bounds."""
        flat = flatten(self.parameters)
        start = dict(start or {})
        unknown = set(start) - set(self.paths)
        if unknown:
            raise InputError(f"start value(s) for parameter(s) that are not free: {', '.join(sorted(unknown))}")
        values = np.array([float(start.get(free.path, flat[free.path])) for free in self.free])
        for free, value in zip(self.free, values):
            if not free.lower <= value <= free.upper:
                raise InputError(f"start value {free.path} = {value:g} [{free.unit}] is outside its bounds "
                                 f"[{free.lower:g}, {free.upper:g}]; give a start inside them")
        return values

    def to_unit(self, values) -> np.ndarray:
        """Unit coordinates of free values [units]."""
        return np.array([free.to_unit(v) for free, v in zip(self.free, values)], dtype=float)

    def values(self, u) -> np.ndarray:
        """Free values [units] at unit coordinates ``u``."""
        return np.array([float(free.from_unit(x)) for free, x in zip(self.free, u)])

    def updates(self, u) -> dict[str, float]:
        """``{path: value}`` at unit coordinates ``u`` (clipped to [0, 1], i.e. to the bounds)."""
        return dict(zip(self.paths, self.values(np.clip(np.asarray(u, dtype=float), 0.0, 1.0)).tolist()))

    def parameters_at(self, u, *, source: str = "calibration") -> Parameters:
        """The parameter set with the free values at unit coordinates ``u``."""
        return replace(self.parameters, self.updates(u), source=source)

    # ------------------------------------------------------------------ residual

    def residual_of(self, model_log_psd: np.ndarray) -> np.ndarray:
        """Eq. 19: measured minus model log10 PSD over the band [-]."""
        return self.measured_log_psd - model_log_psd

    def residual(self, u) -> np.ndarray:
        """Eq. 19 at unit coordinates ``u`` (one model run in this process)."""
        return self.residual_of(self.model(self.updates(u)))

    def describe(self) -> dict[str, Any]:
        """The problem's settings, for ``calibration.json``."""
        meta = self.measurement.metadata
        return {"measurement": str(meta.get("source", "in memory")), "synthetic": bool(self.measurement.synthetic),
                "drive_channel": self.drive_channel, "sample_rate": self.rate,
                "duration": self.n_samples / self.rate, "discard": self.discard, "band": list(self.band),
                "bins": int(len(self.frequencies)), "welch": dict(self.welch), "substeps": self.model.substeps,
                "newton_tol": self.model.newton_tol, "parameter_set": self.parameters.name,
                "free": [free.describe() for free in self.free]}


def pearson(a, b) -> float:
    """Pearson correlation coefficient of two vectors [-] (the paper's fit measure on log-PSDs)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.corrcoef(a, b)[0, 1])


__all__ = ["TABLE3", "CalibrationProblem", "FreeParameter", "ModelSpectrum", "free_parameters", "pearson",
           "table3_parameter"]
