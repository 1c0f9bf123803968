"""Fit the model's valve characteristics (and gas pressure, friction) to a target F–v curve.

The unknowns are flow scale factors of the valve tables (the knobs of the paper's Table 4),
optionally the gas charge pressure and the dry friction force. For each trial set the F–v
ladder is simulated on the tester (:func:`~damperlab.fv.fv_from_model`, one short sine per
point), and each point's peak force in each direction is compared with the target *at the
velocity the simulation reached* (the tester lags at speed, so the achieved peak velocity is
used, not the nominal one). The residual of a point is its deviation divided by the
tolerance half-width there, so |r| ≤ 1 means inside the band; with the gas pressure free,
the gas force of the slowest point is one more residual. SciPy's bounded
``least_squares(method="trf")`` minimises ½Σr² over the unknowns scaled by their start
values, with forward differences of 1 % steps (the fixed-step solver is smooth on that scale).
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares

from .._files import write_text
from .._progress import progress_callback
from ..errors import InputError, SimulationError
from ..parameters import Parameters, default_parameters, flatten, parameter_hash, replace
from .characterise import fv_from_model
from .conventions import DESCRIPTIONS, REBOUND_POSITIVE, check_convention, sign_from_rebound_positive
from .programme import FVProgramme, load_programme
from .result import FVResult
from .target import FVTarget

VALVES = ("piston_rebound", "piston_compression", "base_compression", "base_intake")
ALIASES = {**{name: f"damper.valves.{name}.flow_scale" for name in VALVES},
           "gas_pressure": "damper.geometry.gas_pressure", "friction": "damper.friction.max_force"}
DEFAULT_FREE = VALVES
DEFAULT_BOUNDS = {**{ALIASES[name]: (0.2, 5.0) for name in VALVES},
                  "damper.geometry.gas_pressure": (1.5e5, 3.0e6), "damper.friction.max_force": (0.0, 300.0)}
FAILED_RESIDUAL = 1e3  # residual of every point when a trial simulation fails [-]
DIFF_STEP = 1e-2  # forward-difference step relative to each scaled unknown [-]


def resolve_free(free: Sequence[str]) -> tuple[str, ...]:
    """Dotted parameter paths of the free names (aliases: valve names, ``gas_pressure``, ``friction``)."""
    paths = []
    for name in free:
        path = ALIASES.get(name, name)
        if path not in DEFAULT_BOUNDS:
            raise InputError(f"cannot fit {name!r}: free parameters are {', '.join(ALIASES)} "
                             f"(or their paths {', '.join(DEFAULT_BOUNDS)})")
        if path in paths:
            raise InputError(f"free parameter {name!r} given twice")
        paths.append(path)
    if not paths:
        raise InputError("no free parameter to fit")
    return tuple(paths)


def compare_to_target(result: FVResult, target: FVTarget) -> list[dict[str, Any]]:
    """Each point of ``result`` against ``target`` at the velocity the point reached.

    Returns
    -------
    list of dict
        Per point and direction (``"rebound"``, ``"compression"``), then one ``"gas"`` row if
        the target has a gas force: ``point``, ``direction``, ``speed`` (|peak velocity|)
        [m/s], ``force``, ``target_force`` [N] (rebound-positive), ``tolerance`` [N],
        ``deviation`` = force − target [N], ``normalised`` = deviation / tolerance [-] and
        ``inside`` (|normalised| ≤ 1).
    """
    r = result.with_convention(REBOUND_POSITIVE)
    rows = []
    for i in range(r.n_points):
        for direction, speed in (("rebound", r["rebound_velocity"][i]), ("compression", -r["compression_velocity"][i])):
            force = float(r[f"{direction}_force"][i])
            goal, tol = (float(a) for a in target.force_at(direction, speed))
            rows.append(_row(i, direction, float(speed), force, goal, tol))
    if not math.isnan(target.gas_force):
        slowest = int(np.argmin(r["rebound_velocity"] - r["compression_velocity"]))
        speed = float(0.5 * (r["rebound_velocity"][slowest] - r["compression_velocity"][slowest]))
        rows.append(_row(slowest, "gas", speed, float(r["gas_force"][slowest]), target.gas_force,
                         target.gas_force_tolerance))
    return rows


def _row(point, direction, speed, force, goal, tol) -> dict[str, Any]:
    deviation = force - goal
    return {"point": point, "direction": direction, "speed": speed, "force": force, "target_force": goal,
            "tolerance": tol, "deviation": deviation, "normalised": deviation / tol,
            "inside": bool(abs(deviation) <= tol)}


@dataclass
class FVFit:
    """Outcome of :func:`fit_fv`.

    Attributes
    ----------
    names : tuple of str
        Dotted paths of the fitted parameters.
    initial, values : ndarray
        Start and fitted values (SI: flow scales [-], gas pressure [Pa], friction [N]).
    lower, upper : ndarray
        Bounds.
    parameters : Parameters
        The fitted parameter set.
    target : FVTarget
        What was fitted.
    programme : FVProgramme
        The ladder simulated for each trial.
    initial_fv, fitted_fv : FVResult
        Simulated F–v before and after.
    initial_rows, rows : list of dict
        :func:`compare_to_target` before and after.
    success : bool
        SciPy's ``success``; ``status``, ``message``, ``nfev`` (function evaluations without
        those of the finite-difference Jacobian) and ``cost`` (½Σr²) are SciPy's too.
    failed_evaluations : int
        Trial simulations that failed (their residuals were set to ``FAILED_RESIDUAL``).
    correlation : ndarray
        Correlation of the fitted unknowns from the Jacobian at the optimum, (JᵀJ)⁻¹
        normalised; |ρ| near 1 means the target cannot tell those parameters apart.
    history : list of float
        Cost ½Σr² of every F–v evaluation (Jacobian ones included), in order.
    convention : str
        Convention of the tables and files.
    """

    names: tuple[str, ...]
    initial: np.ndarray
    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    parameters: Parameters
    target: FVTarget
    programme: FVProgramme
    initial_fv: FVResult
    fitted_fv: FVResult
    initial_rows: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    success: bool
    status: int
    message: str
    nfev: int
    cost: float
    failed_evaluations: int
    correlation: np.ndarray
    history: list[float] = field(default_factory=list)
    convention: str = REBOUND_POSITIVE

    @property
    def at_bound(self) -> list[bool]:
        """Whether each fitted value sits on a bound (within 0.1 % of the range)."""
        span = self.upper - self.lower
        return [bool(v - lo <= 1e-3 * s or hi - v <= 1e-3 * s)
                for v, lo, hi, s in zip(self.values, self.lower, self.upper, span)]

    @property
    def evaluations(self) -> int:
        """F–v evaluations done, the Jacobian's included (each one simulation per ladder point)."""
        return len(self.history)

    @property
    def all_inside(self) -> bool:
        """True if every compared point of the fitted F–v lies inside the tolerance band."""
        return all(row["inside"] for row in self.rows)

    def to_xarray(self):
        """The fit as an :class:`xarray.Dataset`: fitted parameters (start, value, bounds, at
        bound, correlation) and the per-point table (dimension ``row``), signed in ``convention``."""
        import xarray as xr

        rows = self.table()
        data = {"initial": ("parameter", np.asarray(self.initial, dtype=float)),
                "value": ("parameter", np.asarray(self.values, dtype=float)),
                "lower": ("parameter", np.asarray(self.lower, dtype=float)),
                "upper": ("parameter", np.asarray(self.upper, dtype=float)),
                "at_bound": ("parameter", np.asarray(self.at_bound)),
                "correlation": (("parameter", "parameter_2"), np.asarray(self.correlation, dtype=float))}
        for key in ("velocity", "target_force", "tolerance", "initial_force", "fitted_force", "deviation", "inside"):
            data[key] = ("row", np.asarray([r[key] for r in rows]))
        coords = {"parameter": list(self.names), "parameter_2": list(self.names),
                  "point": ("row", [r["point"] for r in rows]), "direction": ("row", [r["direction"] for r in rows])}
        return xr.Dataset(data, coords=coords, attrs={"convention": self.convention, "success": int(self.success),
                                                       "all_inside": int(self.all_inside), "cost": float(self.cost),
                                                       "message": str(self.message)})

    def table(self) -> list[dict[str, Any]]:
        """Per point and direction, before and after, forces signed in ``convention``."""
        sign = sign_from_rebound_positive(self.convention)
        out = []
        for before, after in zip(self.initial_rows, self.rows):
            vsign = sign if after["direction"] != "compression" else -sign
            out.append({"point": after["point"], "direction": after["direction"],
                        "velocity": vsign * after["speed"] if after["direction"] != "gas" else 0.0,
                        "target_force": sign * after["target_force"], "tolerance": after["tolerance"],
                        "initial_force": sign * before["force"], "fitted_force": sign * after["force"],
                        "deviation": sign * after["deviation"], "normalised": sign * after["normalised"],
                        "inside": after["inside"]})
        return out

    def summary(self) -> str:
        """Fitted values and the per-point comparison as text."""
        lines = [f"F-v fit to {self.target.name!r}: {'converged' if self.success else 'NOT converged'} "
                 f"({self.message}); {self.evaluations} F-v evaluations, cost {self.cost:.4g}"
                 + (f", {self.failed_evaluations} failed simulations" if self.failed_evaluations else "")]
        for name, x0, x, bound in zip(self.names, self.initial, self.values, self.at_bound):
            lines.append(f"  {name:<45} {x0:12.5g} -> {x:12.5g}" + ("  (at a bound)" if bound else ""))
        lines.append(f"convention {self.convention}; velocity [m/s], forces and tolerance [N]")
        lines.append(f"{'point':>5} {'direction':>11} {'velocity':>9} {'target':>9} {'±tol':>7} {'initial':>9} "
                     f"{'fitted':>9} {'dev/tol':>8}  inside")
        for row in self.table():
            lines.append(f"{row['point']:5d} {row['direction']:>11} {row['velocity']:9.4f} {row['target_force']:9.1f} "
                         f"{row['tolerance']:7.1f} {row['initial_force']:9.1f} {row['fitted_force']:9.1f} "
                         f"{row['normalised']:8.3f}  {'yes' if row['inside'] else 'NO'}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON (the F–v results themselves are saved separately)."""
        return {"format": "damperlab-fv-fit", "version": 1, "convention": self.convention,
                "convention_description": DESCRIPTIONS[self.convention],
                "target": self.target.to_dict(), "programme": self.programme.to_dict(),
                "parameters": [{"name": n, "initial": float(a), "fitted": float(b), "lower": float(lo),
                                "upper": float(hi), "at_bound": ab}
                               for n, a, b, lo, hi, ab in zip(self.names, self.initial, self.values, self.lower,
                                                              self.upper, self.at_bound)],
                "success": self.success, "status": self.status, "message": self.message, "nfev": self.nfev,
                "cost": self.cost, "evaluations": self.evaluations, "failed_evaluations": self.failed_evaluations,
                "correlation": self.correlation.tolist(), "history": list(self.history),
                "all_inside": self.all_inside, "points": self.table(),
                "parameter_hash": parameter_hash(self.parameters)}

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_dict` as JSON (``.json``) or the per-point table as CSV (``.csv``)."""
        path = Path(path)
        if path.suffix.lower() == ".json":
            text = json.dumps(_finite(self.to_dict()), indent=1, allow_nan=False) + "\n"
        elif path.suffix.lower() == ".csv":
            buffer = io.StringIO()
            buffer.write(f"# damperlab F-v fit to {self.target.name}; convention: {self.convention}: "
                         f"{DESCRIPTIONS[self.convention]}\n")
            rows = self.table()
            writer = csv.writer(buffer, lineterminator="\n")
            units = {"velocity": "m/s", "target_force": "N", "tolerance": "N", "initial_force": "N",
                     "fitted_force": "N", "deviation": "N", "normalised": "1"}
            writer.writerow([f"{k} [{units[k]}]" if k in units else k for k in rows[0]])
            for row in rows:
                writer.writerow(list(row.values()))
            text = buffer.getvalue()
        else:
            raise InputError(f"{path}: unknown fit output format {path.suffix!r} (use .json or .csv)")
        return write_text(path, text)


def fit_fv(target: FVTarget, parameters: Parameters | None = None, free: Sequence[str] = DEFAULT_FREE, *,
           programme: FVProgramme | str | None = None, bounds: Mapping[str, tuple[float, float]] | None = None,
           initial: Mapping[str, float] | None = None, max_nfev: int = 40, xtol: float = 1e-6,
           ftol: float = 1e-8, convention: str = REBOUND_POSITIVE, progress=None) -> FVFit:
    """Calibrate valve flow scales (and gas pressure, friction) to a target peak F–v curve.

    Parameters
    ----------
    target : FVTarget
        The target (:func:`~damperlab.fv.load_target`, :meth:`FVTarget.from_table`,
        :meth:`FVTarget.from_result`).
    parameters : Parameters, optional
        Start and fixed values; default the paper's set.
    free : sequence of str
        Unknowns: ``piston_rebound``, ``piston_compression``, ``base_compression``,
        ``base_intake`` (flow scale factors), ``gas_pressure`` [Pa], ``friction`` [N], or
        their dotted paths; default the four flow scales.
    programme : FVProgramme or str, optional
        The ladder of each trial; default the ``quick`` preset (one cycle per point) at the
        target's velocities, with the target's stroke amplitudes when it has them (a measured
        target) and the preset's otherwise.
    bounds : mapping, optional
        ``{name or path: (low, high)}`` replacing :data:`DEFAULT_BOUNDS`.
    initial : mapping, optional
        ``{name or path: start value}``; default the values in ``parameters``.
    max_nfev : int
        Most function evaluations of :func:`scipy.optimize.least_squares` (its
        finite-difference Jacobian adds one F–v evaluation per unknown and iteration).
    xtol, ftol : float
        Tolerances of :func:`scipy.optimize.least_squares`.
    convention : str
        Sign convention of the reported tables.
    progress : bool or callable, optional
        True: a progress bar on stderr; a callable: ``progress(evaluations, bound)`` after each
        F–v evaluation (see :mod:`damperlab._progress`), ``bound`` =
        ``max_nfev·(1 + number of unknowns)`` an upper bound of the total.

    Returns
    -------
    FVFit

    Raises
    ------
    InputError
        For unknown free names, start values outside the bounds.
    SimulationError
        If the start parameters cannot be simulated.
    """
    base = parameters if parameters is not None else default_parameters()
    convention = check_convention(convention)
    names = resolve_free(free)
    if programme is None:
        stroke = {"amplitude": target.amplitude} if target.amplitude else {}
        programme = load_programme("quick").with_velocities(target.velocities, **stroke)
    elif isinstance(programme, (str, Path)):
        programme = load_programme(programme)
    limits = dict(DEFAULT_BOUNDS)
    for key, pair in (bounds or {}).items():
        limits[resolve_free([key])[0]] = tuple(float(b) for b in pair)
    flat = flatten(base)
    starts = {resolve_free([k])[0]: float(v) for k, v in (initial or {}).items()}
    x_initial = np.array([starts.get(n, float(flat[n])) for n in names])
    lower = np.array([limits[n][0] for n in names])
    upper = np.array([limits[n][1] for n in names])
    for n, x, lo, hi in zip(names, x_initial, lower, upper):
        if not lo <= x <= hi:
            raise InputError(f"start value {n} = {x:g} is outside its bounds [{lo:g}, {hi:g}]")
        if not lo < hi:
            raise InputError(f"bounds of {n} are empty: [{lo:g}, {hi:g}]")
    reference = np.where(x_initial > 0, x_initial, (upper - lower) / 10.0)
    fit_gas = "damper.geometry.gas_pressure" in names
    history: list[float] = []
    failures = [0]

    def parameters_at(z: np.ndarray) -> Parameters:
        return replace(base, dict(zip(names, (float(v) for v in z * reference))), source="fit_fv")

    def residuals_of(rows) -> np.ndarray:
        return np.array([row["normalised"] for row in rows if row["direction"] != "gas" or fit_gas])

    def evaluate(z: np.ndarray) -> np.ndarray:
        if np.array_equal(z, z0):  # least_squares starts where the initial F–v was computed
            res = residuals_of(initial_rows)
            history.append(0.5 * float(res @ res))
            return res
        try:
            rows = compare_to_target(fv_from_model(parameters_at(z), programme), target)
            res = residuals_of(rows)
        except SimulationError:
            failures[0] += 1
            res = np.full(n_residuals, FAILED_RESIDUAL)
        history.append(0.5 * float(res @ res))
        if progress is not None:
            progress(len(history), max_nfev * (1 + len(names)))
        return res

    z0 = x_initial / reference
    progress, close_progress = progress_callback(progress, "fit_fv", "eval")
    initial_fv = fv_from_model(parameters_at(z0), programme, convention=convention)
    initial_rows = compare_to_target(initial_fv, target)
    n_residuals = len(residuals_of(initial_rows))
    solution = least_squares(evaluate, z0, bounds=(lower / reference, upper / reference), method="trf",
                             diff_step=DIFF_STEP, x_scale=1.0, max_nfev=max_nfev, xtol=xtol, ftol=ftol)
    close_progress()
    values = solution.x * reference
    fitted = parameters_at(solution.x)
    fitted_fv = fv_from_model(fitted, programme, convention=convention)
    return FVFit(names=names, initial=x_initial, values=values, lower=lower, upper=upper, parameters=fitted,
                 target=target, programme=programme, initial_fv=initial_fv, fitted_fv=fitted_fv,
                 initial_rows=initial_rows, rows=compare_to_target(fitted_fv, target),
                 success=bool(solution.success), status=int(solution.status), message=str(solution.message),
                 nfev=int(solution.nfev), cost=float(solution.cost), failed_evaluations=failures[0],
                 correlation=_correlation(solution.jac), history=history, convention=convention)


def _correlation(jac: np.ndarray) -> np.ndarray:
    """Correlation matrix of (JᵀJ)⁻¹ (pseudo-inverse if singular)."""
    cov = np.linalg.pinv(jac.T @ jac)
    d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    return cov / np.outer(d, d)


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value
