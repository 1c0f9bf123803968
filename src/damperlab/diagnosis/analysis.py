"""The statistics of a diagnosis: each candidate's change with its simultaneous interval, the ranking,
identifiability, and the verdict in words (see :mod:`damperlab.diagnosis`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from scipy import stats

from ..errors import InputError
from ..parameters import Parameters, leaves
from .candidates import MAX_CORRELATION, plain_name

JACOBIAN_REFUSALS = ("exact_jacobian_refused", "uncertainty_jacobian_refused")  # keys of a fit's jacobian_check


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
    lack_of_fit_noise: dict | None = None  # the noise-only verdicts, when lack_of_fit is against good parts' scatter
    scatter_se: dict = field(default_factory=dict)  # {path: standard deviation the stated scatter gives its estimate [decades]}

    @property
    def misfit(self) -> list[str]:
        """Tests whose lack-of-fit test found a model discrepancy."""
        return [t for t, v in self.lack_of_fit.items() if (v or {}).get("trustworthy") is False]

    @property
    def jacobian_check(self) -> dict:
        """The calibration's ``fit["jacobian_check"]`` (the Jacobians asked for and used, and why an exact one was
        refused); empty without a calibration."""
        return dict(((getattr(self.calibration, "fit", None) or {}).get("jacobian_check")) or {})

    @property
    def jacobian_refused(self) -> list[str]:
        """Why each exact Jacobian asked for did not apply (the optimiser's, the intervals'): the fallback said."""
        check = self.jacobian_check
        return [check[k] for k in JACOBIAN_REFUSALS if k in check]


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
    one_sided: str = ""  # "above": the interval is open above (≥ lower), "below": open below (≤ upper) [-]

    def text(self) -> str:
        """E.g. ``"base compression valve bleed −18 % [−22, −14] %"``, or ``"base compression valve
        preload ≥ +7.1 % (open above: …)"`` for a one-sided interval."""
        if self.one_sided in ("above", "below"):
            return f"{self.name} {interval_text(self)}"
        return f"{self.name} {_pct(self.change)} {interval_text(self)}"


def _ratio(decades: float) -> float:
    """10**decades, infinite beyond the float range (an interval of a refit's unidentified parameter)."""
    return math.inf if decades > 300.0 else 10.0 ** decades


def _pct(x: float | None, unit: bool = True) -> str:
    """A relative change in per cent, signed ("−18.0 %"); "?" if not finite, "—" if None (a JSON null)."""
    if x is None:
        return "—"
    s = f"{100 * x:+.1f}".replace("-", "−") if math.isfinite(x) else "?"
    return s + (" %" if unit else "")


def interval_text(c, unit: bool = True, explain: bool = True) -> str:
    """The interval of a change (a :class:`Change`, or its dict as in ``diagnosis.json``) in words: ``"[−22.0,
    −14.0] %"``, or for a one-sided interval its bound, ``"≥ +7.1 % (open above: this test sees no larger
    change)"``. ``unit=False``: without "%" (a table whose column states it); ``explain=False``: the bound alone.
    The one formatter of an interval: the screen's equivalents and the report call it."""
    get = c.get if isinstance(c, dict) else lambda key: getattr(c, key, None)
    side, per = get("one_sided") or "", " %" if unit else ""
    if side in ("above", "below"):
        bound = f"≥ {_pct(get('lower'), False)}" if side == "above" else f"≤ {_pct(get('upper'), False)}"
        return bound + per + (f" (open {side}: this test sees no larger change)" if explain else "")
    return f"[{_pct(get('lower'), False)}, {_pct(get('upper'), False)}]{per}"


def changes(golden: PartFit, part: PartFit, candidates, level: float = 0.95, min_change: float = 0.0,
            max_correlation: float = MAX_CORRELATION, hypotheses: int = 0) -> list[Change]:
    """Every candidate's change with its simultaneous interval, ranked (see the module notes):
    identifiable candidates by significance first, then the others. ``hypotheses``: the number of
    parameters the intervals are simultaneous over when more were searched than fitted (a screen)."""
    apart = {}
    for (a, b), r in part.correlation.items():
        if abs(r) >= max_correlation:
            apart.setdefault(a, []).append(f"the tests cannot tell it apart from {plain_name(b)} (correlation {r:+.3f})")
    rows = []
    for f in candidates:
        g = float(golden.values.get(f.path, leaves(golden.parameters)[f.path]))
        p = float(part.values[f.path])
        if not (p > 0 and g > 0):
            raise InputError(f"candidate {f.path}: golden {g!r}, part {p!r}: a change is log10(part/golden) and "
                             "needs positive values (give the candidate positive bounds)")
        d = math.log10(p / g)
        se = math.hypot(part.se_decades[f.path], golden.se_decades.get(f.path, 0.0), part.scatter_se.get(f.path, 0.0))
        notes = [f"part: {n}" for n in part.notes.get(f.path, [])]
        notes += [f"golden: {n}" for n in golden.notes.get(f.path, [])]
        if f.path not in golden.values:
            notes.append("golden value a-priori (not calibrated)")
        if f.path in part.scatter_se:
            notes.append(f"interval includes good parts' scatter (±{part.scatter_se[f.path]:.3g} decades, 1 sigma, of "
                         "its estimate: its own and the others' through the fit)")
        ok = bool(part.identifiable[f.path] and golden.identifiable.get(f.path, True) and math.isfinite(se))
        notes += [] if ok else apart.get(f.path, [])  # a strong correlation explains a wide interval
        z = abs(d) / se if se > 0 else (math.inf if d else 0.0)
        rows.append((f, g, p, d, se, z, ok, notes))
    n = max(1, sum(ok for *_, ok, _ in rows), int(hypotheses))
    zc = float(stats.norm.ppf(1.0 - (1.0 - level) / (2 * n)))
    out = []
    for f, g, p, d, se, z, ok, notes in rows:
        lo, hi = (_ratio(d - zc * se) - 1.0, _ratio(d + zc * se) - 1.0) if math.isfinite(se) else (-1.0, math.inf)
        moved = bool(ok and (lo > 0 or hi < 0) and abs(p / g - 1.0) >= min_change)
        out.append(Change(f.path, plain_name(f.path), f.unit, g, p, p / g - 1.0, lo, hi, z, ok, moved, notes))
    return sorted(out, key=lambda c: (not c.identifiable, -c.z if c.identifiable else 0.0))


def verdict(rows: Sequence[Change], golden: PartFit, part: PartFit, min_change: float = 0.0) -> str:
    """The plain-language verdict: what moved, what did not, what the tests cannot tell."""
    moved = [c for c in rows if c.moved]
    small = [c for c in rows if c.identifiable and not c.moved and (c.lower > 0 or c.upper < 0)]
    unknown = [c for c in rows if not c.identifiable]
    if moved:
        text = "; ".join(c.text() for c in moved) + " moved"
        rest = [c for c in rows if c.identifiable and not c.moved and c not in small]
        text += "; others within their intervals" if rest else ""
    else:
        text = "no significant change: every identifiable candidate within its interval" if not small else \
            f"no change of at least {100 * min_change:g} %"
    if small:
        text += f"; changed by less than {100 * min_change:g} % (within the tolerance): " + \
            ", ".join(c.text() for c in small)
    if unknown:
        text += "; not identifiable from these tests: " + ", ".join(c.name for c in unknown)
    if golden.misfit:
        text += (f"; WARNING: the golden part's fit leaves a model discrepancy (lack of fit: "
                 f"{', '.join(golden.misfit)}): free more of its parameters (golden_free, e.g. the rig's: table3)")
    if part.misfit and part.lack_of_fit_noise is not None:
        text += ("; WARNING: the part's fit differs from good parts by more than noise and the stated scatter "
                 "leave: it differs in a way the candidates do not describe, so these changes may be compensations")
    elif part.misfit:
        text += (f"; WARNING: the part's fit leaves a model discrepancy (lack of fit: {', '.join(part.misfit)}): "
                 "it differs in a way the candidates do not describe, so these changes may be compensations")
    elif part.lack_of_fit_noise is not None:
        text += "; the part's fit is consistent with good parts (noise and the stated scatter)"
    return text


__all__ = ["JACOBIAN_REFUSALS", "Change", "PartFit", "changes", "interval_text", "verdict"]
