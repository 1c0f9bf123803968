"""DiagnosisResult: the ranked changes, the verdict, both calibrations, and the files of a diagnosis."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..parameters import Parameters
from .analysis import Change, PartFit


def _provenance(parameters: Parameters) -> dict:
    from .._files import package_version
    from ..parameters import parameter_hash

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
    screen : ScreenResult or None
        The screen of every parameter a part can change and its confirming refit, when it ran.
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
    screen: object = None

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
        if self.screen is not None:
            lines += self._screen_lines()
        lines += [f"  NOTE ({', '.join(n['fits'])}): {n['reason']}" for n in self.jacobian_notes()]
        return "\n".join(lines)

    def jacobian_notes(self) -> list[dict]:
        """Each reason an exact Jacobian asked for (``jacobian=``, ``uncertainty_jacobian=``) did not apply, with the
        fits it concerns: ``[{"reason": text, "fits": ["golden", "part", "screen refit 1", …]}]`` (empty when none)."""
        fits = [(self.golden.label, self.golden.jacobian_refused), (self.part.label, self.part.jacobian_refused)]
        for k, entry in enumerate(getattr(self.screen, "rounds", None) or []):
            fits.append((f"screen refit {k + 1}", entry.get("jacobian_refused", [])))
        out = {}
        for label, texts in fits:
            for text in texts:
                out.setdefault(text, []).append(label)
        return [{"reason": text, "fits": labels} for text, labels in out.items()]

    def _screen_lines(self) -> list[str]:
        s = self.screen
        lines = [f"screen: {s.searched} parameters, {s.runs} model runs in {s.sensitivity_seconds:.0f} s; "
                 f"share of the part's residual at the golden estimate each explains alone (noise leaves "
                 f"{s.noise / s.total:.2%} of it)"]
        for row in [r for r in s.ranking if r.rank > 0][:8]:
            group = f"  (with {', '.join(row.group)}: |r| >= 0.95)" if row.group else ""
            group += ("  (alike at this size: " + ", ".join(f"{p} {100 * c:+.1f} %" for p, c in row.alike.items())
                      + ")") if row.alike else ""
            lines.append(f"  {row.rank:>3}  {row.share:7.1%}  {row.name:<55} change {100 * row.change:+.1f} %{group}")
        for a, b, share, ca, cb in s.pairs[:3]:
            lines.append(f"  pair {share:7.1%}  {a} {100 * ca:+.1f} % with {b} {100 * cb:+.1f} %")
        for k, entry in enumerate(s.rounds):
            lines.append(f"  refit {k + 1}: {', '.join(entry['free'])}: {entry['lack_of_fit']}")
        lines.append("  the refit's changes (intervals simultaneous over every parameter searched): "
                     + ("the answer" if s.confirmed else "NOT an answer: the refit leaves a model discrepancy"))
        for c in s.changes:
            state = ("MOVED" if s.confirmed else "changed") if c.moved else \
                "not identifiable" if not c.identifiable else "within"
            lines.append(f"  {state:>16}  {c.text()}")
        for path, text in s.separation.items():
            lines.append(f"  {path} and its group: {text}")
        for path, members in getattr(s, "groups", {}).items():
            lines.append(f"  {path}: one explanation with {', '.join(members)} (|r| >= {s.max_correlation:g}): "
                         "the tests identify the combination, not each one")
        hidden = getattr(s, "not_visible", {})
        if hidden:
            lines.append(f"  not visible in this test ({len(hidden)}: a ±{100 * s.step:g} % change alone moves the "
                         "residual by less than the simultaneous quantile; no screen can find them here):")
            lines += [f"    {path}" + (f": {s.visible_in[path]}" if path in s.visible_in else "") for path in hidden]
        return lines

    def to_dict(self) -> dict:
        """Everything of ``diagnosis.json`` (strict JSON after :func:`finite_json`)."""
        from dataclasses import asdict

        def fit(f: PartFit, sources):
            tests = (getattr(f.calibration, "problem", None) or {}).get("tests") or []
            return {"sources": sources, "specimens": {t["name"]: t.get("specimen") or {} for t in tests}, "values": f.values, "standard_error_decades": f.se_decades,
                    "identifiable": f.identifiable, "notes": f.notes, "lack_of_fit": f.lack_of_fit,
                    "seconds": f.seconds, "overlays": f.overlays, "jacobian_check": f.jacobian_check,
                    **({"lack_of_fit_noise": f.lack_of_fit_noise, "scatter_se_decades": f.scatter_se}
                       if f.lack_of_fit_noise is not None else {})}

        fv = {label: {key: np.asarray(r[key]).tolist() for key in
                      ("rebound_velocity", "rebound_force", "compression_velocity", "compression_force")}
              for label, r in self.fv.items()}
        return {"format": "damperlab-diagnosis", "version": 1, "verdict": self.verdict,
                "moved": [c.path for c in self.moved], "level": self.level, "simultaneous": "bonferroni",
                "min_change": self.min_change, "changes": [asdict(c) for c in self.changes],
                "candidates": [c.describe() for c in self.candidates],
                "golden": fit(self.golden, self.golden_sources), "part": fit(self.part, self.part_sources),
                "fv": fv, "seconds": self.seconds, "files": dict(FILES), "jacobian_notes": self.jacobian_notes(),
                "screen": None if self.screen is None else self.screen.to_dict(), **_provenance(self.part.parameters)}

    def save(self, directory) -> dict[str, Path]:
        """Write ``diagnosis.json``, both parameter sets, and each calibration in ``golden/`` and
        ``part/`` (and the screen's confirming refit in ``screen/``); their paths by kind."""
        import json

        from .._files import write_text
        from ..calibration.result import finite_json
        from ..parameters import save_parameters

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = {kind: directory / name for kind, name in FILES.items()}
        write_text(paths["json"], json.dumps(finite_json(self.to_dict()), indent=1, allow_nan=False) + "\n")
        save_parameters(self.golden.parameters, paths["golden"])
        save_parameters(self.part.parameters, paths["part"])
        refit = getattr(self.screen, "refit", None)
        for fit in (self.golden, self.part) + ((refit,) if refit is not None else ()):
            if fit.calibration is not None:
                folder = "screen" if fit is refit else fit.label
                paths[f"{folder}_calibration"] = fit.calibration.save(directory / folder)["json"]
                write_text(directory / folder / "provenance.json", json.dumps(
                    {"written_by": "damperlab.diagnose", **_provenance(fit.parameters)}, indent=1) + "\n")
        return paths


__all__ = ["FILES", "DiagnosisResult"]
