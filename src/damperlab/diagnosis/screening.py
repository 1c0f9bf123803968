"""Screening: which of every parameter a production part can change explains the part's residual.

When the candidates do not explain a part (its fit leaves a model discrepancy) the question is
which of the set's parameters to look at. The screen answers it from sensitivities at the
golden estimate: two model runs of the part's tests per parameter, θ·(1 + h) and θ/(1 + h)
(h = ``step``, 15 %: the size of the changes looked for), give the path of the part's stacked
residual ε (each test scaled by its noise, :mod:`damperlab.calibration.multitest`) along a
change δ = log10(θ/θ_golden) of that parameter alone,

    ε(δ) ≈ r + c_j δ + q_j δ²      [noise units],

r the part's residual at the golden estimate, c_j the central secant (the Jacobian column) and
q_j the curvature. A straight projection (q = 0) is not enough: on the issue's example the 1 %
column of a face shim's thickness pointed away (cos 0.01) from the effect of its −13 % change,
which turns as the disc's opening moves. A parameter's *share* is the part of ‖r‖² that its
best change along the path removes (searched over ±3 h, within its refit bounds); two
parameters together are searched the same way over every pair (no cross term). The ranking
starts with the best pair when it explains more than the best single parameter, then follows
the single shares. Noise alone leaves about m (the number of residuals) of ‖r‖²: the share
that is not noise is 1 − m/‖r‖².

Parameters whose columns c are nearly parallel (|cos| ≥ :data:`~damperlab.diagnosis.candidates.MAX_CORRELATION`)
cannot be told apart by these tests: they are one explanation (a *group*, named by its best-ranked
member), and :func:`~damperlab.diagnosis.separation.separating_test` says whether an F–v ladder or a
sine test would tell them apart.

Which parameters are screened is derived from the schema (:func:`screened_paths`): every numeric
field of the damper (each array element by index: each shim), and of the rig with ``rig=True``,
except those in :data:`NOT_SCREENED` (constants, oil data, numerical devices, law coefficients,
test conditions; each with its reason), the fields of a law the set does not use (a field whose
doc starts with another law's name, e.g. ``"lugre: …"`` under the tanh friction law) and zero
values (a change is a ratio). A field added to the schema is screened unless it is listed there.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..calibration.free import FreeParameter
from ..errors import InputError, ParameterError
from ..parameters import Parameters, replace
from .candidates import MAX_CORRELATION, RELATIVE_BOUNDS, plain_name

STEP = 0.15  # relative change of the screen's secants, each way [-] (the size of the changes looked for)
REACH = 3.0  # the paths are searched to this many secant steps each way [-]
GRID = 61  # points of each path's search [-]
PAIRS_SHOWN = 5  # best pairs kept in the result
BOUND_HALVINGS = 10  # halvings that bring a refused refit bound to the set's limit: within 2**-10 of its log [-]
ALIKE_ROWS = 10  # rows of the ranking whose like parameters at the part's size are listed

# "Section.field" or "Section" -> why it is not screened (a production part does not change it)
NOT_SCREENED = {
    "Fluid.bulk_modulus": "an oil property: one oil for every part",
    "Fluid.reference_density": "an oil property: one oil for every part",
    "Fluid.gas_constant": "a physical constant",
    "Fluid.gas_molar_mass": "a property of the charge gas",
    "Fluid.temperature": "a test condition, not a property of the part",
    "Fluid.atmospheric_pressure": "a test condition, not a property of the part",
    "Geometry.rod_diameter": "a drawing dimension of the rod, ground to micrometres",
    "Geometry.bore_diameter": "a drawing dimension of the pressure tube, honed to micrometres",
    "Geometry.rebound_length": "a drawing dimension of the tubes",
    "Geometry.compression_length": "a drawing dimension of the tubes",
    "Geometry.reserve_volume": "a drawing dimension of the tubes",
    "Geometry.tube_mass": "a mass, weighed",
    "Topmount.moving_mass": "a mass, weighed",
    "Friction.reference_velocity": "the friction law's knee: a coefficient of the law",
    "Valves.smoothing_pressure": "a numerical smoothing width",
    "ValveTable.delta_p": "the measured table's points (its flow scale is screened)",
    "ValveTable.flow": "the measured table's points (its flow scale is screened)",
    "ValveTable.laminar_share": "a coefficient of the temperature law",
    "ParametricValve.discharge_coefficient": "a flow coefficient: it acts as the areas it multiplies",
    "ParametricValve.laminar_pressure": "the orifice law's laminar-turbulent transition",
    "ParametricValve.max_pressure": "the tabulation's range: a numerical device",
    "ParametricValve.flow_scale": "a modelling multiplier (the valve's own parameters are screened)",
    "ParametricValve.laminar_share": "a coefficient of the temperature law",
    "DiscValve.bleed_discharge_coefficient": "a flow coefficient: it acts as the bleed area it multiplies",
    "DiscValve.discharge_coefficient": "a flow coefficient: it acts as the areas it multiplies",
    "DiscValve.seat_radius": "a machined dimension of the piston or valve body",
    "DiscValve.pressure_area": "a machined dimension of the piston or valve body",
    "DiscValve.youngs_modulus": "a material constant of the shim steel",
    "DiscValve.poisson_ratio": "a material constant of the shim steel",
    "DiscValve.laminar_pressure": "the orifice law's laminar-turbulent transition",
    "DiscValve.max_pressure": "the tabulation's range: a numerical device",
    "DiscValve.flow_scale": "a modelling multiplier (the valve's own dimensions are screened)",
    "DiscValve.laminar_share": "a coefficient of the temperature law",
    "DiscValve.ring_shim_behind": "an index in the stack, not a dimension",
    "Adjuster": "the clicker's positions are set on the rig, its needle is a bought part",
    "Thermal": "oil data and the heat balance: the same for every part",
    "GasRelease": "the oil's gas solubility and rates: properties of the oil",
    "Actuator.transition_pressure": "the orifice laws' laminar-turbulent transition",
    "ServoValve.null_width": "a numerical smoothing width",
    "Controller": "the controller's settings are known",
    "Test": "the test's settings are known",
}


def _walk(obj, prefix: str):
    """(path, section, field, value) of every numeric field under ``obj`` (array elements by index)."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        path = f"{prefix}.{f.name}" if prefix else f.name
        if dataclasses.is_dataclass(value):
            yield from _walk(value, path)
        elif "unit" in f.metadata and isinstance(value, (int, float)) and not isinstance(value, bool):
            yield path, obj, f, float(value)
        elif "unit_array" in f.metadata:
            for i, v in enumerate(value):
                yield f"{path}[{i}]", obj, f, float(v)


def _unused(section, f) -> str | None:
    """Why a field of a section with a ``law`` switch is not used: its doc names another law
    (e.g. ``"lugre: …"`` while the set's friction law is tanh)."""
    law = getattr(section, "law", None)
    doc = f.metadata.get("doc", "")
    prefix = doc.split(":", 1)[0]
    if isinstance(law, str) and prefix != law and prefix.isidentifier() and ":" in doc and f"{law}:" not in doc:
        return f"used by the {prefix} law only (this set's law: {law})"
    return None


def screened_paths(parameters: Parameters, rig: bool = False) -> tuple[list[str], dict[str, str]]:
    """The parameter paths a production part can change (see the module notes), and the others
    with why they are not screened ({path: reason})."""
    paths, skipped = [], {}
    for section in ("damper", "rig") if rig else ("damper",):
        for path, obj, f, value in _walk(getattr(parameters, section), section):
            cls = type(obj).__name__
            reason = NOT_SCREENED.get(f"{cls}.{f.name}") or NOT_SCREENED.get(cls) or _unused(obj, f)
            if reason is None and not value > 0:
                reason = f"{value:g} in the set: a change is a ratio to a positive value"
            if reason:
                skipped[path] = reason
            else:
                paths.append(path)
    if not rig:
        skipped["rig.*"] = "the rig's parameters (screen them with rig=True, --screen-rig)"
    return paths, skipped


def given_paths(parameters: Parameters, paths) -> tuple[list[str], dict[str, str]]:
    """The paths of a screen given by hand (``diagnose(screen_paths=...)``), checked: each a numeric
    field of the set with a positive value; the schema's other screened paths with why not."""
    from ..parameters import leaves

    items = [paths] if isinstance(paths, str) else list(paths)
    flat = leaves(parameters)
    for p in items:
        value = flat.get(p) if isinstance(p, str) else None
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
            raise InputError(f"screen_paths: {p!r} = {value!r} in the parameter set {parameters.name!r}: a screened "
                             "parameter must be a numeric field with a positive value (a change is a ratio)")
    if not items or len(set(items)) != len(items):
        raise InputError("screen_paths: " + ("no path given" if not items else
                                             f"given twice: {', '.join(sorted({p for p in items if items.count(p) > 1}))}"))
    schema, skipped = screened_paths(parameters)
    skipped.update({p: "not in the screen_paths given" for p in schema if p not in items})
    return items, skipped


def valid_bounds(parameters: Parameters, path: str, value: float) -> FreeParameter:
    """The candidate of a screened path: ×0.5–×2 of its value (log10), each bound that the set
    refuses (e.g. a shim that no longer covers the seat, an oil volume that leaves no gas) brought
    to the set's own limit: the farthest factor it accepts, found by :data:`BOUND_HALVINGS` halvings
    (in log) between the value and the refused factor. InputError if it cannot move both ways.

    Halving the factor itself (√2, then 2^¼, …) put the oil volume's bound at +18.9 % where the set
    allows +33.8 %: a part 17.7 % fuller was refitted against that bound and left misfit (the
    trust-region optimiser's steps shrink near a bound: it stopped at +18.8 %, 131.7 against the
    truth's 127.0; ``benchmarks/diagnose.py --screen`` case 13)."""
    def accepts(log_factor: float) -> bool:
        try:
            replace(parameters, {path: value * math.exp(log_factor)}, source="screen bounds")
            return True
        except ParameterError:
            return False

    bounds = []
    for factor in RELATIVE_BOUNDS:
        accepted, refused = (math.log(factor), None) if accepts(math.log(factor)) else (0.0, math.log(factor))
        for _ in range(BOUND_HALVINGS if refused is not None else 0):
            middle = 0.5 * (accepted + refused)
            accepted, refused = (middle, refused) if accepts(middle) else (accepted, middle)
        bounds.append(value * math.exp(accepted))
    if not bounds[0] < value < bounds[1]:
        raise InputError(f"screen: {path} = {value:g} cannot move in either direction within the set's limits")
    return FreeParameter(path, bounds[0], bounds[1], "log10")


@dataclass
class Ranked:
    """One parameter of the screen's ranking."""

    path: str
    name: str
    rank: int  # 1 = best; 0: not ranked (no effect on these tests)
    share: float  # share of ‖r‖² its change alone removes [-]
    change: float  # the change alone that removes it (relative) [-]
    group: list = field(default_factory=list)  # paths the tests cannot tell apart from it (|cos| ≥ max_correlation)
    cosine: dict = field(default_factory=dict)  # {group member: cos of the columns}
    alike: dict = field(default_factory=dict)  # {path: its change that does as well at this size (quadratic paths)}


def _grid(d: float, lower: float, upper: float) -> np.ndarray:
    """The changes [decades] along which a parameter's path is searched: ±REACH·d within its bounds."""
    return np.linspace(max(-REACH * d, lower), min(REACH * d, upper), GRID)


def rank(slope: np.ndarray, curve: np.ndarray, residual: np.ndarray, paths, d: float, bounds=None,
         max_correlation: float = MAX_CORRELATION, exclude=(), alike: float = 0.0) -> dict:
    """The ranking by the share of ``residual`` each parameter's change explains (module notes).

    ``slope``, ``curve`` (m, n): first and second derivative of the residual per decade (the
    path r(δ) = r + slope·δ + curve·δ²); ``d``: the secant's half-step [decades]; ``bounds``
    [(lower, upper)] in decades from the golden value; ``alike``: for the first :data:`ALIKE_ROWS`
    rows, the parameters whose path comes within this sum of squares [noise units] of the row's
    best change alone (the part's tests cannot tell them apart at this size). Returns ``{"rows": [Ranked],
    "pairs": [(a, b, share, change a, change b)], "total": ‖r‖², "noise": m}``."""
    A, Q, r = (np.asarray(x, float) for x in (slope, curve, residual))
    m, n = A.shape
    bounds = bounds or [(-math.log10(2.0), math.log10(2.0))] * n
    total = float(r @ r)
    norms = np.linalg.norm(A, axis=0)
    live = (norms > 0) & np.array([p not in exclude for p in paths])
    grids = [_grid(d, *bounds[j]) for j in range(n)]
    paths_u = [A[:, j][None, :] * g[:, None] + Q[:, j][None, :] * g[:, None] ** 2 for j, g in enumerate(grids)]
    own = [np.sum(u * u, axis=1) + 2 * u @ r for u in paths_u]  # ‖r + u‖² − ‖r‖² along each path
    best = [int(np.argmin(o)) for o in own]
    single = np.array([max(-own[j][best[j]], 0.0) if live[j] else 0.0 for j in range(n)])
    change = np.array([10.0 ** grids[j][best[j]] - 1.0 for j in range(n)])
    unit = A / np.where(norms > 0, norms, 1.0)
    cos = unit.T @ unit
    pairs = []
    idx = np.flatnonzero(live)
    for x, j in enumerate(idx):
        for k in idx[x + 1:]:
            if abs(cos[j, k]) >= max_correlation:
                continue
            gain = own[j][:, None] + own[k][None, :] + 2 * paths_u[j] @ paths_u[k].T
            i1, i2 = np.unravel_index(int(np.argmin(gain)), gain.shape)
            pairs.append((float(-gain[i1, i2]), j, k, i1, i2))
    pairs.sort(key=lambda t: -t[0])
    chosen, grouped = [], set()

    def take(j):
        chosen.append(j)
        grouped.update(k for k in idx if abs(cos[j, k]) >= max_correlation)
        grouped.add(j)

    at = list(best)  # where on its path each row's change is (a leading pair's: the pair's)
    if pairs and pairs[0][0] > single.max():  # the best pair first: two changes explain more than one
        _, j, k, i1, i2 = pairs[0]
        at[j], at[k] = i1, i2
        for x in sorted((j, k), key=lambda x: -single[x]):
            take(x)
    for k in np.argsort(-single):
        if live[k] and k not in grouped:
            take(k)
    rows, assigned = [], set(chosen)
    for j in chosen:
        group = [paths[k] for k in idx if k not in assigned and abs(cos[j, k]) >= max_correlation]
        assigned.update(paths.index(p) for p in group)
        rows.append(Ranked(paths[j], plain_name(paths[j]), len(rows) + 1, float(single[j] / total),
                           float(change[j]), group, {p: float(cos[j, paths.index(p)]) for p in group}))
    for k in range(n):
        if k not in assigned and paths[k] not in exclude:
            rows.append(Ranked(paths[k], plain_name(paths[k]), 0, 0.0, 0.0))
    if alike > 0:
        for row in rows[:ALIKE_ROWS]:
            j = paths.index(row.path)
            target = paths_u[j][at[j]]
            if target @ target < alike:  # the row's own change is below the quantile: anything is alike
                continue
            for k in idx:
                if k == j or paths[k] in row.group:
                    continue
                u = paths_u[k]
                gap = np.sum(u * u, axis=1) - 2 * u @ target + target @ target
                i = int(np.argmin(gap))
                if gap[i] < alike:
                    row.alike[paths[k]] = float(10.0 ** grids[k][i] - 1.0)
    rep = {paths.index(p): paths.index(row.path) for row in rows for p in row.group}
    shown, seen = [], set()
    for g, j, k, a, b in pairs:  # one pair per two groups
        key = frozenset((rep.get(j, j), rep.get(k, k)))
        if key in seen or len(key) < 2:
            continue
        seen.add(key)
        shown.append((paths[j], paths[k], g / total, float(10.0 ** grids[j][a] - 1.0), float(10.0 ** grids[k][b] - 1.0)))
        if len(shown) == PAIRS_SHOWN:
            break
    return {"rows": rows, "pairs": shown, "total": total, "noise": float(m)}


@dataclass
class Sensitivities:
    """The screen's sensitivities at the golden estimate: the part's residual per decade of each path."""

    paths: list
    values: dict  # golden value of each path
    free: tuple  # FreeParameter of each path (bounds of a refit)
    slope: np.ndarray  # (m, n) ∂ε/∂log10 θ, central secant [noise units per decade]
    curve: np.ndarray  # (m, n) ½ ∂²ε/∂(log10 θ)² [noise units per decade²]
    residual: np.ndarray  # the part's ε at the golden estimate
    step: float
    skipped: dict
    runs: int
    seconds: float
    problem: object = None  # the MultiProblem (its model gives residuals at other values)
    cpu_seconds: float = 0.0  # CPU time of this process and its worker processes [s]
    workers: int | None = None  # worker processes of the model runs (None: min(2, cores))

    @property
    def half_step(self) -> float:
        """The secant's half-step [decades]."""
        return math.log10(1.0 + self.step)

    @property
    def bounds(self) -> list:
        """Each path's refit bounds in decades from its golden value."""
        return [(math.log10(f.lower / self.values[f.path]), math.log10(f.upper / self.values[f.path]))
                for f in self.free]

    def rank(self, residual=None, exclude=(), max_correlation: float = MAX_CORRELATION, alike: float = 0.0) -> dict:
        """:func:`rank` of ``residual`` (default: the part's at the golden estimate)."""
        r = self.residual if residual is None else residual
        return rank(self.slope, self.curve, r, self.paths, self.half_step, self.bounds, max_correlation, exclude,
                    alike)

    def signatures(self) -> np.ndarray:
        """Each path's signature: the smaller sum of squares [noise units] by which a change of
        ±``step`` alone moves the part's residual (the quadratic path; 0 where the tests do not respond)."""
        d = self.half_step
        up = np.sum((self.slope * d + self.curve * d * d) ** 2, axis=0)
        down = np.sum((-self.slope * d + self.curve * d * d) ** 2, axis=0)
        return np.minimum(up, down)

    def residual_at(self, values: dict) -> np.ndarray:
        """The part's stacked residual with ``values`` ({path: value}) laid over the golden set (one run)."""
        return self.problem.residual_of(self.problem.model({p: float(v) for p, v in values.items()}))

    def residuals_at(self, trials: list) -> list:
        """The part's residual at each of ``trials`` ({path: value} laid over the golden set), the runs
        on :attr:`workers` processes; None where a run failed or the set refused the values."""
        from ..calibration.evaluation import ModelPool

        with ModelPool(self.problem, self.workers) as pool:
            outcomes = pool.map([{p: float(v) for p, v in t.items()} for t in trials])
        return [None if out is None else self.problem.residual_of(out) for out, _ in outcomes]


def sensitivities(tests, golden: Parameters, paths, skipped, extra=(), *, step: float = STEP,
                  workers=None) -> Sensitivities:
    """Two model runs of the part's ``tests`` per path at the golden set, θ·(1 + step) and
    θ/(1 + step), each within the bounds the set allows (:func:`valid_bounds`; in parallel on
    :class:`~damperlab.calibration.evaluation.ModelPool`); ``extra`` FreeParameters (the
    candidates, with their own bounds) included; a path the set lets move neither way is skipped."""
    from ..calibration.evaluation import ModelPool
    from ..calibration.multitest import MultiProblem
    from ..errors import SimulationError
    from ..parameters import leaves

    if not 0 < step <= 0.5:
        raise InputError(f"screen step must lie in (0, 0.5] (a relative change), got {step!r}")
    began, cpu = time.perf_counter(), _cpu()
    flat = leaves(golden)
    skipped = dict(skipped)
    own = {f.path: f for f in extra if f.transform == "log10"}
    free = []
    for p in [*paths, *(q for q in own if q not in paths)]:
        value = float(flat[p])
        try:
            f = own.get(p) or valid_bounds(golden, p, value)
        except InputError as exc:  # the set's own rules forbid any change (e.g. a shim stack's order)
            skipped[p] = str(exc)
            continue
        free.append(f)
    problem = MultiProblem(tests, golden, free)
    values = {f.path: float(flat[f.path]) for f in free}
    d = math.log10(1.0 + step)
    ups = [min(d, math.log10(f.upper / values[f.path])) for f in free]  # within the bounds the set allows
    downs = [min(d, math.log10(values[f.path] / f.lower)) for f in free]
    tasks = [{}]
    for f, up, down in zip(free, ups, downs):
        tasks += [{f.path: values[f.path] * 10.0 ** up}, {f.path: values[f.path] * 10.0 ** -down}]
    with ModelPool(problem, workers) as pool:  # the ± runs repeat the golden run's steps (ModelPool.map_about)
        outcomes = pool.map_about(tasks)
    for task, (out, error) in zip(tasks, outcomes):
        if out is None:
            raise SimulationError(f"screen: the model run with {task or 'the golden values'} failed: {error}")
    r0 = problem.residual_of(outcomes[0][0])
    slope, curve = [], []
    for (r_up, _), (r_down, _), hu, hd in zip(outcomes[1::2], outcomes[2::2], ups, downs):
        a, b = problem.residual_of(r_up) - r0, problem.residual_of(r_down) - r0  # at +hu and −hd decades
        q = (a * hd + b * hu) / (hu * hd * (hu + hd))  # the quadratic through the three points
        curve.append(q)
        slope.append((a - q * hu * hu) / hu)
    slope, curve = np.column_stack(slope), np.column_stack(curve)
    return Sensitivities([f.path for f in free], values, tuple(free), slope, curve, r0, step, skipped,
                         len(tasks), time.perf_counter() - began, problem, _cpu() - cpu, workers)


def _cpu() -> float:
    """CPU time of this process and of its finished (waited-for) child processes [s]."""
    import os

    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


__all__ = ["NOT_SCREENED", "STEP", "Ranked", "Sensitivities", "given_paths", "rank", "screened_paths", "sensitivities",
           "valid_bounds"]
