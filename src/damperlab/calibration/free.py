"""Free parameters of a calibration: dotted path, bounds and the coordinate the optimiser moves in.

The optimisers see only the *unit coordinate* ``u`` in [0, 1] of each free parameter,

    u = (T(θ) − T(lower)) / (T(upper) − T(lower)),    T = identity or log10,

so that one finite-difference step and one stopping tolerance mean the same fraction of every
parameter's range. The defaults are the paper's Table 3 (:data:`TABLE3`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError, ParameterError
from ..parameters import field_info

TRANSFORMS = ("linear", "log10")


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
        if self.transform != "log10":
            return t
        with np.errstate(over="ignore"):  # an interval bound beyond 1e308 is inf
            return 10.0 ** t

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


__all__ = ["TABLE3", "TRANSFORMS", "FreeParameter", "free_parameters", "table3_parameter"]
