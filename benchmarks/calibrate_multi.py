"""The multi-test case of ``benchmarks/calibrate.py --multi``: two random tests and an F–v ladder, known truth.

Truth (virtual rig, thermal model on): rebound-valve flow scale 1.3 and laminar share 0.5
(prior 1.0 and 0.3). Tests: a random test of 1 mm rms at the valve table's reference
temperature (309 K, 0.05 m/s^2 noise), one of 3 mm rms hot (340 K, 0.4 m/s^2 noise), and the
``quick`` F–v ladder at 309 K with 10 N peak-force noise (replayed with the ``quick`` programme it
was made with: commanding the target's reached velocities instead, the default, leaves up to
0.24 σ per point at the truth, from the tester's lag). At 309 K the laminar share has no
effect; at 340 K only its product with the flow scale counts: it is identifiable only jointly.
Prints each value with its joint interval, the truth, the status, and each test's lack of fit;
``--repeats N`` repeats with N noise seeds and counts how often each interval holds the truth.
"""

from __future__ import annotations

import time

import numpy as np

import damperlab as dl
from damperlab.calibration import CalibrationTest, calibrate_tests
from damperlab.fv.quick import fv_peaks
from damperlab.fv.target import FVTarget
from damperlab.spectra import white_noise_psd
from damperlab.synthesize import synthesize

SCALE = "damper.valves.piston_rebound.flow_scale"
SHARE = "damper.valves.piston_rebound.laminar_share"
TRUE = {SCALE: 1.3, SHARE: 0.5}
FORCE_NOISE = 10.0  # N


def make_tests(duration: float, seed: int) -> tuple[list[CalibrationTest], dl.Parameters]:
    """The three tests at the truth (noise seeds from ``seed``) and the prior."""
    prior = dl.replace(dl.default_parameters(), {"damper.thermal.enabled": True})
    truth = dl.replace(prior, TRUE)
    tests = []
    for k, (name, rms, temperature, noise) in enumerate((("small", 0.001, 309.0, 0.05), ("large", 0.003, 340.0, 0.4))):
        p = dl.replace(truth, {"test.initial_temperature": temperature})
        m = synthesize(p, dl.RandomDrive(duration=duration, seed=1 + k, rms=rms), noise=noise, seed=100 * seed + k)
        tests.append(CalibrationTest(name, "random", measurement=m, set={"test.initial_temperature": temperature},
                                     noise_floor=white_noise_psd(noise, m.sample_rate)))
    peaks = fv_peaks(truth, "quick")
    rng = np.random.default_rng(100 * seed + 5)
    n = len(peaks["rebound_force"])
    target = FVTarget(tuple(peaks["rebound_velocity"]), tuple(peaks["rebound_force"] + FORCE_NOISE * rng.standard_normal(n)),
                      (50.0,) * n, tuple(-peaks["compression_velocity"]),
                      tuple(peaks["compression_force"] + FORCE_NOISE * rng.standard_normal(n)), (50.0,) * n,
                      name="quick ladder at the truth")
    tests.append(CalibrationTest("ladder", "fv", target=target, force_noise=FORCE_NOISE, programme="quick"))
    return tests, prior


def multi_case(duration: float = 2.0, repeats: int = 1, workers: int | None = None) -> None:
    """Run the case (see the module notes) ``repeats`` times; print the figures."""
    inside = {name: 0 for name in TRUE}
    for seed in range(repeats):
        tests, prior = make_tests(duration, seed)
        t0 = time.perf_counter()
        result = calibrate_tests(tests, prior, free=[f"{SCALE}:0.5:2", f"{SHARE}:0:1"], truth=TRUE, workers=workers)
        wall = time.perf_counter() - t0
        if seed == 0:
            print(result.summary())
        print(f"seed {seed}: wall {wall:.1f} s, model runs {result.runs[0]['evaluations']}")
        for name, true in TRUE.items():
            lo, hi = result.intervals[name]
            inside[name] += lo <= true <= hi
            print(f"  {name} = {result.values[name]:.4f} [{lo:.4f}, {hi:.4f}] truth {true:g} "
                  f"({result.status[name]}; alone: "
                  + ", ".join(f"{t} {'yes' if v else 'no'}" for t, v in result.identifiability[name]['per_test'].items())
                  + ")")
        print("  lack of fit: " + "; ".join(f"{t}: {v['verdict']}" for t, v in result.lack_of_fit.items()))
    if repeats > 1:
        print("truth inside the 95 % joint interval: " + ", ".join(f"{n}: {k}/{repeats}" for n, k in inside.items()))
