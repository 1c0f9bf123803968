"""Production-part diagnosis: which physical parameters of a part moved from the golden part's.

:func:`diagnose` calibrates the golden part (its tests, from the given parameter set, with a
stated set of parameters free), then calibrates the production part starting from the golden
result with the *candidates* free (valve laws — bleed areas, preloads or table flow scales —,
gas charge, aeration, friction, topmount). For each candidate the change is

    d = log10(θ_part / θ_golden),    se(d) = √(se_part² + se_golden²)   [decades],

the two calibrations being of independent measurements (a candidate that the golden
calibration does not free has se_golden = 0: its golden value is a-priori). Intervals are
*simultaneous* over the ranked candidates (Bonferroni: each at 1 − (1 − level)/n), so that
"no significant change" is wrong at most 1 − ``level`` of the time for an unchanged part, and
reported as relative changes 10^(d ± z·se) − 1. A candidate *moved* if its interval excludes
zero and the change is at least ``min_change``; candidates are ranked by |d|/se.

Identifiability: a candidate the part's tests cannot determine (flagged by the calibration:
whole-range effect below the threshold, or an interval wider than the estimate), or that they
cannot tell apart from another candidate (|correlation| ≥ ``max_correlation`` at the part's
estimate), is reported as such and not ranked. A lack-of-fit verdict of the part's calibration
("model discrepancy") means the part differs in a way the candidates do not describe; the
verdict says so.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats

from .calibration import CalibrationTest, calibrate_tests
from .calibration.free import TABLE3, FreeParameter
from .errors import InputError, ParameterError
from .measurement import Measurement, read_measurement
from .parameters import Parameters, default_parameters, field_info, flatten

VALVES = ("piston_rebound", "piston_compression", "base_compression", "base_intake", "rod_guide")
OTHER_ALIASES = {"gas_pressure": "damper.geometry.gas_pressure", "friction": "damper.friction.max_force",
                 "topmount": "damper.topmount.stiffness", "topmount_damping": "damper.topmount.damping",
                 "aeration": "damper.fluid.gas_oil_mass_ratio"}
# the valve field a valve's name stands for, by valve kind (the engineer's first knob)
VALVE_FIELD = {"table": "flow_scale", "parametric": "bleed_area", "disc": "bleed_area"}
DEFAULT_CANDIDATES = ("base_compression", "piston_rebound", "piston_compression", "gas_pressure", "friction")
RELATIVE_BOUNDS = (0.5, 2.0)  # bounds of a candidate given by name: this factor range of its value [-]
MAX_CORRELATION = 0.95  # |r| at which two candidates are said not to be told apart [-]
NAMES = {"flow_scale": "flow scale", "bleed_area": "bleed", "preload_deflection": "preload",
         "spring_stiffness": "spring", "port_area": "port area", "crack_pressure": "cracking pressure",
         "gas_pressure": "gas charge", "max_force": "friction", "gas_oil_mass_ratio": "aeration (free gas)"}


def plain_name(path: str) -> str:
    """A parameter's name in words, e.g. ``"base compression valve bleed"`` for
    ``damper.valves.base_compression.bleed_area``."""
    parts = path.split(".")
    leaf = NAMES.get(parts[-1], parts[-1].replace("_", " "))
    if len(parts) == 4 and parts[1] == "valves":
        return f"{parts[2].replace('_', ' ')} valve {leaf}"
    if parts[-2:] in (["topmount", "stiffness"], ["topmount", "damping"]):
        return f"topmount {parts[-1]}"
    return leaf


def candidate_parameters(candidates, parameters: Parameters) -> tuple[FreeParameter, ...]:
    """Free parameters of the candidates: a valve name (its bleed area, or flow scale for a
    table), an alias (``gas_pressure``, ``friction``, ``topmount``, ``topmount_damping``,
    ``aeration``), a dotted path (bounds ×0.5–×2 of its value in ``parameters``, log10), or
    ``"path:lower:upper[:log]"`` / :class:`FreeParameter` (given bounds)."""
    items = DEFAULT_CANDIDATES if candidates is None else [candidates] if isinstance(candidates, str) else candidates
    flat = flatten(parameters)
    out = []
    for item in items:
        if isinstance(item, FreeParameter):
            out.append(item)
            continue
        if not isinstance(item, str):
            raise InputError(f"candidate {item!r}: expected a name, a path or PATH:LOWER:UPPER[:log]")
        if ":" in item:
            out.append(FreeParameter.parse(item))
            continue
        path = OTHER_ALIASES.get(item, item)
        if item in VALVES:
            kind = getattr(parameters.damper.valves, item).kind
            path = f"damper.valves.{item}.{VALVE_FIELD.get(kind, 'flow_scale')}"
        try:
            field_info(path)
        except ParameterError as exc:
            raise InputError(f"candidate {item!r}: {exc} (or a valve name: {', '.join(VALVES)}; "
                             f"or {', '.join(OTHER_ALIASES)})") from None
        value = flat.get(path)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
            raise InputError(f"candidate {item!r}: {path} = {value!r} in the parameter set {parameters.name!r}; "
                             "bounds by name need a positive value (give PATH:LOWER:UPPER)")
        out.append(FreeParameter(path, value * RELATIVE_BOUNDS[0], value * RELATIVE_BOUNDS[1], "log10"))
    paths = [f.path for f in out]
    twice = sorted({p for p in paths if paths.count(p) > 1})
    if twice or not out:
        raise InputError(f"candidate(s) given twice: {', '.join(twice)}" if twice else "no candidate given")
    return tuple(out)


def _golden_free(items, cands, params) -> tuple[FreeParameter, ...]:
    """The golden calibration's free parameters: ``"table3"`` (the paper's four, Table 3 bounds), a
    candidate (its bounds), a Table 3 path (its bounds), else as :func:`candidate_parameters`."""
    out = []
    for item in [items] if isinstance(items, str) else items:
        if item == "table3":
            out += TABLE3
        elif isinstance(item, str) and ":" not in item:
            out.append(next((c for c in (*cands, *TABLE3) if c.path == item), None)
                       or candidate_parameters([item], params)[0])
        else:
            out += candidate_parameters([item], params)
    paths = [f.path for f in out]
    twice = sorted({p for p in paths if paths.count(p) > 1})
    if twice or not out:
        raise InputError(f"golden free parameter(s) given twice: {', '.join(twice)}" if twice
                         else "no golden free parameter given")
    return tuple(out)


RANDOM_OPTIONS = ("band", "discard", "fade_in", "welch", "drive_channel", "noise_floor")  # of each random test
FV_OPTIONS = ("force_noise", "programme")  # of each F–v test


def _tests(items, label: str, options: dict) -> list[CalibrationTest]:
    """The tests of one part: Measurements or paths (random tests), FVTargets (F–v ladders) or
    :class:`CalibrationTest` s, one or a sequence; ``options`` of :data:`RANDOM_OPTIONS` and
    :data:`FV_OPTIONS` apply to the tests of that kind made here."""
    from .fv import FVTarget

    one = (str, Measurement, FVTarget, CalibrationTest)
    items = [items] if isinstance(items, one) or hasattr(items, "__fspath__") else list(items)
    if not items:
        raise InputError(f"{label}: no measurement given")
    random = {k: options[k] for k in RANDOM_OPTIONS if k in options}
    fv = {k: options[k] for k in FV_OPTIONS if k in options}
    out, count = [], {"random": 0, "fv": 0}
    for item in items:
        if isinstance(item, CalibrationTest):
            out.append(item)
            continue
        kind = "fv" if isinstance(item, FVTarget) else "random"
        count[kind] += 1
        name = f"{kind}{count[kind]}"
        if kind == "fv":
            out.append(CalibrationTest(name, "fv", target=item, **fv))
        else:
            m = item if isinstance(item, Measurement) else read_measurement(item)
            out.append(CalibrationTest(name, "random", measurement=m, **random))
    names = [t.name for t in out]
    if len(set(names)) != len(names):
        raise InputError(f"{label}: test names given twice: {', '.join(sorted({n for n in names if names.count(n) > 1}))}")
    return out


@dataclass
class PartFit:
    """What the diagnosis keeps of one part's calibration (see :func:`diagnose`)."""

    label: str
    parameters: Parameters
    values: dict
    se_decades: dict  # standard error of log10(value) per free path [decades]
    identifiable: dict
    notes: dict
    correlation: dict  # {(path, path): r}
    lack_of_fit: dict  # {test: lack-of-fit verdict}
    overlays: dict  # {test: MultiCalibrationResult.overlays entry (PSDs or F–v peaks)}
    calibration: object = None  # the MultiCalibrationResult, saved beside the diagnosis
    seconds: float = 0.0

    @property
    def misfit(self) -> list[str]:
        """Tests whose lack-of-fit test found a model discrepancy."""
        return [t for t, v in self.lack_of_fit.items() if (v or {}).get("trustworthy") is False]


def _fit(label, tests, parameters, free, options) -> PartFit:
    """Calibrate one part's tests together (:func:`damperlab.calibration.calibrate_tests`)."""
    began = time.perf_counter()
    result = calibrate_tests(tests, parameters, free, **options)
    unc = result.uncertainty
    se = {}
    for i, f in enumerate(result.unknowns):
        s, v = float(unc.standard_error[i]), float(result.estimate[i])
        se[f.path] = s if f.transform == "log10" else s / (abs(v) * math.log(10.0)) if v else math.inf
    paths = result.names
    corr = {(a, b): float(unc.correlation[i, j]) for i, a in enumerate(paths) for j, b in enumerate(paths) if i != j}
    at_bound = unc.at_bound or (None,) * len(paths)
    notes = {p: list(r) + ([f"at the {side} bound"] if side else [])
             + ([result.status[p]] if result.status.get(p) == "identifiable only jointly" else [])
             for p, r, side in zip(paths, unc.reasons, at_bound)}
    return PartFit(label, result.parameters, result.values, se, result.identifiable, notes, corr,
                   dict(result.lack_of_fit), dict(result.overlays), result, time.perf_counter() - began)


@dataclass
class Change:
    """The change of one candidate from the golden part to the production part."""

    path: str
    name: str
    unit: str
    golden: float
    part: float
    change: float  # relative change θ_part/θ_golden − 1 [-]
    lower: float  # simultaneous interval of the relative change [-]
    upper: float
    z: float  # |log10 ratio| / its standard error [-]
    identifiable: bool
    moved: bool
    notes: list = field(default_factory=list)

    def text(self) -> str:
        """E.g. ``"base compression valve bleed −18 % [−22, −14] %"``."""
        return f"{self.name} {_pct(self.change)} [{_pct(self.lower, False)}, {_pct(self.upper, False)}] %"


def _pct(x: float, unit: bool = True) -> str:
    s = f"{100 * x:+.1f}".replace("-", "−") if math.isfinite(x) else "?"
    return s + (" %" if unit else "")


def changes(golden: PartFit, part: PartFit, candidates, level: float = 0.95, min_change: float = 0.0,
            max_correlation: float = MAX_CORRELATION) -> list[Change]:
    """Every candidate's change with its simultaneous interval, ranked (see the module notes):
    identifiable candidates by significance first, then the others."""
    apart = {}
    for (a, b), r in part.correlation.items():
        if abs(r) >= max_correlation:
            apart.setdefault(a, []).append(f"the tests cannot tell it apart from {plain_name(b)} (correlation {r:+.3f})")
    rows = []
    for f in candidates:
        g = float(golden.values.get(f.path, flatten(golden.parameters)[f.path]))
        p = float(part.values[f.path])
        d = math.log10(p / g)
        se = math.hypot(part.se_decades[f.path], golden.se_decades.get(f.path, 0.0))
        notes = [f"part: {n}" for n in part.notes.get(f.path, [])]
        notes += [f"golden: {n}" for n in golden.notes.get(f.path, [])]
        if f.path not in golden.values:
            notes.append("golden value a-priori (not calibrated)")
        ok = bool(part.identifiable[f.path] and golden.identifiable.get(f.path, True) and math.isfinite(se)
                  and f.path not in apart)
        notes += apart.get(f.path, [])
        z = abs(d) / se if se > 0 else (math.inf if d else 0.0)
        rows.append((f, g, p, d, se, z, ok, notes))
    n = max(1, sum(ok for *_, ok, _ in rows))
    zc = float(stats.norm.ppf(1.0 - (1.0 - level) / (2 * n)))
    out = []
    for f, g, p, d, se, z, ok, notes in rows:
        lo, hi = (10.0 ** (d - zc * se) - 1.0, 10.0 ** (d + zc * se) - 1.0) if math.isfinite(se) else (-1.0, math.inf)
        moved = bool(ok and (lo > 0 or hi < 0) and abs(p / g - 1.0) >= min_change)
        out.append(Change(f.path, plain_name(f.path), f.unit, g, p, p / g - 1.0, lo, hi, z, ok, moved, notes))
    return sorted(out, key=lambda c: (not c.identifiable, -c.z if c.identifiable else 0.0))


def verdict(rows: Sequence[Change], golden: PartFit, part: PartFit, min_change: float = 0.0) -> str:
    """The plain-language verdict: what moved, what did not, what the tests cannot tell."""
    moved = [c for c in rows if c.moved]
    small = [c for c in rows if c.identifiable and not c.moved and (c.lower > 0 or c.upper < 0)]
    unknown = [c for c in rows if not c.identifiable]
    if moved:
        text = "; ".join(c.text() for c in moved) + (" moved" if len(moved) > 1 else " moved")
        rest = [c for c in rows if c.identifiable and not c.moved]
        text += "; others within their intervals" if rest else ""
    else:
        text = "no significant change: every identifiable candidate within its interval" if not small else \
            "no change of at least the tolerance"
    if small:
        text += f"; changed by less than {100 * min_change:g} %: " + ", ".join(c.text() for c in small)
    if unknown:
        text += "; not identifiable from these tests: " + ", ".join(c.name for c in unknown)
    if golden.misfit:
        text += (f"; WARNING: the golden part's fit leaves a model discrepancy (lack of fit: "
                 f"{', '.join(golden.misfit)}): free more of its parameters (golden_free, e.g. the rig's: table3)")
    if part.misfit:
        text += (f"; WARNING: the part's fit leaves a model discrepancy (lack of fit: {', '.join(part.misfit)}): "
                 "it differs in a way the candidates do not describe, so these changes may be compensations")
    return text


def _provenance(parameters: Parameters) -> dict:
    from ._files import package_version
    from .parameters import parameter_hash

    return {"damperlab_version": package_version(), "parameter_hash": parameter_hash(parameters)}


FILES = {"json": "diagnosis.json", "golden": "golden_parameters.toml", "part": "part_parameters.toml"}


@dataclass
class DiagnosisResult:
    """Outcome of :func:`diagnose`: the ranked changes, the verdict, both calibrations, F–v overlays.

    Attributes
    ----------
    changes : list of Change
        Ranked: identifiable candidates by significance, then the others.
    verdict : str
        The plain-language verdict.
    golden, part : PartFit
        The two calibrations (``part.parameters``: the fitted production part).
    candidates : tuple of FreeParameter
        The candidates with their bounds.
    level, min_change : float
        Simultaneous level of the intervals and the smallest change called moved [-].
    fv : dict of str → FVResult
        Model F–v of the golden (fitted) and the part (fitted) sets.
    golden_sources, part_sources : dict of str → str
        Where each test of each part came from, by test name.
    seconds : float
        Wall time of the whole diagnosis [s].
    """

    changes: list
    verdict: str
    golden: PartFit
    part: PartFit
    candidates: tuple
    level: float
    min_change: float
    fv: dict
    golden_sources: dict
    part_sources: dict
    seconds: float = 0.0

    @property
    def moved(self) -> list[Change]:
        """The candidates that moved, most significant first."""
        return [c for c in self.changes if c.moved]

    def summary(self) -> str:
        """The verdict, then one line per candidate (notes: why one is not identifiable, bounds;
        all notes are in :meth:`to_dict`)."""
        lines = [f"diagnosis: {self.verdict}",
                 f"  {len(self.candidates)} candidates; intervals simultaneous at {self.level:.0%} (Bonferroni)"
                 + (f"; moved means a change of at least {100 * self.min_change:g} %" if self.min_change else "")]
        for c in self.changes:
            state = "MOVED" if c.moved else "not identifiable" if not c.identifiable else "within"
            lines.append(f"  {state:>16}  {c.text():<60} {c.golden:.5g} -> {c.part:.5g} [{c.unit}]  z {c.z:.1f}"
                         + "".join(f"\n{'':>20}note: {n}" for n in c.notes if not c.identifiable or "bound" in n))
        for fit in (self.golden, self.part):
            for test, lack in fit.lack_of_fit.items():
                lines.append(f"  lack of fit ({fit.label}, {test}): {(lack or {}).get('message', '')}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """Everything of ``diagnosis.json`` (strict JSON after :func:`finite_json`)."""
        from dataclasses import asdict

        def fit(f: PartFit, sources):
            return {"sources": sources, "values": f.values, "standard_error_decades": f.se_decades,
                    "identifiable": f.identifiable, "notes": f.notes, "lack_of_fit": f.lack_of_fit,
                    "seconds": f.seconds, "overlays": f.overlays}

        fv = {label: {key: np.asarray(r[key]).tolist() for key in
                      ("rebound_velocity", "rebound_force", "compression_velocity", "compression_force")}
              for label, r in self.fv.items()}
        return {"format": "damperlab-diagnosis", "version": 1, "verdict": self.verdict,
                "moved": [c.path for c in self.moved], "level": self.level, "simultaneous": "bonferroni",
                "min_change": self.min_change, "changes": [asdict(c) for c in self.changes],
                "candidates": [c.describe() for c in self.candidates],
                "golden": fit(self.golden, self.golden_sources), "part": fit(self.part, self.part_sources),
                "fv": fv, "seconds": self.seconds, "files": dict(FILES), **_provenance(self.part.parameters)}

    def save(self, directory) -> dict[str, Path]:
        """Write ``diagnosis.json``, both parameter sets, and each calibration in ``golden/`` and
        ``part/``; their paths by kind."""
        import json

        from ._files import write_text
        from .calibration.result import finite_json
        from .parameters import save_parameters

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = {kind: directory / name for kind, name in FILES.items()}
        write_text(paths["json"], json.dumps(finite_json(self.to_dict()), indent=1, allow_nan=False) + "\n")
        save_parameters(self.golden.parameters, paths["golden"])
        save_parameters(self.part.parameters, paths["part"])
        for fit in (self.golden, self.part):
            if fit.calibration is not None:
                paths[f"{fit.label}_calibration"] = fit.calibration.save(directory / fit.label)["json"]
                write_text(directory / fit.label / "provenance.json", json.dumps(
                    {"written_by": "damperlab.diagnose", **_provenance(fit.parameters)}, indent=1) + "\n")
        return paths


def diagnose(golden, part, parameters: Parameters | None = None, candidates=None, *, golden_free=None,
             level: float = 0.95, min_change: float = 0.0, max_correlation: float = MAX_CORRELATION,
             fv_programme: str | None = "quick", **options) -> DiagnosisResult:
    """Which physical parameters of a production part moved from those of the golden part.

    Parameters
    ----------
    golden, part : Measurement, path-like, FVTarget, CalibrationTest or a sequence of them
        The tests of the golden part and of the production part: random tests on the rig
        (measurements or their files; named ``random1``, …), F–v ladders (targets, e.g.
        :func:`damperlab.fv.load_target` or :meth:`FVTarget.from_result` of dyno records; named
        ``fv1``, …), or tests made by hand. One calibration per part over all its tests.
    parameters : Parameters, optional
        The a-priori set the golden calibration starts from. Default: the paper's.
    candidates : sequence, optional
        Parameters that may have moved (see :func:`candidate_parameters`); default
        :data:`DEFAULT_CANDIDATES`.
    golden_free : sequence, optional
        Free parameters of the golden calibration besides the candidates: ``"table3"`` (the
        rig's and mounting's four of the paper's Table 3, their bounds), or names and paths as
        in ``candidates`` (a Table 3 path takes its Table 3 bounds). They stay at the golden
        values for the part: same rig, same mounting.
    level : float
        Simultaneous confidence level of the change intervals [-].
    min_change : float
        Smallest relative change called "moved" [-] (0: any significant change).
    max_correlation : float
        |correlation| of two candidates at the part's estimate from which they are reported
        as not told apart [-].
    fv_programme : str or None
        F–v programme of the model F–v overlays of the golden and fitted part (None: none).
    **options
        Settings of the tests made here (random: ``band``, ``discard``, ``fade_in``, ``welch``,
        ``drive_channel``, ``noise_floor``; F–v: ``force_noise``, ``programme``; see
        :class:`~damperlab.calibration.CalibrationTest`), the rest passed to both
        :func:`~damperlab.calibration.calibrate_tests` (``method`` —
        default ``"trf"``: started at the golden values, the exact middle of the candidates'
        ranges, ``"lm"`` stopped at the start on a part with two changes —, ``workers``,
        ``progress``, …).

    Returns
    -------
    DiagnosisResult

    Raises
    ------
    InputError
        For bad files, candidates, levels; SimulationError if a calibration's model fails.
    """
    if not 0 < level < 1:
        raise InputError(f"level must lie in (0, 1), got {level!r}")
    if not (isinstance(min_change, (int, float)) and 0 <= min_change < 1):
        raise InputError(f"min_change must lie in [0, 1) (a fraction), got {min_change!r}")
    if not 0 < max_correlation <= 1:
        raise InputError(f"max_correlation must lie in (0, 1], got {max_correlation!r}")
    params = parameters if parameters is not None else default_parameters()
    cands = candidate_parameters(candidates, params)
    gfree = cands if golden_free is None else cands + tuple(
        f for f in _golden_free(golden_free, cands, params) if f.path not in {c.path for c in cands})
    test_options = {k: options.pop(k) for k in (*RANDOM_OPTIONS, *FV_OPTIONS) if k in options}
    golden_tests, part_tests = _tests(golden, "golden", test_options), _tests(part, "part", test_options)
    options = {"level": level, "method": "trf", **options}
    began = time.perf_counter()
    g = _fit("golden", golden_tests, params, gfree, options)
    p = _fit("part", part_tests, g.parameters, cands, options)
    rows = changes(g, p, cands, level, min_change, max_correlation)
    fv = {}
    if fv_programme:
        from .fv import fv_from_model

        fv = {"golden (fitted)": fv_from_model(g.parameters, fv_programme),
              "part (fitted)": fv_from_model(p.parameters, fv_programme)}
    return DiagnosisResult(rows, verdict(rows, g, p, min_change), g, p, cands, level, min_change, fv,
                           _sources(golden_tests), _sources(part_tests), time.perf_counter() - began)


def _sources(tests) -> dict[str, str]:
    """{test: where it came from}."""
    return {t.name: str(t.measurement.metadata.get("source", "")) if t.kind == "random" else
            f"F-v target {getattr(t.target, 'name', t.target)}" for t in tests}


__all__ = ["DEFAULT_CANDIDATES", "Change", "DiagnosisResult", "PartFit", "candidate_parameters", "changes", "diagnose", "plain_name",
           "verdict"]
