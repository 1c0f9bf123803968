"""Screen and confirm: rank every parameter a part can change, refit the best few, and state an answer
only when the refit is consistent with noise (see :mod:`damperlab.diagnosis.screening`).

The confirming refits free the best-ranked parameters (one per group of parameters the tests
cannot tell apart; the candidates, which are in every refit, not counted) together with
every candidate (re-estimated for the part: one held at its golden estimate leaves that estimate's
error, within its standard error, in the bins where the signal dominates the noise, and the part's
lack-of-fit test does not allow for it), the first started at its parameter's least point alone in exact runs
(:mod:`~damperlab.diagnosis.members`), each larger one at the smaller one's least point: first the best one,
then the best two, up to ``top`` (best by the least residual alone in those exact runs), stopping at the first
refit consistent with noise (the smallest explanation: a larger refit can trade a change
between near-degenerate parameters — seen: a face shim's −12 % shared out as −5 % and a clamp
radius −3 %, consistent with noise but wrong). Its changes get intervals simultaneous over *every parameter searched*
(Bonferroni over the screened parameters and the candidates, not only the refit's): the refit's
parameters were chosen as those that fit best, and an unchanged part's best few fit its noise.
When the candidates' own fit was already consistent with noise (a screen on request), the
refit must also lower the part's residual by more than a chi-square quantile (its added
parameters' degrees of freedom, at the simultaneous level over every parameter searched; the
residual in noise units, adjacent Welch bins taken as independent), or the candidates' answer
stands: a parameter whose response turns at a threshold (a preload near cracking) can otherwise
show a narrow linearised interval that the data do not support.
A confirmed change is named with the other screened parameters that explain the part as well
(its *equivalents*): those whose quadratic path (:mod:`~damperlab.diagnosis.screening`) comes
within a chi-square quantile of the change's effect, each checked by one model run with it in
the change's place (the rise of the residual's sum of squares below the quantile of one degree
of freedom at the simultaneous level) — e.g. equal leaves of one stack, which bend as one plate,
or a stack's clamp radius and a shim's thickness where the tests see only the stack's
stiffness. Their intervals are the change's, scaled by the ratio of the local slopes. The
quadratic paths miss a change beyond a valve's knee (benchmark case 8: a base compression shim
−18.4 % named as that valve's clamp radius −7.4 % alone), so the parameters the exact scans found
to lower the residual alone (:mod:`~damperlab.diagnosis.members`) are checked too, each with ``c``
back at its golden value near its best change alone and, when that comes within the quantile,
profiled (:func:`~damperlab.diagnosis.profile.member_equivalents`; their intervals are their
profiles'). A change with equivalents is one explanation with them: the tests cannot tell them
apart, and the test that would is computed from the explanations' own predicted peak forces
(:func:`~damperlab.diagnosis.separation.separating_explanations`).
If the ``top`` still leave a model discrepancy, the screen ranks what they leave (the same
sensitivities, no new runs but one) and the next :data:`ADDED` join for one last refit; then the
answer is "unexplained", with what is left, and no name.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from ..errors import InputError, ParameterError, SimulationError
from .analysis import Change, PartFit, changes
from .candidates import MAX_CORRELATION, plain_name
from .equivalents import equivalent_text, equivalents, exact, group_of
from .members import by_exact_fit, representatives
from .profile import profile_rows

ADDED = 2  # parameters that join the refit after a round that leaves a discrepancy [-]


@dataclass
class ScreenResult:
    """What the screen found: the ranking with shares, the best pairs, the confirming refit and its answer.

    Attributes
    ----------
    ranking : list of Ranked
        Every screened parameter, best first (``rank`` 0: no effect on these tests).
    pairs : list of tuple
        The best pairs: (path, path, share, change, change).
    total, noise : float
        ‖r‖² of the part's residual at the golden estimate, and what noise alone leaves (m).
    refit : PartFit or None
        The last confirming refit.
    changes : list of Change
        Its changes (intervals simultaneous over every parameter searched).
    confirmed : bool
        The refit is consistent with noise: its changes are the answer.
    verdict : str
        The answer in words, or what is left unexplained.
    rounds : list of dict
        Each refit: its free parameters, lack-of-fit ratio and p, what the screen ranked next.
    skipped : dict
        Parameters not screened and why.
    """

    ranking: list
    pairs: list
    total: float
    noise: float
    searched: int
    step: float
    refit: PartFit | None = None
    changes: list = field(default_factory=list)
    confirmed: bool = False
    verdict: str = ""
    rounds: list = field(default_factory=list)
    skipped: dict = field(default_factory=dict)
    seconds: float = 0.0
    sensitivity_seconds: float = 0.0
    runs: int = 0
    separation: dict = field(default_factory=dict)  # {group representative: how it could be told apart}
    equivalents: dict = field(default_factory=dict)  # {moved path: {path that fits as well: its change, interval}}
    groups: dict = field(default_factory=dict)  # {moved path: {path of its |r| ≥ max_correlation group: cos}}
    not_visible: dict = field(default_factory=dict)  # {path: signature of ±step}: below the quantile
    visible_in: dict = field(default_factory=dict)  # {path not visible: which other test would see it}
    sensitivity_cpu_seconds: float = 0.0
    max_correlation: float = MAX_CORRELATION
    representatives: dict = field(default_factory=dict)  # {group's row: {member: exact sum of squares}}
    profiles: dict = field(default_factory=dict)  # {refit path: its profile interval}: the unsized ones

    @property
    def moved(self) -> list[Change]:
        """The confirmed answer: the refit's moved parameters (empty unless confirmed)."""
        return [c for c in self.changes if c.moved] if self.confirmed else []

    def group_of(self, path: str) -> list[str]:
        """The parameters the tests cannot tell apart from ``path`` (its group in the ranking)."""
        return next((row.group for row in self.ranking if row.path == path), [])

    def explains(self, path: str) -> str | None:
        """How the confirmed answer accounts for ``path``: ``"itself"`` (named), ``"equivalent"``
        (named as fitting as well as a named change), ``"group"`` (in the |r| ≥ 0.95 group of a named
        change: the combination is identified, not each one), or None."""
        for c in self.moved:
            if c.path == path:
                return "itself"
        for c in self.moved:
            if path in self.equivalents.get(c.path, {}):
                return "equivalent"
        for c in self.moved:
            if path in self.groups.get(c.path, {}):
                return "group"
        return None

    def to_dict(self) -> dict:
        from dataclasses import asdict

        return {"searched": self.searched, "step": self.step, "residual_sum_of_squares": self.total,
                "noise_sum_of_squares": self.noise, "sensitivity_runs": self.runs,
                "sensitivity_seconds": self.sensitivity_seconds, "seconds": self.seconds,
                "sensitivity_cpu_seconds": self.sensitivity_cpu_seconds,
                "ranking": [asdict(r) for r in self.ranking],
                "pairs": [{"parameters": [a, b], "share": s, "changes": [ca, cb]} for a, b, s, ca, cb in self.pairs],
                "confirmed": self.confirmed, "verdict": self.verdict,
                "answer": [c.path for c in self.moved],
                "changes": [asdict(c) for c in self.changes], "rounds": self.rounds,
                "refit": None if self.refit is None else {
                    "values": self.refit.values, "standard_error_decades": self.refit.se_decades,
                    "lack_of_fit": self.refit.lack_of_fit, "seconds": self.refit.seconds},
                "separation": self.separation, "equivalents": self.equivalents, "groups": self.groups,
                "not_visible": self.not_visible, "visible_in": self.visible_in,
                "representatives": self.representatives, "not_screened": self.skipped,
                "profiles": self.profiles}


def _lack(fit: PartFit) -> str:
    worst = max((v or {} for v in fit.lack_of_fit.values()), key=lambda v: v.get("ratio", 0.0), default={})
    level = f", test level α = {worst['alpha']:g}" if "alpha" in worst else ""
    return (f"residual {worst.get('ratio', float('nan')):.3g}x the noise level, "
            f"p = {worst.get('p_value', float('nan')):.2g}{level}")


def _named(c: Change, screen: ScreenResult) -> str:
    others = screen.equivalents.get(c.path, {})
    text = c.text()
    if others:  # other parameters that fit the part as well: the tests cannot tell them apart
        text += " (or, fitting as well: " + ", ".join(equivalent_text(p, e) for p, e in others.items()) + \
            ": the tests cannot tell them apart)"
    group = [p for p in screen.groups.get(c.path, {}) if p not in others]
    if group:  # parallel columns: one explanation, whichever of them moved
        text += (" — one explanation with " + ", ".join(plain_name(p) for p in group) + " (|r| ≥ "
                 f"{screen.max_correlation:g} on these tests: they identify the combination, not each one)")
    return text


def inside_bounds(start: dict, free_of: dict) -> dict:
    """``start`` {path: value} with each value moved onto its free parameter's bounds where it lies outside them.

    A refit's start is computed (a best change alone times 10**decades, or the last refit's estimate), so one on a
    bound can come out a rounding step beyond it, which the calibration refuses as a user's start (session 10: a
    gas-release part's screen stopped with "start value damper.geometry.gas_pressure = 250000 [Pa] is outside its
    bounds [250000, 1e+06]")."""
    return {p: min(max(v, free_of[p].lower), free_of[p].upper) for p, v in start.items()}


def screen_and_confirm(sens, golden: PartFit, part_tests, first: list[Change], candidates, fit, options, *,
                       first_misfit: bool = True, top: int = 3, level: float = 0.95, min_change: float = 0.0,
                       max_correlation: float = MAX_CORRELATION, part_free=(), separate: bool = True) -> ScreenResult:
    """Rank, refit the best ``top`` with the first fit's moved candidates, and judge (module notes).

    ``fit(label, tests, parameters, free, options)`` is the diagnosis' calibration of one part."""
    began = time.perf_counter()
    searched = len(sens.paths)
    rise = float(stats.chi2.isf((1.0 - level) / searched, 1))  # one parameter for another, simultaneous
    ranked = sens.rank(max_correlation=max_correlation, alike=rise)
    free_of = {f.path: f for f in sens.free}
    free_of.update({c.path: c for c in candidates})
    result = ScreenResult(ranked["rows"], ranked["pairs"], ranked["total"], ranked["noise"], searched, sens.step,
                          skipped=dict(sens.skipped), sensitivity_seconds=sens.seconds, runs=sens.runs,
                          sensitivity_cpu_seconds=sens.cpu_seconds, max_correlation=max_correlation)
    signature = sens.signatures()  # what ±step of each alone does to these tests
    result.not_visible = {p: float(signature[k]) for k, p in enumerate(sens.paths) if signature[k] < rise}
    # every candidate is in every refit (re-estimated for the part: held at the golden estimate, its error —
    # within its standard error — shows in the bins where the signal dominates the noise, which the part's
    # lack-of-fit test does not allow for: an oil volume +17.7 % was refitted at +19.2 % and misfit, Q 300.6
    # against the 99 % quantile 174.6 at the true oil volume with the golden friction estimate, 140.4 with
    # the true friction: benchmarks/diagnose.py --screen case 13)
    moved = [c.path for c in candidates]
    # the best-ranked that are not in the refit already (a candidate ranked high would repeat a refit),
    # each group by its member that does best in exact runs (the quadratic paths rank a group, not its members)
    best_rows = [row for row in ranked["rows"] if row.rank > 0 and row.path not in moved][:top]
    where = {}  # {row: {member: its best change alone, decades}} (a named change's exact equivalents start there)
    starts, alone = {}, {}  # {path: its best change alone in exact runs, decades} (the first refit starts there), its sum
    ranked_paths, result.representatives = representatives(sens, best_rows, moved, where, starts, alone)
    ranked_paths = by_exact_fit(ranked_paths, alone)  # the refits take them in the order of their exact fit alone
    sizes = list(range(1, len(ranked_paths) + 1)) or [0]
    refit, chosen, extra_round = None, [], False
    while True:
        chosen = ranked_paths[:sizes.pop(0)] if sizes else chosen
        paths = [p for p in moved if p not in chosen] + chosen
        if not paths:  # nothing moved and nothing the tests respond to
            result.verdict = f"screen of {searched} parameters: no parameter responds in these tests; nothing refitted"
            return result
        free = tuple(free_of[p] for p in paths)
        # the first refit starts at its parameter's best change alone (exact runs: the optimiser, started at the
        # golden values, can go downhill the other way, case 10 of members._scan); a larger one at the smaller one's least
        # point (it can only lower the residual), its added parameters at the golden values
        start = {p: sens.values[p] * 10.0 ** starts[p] for p in chosen if p in starts} if refit is None else \
            {p: refit.values[p] for p in paths if p in refit.values}
        start = inside_bounds(start, free_of)
        refit = fit(f"part (screen refit {len(result.rounds) + 1})", part_tests, golden.parameters,
                    free + tuple(part_free), {**options, "start": start} if start else options)
        rows = changes(golden, refit, free, level, min_change, max_correlation, hypotheses=searched)
        entry = {"free": paths, "lack_of_fit": _lack(refit), "misfit": refit.misfit, "seconds": refit.seconds}
        if refit.jacobian_refused:  # an exact Jacobian asked for that did not apply: said with the round
            entry["jacobian_refused"] = refit.jacobian_refused
        result.rounds.append(entry)
        if not refit.misfit or (not sizes and extra_round):
            break
        if sizes:  # the smallest refit consistent with noise: the next-ranked joins
            continue
        extra_round = True  # the top few leave a discrepancy: rank what they leave, the next best join once
        left = sens.rank(sens.residual_at({p: refit.values[p] for p in paths}), exclude=paths,
                         max_correlation=max_correlation)
        following = [row.path for row in left["rows"] if row.rank > 0 and row.path not in paths][:ADDED]
        entry["next"] = following
        entry["left_share"] = {row.path: row.share for row in left["rows"][:ADDED]}
        if not following:
            break
        chosen = chosen + following
    result.confirmed = not refit.misfit
    if result.confirmed:  # the screened parameters' profile intervals (one-sided where flat), and unsized candidates'
        rows, result.profiles = profile_rows(sens, rows, {p: refit.values[p] for p in paths}, rise, min_change,
                                             {c.path for c in candidates}, unsized_only=bool(refit.scatter_se))
    result.refit, result.changes = refit, rows
    head = f"screen of {searched} parameters"
    gain = None
    if not result.confirmed and not first_misfit:  # the candidates' fit was consistent, the refits are not
        result.changes = [dataclasses.replace(c, moved=False) for c in rows]
        result.verdict = (f"{head}: no screened parameter improves on the candidates' fit (the refits, started at "
                          f"the golden estimate, leave a discrepancy that the candidates' fit does not: "
                          f"{_lack(refit)}): the candidates' answer stands")
        result.seconds = time.perf_counter() - began + sens.seconds
        return result
    if result.confirmed and not first_misfit:  # the candidates alone were consistent: is the refit better?
        before = sens.residual_at({c.path: c.part for c in first})
        after = sens.residual_at({p: refit.values[p] for p in paths})
        gain = float(before @ before - after @ after)
        added = len([p for p in paths if p not in {c.path for c in first}])
        threshold = float(stats.chi2.isf((1.0 - level) / searched, max(added, 1)))
        result.rounds[-1].update(gain_over_candidates=gain, gain_threshold=threshold)
        if gain < threshold:
            result.changes = [dataclasses.replace(c, moved=False) for c in rows]
            result.verdict = (f"{head}: no screened parameter improves on the candidates' fit (the refit lowers "
                              f"the residual by {gain:.3g} in noise units, less than {threshold:.3g}, chi-square "
                              f"with {added} degrees of freedom at the simultaneous level): the candidates' answer "
                              "stands")
            result.seconds = time.perf_counter() - began + sens.seconds
            return result
    if result.confirmed:
        named = [c for c in rows if c.moved]
        values = {p: refit.values[p] for p in paths}
        result.equivalents = {}
        for c in named:  # along the quadratic paths (a one-sided change's flat region is on none), then exact
            e = {} if c.one_sided else equivalents(sens, c, values, rise)
            e.update(exact(sens, c, values, rise, result, where, starts, found=e))
            if e:
                result.equivalents[c.path] = e
        result.groups = {c.path: g for c in named if (g := group_of(sens, c.path, max_correlation))}
        result.rounds[-1]["equivalent_threshold"] = rise
        text = "; ".join(_named(c, result) for c in named) + " moved" if named else \
            "no significant change among the screened parameters"
        unsized = [c for c in rows if not c.identifiable and c.path not in {f.path for f in candidates}]
        if unsized and first_misfit and not named:  # consistent only with parameters whose size the tests do not fix
            text += ("; but no change is stated: the refit is consistent with noise only with " +
                     ", ".join(c.name for c in unsized) + " also free, which these tests cannot size (open "
                     "intervals; e.g. a disc made stiffer than it needs to stop opening in this test fits as well "
                     "at any stiffness)")
        result.verdict = f"{head}: {text} (refit of {', '.join(plain_name(p) for p in paths)} consistent with " \
                         f"noise: {_lack(refit)})"
    else:
        last = sens.rank(sens.residual_at({p: refit.values[p] for p in paths}), exclude=paths,
                         max_correlation=max_correlation)
        best = next((row for row in last["rows"] if row.rank > 0), None)
        rest = f"; of what it leaves, the best further parameter ({best.name}) explains {best.share:.0%}" if best else ""
        result.verdict = (f"{head}: UNEXPLAINED: the refit of {', '.join(plain_name(p) for p in paths)} still leaves "
                          f"a model discrepancy ({_lack(refit)}){rest}: the part differs in a way no screened "
                          "parameter describes (or in more at once); no answer is stated")
    if result.not_visible:
        result.verdict += (f"; not visible in this test: {len(result.not_visible)} of the {searched} parameters (a "
                           f"±{100 * sens.step:g} % change alone moves the part's residual by less than {rise:.3g}, "
                           "the simultaneous quantile; `not_visible`" + (", with the test that would see each" if
                                                                        separate else "") + ")")
    if separate:
        from .separation import separating_explanations, separating_test, visibility

        try:
            result.visible_in = visibility(golden.parameters, list(result.not_visible), step=sens.step)
        except (InputError, SimulationError) as exc:  # a failed F–v run is a note, not the end
            result.visible_in = {p: f"no F–v visibility computed: {exc}" for p in result.not_visible}

        unit = sens.slope / np.where(np.linalg.norm(sens.slope, axis=0) > 0, np.linalg.norm(sens.slope, axis=0), 1.0)
        pairs = {row.path: row.group[0] for row in ranked["rows"][:top] if row.group}
        values = {p: refit.values[p] for p in paths}
        for path, others in result.equivalents.items():  # an answer and its best equivalent (the smallest rise)
            apart = {p: e for p, e in others.items() if "identical_to" not in e} or others
            other = min(apart, key=lambda p: apart[p]["residual_rise"])
            e = others[other]
            if "identical_to" in e or not math.isfinite(e["change"]):
                pairs.setdefault(path, other)
                continue
            pairs.pop(path, None)
            swap = {**values, **{p: values[p] * (1.0 + x) for p, x in e.get("others_adjusted", {}).items()},
                    path: sens.values[path], other: sens.values[other] * (1.0 + e["change"])}
            try:
                result.separation[path] = separating_explanations(
                    golden.parameters, values, swap, (f"{plain_name(path)} {100 * (values[path] / sens.values[path] - 1):+.1f} %",
                                                      f"{plain_name(other)} {100 * e['change']:+.1f} %"))
            except (InputError, SimulationError, ParameterError) as exc:  # a failed F–v run is a note, not the end
                result.separation[path] = f"no F–v separation computed: {exc}"
            result.verdict += f"; to tell {plain_name(path)} from {plain_name(other)}: {result.separation[path]}"
        for path, other in pairs.items():
            j, k = sens.paths.index(path), sens.paths.index(other)
            try:
                result.separation[path] = separating_test(golden.parameters, path, other, float(unit[:, j] @ unit[:, k]),
                                                          step=sens.step, max_correlation=max_correlation,
                                                          columns=(sens.slope[:, j], sens.slope[:, k]))
            except (InputError, SimulationError) as exc:  # a failed F–v run is a note, not the end
                result.separation[path] = f"no F–v separation computed: {exc}"
    result.seconds = time.perf_counter() - began + sens.seconds
    return result


__all__ = ["ScreenResult", "screen_and_confirm"]
