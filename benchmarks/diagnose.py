"""Benchmark: production-part diagnosis on the virtual rig (issue 12, item 4).

The paper's damper on physical disc valves (:func:`damperlab.valves.physical_valves`, the
nearest disc valve to each table) is the golden part; a production part has the base
compression valve's bleed area 20 % smaller and the gas charge 15 % lower. Both are "measured"
by the virtual rig (random test of ``--duration`` s, 0.01 m/s^2 rms accelerometer noise, their
own noise seeds) and, with ``--fv``, on an F–v ladder (the ``quick`` programme's peak forces,
±3 % tolerance, as a target). :func:`damperlab.diagnose` then calibrates the golden part and the
production part with eight candidates free (the four valves' bleed areas, gas charge,
friction, topmount stiffness, aeration) and names what moved. An unchanged part (another noise
seed) is diagnosed too. Prints the verdicts, each candidate's change with its interval, and
the wall times.

``--coverage N``: N unchanged parts, each against its own golden part (independent noise seeds,
``--candidates``), truth known: per candidate the golden's and the part's estimate against the
truth in units of their standard errors, the change d/se, and how often the simultaneous
intervals call anything "moved" (a false alarm; the level promises at most 5 %), with
Clopper–Pearson intervals; ``--out`` writes the per-seed rows (JSON).

``--screen N``: N production parts (each its own noise seed, against one golden part) with one or
two changes among parameters that are not default candidates (shims, preloads, port areas, oil
volume, rod-guide leakage; drawn from :data:`SCREEN_POOL` with sizes of 8-20 %), and
``--unchanged K`` unchanged parts (noise only: ``--screen 0 --unchanged K`` measures the false-alarm
rate, with its Clopper-Pearson interval), diagnosed with the default candidates and ``screen=True`` (``--auto``: ``screen=None``, the default of
:func:`damperlab.diagnose`, which screens only when the candidates' fit leaves a discrepancy):
how often each true change is in the screen's top three (itself or a parameter the tests cannot
tell apart from it), how often the confirmed answer's interval holds it, false alarms of the
unchanged parts, and the screening time (sensitivities and refits); ``--out`` writes the rows.

``--scatter S`` gives every part production scatter (every screened parameter and candidate
×exp(S N(0, 1)), on top of a changed part's changes); ``--reference-scatter S`` diagnoses against
that scatter (``diagnose(scatter=S)``): a good part should pass, a changed one still be found.

``--unexplained``: parts that differ in what no screened parameter describes (the truth made with
LuGre friction, or with gas release on, while the model has tanh friction and gas off), with
the default candidates and the whole screen: each must end "UNEXPLAINED".

Run: ``.venv/bin/python benchmarks/diagnose.py [--duration S] [--fv] [--coverage N [--candidates A,B,..]]
[--screen N [--unchanged K] [--first-seed S] [--cases LIST]] [--unexplained]`` (a script, not a test).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import damperlab as dl
from damperlab.diagnosis import diagnose
from damperlab.parameters import flatten, leaves
from damperlab.spectra import white_noise_psd
from damperlab.valves import physical_valves

BLEED = "damper.valves.base_compression.bleed_area"
GAS = "damper.geometry.gas_pressure"
CANDIDATES = ["base_compression", "piston_rebound", "piston_compression", "base_intake", "gas_pressure", "friction",
              "topmount", "aeration"]
NOISE = 0.01  # accelerometer noise rms [m/s^2]


def measure(params, seed: int, with_fv: bool):
    """The virtual rig's tests of one part: a random test, and optionally an F–v ladder target."""
    from damperlab.fv import FVTarget, fv_from_model

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dl.AccuracyWarning)
        tests = [dl.synthesize(params, noise=NOISE, seed=seed)]
    if with_fv:
        tests.append(FVTarget.from_result(fv_from_model(params, "quick"), relative_tolerance=0.03))
    return tests


def coverage(seeds: int, duration: float, candidates: list[str], with_fv: bool, out: str | None = None,
             workers: int | None = 2) -> None:
    """False alarms and z statistics of unchanged parts (see the module notes)."""
    import json
    import math

    import numpy as np
    from scipy import stats

    golden_params, _ = physical_valves(dl.replace(dl.default_parameters(), {"test.duration": duration}))
    flat = flatten(golden_params)
    rows, began = [], time.perf_counter()
    for seed in range(seeds):
        golden = measure(golden_params, 1000 + 2 * seed, with_fv)
        part = measure(golden_params, 1001 + 2 * seed, with_fv)
        result = diagnose(golden, part, golden_params, candidates, noise_floor=white_noise_psd(NOISE, 2000.0),
                          fv_programme=None, workers=workers)
        row = {"seed": seed, "moved": [c.path for c in result.changes if c.moved], "candidates": {}}
        for c in result.changes:
            true = float(flat[c.path])
            g, p = result.golden, result.part
            se_g, se_p = g.se_decades.get(c.path, 0.0), p.se_decades[c.path]
            row["candidates"][c.path] = {
                "identifiable": c.identifiable, "z_change": math.log10(c.part / c.golden) / math.hypot(se_g, se_p),
                "z_golden": math.log10(g.values[c.path] / true) / se_g if se_g else None,
                "z_part": math.log10(p.values[c.path] / true) / se_p, "lower": c.lower, "upper": c.upper}
        rows.append(row)
        print(f"seed {seed}: moved {row['moved'] or 'nothing'}; z change "
              + ", ".join(f"{plain(k)} {v['z_change']:+.2f}" for k, v in row["candidates"].items())
              + f" ({time.perf_counter() - began:.0f} s)", flush=True)
        if out:
            with open(out, "w") as fh:
                json.dump({"duration": duration, "candidates": candidates, "fv": with_fv, "rows": rows}, fh, indent=1)
    k = sum(bool(r["moved"]) for r in rows)
    hi = stats.beta.ppf(0.975, k + 1, seeds - k) if k < seeds else 1.0
    lo = stats.beta.ppf(0.025, k, seeds - k + 1) if k else 0.0
    print(f"false alarms (anything moved): {k}/{seeds} (Clopper-Pearson 95 % [{lo:.0%}, {hi:.0%}])")
    for path in rows[0]["candidates"]:
        for key in ("z_golden", "z_part", "z_change"):
            z = np.array([r["candidates"][path][key] for r in rows if r["candidates"][path][key] is not None])
            if z.size:
                print(f"  {plain(path)} {key}: mean {np.mean(z):+.2f}, rms {np.sqrt(np.mean(z ** 2)):.2f}, "
                      f"|z| > 1.96: {np.count_nonzero(np.abs(z) > 1.96)}/{z.size}")
    pooled = np.array([v["z_change"] for r in rows for v in r["candidates"].values() if v["identifiable"]])
    print(f"  pooled over the identifiable changes: d/se rms {np.sqrt(np.mean(pooled ** 2)):.2f} over {pooled.size}, "
          f"|d/se| > 1.96: {np.count_nonzero(np.abs(pooled) > 1.96)}")
    print(f"{seeds} seeds in {time.perf_counter() - began:.0f} s")


SCREEN_POOL = ("damper.valves.piston_compression.shim_thicknesses[0]", "damper.valves.piston_rebound.shim_thicknesses[1]",
               "damper.valves.base_compression.shim_thicknesses[2]", "damper.valves.base_compression.preload_deflection",
               "damper.valves.piston_rebound.preload_deflection", "damper.valves.piston_compression.preload_deflection",
               "damper.valves.piston_rebound.port_area", "damper.valves.base_intake.shim_thicknesses[0]",
               "damper.geometry.oil_volume", "damper.valves.rod_guide.flow_scale")


def _cpu() -> float:
    """CPU time of this process and its finished worker processes [s]."""
    import os

    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def searched_count(golden_params) -> int:
    """How many parameters the whole screen searches on this set (the schema's list with the default
    candidates, less those the set lets move neither way): the Bonferroni count of its intervals."""
    from damperlab.diagnosis import candidate_parameters
    from damperlab.diagnosis.screening import screened_paths, valid_bounds
    from damperlab.errors import InputError

    paths, _ = screened_paths(golden_params)
    flat, n = leaves(golden_params), 0
    for p in paths:
        try:
            valid_bounds(golden_params, p, float(flat[p]))
            n += 1
        except InputError:
            pass
    return n + len([c for c in candidate_parameters(None, golden_params) if c.path not in paths])


def needed_signature(searched: int, level: float = 0.95, power: float = 0.90) -> float:
    """The signature [noise units] a change needs to be *detectable*: the noncentrality at which the
    one-parameter test at the screen's simultaneous level (Bonferroni over ``searched``) rejects with
    probability ``power``, (z_{1 − (1 − level)/(2 n)} + z_power)²."""
    from scipy import stats

    return float((stats.norm.isf((1.0 - level) / (2 * searched)) + stats.norm.ppf(power)) ** 2)


def detectability(golden_params, part, truth: dict, each: bool = True) -> dict:
    """Each true change's signature on the part's test, before any diagnosis: the sum of squares, in
    noise units, of the change of the noise-free model's residual that this change makes *in the part*
    (the true part's set against the same without this change: another change can mask it, e.g. a
    stiffer piston compression stack that keeps the base valve shut), and of all the part's changes
    against the golden part's true set (``"all"``)."""
    from damperlab.calibration import CalibrationTest
    from damperlab.calibration.free import FreeParameter
    from damperlab.calibration.multitest import MultiProblem

    if not truth:
        return {}
    g = leaves(golden_params)
    test = [CalibrationTest("random1", "random", measurement=part[0], noise_floor=white_noise_psd(NOISE, 2000.0))]
    problem = MultiProblem(test, golden_params, [FreeParameter(p, 0.5 * g[p], 2.0 * g[p], "log10") for p in truth])
    whole = problem.model(dict(truth))
    out = {}
    for path in [*truth, "all"] if each else ["all"]:
        d = whole - problem.model({} if path == "all" else {p: v for p, v in truth.items() if p != path})
        out[path] = float(d @ d)
    return out


def scatter_truth(golden_params, scatter: float, rng) -> dict:
    """A good part with production scatter: every screened parameter and every default candidate
    multiplied by exp(``scatter`` × N(0, 1)), in turn, each kept only when the set accepts it (a
    shim stack's order: equal shims' diameters cannot move)."""
    from damperlab.diagnosis import candidate_parameters
    from damperlab.diagnosis.screening import screened_paths
    from damperlab.errors import ParameterError

    paths, _ = screened_paths(golden_params)
    paths += [c.path for c in candidate_parameters(None, golden_params) if c.path not in paths]
    flat, truth = leaves(golden_params), {}
    for p in paths:
        trial = {**truth, p: float(flat[p]) * float(np.exp(scatter * rng.standard_normal()))}
        try:
            dl.replace(golden_params, trial)
        except ParameterError:
            continue
        truth = trial
    return truth


def screen_parts(parts: int, unchanged: int, duration: float, first_seed: int = 0, out: str | None = None,
                 workers: int | None = 2, auto: bool = False, scatter: float = 0.0, min_change: float = 0.0,
                 reference: float | None = None, cases: list[int] | None = None) -> None:
    """Screen-and-confirm over changed and unchanged parts (see the module notes); ``cases``: only
    these changed cases (each case's part depends on its number alone), then ``unchanged`` parts."""
    import json
    import math

    from damperlab.diagnosis.separation import visibility

    golden_params, _ = physical_valves(dl.replace(dl.default_parameters(), {"test.duration": duration}))
    flat = leaves(golden_params)
    searched = searched_count(golden_params)
    need = needed_signature(searched)
    print(f"{searched} parameters searched; a change is detectable when its signature (the noise-free sum of squares "
          f"by which it moves the part's test in the part, in noise units, from the true sets) is at least {need:.3g}: "
          f"the one-parameter test at the simultaneous 95 % level over {searched} has 90 % power there", flush=True)
    golden = measure(golden_params, 5000, False)
    rows, began, earlier = [], time.perf_counter(), None
    if cases is None:
        cases = list(range(first_seed, first_seed + parts))
    cases = [*cases, *range(first_seed + parts, first_seed + parts + unchanged)]
    for k, case in enumerate(cases):
        rng = np.random.default_rng(case)
        truth, changed = {}, k < len(cases) - unchanged
        if changed:
            for path in rng.choice(SCREEN_POOL, size=1 + int(rng.random() < 0.5), replace=False):
                size = rng.uniform(0.08, 0.20) * rng.choice([-1.0, 1.0])
                truth[str(path)] = float(flat[path]) * (1.0 + size)
        spread = scatter_truth(golden_params, scatter, rng) if scatter > 0 else {}  # every part's scatter
        spread = {p: v for p, v in spread.items() if p not in truth}
        if spread:
            try:
                dl.replace(golden_params, {**spread, **truth})
            except dl.ParameterError:  # the change and the scatter together break a stack's order: no scatter
                spread = {}
        part = measure(dl.replace(golden_params, {**spread, **truth}) if truth or spread else golden_params,
                       5001 + case, False)
        relative = {p: v / flat[p] - 1.0 for p, v in truth.items()}
        if not changed:
            truth, relative = spread, {p: v / flat[p] - 1.0 for p, v in spread.items()}
        sig = detectability(golden_params, part, truth, each=changed)
        row = {"case": case, "changed": changed, "truth": relative, "signature": sig, "needed": need,
               "detectable": {p: sig[p] >= need for p in truth} if changed else {}}
        if changed:
            print(f"case {case}: truth " + ", ".join(
                f"{plain(p)} {100 * v:+.1f} % (signature {sig[p]:.3g}: {'detectable' if sig[p] >= need else 'NOT detectable'})"
                for p, v in relative.items()), flush=True)
        elif truth:
            big = sorted(relative.items(), key=lambda kv: -abs(kv[1]))[:3]
            print(f"case {case}: good part with {100 * scatter:g} % scatter in {len(truth)} parameters (largest "
                  + ", ".join(f"{plain(p)} {100 * v:+.1f} %" for p, v in big) + f"; signature of all {sig['all']:.3g})",
                  flush=True)
        t0, c0 = time.perf_counter(), _cpu()
        result = diagnose(earlier or golden, part, golden_params, noise_floor=white_noise_psd(NOISE, 2000.0),
                          fv_programme=None, workers=workers, screen=None if auto else True, min_change=min_change,
                          scatter=reference)
        earlier = earlier or result  # one golden part: its calibration is made once
        s = result.screen
        row.update(seconds=time.perf_counter() - t0, cpu_seconds=_cpu() - c0, verdict=result.verdict,
                   candidates_moved=[c.path for c in result.changes if c.moved], screened=s is not None)
        if s is None:  # auto: the candidates' fit was consistent, no screen
            row.update(confirmed=False, answer=[], unexplained=False, screen_seconds=0.0, screen_cpu_seconds=0.0,
                       refit_seconds=0.0, runs=0, named=0, found={p: False for p in truth},
                       found_alike={p: False for p in truth}, recovered={p: False for p in truth},
                       explained={p: None for p in truth}, wrong=[])
            print(f"  not screened (the candidates' fit is consistent with noise): {result.verdict} "
                  f"({row['seconds']:.0f} s)", flush=True)
        else:
            top = [r for r in s.ranking if r.rank > 0][:3]
            row.update(confirmed=s.confirmed, answer=[c.path for c in s.moved], unexplained="UNEXPLAINED" in s.verdict,
                       screen_seconds=s.sensitivity_seconds, screen_cpu_seconds=s.sensitivity_cpu_seconds,
                       refit_seconds=sum(e["seconds"] for e in s.rounds), runs=s.runs, rounds=len(s.rounds),
                       named=len(s.moved) + sum(len(s.equivalents.get(c.path, {})) for c in s.moved),
                       top=[r.path for r in top], found={}, found_alike={}, recovered={}, explained={})
            for path, change in relative.items() if changed else ():
                row["found"][path] = any(path == r.path or path in r.group for r in top)
                row["found_alike"][path] = any(path == r.path or path in r.group or path in r.alike for r in top)
                how = s.explains(path)
                c = next((c for c in s.moved if c.path == path or path in s.equivalents.get(c.path, {})), None)
                if how == "equivalent":
                    lower, upper = (s.equivalents[c.path][path][k] for k in ("lower", "upper"))
                else:
                    lower, upper = (c.lower, c.upper) if c is not None else (math.nan, math.nan)
                row["recovered"][path] = bool(how in ("itself", "equivalent") and lower <= change <= upper)
                row["explained"][path] = how
                side = (s.equivalents[c.path][path].get("one_sided", "") if how == "equivalent" else
                        c.one_sided if c is not None else "")
                row.setdefault("one_sided", {})[path] = side
            # a named change the truth does not hold: its interval excludes its true change (0 if unchanged),
            # and it stands for no other true change (one fitting as well, or of its |r| >= 0.95 group)
            stands_in = lambda c: any(p != c.path and (p in s.equivalents.get(c.path, {}) or p in s.groups.get(c.path, {}))
                                      for p in relative)
            row["wrong"] = [c.path for c in s.moved if not c.lower <= relative.get(c.path, 0.0) <= c.upper
                            and not stands_in(c)]
            print(f"  top three {[plain(r.path) for r in top]}; {s.verdict} ({row['seconds']:.0f} s wall, "
                  f"{row['cpu_seconds']:.0f} s CPU; sensitivities {s.runs} runs {row['screen_seconds']:.0f} s wall "
                  f"{row['screen_cpu_seconds']:.0f} s CPU; refits {row['refit_seconds']:.0f} s)", flush=True)
        hidden = [p for p in truth if changed and not row["detectable"][p]]
        if hidden:
            row["visible_in"] = visibility(golden_params, hidden, step={p: relative[p] for p in hidden})
            for p in hidden:
                print(f"  {plain(p)}: not visible in this test; {row['visible_in'][p]}", flush=True)
        rows.append(row)
        if out:
            with open(out, "w") as fh:
                json.dump({"duration": duration, "searched": searched, "needed_signature": need, "scatter": scatter,
                           "min_change": min_change, "reference_scatter": reference, "rows": rows}, fh, indent=1,
                          default=str)
    report(rows, unchanged, scatter, auto)
    print(f"{time.perf_counter() - began:.0f} s in all")


def report(rows: list, unchanged: int, scatter: float = 0.0, auto: bool = False) -> None:
    """The benchmark's figures from its rows (also ``--report FILE`` of an earlier ``--out``)."""
    changed = [r for r in rows if r["changed"]]
    each = [(r, p) for r in changed for p in r["truth"]]
    seen = [(r, p) for r, p in each if r["detectable"][p]]
    hidden = [(r, p) for r, p in each if not r["detectable"][p]]
    if changed:
        print(f"{len(changed)} changed parts, {len(each)} true changes: {len(seen)} detectable, {len(hidden)} not "
              f"(signature below {changed[0]['needed']:.3g})")
        print(f"detectable changes in the screen's top three (itself or its |r| >= 0.95 group): "
              f"{target([r['found'][p] for r, p in seen])}; with the parameters alike at the part's size: "
              f"{target([r['found_alike'][p] for r, p in seen])}")
        print(f"detectable changes recovered (named, itself or a parameter fitting as well, the truth within its "
              f"interval): {target([r['recovered'][p] for r, p in seen])}; of these by a one-sided interval: "
              f"{sum(r['recovered'][p] and bool(r.get('one_sided', {}).get(p)) for r, p in seen)}")
        print(f"detectable changes explained, counting a named change's |r| >= 0.95 group (the combination "
              f"identified, not each one): {target([r['recovered'][p] or r['explained'][p] == 'group' for r, p in seen])}"
              f"; of these by the group alone: {sum(r['explained'][p] == 'group' and not r['recovered'][p] for r, p in seen)}")
        for r, p in hidden:
            print(f"  not detectable: case {r['case']} {plain(p)} {100 * r['truth'][p]:+.1f} % (signature "
                  f"{r['signature'][p]:.3g}); top three {r['found'][p]}, recovered {r['recovered'][p]}; "
                  f"{r.get('visible_in', {}).get(p, '')}")
        print(f"all true changes, detectable or not: top three {interval(sum(r['found'][p] for r, p in each), len(each))}; "
              f"recovered {interval(sum(r['recovered'][p] for r, p in each), len(each))}")
        print(f"changed parts confirmed (consistent with noise): {sum(r['confirmed'] for r in changed)}/{len(changed)}; "
              f"a named change whose interval misses its truth: {sum(bool(r['wrong']) for r in changed)}/{len(changed)} "
              f"parts; parameters named per confirmed answer: median "
              f"{np.median([r['named'] for r in changed if r['confirmed']] or [0]):.0f}")
    good = [r for r in rows if not r["changed"]]
    if good:
        kind = f"good parts with {100 * scatter:g} % scatter in every parameter" if scatter else "unchanged parts"
        alarms = [r for r in good if r["answer"] or r["candidates_moved"]]
        print(f"{kind}: false alarms (anything named moved) {interval(len(alarms), len(good))}: by the screen's "
              f"answer {interval(sum(bool(r['answer']) for r in good), len(good))}, by the candidates' fit (its "
              f"verdict's changes) {sum(bool(r['candidates_moved']) for r in good)}/{len(good)}, of these with its "
              f"discrepancy warning (the part's fit misfit, 'may be compensations') "
              f"{sum(bool(r['candidates_moved']) and 'may be compensations' in r['verdict'] for r in good)}; named a change "
              f"its interval says is not its truth: {sum(bool(r.get('wrong')) for r in good)}/{len(good)}; ended "
              f"UNEXPLAINED: {sum(bool(r.get('unexplained')) for r in good)}/{len(good)}; screened "
              f"{sum(r['screened'] for r in good)}/{len(good)}"
              + (" (only on a discrepancy of the candidates' fit)" if auto else " (always)"))
    done = [r for r in rows if r["screened"]]
    if done:
        wall = np.array([r["screen_seconds"] for r in done])
        cpu = np.array([r["screen_cpu_seconds"] for r in done])
        print(f"screen's sensitivities ({max(r['runs'] for r in done)} runs): wall median {np.median(wall):.0f} s, max "
              f"{wall.max():.0f} s; CPU (both worker processes and this one) median {np.median(cpu):.0f} s, max "
              f"{cpu.max():.0f} s; refits median {np.median([r['refit_seconds'] for r in done]):.0f} s wall")
    print(f"whole diagnosis: wall median {np.median([r['seconds'] for r in rows]):.0f} s, CPU median "
          f"{np.median([r['cpu_seconds'] for r in rows]):.0f} s")


def interval(k: int, n: int) -> str:
    """``k/n`` with its Clopper-Pearson 95 % interval."""
    from scipy import stats

    if not n:
        return "0/0"
    lo = stats.beta.ppf(0.025, k, n - k + 1) if k else 0.0
    hi = stats.beta.ppf(0.975, k + 1, n - k) if k < n else 1.0
    return f"{k}/{n} ({k / n:.0%}, Clopper-Pearson 95 % [{lo:.0%}, {hi:.0%}])"


def target(hits: list) -> str:
    """k of n against the issue's target of at least 90 %."""
    k, n = sum(hits), len(hits)
    return f"{interval(k, n)}: target >= 90 % {'met' if n and k >= 0.9 * n else 'NOT met'}"



UNEXPLAINED = {"LuGre friction (the model's law: tanh)": {"damper.friction.law": "lugre"},
               "gas release on (the model's: off)": {"damper.gas.enabled": True}}


def unexplained(duration: float, workers: int | None = 2) -> None:
    """Parts that differ in something no screened parameter describes (:data:`UNEXPLAINED`), each
    diagnosed with the default candidates and the whole screen: the verdict must be "UNEXPLAINED"."""
    golden_params, _ = physical_valves(dl.replace(dl.default_parameters(), {"test.duration": duration}))
    golden, reference, ok = measure(golden_params, 5000, False), None, 0
    for k, (label, truth) in enumerate(UNEXPLAINED.items()):
        part = measure(dl.replace(golden_params, truth), 7001 + k, False)
        t0 = time.perf_counter()
        result = diagnose(reference or golden, part, golden_params, noise_floor=white_noise_psd(NOISE, 2000.0),
                          fv_programme=None, workers=workers)
        reference = reference or result
        s = result.screen
        ends = s is not None and not s.confirmed and not s.moved and "UNEXPLAINED" in s.verdict
        ok += ends
        print(f"{label}: {'UNEXPLAINED' if ends else 'NOT unexplained'} ({time.perf_counter() - t0:.0f} s): "
              f"{result.verdict}", flush=True)
    print(f"parts no screened parameter describes that end UNEXPLAINED: {ok}/{len(UNEXPLAINED)}")


def case_list(text: str) -> list[int]:
    """``--cases``: comma-separated case numbers and ranges (``8,9,18-19``)."""
    out = []
    for item in text.split(","):
        lo, _, hi = item.strip().partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def plain(path: str) -> str:
    """A short name of a parameter path for the coverage lines."""
    parts = path.split(".")
    return ".".join(parts[-2:]) if len(parts) > 2 else path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="random test length [s]")
    parser.add_argument("--fv", action="store_true", help="add an F-v ladder to each part's tests")
    parser.add_argument("--coverage", type=int, metavar="N", help="N unchanged parts: false alarms and z statistics")
    parser.add_argument("--candidates", default=",".join(CANDIDATES), help="comma-separated candidates (--coverage)")
    parser.add_argument("--out", help="JSON file of the per-seed rows (--coverage, --screen)")
    parser.add_argument("--screen", type=int, metavar="N", help="N changed parts screened and confirmed")
    parser.add_argument("--unchanged", type=int, default=0, metavar="K", help="K unchanged parts too (--screen)")
    parser.add_argument("--first-seed", type=int, default=0, help="first case (--screen)")
    parser.add_argument("--cases", metavar="LIST",
                        help="only these changed cases, e.g. 8,9,18,19 or 23-30 (--screen; replaces N and the "
                             "first seed's range; unchanged parts still follow --first-seed + N)")
    parser.add_argument("--auto", action="store_true",
                        help="screen only when the candidates' fit leaves a discrepancy (the default of diagnose; "
                             "--screen: otherwise always)")
    parser.add_argument("--scatter", type=float, default=0.0, metavar="S",
                        help="the unchanged parts get production scatter: every screened parameter and candidate "
                             "x exp(S N(0,1)) (--screen)")
    parser.add_argument("--reference-scatter", type=float, metavar="S",
                        help="diagnose against good parts' scatter S (relative 1 sigma of every screened parameter "
                             "and candidate: diagnose's scatter=S) instead of noise alone (--screen)")
    parser.add_argument("--min-change", type=float, default=0.0, metavar="F",
                        help="smallest relative change called moved (diagnose's min_change; --screen)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes of the model runs (--screen)")
    parser.add_argument("--report", nargs="+", metavar="FILE", help="print the --screen figures of earlier --out files")
    parser.add_argument("--unexplained", action="store_true",
                        help="parts no screened parameter describes (LuGre friction, gas release): UNEXPLAINED?")
    args = parser.parse_args()
    if args.unexplained:
        return unexplained(args.duration)
    if args.report:
        import json

        data = [json.load(open(f)) for f in args.report]
        rows = [r for d in data for r in d["rows"]]
        return report(rows, sum(not r["changed"] for r in rows), max(d.get("scatter", 0.0) for d in data), args.auto)
    if args.screen is not None:
        return screen_parts(args.screen, args.unchanged, args.duration, args.first_seed, args.out, workers=args.workers,
                            auto=args.auto, scatter=args.scatter, min_change=args.min_change,
                            reference=args.reference_scatter, cases=case_list(args.cases) if args.cases else None)
    if args.coverage:
        return coverage(args.coverage, args.duration, args.candidates.split(","), args.fv, args.out)
    golden_params, _ = physical_valves(dl.replace(dl.default_parameters(), {"test.duration": args.duration}))
    flat = flatten(golden_params)
    part_params = dl.replace(golden_params, {BLEED: 0.8 * flat[BLEED], GAS: 0.85 * flat[GAS]})
    began = time.perf_counter()
    golden = measure(golden_params, 1, args.fv)
    parts = {"moved (bleed -20 %, gas -15 %)": measure(part_params, 2, args.fv),
             "unchanged": measure(golden_params, 3, args.fv)}
    print(f"virtual rig: {time.perf_counter() - began:.1f} s for three parts ({args.duration:g} s random test"
          + (" + F-v ladder" if args.fv else "") + ")")
    for label, part in parts.items():
        began = time.perf_counter()
        result = diagnose(golden, part, golden_params, CANDIDATES, noise_floor=white_noise_psd(NOISE, 2000.0))
        print(f"\n=== {label}: {time.perf_counter() - began:.1f} s (golden fit {result.golden.seconds:.1f} s, "
              f"part fit {result.part.seconds:.1f} s)")
        print(result.summary())


if __name__ == "__main__":
    main()
