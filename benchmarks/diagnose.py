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

Run: ``.venv/bin/python benchmarks/diagnose.py [--duration S] [--fv] [--coverage N [--candidates A,B,..]]``
(a script, not a test).
"""

from __future__ import annotations

import argparse
import time
import warnings

import damperlab as dl
from damperlab.diagnosis import diagnose
from damperlab.parameters import flatten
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
    parser.add_argument("--out", help="JSON file of the per-seed rows (--coverage)")
    args = parser.parse_args()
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
