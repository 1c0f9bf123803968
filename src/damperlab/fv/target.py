"""Target F–v curves: a specification table or a measured characterisation, with tolerance bands.

A target holds, per direction, points (peak velocity magnitude [m/s], peak force [N],
tolerance half-width [N]); forces are stored rebound-positive (rebound force > 0, compression
force < 0 at speed). Between points the target is piecewise linear in velocity, and continued
linearly beyond the end points (:meth:`FVTarget.force_at`).

Specification files
-------------------
CSV: optional ``#`` lines (``# convention: compression-positive`` sets the sign convention of
the forces; default rebound-positive), a header and one row per velocity. Columns (units in
brackets, SI if omitted): ``velocity [m/s|mm/s|in/s]``, ``rebound_force [N|kN|lbf]``,
``compression_force``, and optionally ``tolerance`` (both directions), or
``rebound_tolerance`` and ``compression_tolerance``, in a force unit or ``[%]`` of the force.
The points CSV that :class:`~damperlab.fv.result.FVResult` writes (``rebound_velocity``,
``compression_velocity`` columns) is read too.

TOML::

    name = "customer spec A"
    convention = "rebound-positive"
    velocity_unit = "m/s"          # optional, default m/s
    force_unit = "N"               # optional, default N
    velocity = [0.05, 0.13, 0.26, 0.52, 1.0]
    rebound_force = [120, 420, 800, 1300, 2000]
    compression_force = [-80, -250, -450, -700, -1000]
    relative_tolerance = 0.1       # or tolerance = [...] in force_unit
    gas_force = -150               # optional, in force_unit

Forces must be signed in the stated convention: at the highest velocity the rebound and
compression forces must lie on their own sides, or the file is refused (a table of
magnitudes is the usual mistake).
"""

from __future__ import annotations

import csv
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .. import units
from ..errors import InputError
from .conventions import DESCRIPTIONS, REBOUND_POSITIVE, check_convention, sign_from_rebound_positive
from .result import FVResult

DEFAULT_RELATIVE_TOLERANCE = 0.10  # tolerance half-width as a fraction of the force [-] [J]
DEFAULT_MINIMUM_TOLERANCE = 10.0  # smallest tolerance half-width [N] [J]
_TOML_KEYS = {"name", "convention", "velocity_unit", "force_unit", "velocity", "rebound_force", "compression_force",
              "tolerance", "rebound_tolerance", "compression_tolerance", "relative_tolerance", "minimum_tolerance",
              "gas_force", "gas_force_tolerance"}


@dataclass(frozen=True)
class FVTarget:
    """Target peak F–v points with tolerance bands, stored rebound-positive.

    Parameters
    ----------
    rebound_velocity, compression_velocity : tuple of float
        Peak velocity magnitudes of the points [m/s], increasing.
    rebound_force, compression_force : tuple of float
        Peak forces [N], rebound-positive.
    rebound_tolerance, compression_tolerance : tuple of float
        Tolerance half-widths [N], positive.
    gas_force : float
        Target gas force [N], rebound-positive (NaN: none).
    gas_force_tolerance : float
        Its tolerance half-width [N].
    amplitude : tuple of float
        Stroke amplitude of each point [m] where the target was measured with a known
        stroke (a fit then simulates the same stroke); empty if unknown.
    name : str
        What the target is (file, specification).
    """

    rebound_velocity: tuple[float, ...]
    rebound_force: tuple[float, ...]
    rebound_tolerance: tuple[float, ...]
    compression_velocity: tuple[float, ...]
    compression_force: tuple[float, ...]
    compression_tolerance: tuple[float, ...]
    gas_force: float = math.nan
    gas_force_tolerance: float = DEFAULT_MINIMUM_TOLERANCE
    amplitude: tuple[float, ...] = ()
    name: str = "target"

    def __post_init__(self):
        for direction in ("rebound", "compression"):
            arrays = [tuple(float(a) for a in getattr(self, f"{direction}_{k}")) for k in
                      ("velocity", "force", "tolerance")]
            v, f, tol = arrays
            if not (len(v) == len(f) == len(tol)) or len(v) == 0:
                raise InputError(f"{self.name}: {direction} velocity, force and tolerance need the same, non-zero "
                                 f"number of points (got {len(v)}, {len(f)}, {len(tol)})")
            if not all(map(math.isfinite, v + f + tol)):
                raise InputError(f"{self.name}: {direction} points hold NaN or inf")
            if any(x <= 0 for x in v) or any(b <= a for a, b in zip(v, v[1:])):
                raise InputError(f"{self.name}: {direction} velocities must be positive and increasing, got {list(v)}")
            if any(t <= 0 for t in tol):
                raise InputError(f"{self.name}: {direction} tolerances must be positive [N], got {list(tol)}")
            for key, values in zip(("velocity", "force", "tolerance"), arrays):
                object.__setattr__(self, f"{direction}_{key}", values)
        if self.rebound_force[-1] <= 0 or self.compression_force[-1] >= 0:
            raise InputError(f"{self.name}: at the highest velocity the rebound force ({self.rebound_force[-1]:g} N) "
                             f"must be positive and the compression force ({self.compression_force[-1]:g} N) negative "
                             "in the rebound-positive convention; give signed forces in the file's convention "
                             "(a table of magnitudes is the usual cause)")
        amplitude = tuple(float(a) for a in self.amplitude)
        if amplitude and (len(amplitude) != len(self.rebound_velocity) or min(amplitude) <= 0):
            raise InputError(f"{self.name}: amplitude needs one positive value [m] per point, got {list(amplitude)}")
        object.__setattr__(self, "amplitude", amplitude)
        object.__setattr__(self, "gas_force", float(self.gas_force))
        object.__setattr__(self, "gas_force_tolerance", float(self.gas_force_tolerance))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_table(cls, velocity: Sequence[float], rebound_force: Sequence[float], compression_force: Sequence[float],
                   *, tolerance=None, rebound_tolerance=None, compression_tolerance=None,
                   relative_tolerance: float = DEFAULT_RELATIVE_TOLERANCE,
                   minimum_tolerance: float = DEFAULT_MINIMUM_TOLERANCE, convention: str = REBOUND_POSITIVE,
                   gas_force: float = math.nan, gas_force_tolerance: float | None = None,
                   name: str = "specification") -> "FVTarget":
        """A specification table: one velocity column for both directions.

        Parameters
        ----------
        velocity : sequence of float
            Peak velocities [m/s] (magnitudes), increasing.
        rebound_force, compression_force : sequence of float
            Peak forces [N], signed in ``convention``.
        tolerance, rebound_tolerance, compression_tolerance : float or sequence, optional
            Absolute tolerance half-widths [N]; default ``max(relative_tolerance·|F|,
            minimum_tolerance)``.
        relative_tolerance : float
            Default tolerance as a fraction of the force [-].
        minimum_tolerance : float
            Smallest default tolerance [N].
        convention : str
            Sign convention of the forces given.
        gas_force : float
            Target gas force [N] in ``convention`` (NaN: none).
        gas_force_tolerance : float, optional
            Its tolerance [N]; default ``minimum_tolerance``.
        name : str
            Name of the target.
        """
        sign = sign_from_rebound_positive(convention)
        v = _floats(velocity, "velocity", name)
        reb = tuple(sign * f for f in _floats(rebound_force, "rebound_force", name))
        com = tuple(sign * f for f in _floats(compression_force, "compression_force", name))
        order = np.argsort(v)
        v, reb, com = (tuple(np.asarray(a)[order]) for a in (v, reb, com))
        tol_r = _tolerance(rebound_tolerance if rebound_tolerance is not None else tolerance, reb,
                           relative_tolerance, minimum_tolerance, name, order)
        tol_c = _tolerance(compression_tolerance if compression_tolerance is not None else tolerance, com,
                           relative_tolerance, minimum_tolerance, name, order)
        return cls(v, reb, tol_r, v, com, tol_c, gas_force=sign * float(gas_force),
                   gas_force_tolerance=minimum_tolerance if gas_force_tolerance is None else gas_force_tolerance,
                   name=name)

    @classmethod
    def from_result(cls, result: FVResult, *, relative_tolerance: float = DEFAULT_RELATIVE_TOLERANCE,
                    minimum_tolerance: float = DEFAULT_MINIMUM_TOLERANCE, name: str | None = None) -> "FVTarget":
        """The peak F–v points of a (measured or simulated) result as a target.

        Tolerances are ``max(relative_tolerance·|F|, minimum_tolerance)``; the gas force is
        that of the slowest point; the points' stroke amplitudes are kept.
        """
        r = result.with_convention(REBOUND_POSITIVE)
        order = np.argsort(r["rebound_velocity"])
        reb, com = r["rebound_force"][order], r["compression_force"][order]
        tol = [tuple(np.maximum(relative_tolerance * np.abs(f), minimum_tolerance)) for f in (reb, com)]
        return cls(tuple(r["rebound_velocity"][order]), tuple(reb), tol[0],
                   tuple(-r["compression_velocity"][order]), tuple(com), tol[1],
                   gas_force=float(r["gas_force"][order[0]]), gas_force_tolerance=minimum_tolerance,
                   amplitude=tuple(r["amplitude"][order]), name=name or f"F-v {r.kind}: " + ", ".join(r.sources))

    # ------------------------------------------------------------------ use
    @property
    def n_points(self) -> int:
        """Number of target points per direction."""
        return len(self.rebound_velocity)

    @property
    def velocities(self) -> tuple[float, ...]:
        """Nominal ladder velocities of the target [m/s]: the mean of the two directions' speeds."""
        return tuple(0.5 * (a + b) for a, b in zip(self.rebound_velocity, self.compression_velocity))

    def force_at(self, direction: str, speed) -> tuple[np.ndarray, np.ndarray]:
        """Target force and tolerance [N] (rebound-positive) at velocity magnitudes ``speed`` [m/s].

        Piecewise linear between the points, continued linearly beyond the ends (constant
        with a single point).
        """
        v = np.asarray(getattr(self, f"{direction}_velocity"))
        return (_linear(v, np.asarray(getattr(self, f"{direction}_force")), speed),
                _linear(v, np.asarray(getattr(self, f"{direction}_tolerance")), speed))

    def in_convention(self, convention: str) -> dict[str, np.ndarray]:
        """Velocities and forces signed in ``convention`` (for plots and tables)."""
        sign = sign_from_rebound_positive(convention)
        return {"rebound_velocity": sign * np.asarray(self.rebound_velocity),
                "rebound_force": sign * np.asarray(self.rebound_force),
                "rebound_tolerance": np.asarray(self.rebound_tolerance),
                "compression_velocity": -sign * np.asarray(self.compression_velocity),
                "compression_force": sign * np.asarray(self.compression_force),
                "compression_tolerance": np.asarray(self.compression_tolerance),
                "gas_force": sign * self.gas_force}

    def to_dict(self) -> dict[str, Any]:
        """Plain values (rebound-positive) with the convention stated."""
        return {"name": self.name, "convention": REBOUND_POSITIVE, "convention_description":
                DESCRIPTIONS[REBOUND_POSITIVE], "rebound_velocity": list(self.rebound_velocity),
                "rebound_force": list(self.rebound_force), "rebound_tolerance": list(self.rebound_tolerance),
                "compression_velocity": list(self.compression_velocity),
                "compression_force": list(self.compression_force),
                "compression_tolerance": list(self.compression_tolerance),
                "gas_force": None if math.isnan(self.gas_force) else self.gas_force,
                "gas_force_tolerance": self.gas_force_tolerance, "amplitude": list(self.amplitude)}


def load_target(path: str | Path, *, relative_tolerance: float = DEFAULT_RELATIVE_TOLERANCE,
                minimum_tolerance: float = DEFAULT_MINIMUM_TOLERANCE) -> FVTarget:
    """Read a target: a specification (``.csv``, ``.toml``) or a saved F–v result (``.json``, ``.nc``).

    Parameters
    ----------
    path : path-like
        The file (formats in the module notes).
    relative_tolerance, minimum_tolerance : float
        Default tolerance [-] and its floor [N] where the file gives none.

    Raises
    ------
    InputError
        For a missing or malformed file, unknown units or keys, or unsigned forces.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such target file")
    suffix = path.suffix.lower()
    if suffix in (".json", ".nc"):
        return FVTarget.from_result(FVResult.load(path), relative_tolerance=relative_tolerance,
                                    minimum_tolerance=minimum_tolerance, name=path.name)
    if suffix == ".toml":
        return _read_toml(path, relative_tolerance, minimum_tolerance)
    if suffix == ".csv":
        return _read_csv(path, relative_tolerance, minimum_tolerance)
    raise InputError(f"{path}: unknown target format {suffix!r} (use .csv, .toml, .json or .nc)")


def _read_toml(path: Path, relative_tolerance: float, minimum_tolerance: float) -> FVTarget:
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    unknown = set(data) - _TOML_KEYS
    if unknown:
        raise InputError(f"{path}: unknown key(s) {', '.join(sorted(unknown))} "
                         f"(known: {', '.join(sorted(_TOML_KEYS))})")
    for key in ("velocity", "rebound_force", "compression_force"):
        if key not in data:
            raise InputError(f"{path}: missing {key!r}")
    where = str(path)
    fv = units.factor("velocity", data.get("velocity_unit", "m/s"), f"{where}, velocity_unit")
    ff = units.factor("force", data.get("force_unit", "N"), f"{where}, force_unit")

    def scaled(key, factor):
        value = data.get(key)
        if value is None:
            return None
        return [factor * x for x in _floats(value, key, where)] if isinstance(value, list) else factor * float(value)

    return FVTarget.from_table(
        scaled("velocity", fv), scaled("rebound_force", ff), scaled("compression_force", ff),
        tolerance=scaled("tolerance", ff), rebound_tolerance=scaled("rebound_tolerance", ff),
        compression_tolerance=scaled("compression_tolerance", ff),
        relative_tolerance=float(data.get("relative_tolerance", relative_tolerance)),
        minimum_tolerance=float(data.get("minimum_tolerance", minimum_tolerance)),
        convention=check_convention(data.get("convention", REBOUND_POSITIVE)),
        gas_force=scaled("gas_force", ff) if "gas_force" in data else math.nan,
        gas_force_tolerance=scaled("gas_force_tolerance", ff), name=str(data.get("name", path.name)))


_HEADER = re.compile(r"^\s*(?P<name>[A-Za-z_ ]+?)\s*(\[(?P<unit>[^\]]*)\])?\s*$")


def _read_csv(path: Path, relative_tolerance: float, minimum_tolerance: float) -> FVTarget:
    lines = path.read_text(encoding="utf-8-sig").splitlines()
    convention = REBOUND_POSITIVE
    for line in lines:
        match = re.search(r"convention:\s*([a-z-]+)", line) if line.startswith("#") else None
        if match:
            convention = check_convention(match.group(1))
            break
    rows = [row for row in csv.reader(line for line in lines if line.strip() and not line.startswith("#"))]
    if len(rows) < 2:
        raise InputError(f"{path}: need a header and at least one row")
    columns = {}
    for k, text in enumerate(rows[0]):
        match = _HEADER.match(text)
        if not match:
            raise InputError(f"{path}: cannot read column header {text!r} (expected e.g. 'velocity [m/s]')")
        columns[match["name"].strip().lower().replace(" ", "_")] = (k, (match["unit"] or "").strip())

    def column(name, kind, required=True):
        if name not in columns:
            if required:
                raise InputError(f"{path}: missing column {name!r} (has {', '.join(columns)})")
            return None
        k, unit = columns[name]
        try:
            values = [float(row[k]) for row in rows[1:]]
        except (ValueError, IndexError) as exc:
            raise InputError(f"{path}: column {name!r}: unreadable value ({exc})") from None
        if kind == "tolerance" and unit == "%":
            return ("relative", [v / 100.0 for v in values])
        kind = "force" if kind == "tolerance" else kind
        default_unit = {"velocity": "m/s", "length": "m"}.get(kind, "N")
        factor = units.factor(kind, unit or default_unit, f"{path}, column {name!r}")
        return [factor * v for v in values]

    rebound = column("rebound_force", "force")
    compression = column("compression_force", "force")
    if "rebound_velocity" in columns:  # the points table of an FVResult
        sign = sign_from_rebound_positive(convention)
        v_r = [abs(v) for v in column("rebound_velocity", "velocity")]
        v_c = [abs(v) for v in column("compression_velocity", "velocity")]
        order = np.argsort(v_r)  # points stay paired, as in FVTarget.from_result
        reb, com = (sign * np.asarray(f)[order] for f in (rebound, compression))
        tol = [tuple(np.maximum(relative_tolerance * np.abs(f), minimum_tolerance)) for f in (reb, com)]
        gas = column("gas_force", "force", required=False)
        amplitude = column("amplitude", "length", required=False)
        return FVTarget(tuple(np.asarray(v_r)[order]), tuple(reb), tol[0], tuple(np.asarray(v_c)[order]), tuple(com),
                        tol[1], gas_force=sign * gas[int(order[0])] if gas else math.nan,
                        gas_force_tolerance=minimum_tolerance,
                        amplitude=tuple(np.asarray(amplitude)[order]) if amplitude else (), name=path.name)
    def tolerance(key, forces):
        value = column(key, "tolerance", required=False)
        if isinstance(value, tuple):  # [%] of the force, floored
            return [max(r * abs(f), minimum_tolerance) for r, f in zip(value[1], forces)]
        return value

    tolerances = {"rebound_tolerance": tolerance("rebound_tolerance", rebound) or tolerance("tolerance", rebound),
                  "compression_tolerance": (tolerance("compression_tolerance", compression)
                                            or tolerance("tolerance", compression))}
    return FVTarget.from_table(column("velocity", "velocity"), rebound, compression,
                               relative_tolerance=relative_tolerance, minimum_tolerance=minimum_tolerance,
                               convention=convention, name=path.name, **tolerances)


def _tolerance(given, forces, relative, minimum, name, order) -> tuple[float, ...]:
    forces = np.asarray(forces, dtype=float)
    if given is None:
        return tuple(np.maximum(relative * np.abs(forces), minimum))
    values = np.broadcast_to(np.asarray(given, dtype=float), forces.shape) if np.ndim(given) == 0 else \
        np.asarray(given, dtype=float)
    if values.shape != forces.shape:
        raise InputError(f"{name}: {values.size} tolerances for {forces.size} points")
    return tuple(values if np.ndim(given) == 0 else values[order])


def _floats(values, key, where) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise InputError(f"{where}: {key} must be a list of numbers, got {values!r}") from None
    return out


def _linear(x: np.ndarray, y: np.ndarray, at) -> np.ndarray:
    at = np.asarray(at, dtype=float)
    if len(x) == 1:
        return np.full(at.shape, y[0])
    inside = np.interp(at, x, y)
    low = y[0] + (y[1] - y[0]) / (x[1] - x[0]) * (at - x[0])
    high = y[-1] + (y[-1] - y[-2]) / (x[-1] - x[-2]) * (at - x[-1])
    return np.where(at < x[0], low, np.where(at > x[-1], high, inside))
