"""Peak F–v points of the model, fast: the ladder of :func:`~damperlab.fv.fv_from_model` reduced to
what a tolerance band check needs.

The same sine tests on the tester (same drive, settling, rate and substeps per point) and the
same cycle analysis (:func:`damperlab.fv.signals.analyse_cycle`), so the peak forces and
velocities are those of :func:`~damperlab.fv.fv_from_model` (a test holds them equal, bit for
bit); left out is what the check does not need: the loops, energies, gas forces (and the
stroke reversals they take), the result object, and any accuracy re-run of ``simulate``. On
the paper's damper with the ``quick`` programme it took 0.086 s of CPU against 0.100 s for ``fv_from_model`` (median of 5, measured
on a loaded machine). Used by the what-if page (``damperlab app``) on every change and by its
tolerance Monte Carlo.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..parameters import Parameters, derive
from ..simulation import repeat_pattern, simulate
from .characterise import PHASE_POINTS, STROKE_MARGIN
from .programme import FVProgramme, load_programme
from .signals import Reversals, analyse_cycle
from .fit_points import point_row
from .target import FVTarget

PEAK_KEYS = ("rebound_force", "compression_force", "rebound_velocity", "compression_velocity")
NO_REVERSALS = Reversals(np.empty(0), np.empty(0), float("nan"))  # the reversals give the gas force only: not needed


def _options() -> dict:
    return {"accuracy_estimate": False} if "accuracy_estimate" in inspect.signature(simulate).parameters else {}


def fv_peaks(params: Parameters, programme: FVProgramme | str = "quick", *, method: str | None = None,
             patterns=None, record: list | None = None) -> dict[str, np.ndarray]:
    """Peak forces [N] and velocities [m/s] per ladder point, rebound-positive, mean over the cycles.

    Parameters
    ----------
    params : Parameters
        Damper and tester.
    programme : FVProgramme or str
        The ladder, or a preset name / TOML path; default ``"quick"`` (one cycle per point).
    method : str, optional
        The points' solver method (:func:`damperlab.simulate`'s ``method``); default simulate's.
    patterns : sequence, optional
        Per point, the steps of a centre run to repeat (``record`` of that run; None entries: the
        point's own steps), so that a finite difference's runs take the centre's steps when the
        solver's method chooses them (``"esdirk3"``).
    record : list, optional
        Appended, per point, the pattern that repeats its steps (None for a fixed-step method).

    Returns
    -------
    dict
        ``rebound_force``, ``compression_force`` [N] and ``rebound_velocity``,
        ``compression_velocity`` [m/s], one value per point (arrays), and the programme's
        ``nominal_velocity`` [m/s].

    Raises
    ------
    InputError
        If an amplitude would drive the piston beyond 90 % of the stroke limits.
    SimulationError
        If a simulation fails.
    """
    if isinstance(programme, (str, Path)):
        programme = load_programme(programme)
    limits = derive(params)
    limit = STROKE_MARGIN * min(-limits.rebound_stroke_limit, limits.compression_stroke_limit)
    if max(programme.amplitudes) > limit:
        raise InputError(f"F–v programme {programme.name!r}: amplitude {max(programme.amplitudes):.4g} m exceeds "
                         f"{STROKE_MARGIN:.0%} of the damper's stroke limit ({limit / STROKE_MARGIN:.4g} m)")
    out = {k: np.empty(programme.n_points) for k in PEAK_KEYS}
    out["nominal_velocity"] = np.asarray(programme.velocities, dtype=float)
    options = _options() if method is None else {**_options(), "method": method}
    for i in range(programme.n_points):
        result = programme.simulate_point(params, i, None if patterns is None else patterns[i], **options)
        if record is not None:
            record.append(repeat_pattern(result))
        x, v, force = -result["stroke"], -result["stroke_velocity"], result["damper_force"]
        period = result.sample_rate / programme.frequencies[i]
        cycles = [analyse_cycle(x, v, force, k * period, (k + 1) * period, NO_REVERSALS, result.sample_rate,
                                PHASE_POINTS, None, period=period) for k in range(programme.cycles)]
        for key in PEAK_KEYS:
            out[key][i] = np.mean([c[key] for c in cycles])
    return out


def compare_peaks(peaks: dict[str, np.ndarray], target: FVTarget) -> list[dict[str, Any]]:
    """Each point of :func:`fv_peaks` against ``target``, as :func:`damperlab.fv.compare_to_target` rows
    (without the gas row; the keys are listed there)."""
    rows = []
    nominal = peaks.get("nominal_velocity", np.full(len(peaks["rebound_force"]), np.nan))
    for i in range(len(peaks["rebound_force"])):
        for direction, speed in (("rebound", peaks["rebound_velocity"][i]),
                                 ("compression", -peaks["compression_velocity"][i])):
            force = float(peaks[f"{direction}_force"][i])
            goal, tol = (float(a) for a in target.force_at(direction, speed))
            v = np.asarray(getattr(target, f"{direction}_velocity"))
            rows.append(point_row(i, direction, float(nominal[i]), float(speed), force, goal, tol,
                                  not 0.99 * v[0] <= speed <= 1.01 * v[-1]))
    return rows
