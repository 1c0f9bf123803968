"""Profile intervals of a refit's parameter, one-sided where its effect stops (see :mod:`damperlab.diagnosis.confirm`).

A parameter whose change drives the part to a bound of its effect — a disc valve made so stiff
that it no longer opens in the test — leaves the part's residual flat beyond some value: the
linearised interval of the refit is then open (the slope is zero at the estimate) and says
nothing, although the data do bound the change on one side. The profile of the lack-of-fit
statistic does (the profile-likelihood interval of Gaussian residuals):

    S(δ) = min over the refit's other parameters of ‖ε(δ, ·)‖²      [noise units],

δ = log10(θ/θ_golden), and the interval is {δ : S(δ) − S_min ≤ t}, t the chi-square quantile of
one degree of freedom at the simultaneous level over every parameter searched (the refit's
other intervals are simultaneous the same way). Each S(δ) is an exact model run, the other
parameters re-adjusted by Gauss–Newton steps (each one run; the smallest sum of squares met is
kept) until a step lowers S by less than :data:`ADJUST_TOLERANCE`, at most :data:`ADJUST`, along
their local Jacobian at the estimate (forward differences of :data:`LOCAL_STEP`, one run each),
each point started from the others' values at the nearest point already profiled. Not the
screen's slopes (secants of ±15 % at the golden estimate): on benchmark case 4 (oil volume
+19.7 % alone) one step along them left S(truth) − S_min at 15–20 against 4.8 with the others
re-fitted by least squares, so the interval, [+20.1, +22.3] % for a refit at +21.3 %, missed the
truth; the gas charge's and the bleeds' columns turn with the oil volume (the gas volume shrinks).
A re-adjustment can only lower S towards its true minimum, so the interval is the true profile's
or narrower, never wider. The interval is searched from the
estimate to each of the parameter's refit bounds on :data:`POINTS` points (again from the least
point found, if the estimate lies outside the interval), and each crossing of t refined by
:data:`BISECTIONS` halvings; a side on which S stays within t up to the bound is
*open*: the change is stated as "≥ x" (or "≤ x"), the test seeing no difference beyond.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, SimulationError
from .separation import identical

POINTS = 8  # points of the profile from the estimate to each bound [-]
BISECTIONS = 8  # halvings of each crossing: (bound − estimate)/POINTS/2**8, ~0.15 % of a ×2 range [-]
ADJUST = 6  # most Gauss–Newton steps of the other refit parameters at each point of the profile [-]
ADJUST_TOLERANCE = 0.01  # a step lowering S by less ends them [noise units; the quantile t is ~4-15]
LOCAL_STEP = math.log10(1.01)  # forward difference of the others' local Jacobian at the estimate [decades]
NEAR_ADJUST = 1  # Gauss–Newton steps along the screen's slopes in a member's cheap check before its profile [-]


def profile(sens, values: dict, path: str, threshold: float, *, fixed=()) -> dict:
    """The profile interval of ``path`` at the refit ``values`` ({path: value}, every refit parameter
    in ``sens.paths``) (module notes); ``fixed``: other refit parameters held at their values.

    Returns ``{"lower", "upper"}`` [decades from the golden value; ±inf where open],
    ``"open"`` (``"above"``, ``"below"``, ``"both"`` or ``""``), ``"estimate"`` [decades],
    ``"minimum"`` S_min, ``"searched"`` (the bounds searched, decades), ``"runs"`` and ``"points"``
    ([(δ, S)])."""
    k = sens.paths.index(path)
    golden = sens.values[path]
    estimate = math.log10(values[path] / golden)
    lower, upper = sens.bounds[k]
    others = [p for p in values if p != path and p in sens.paths and p not in fixed]
    limits = [sens.bounds[sens.paths.index(p)] for p in others]
    runs, points, started = [0], [], {}  # started: {δ: the others' values [decades] where its point ended}
    slope = _local_jacobian(sens, values, others, limits, runs) if others else None

    def at(d: float) -> float:
        near = min(started, key=lambda e: abs(e - d), default=None)  # continuation: the nearest point's others
        x = np.array(started[near]) if near is not None else \
            np.array([math.log10(values[p] / sens.values[p]) for p in others])
        best, last, kept = math.inf, math.inf, x.copy()
        for _ in range(ADJUST + 1 if others else 1):
            try:
                r = sens.residual_at({**values, **{p: sens.values[p] * 10.0 ** float(v) for p, v in zip(others, x)},
                                      path: golden * 10.0 ** d})
            except (SimulationError, ParameterError):  # a run that fails or a set refused: no point
                break
            runs[0] += 1
            ss = float(r @ r)
            if ss < best:
                best, kept = ss, x.copy()
            if not others or last - ss < ADJUST_TOLERANCE:  # converged, or the step did not lower S
                break
            last = min(last, ss)
            x = kept + np.linalg.lstsq(slope, -r, rcond=None)[0]
            x = np.clip(x, [lo for lo, _ in limits], [hi for _, hi in limits])
        started[d] = kept
        points.append((d, best))
        return best

    centre = at(estimate)
    for _ in range(2):  # once more from the profile's least point if the estimate lies outside the interval
        sides = {}
        for side, bound in (("below", lower), ("above", upper)):
            grid = [estimate + (bound - estimate) * i / POINTS for i in range(1, POINTS + 1)]
            sides[side] = (grid, [at(d) for d in grid])
        minimum = min(s for _, s in points)
        if centre - minimum <= threshold:
            break
        estimate, centre = min(points, key=lambda t: t[1])
    edge = {}
    for side, (grid, sums) in sides.items():
        outside = next((i for i, s in enumerate(sums) if s - minimum > threshold), None)
        if outside is None:  # flat to the bound: open on this side
            edge[side] = None
            continue
        inner, outer = (estimate if outside == 0 else grid[outside - 1]), grid[outside]
        for _ in range(BISECTIONS):
            mid = 0.5 * (inner + outer)
            if at(mid) - minimum > threshold:
                outer = mid
            else:
                inner = mid
        edge[side] = outer  # the first value known to lie outside: the interval holds [inner, outer)
    opened = [side for side in ("below", "above") if edge[side] is None]
    return {"lower": -math.inf if edge["below"] is None else edge["below"],
            "upper": math.inf if edge["above"] is None else edge["above"],
            "open": "both" if len(opened) == 2 else opened[0] if opened else "",
            "estimate": estimate, "minimum": minimum, "threshold": float(threshold),
            "searched": (lower, upper), "runs": runs[0], "points": sorted(points)}


def _local_jacobian(sens, values: dict, others: list, limits: list, runs: list) -> np.ndarray:
    """∂ε/∂log10 θ of ``others`` at ``values`` (forward differences of :data:`LOCAL_STEP`, backward at an upper
    bound) [noise units per decade]; where a run fails or the set refuses the value, the screen's slope."""
    x = {p: math.log10(values[p] / sens.values[p]) for p in others}
    steps = [LOCAL_STEP if x[p] + LOCAL_STEP <= hi else -LOCAL_STEP for p, (_, hi) in zip(others, limits)]
    columns = [sens.slope[:, sens.paths.index(p)] for p in others]
    try:
        base = sens.residual_at(values)
    except (SimulationError, ParameterError):
        return np.column_stack(columns)
    runs[0] += 1
    for j, (p, h) in enumerate(zip(others, steps)):
        try:
            columns[j] = (sens.residual_at({**values, p: sens.values[p] * 10.0 ** (x[p] + h)}) - base) / h
        except (SimulationError, ParameterError):
            continue
        runs[0] += 1
    return np.column_stack(columns)


def _relative(decades: float) -> float:
    """10**decades − 1 (−1 and +inf for the open ends)."""
    return -1.0 if decades == -math.inf else math.inf if decades == math.inf else 10.0 ** decades - 1.0


def profiled(c, pr: dict, min_change: float = 0.0):
    """The :class:`~damperlab.diagnosis.analysis.Change` ``c`` with the profile interval ``pr`` of
    :func:`profile` in place of its linearised one: one-sided where the profile is open on one side,
    moved when the interval excludes no change (and reaches ``min_change``); a profile open on both
    sides leaves ``c`` not identifiable."""
    import dataclasses

    lower, upper = _relative(pr["lower"]), _relative(pr["upper"])
    searched = "; ".join(f"{side} to {100 * _relative(b):+.0f} %" for side, b in zip(("down", "up"), pr["searched"]))
    if pr["open"] == "both":
        return dataclasses.replace(c, identifiable=False, moved=False, notes=c.notes + [
            f"profile flat within the lack-of-fit quantile over the whole range searched ({searched}): not sized"])
    change = c.change
    if not lower <= change <= upper:  # the profile found a lower sum of squares elsewhere: its least point
        change = _relative(min(pr["points"], key=lambda t: t[1])[0])
    if pr["open"] == "above":
        moved = lower > 0 and lower >= min_change
    elif pr["open"] == "below":
        moved = upper < 0 and -upper >= min_change
    else:
        moved = (lower > 0 or upper < 0) and abs(change) >= min_change
    note = (f"profile interval (the lack-of-fit statistic within {pr['threshold']:.3g} of its least, "
            f"{pr['minimum']:.4g}, the other refit parameters re-adjusted; {pr['runs']} runs; searched {searched})")
    if pr["open"]:
        note += f": open {pr['open']}, the residual flat beyond (the test sees no difference)"
    return dataclasses.replace(c, change=change, lower=lower, upper=upper, identifiable=True, moved=bool(moved),
                               one_sided=pr["open"], notes=c.notes + [note])


def profile_rows(sens, rows: list, values: dict, threshold: float, min_change: float = 0.0,
                 candidates=(), unsized_only: bool = False) -> tuple[list, dict]:
    """``rows`` (a confirmed refit's changes) with a profile interval (:func:`profiled`) for each
    screened parameter of the refit and each candidate that the linearised interval cannot size;
    and {path: its profile}. A screened parameter's linearised interval can be closed where its
    profile is not: on the benchmark's part with a base compression shim +15 % the refit stopped at
    the preload +0.8 % [+0.2, +1.4] %, where the profile is flat (133.1–133.2) from +9.8 % to +100 %:
    "≥ +0.5 %". ``unsized_only``: only those the linearised interval cannot size (against good parts'
    scatter, whose share of a sized interval the noise-only profile does not hold)."""
    out, profiles = [], {}
    for c in rows:
        if (c.identifiable and (c.path in candidates or unsized_only)) or c.path not in sens.paths \
                or c.path not in values:
            out.append(c)
            continue
        pr = profile(sens, values, c.path, threshold)
        profiles[c.path] = pr
        out.append(profiled(c, pr, min_change))
    return out, profiles


def _near(sens, c, values: dict, path: str, start: float) -> float:
    """The least sum of squares [noise units] of ``path`` in ``c``'s place near ``start`` [decades]: ``c`` at
    its golden value, the refit's other parameters at ``values``, a bounded line search of exact runs
    over ±:data:`~damperlab.diagnosis.members.SCAN_SPACING` of ``start`` (the exact scan's neighbours;
    to :data:`~damperlab.diagnosis.members.MEMBER_TOLERANCE`, at most
    :data:`~damperlab.diagnosis.members.MEMBER_RUNS` runs), then :data:`NEAR_ADJUST` Gauss–Newton steps of
    the others along the screen's slopes: a cheap check before a member is profiled."""
    from scipy.optimize import minimize_scalar

    from .members import MEMBER_RUNS, MEMBER_TOLERANCE, SCAN_SPACING

    lower, upper = sens.bounds[sens.paths.index(path)]
    trial = {**values, c.path: sens.values[c.path]}
    others = [p for p in values if p != c.path and p in sens.paths]
    slope = sens.slope[:, [sens.paths.index(p) for p in others]]

    def run(x, adjusted=None):
        try:
            return sens.residual_at({**(adjusted or trial), path: sens.values[path] * 10.0 ** x})
        except (SimulationError, ParameterError):
            return None

    def ss(x):
        r = run(x)
        return math.inf if r is None else float(r @ r)

    a, b = max(start - SCAN_SPACING, lower), min(start + SCAN_SPACING, upper)
    x, best = start, ss(start)
    if b > a:
        found = minimize_scalar(ss, bounds=(a, b), method="bounded",
                                options={"xatol": MEMBER_TOLERANCE, "maxiter": MEMBER_RUNS})
        if found.fun < best:
            x, best = float(found.x), float(found.fun)
    adjusted = dict(trial)
    for _ in range(NEAR_ADJUST if others and math.isfinite(best) else 0):
        r = run(x, adjusted)
        if r is None:
            break
        move = np.linalg.lstsq(slope, -r, rcond=None)[0]
        for p, m, (lo, hi) in zip(others, move, [sens.bounds[sens.paths.index(p)] for p in others]):
            now = math.log10(adjusted[p] / sens.values[p])
            adjusted[p] = sens.values[p] * 10.0 ** min(max(now + float(m), lo), hi)
        r = run(x, adjusted)
        best = min(best, math.inf if r is None else float(r @ r))
    return best


def member_equivalents(sens, c, values: dict, threshold: float, members: dict, minimum: float, skip=()) -> dict:
    """The other parameters that fit the part as well as ``c``, found by exact runs: each of ``members``
    ({path: start}, its best change alone in exact runs, decades; :func:`~damperlab.diagnosis.members.representatives`)
    not in the refit nor in ``skip`` is checked near its start (:func:`_near`) and, when that comes
    within ``threshold`` of the refit's sum of squares ``minimum``, profiled with ``c`` back at its
    golden value; kept when its profile's least sum of squares is within ``threshold`` of ``minimum``,
    with its own (profile) interval. The quadratic paths through ±step reach neither a one-sided
    change's flat region nor a change beyond a valve's knee: benchmark case 8 (a base compression
    shim −18.4 % with the rod guide's leakage −17.5 %) was named that valve's clamp radius −7.4 %
    alone, the shim's well (0.03 decades wide, :func:`~damperlab.diagnosis.members._scan`) on no
    quadratic path."""
    out = {}
    for path, start in members.items():
        if path == c.path or path in values or path not in sens.paths or path in skip or path in out:
            continue
        if _near(sens, c, values, path, start) - minimum > threshold:
            continue
        trial = {**values, c.path: sens.values[c.path], path: sens.values[path] * 10.0 ** start}
        pr = profile(sens, trial, path, threshold, fixed=(c.path,))
        rise = pr["minimum"] - minimum
        if rise > threshold or pr["open"] == "both":
            continue
        out[path] = {"change": _relative(pr["estimate"]), "lower": _relative(pr["lower"]),
                     "upper": _relative(pr["upper"]), "one_sided": pr["open"], "residual_rise": float(rise),
                     "profile_runs": pr["runs"]}
        column = sens.slope[:, sens.paths.index(path)]
        for other in sens.paths:  # parameters the model responds to identically (equal leaves of one stack)
            if other not in out and other not in values and other != path and \
                    identical(column, sens.slope[:, sens.paths.index(other)]):
                out[other] = {**out[path], "identical_to": path}
    return out


__all__ = ["ADJUST", "ADJUST_TOLERANCE", "BISECTIONS", "LOCAL_STEP", "POINTS", "member_equivalents", "profile", "profile_rows", "profiled"]
