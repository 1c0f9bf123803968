"""Benchmark: 4-parameter second-order calibration of a 10 s synthetic test (target: <= 30 s on 2 cores).

The virtual rig makes a 10 s random test at hidden "true" Table 3 values (c_TM = 20 N s/m,
Cd_sv = 0.45, zeta_v = 1.2, A_L = 1e-11 m^2) with 0.01 m/s^2 rms accelerometer noise; the
calibration starts from the paper's Table 3 estimates (the default parameter set) and uses the
default settings: bounded trust-region Levenberg-Marquardt (scipy "trf"), forward-difference
Jacobian with the columns run on 2 worker processes. Prints wall time, iterations, model runs,
the time of one model run and of one Jacobian, and the estimate; with ``--noise-floor`` the
calibration is told the sensor's noise floor (2·rms²/fs, as from a datasheet) as well.

Run: ``.venv/bin/python benchmarks/calibrate.py [--noise-floor]`` (a script, not a test).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import damperlab as dl
from damperlab.calibration import calibrate
from damperlab.spectra import white_noise_psd
from damperlab.synthesize import synthesize

TRUTH = {"damper.topmount.damping": 20.0, "rig.servo_valve.discharge_coefficient": 0.45,
         "rig.servo_valve.damping_ratio": 1.2, "rig.actuator.leakage_area": 1e-11}


def run_times(log) -> tuple[list[float], list[float]]:
    """Wall times [s] of the single model runs and of the finite-difference batches, from the run log."""
    single, batches, previous = [], [], 0.0
    for i, entry in enumerate(log):
        last_of_batch = i + 1 == len(log) or log[i + 1]["purpose"] != "jacobian"
        if entry["purpose"] == "point":
            single.append(entry["elapsed"] - previous)
        elif last_of_batch:
            batches.append(entry["elapsed"] - previous)
        if entry["purpose"] == "point" or last_of_batch:
            previous = entry["elapsed"]
    return single, batches


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="test length [s]")
    parser.add_argument("--noise", type=float, default=0.01, help="accelerometer noise rms [m/s^2]")
    parser.add_argument("--workers", type=int, default=None, help="Jacobian processes (default min(2, cores))")
    parser.add_argument("--noise-floor", action="store_true", help="give the calibration the sensor's noise floor")
    args = parser.parse_args()

    params = dl.default_parameters()
    truth = dl.replace(params, TRUTH, source="benchmark truth")
    drive = dl.RandomDrive(duration=args.duration, seed=7)
    t0 = time.perf_counter()
    measurement = synthesize(truth, drive, noise=args.noise, seed=1)
    synth_time = time.perf_counter() - t0
    print(f"synthesized a {args.duration:g} s test in {synth_time:.1f} s (includes loading the compiled model)")

    t0 = time.perf_counter()
    floor = white_noise_psd(args.noise, params.test.output_rate) if args.noise_floor else 0.0
    print(f"noise floor given to the calibration: {floor:.3g} (m/s^2)^2/Hz")
    result = calibrate(measurement, params, method="lm", workers=args.workers, noise_floor=floor)
    wall = time.perf_counter() - t0
    run = result.runs[0]
    single, batches = run_times(result.evaluations["lm"])
    print(f"wall time {wall:.1f} s (optimiser {run['wall_time']:.1f} s + 2 runs for the time series), "
          f"iterations {run['iterations']}, model runs {run['evaluations']}, status: {run['status']}")
    print(f"one model run in this process: median {np.median(single):.2f} s ({len(single)} runs); one "
          f"Jacobian ({len(result.free)} forward-difference runs on the worker processes): median "
          f"{np.median(batches):.2f} s ({len(batches)} Jacobians)")
    print(result.summary())


if __name__ == "__main__":
    main()
