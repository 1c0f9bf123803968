"""The tolerance Monte Carlo's solver settings, lever by lever: work per part and what each moves.

For the first ``--parts`` toleranced parts of the page's default tolerances (seed 0, 2 s window,
as ``damperlab app`` runs them), each part's random test and F–v ladder under:

- session 10's settings (``esdirk3`` at 2 substeps after the test's 0.5 s of settling; the
  ``montecarlo`` ladder with ``steps_per_cycle`` 500 and simulate's Newton tolerance 1e-4),
- each of this session's levers alone (the random test's settling at
  :data:`~damperlab.app.montecarlo.MC_SETTLE_TIME`; the ladder at 1 substep everywhere; the
  ladder's Newton tolerance 3e-4), and all of them (the settings of
  :func:`~damperlab.app.montecarlo.part_response` now).

Printed per setting: the solver's work per part (model evaluations in the Newton iterations,
Newton-matrix factorisations, steps: :func:`damperlab.solver.integrate`'s counters, the same on
any machine), CPU time per part (the fastest of ``--rounds`` alternated rounds, in this
process), and the largest change against session 10's of the levels [dB re the nominal design's
run with the same settings] and of the normalised F–v deviations (deviation / tolerance, whose
change is that of the margins). The fine reference of ``benchmarks/app_latency.py
--mc-accuracy`` is the other check.

Usage: python benchmarks/mc_levers.py [--parts 24] [--rounds 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np

import damperlab as dl
import damperlab.solver as solver
from damperlab.app import controls as ctl
from damperlab.app import montecarlo as mc
from damperlab.app.engine import BANDS, Evaluator
from damperlab.fv.programme import load_programme
from damperlab.fv.quick import compare_peaks, fv_peaks
from damperlab.parameters import flatten, replace
from damperlab.spectra import band_rms, welch_psd

COUNTS = np.zeros(6, dtype=np.int64)  # evaluations, Jacobians, halvings, redone intervals, factorisations, steps


def counting(integrate):
    def wrapped(*args, stats=None, **kwargs):
        mine = np.zeros(6, dtype=np.int64)
        out = integrate(*args, stats=mine, **kwargs)
        COUNTS[:] += mine
        if stats is not None:
            stats[:min(len(stats), 6)] += mine[:len(stats)]
        return out
    return wrapped


def settings() -> dict:
    now = load_programme(mc.MC_PROGRAMME)
    before = dataclasses.replace(now, steps_per_cycle=500, newton_tol=0.0)
    return {"session 10": (0.5, before), f"random test settling {mc.MC_SETTLE_TIME:g} s": (mc.MC_SETTLE_TIME, before),
            "ladder at 1 substep": (0.5, dataclasses.replace(before, steps_per_cycle=now.steps_per_cycle)),
            f"ladder Newton tolerance {now.newton_tol:g}": (0.5, dataclasses.replace(before, newton_tol=now.newton_tol)),
            "all (now)": (mc.MC_SETTLE_TIME, now)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", type=int, default=24)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    solver.integrate = counting(solver.integrate)  # simulate looks it up at each call
    params = dl.default_parameters()
    target = Evaluator(params, parallel=False).target
    tolerances = {c["path"]: {"tolerance": c["tolerance"], "distribution": c["distribution"]}
                  for c in ctl.describe(params) if c["group"] != "Drive"}
    names, delta = mc.sample(params, tolerances, args.parts, 0)
    flat = flatten(params)
    parts = [params] + [replace(params, {p: flat[p] * (1.0 + d) for p, d in zip(names, row)}, source="lever")
                        for row in delta]
    base = dl.RandomDrive.from_test(params.test)
    drive = dl.RandomDrive(duration=mc.DEFAULT_DURATION, rms=base.rms, band=base.band, seed=base.seed)
    options = {k: v for k, v in mc.random_test_options(params).items() if k != "settle_time"}
    cases = settings()
    work = {name: {} for name in cases}
    cpu = {name: {"random test": [], "F-v ladder": []} for name in cases}
    out = {}
    for r in range(args.rounds):
        for name, (settle, ladder) in (list(cases.items()) if r % 2 == 0 else list(cases.items())[::-1]):
            levels, normalised, spent = [], [], {"random test": 0.0, "F-v ladder": 0.0}
            counts = {"random test": np.zeros(6, np.int64), "F-v ladder": np.zeros(6, np.int64)}
            for i, part in enumerate(parts):
                COUNTS[:] = 0
                c = time.thread_time()
                acc = dl.simulate(part, drive, settle_time=settle, **options)["rod_acceleration"]
                c1 = time.thread_time()
                counts["random test"] += COUNTS * (i > 0)
                COUNTS[:] = 0
                peaks = fv_peaks(part, ladder, method=mc.MC_LADDER_METHOD)
                c2 = time.thread_time()
                counts["F-v ladder"] += COUNTS * (i > 0)
                if i:
                    spent["random test"] += c1 - c
                    spent["F-v ladder"] += c2 - c1
                f, psd = welch_psd(acc, part.test.output_rate)
                levels.append(band_rms(f, psd, [(lo, hi) for _, lo, hi in BANDS]))
                normalised.append([row["normalised"] for row in compare_peaks(peaks, target)])
            for key in spent:
                cpu[name][key].append(spent[key] / args.parts)
            work[name] = {key: value / args.parts for key, value in counts.items()}
            levels = np.asarray(levels)
            out[name] = (20 * np.log10(levels[1:] / levels[0]), np.asarray(normalised)[1:])
            print(f"  round {r + 1}: {name} (load average {os.getloadavg()[0]:.1f})", flush=True)
    ref_levels, ref_norm = out["session 10"]
    print(f"{args.parts} toleranced parts of the paper's damper ({mc.DEFAULT_DURATION:g} s window), per part; CPU the "
          f"fastest of {args.rounds} alternated rounds in this process; changes against session 10's settings:")
    for name in cases:
        lv, nm = out[name]
        parts_text = []
        for key in ("random test", "F-v ladder"):
            w = work[name][key]
            parts_text.append(f"{key} {w[0]:,.0f} evaluations, {w[4]:,.0f} LUs, {w[5]:,.0f} steps, "
                              f"{min(cpu[name][key]) * 1e3:.1f} ms CPU")
        total = work[name]["random test"][0] + work[name]["F-v ladder"][0]
        print(f"  {name}: {'; '.join(parts_text)}; {total:,.0f} evaluations in all; levels moved at most "
              f"{np.max(np.abs(lv - ref_levels)):.4f} dB, normalised F-v deviations {np.max(np.abs(nm - ref_norm)):.1e}")


if __name__ == "__main__":
    main()
