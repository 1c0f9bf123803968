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

Run: ``.venv/bin/python benchmarks/diagnose.py [--duration S] [--fv]`` (a script, not a test).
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="random test length [s]")
    parser.add_argument("--fv", action="store_true", help="add an F-v ladder to each part's tests")
    args = parser.parse_args()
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
