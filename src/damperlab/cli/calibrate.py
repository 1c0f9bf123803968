"""``damperlab calibrate``: fit free parameters to a measured rod-acceleration spectrum (paper section 3).

Writes into ``--out``: ``calibrated.toml`` (use it with ``--params`` in any command),
``calibration.json`` (values, intervals, correlation, fit, lack-of-fit verdict, method table,
histories), ``calibration_signals.nc`` and the figures ``calibration_*.png``; prints the
summary. A model discrepancy found by the lack-of-fit test is printed as a warning (also on
stderr); the exit code stays 0, as the files are still written.

Several tests in one problem (:func:`damperlab.calibrate_tests`): repeat ``--measurement``
(random tests), add ``--target`` (F–v ladder targets), or give ``--problem FILE.toml`` for the
full form (tests, weights, per-test settings, free and per-test parameters; keys in
:mod:`damperlab.calibration.problemfile`). It writes ``calibrated.toml``,
``calibration_multi.json``, ``calibrated@<test>.toml`` and ``calibration_multi_*.png``.
"""

from __future__ import annotations

import argparse
import sys

from ..calibration import METHODS, calibrate
from ..calibration.evaluation import JACOBIANS
from ..calibration.free import FreeParameter
from ..calibration.calibrate import FITTED_BY
from ..calibration.exact import UNCERTAINTY_JACOBIANS
from ..calibration.uncertainty import COVARIANCES
from ..errors import InputError
from ..parameters.provenance import with_run
from ..spectra import white_noise_psd
from ._common import seed, warn
from ._common import (add_measurement_options, add_output_options, add_parameter_options, output_dir,
                      parameters_from_args, parse_band, read_measurement_from_args, replayed_channel)
from .synthesize import parse_assignments


def band_from_args(items: list[str]) -> tuple[float, float]:
    """``--band LOW:HIGH`` (or the deprecated ``--band LOW HIGH``) as (low, high) [Hz]."""
    text = ":".join(items) if len(items) == 2 and ":" not in "".join(items) else " ".join(items)
    low, high, _ = parse_band(text, weight=False)
    return low, high


def register(subparsers) -> None:
    """Add the ``calibrate`` command."""
    parser = subparsers.add_parser(
        "calibrate", help="calibrate the model to a measured (or synthetic) rod-acceleration spectrum",
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--measurement", metavar="FILE", action="append", default=[],
                        help="measurement file (CSV, MAT, HDF5, netCDF, TDMS, RPC-III, LVM, MDF4, UFF 58); "
                             "map its columns with --channel; repeat it for a multi-test calibration (one random "
                             "test each)")
    parser.add_argument("--target", metavar="FILE", action="append", default=[],
                        help="F-v target (CSV, TOML, or a saved F-v result .json/.nc) added as an F-v ladder test "
                             "(repeatable): a multi-test calibration")
    parser.add_argument("--sine", metavar="FILE", action="append", default=[],
                        help="rig measurement with a sine drive, added as a sine test (harmonics of the rod "
                             "acceleration; needs --noise-rms or --noise-floor; repeatable): a multi-test calibration")
    parser.add_argument("--problem", metavar="FILE.toml",
                        help="multi-test problem file: tests, weights, per-test settings, free and per-test "
                             "parameters (keys in the README); its keys win over the options")
    parser.add_argument("--per-test", metavar="PATH", action="append", default=[],
                        help="free parameter with one unknown per test, named PATH@TEST (multi-test; repeatable)")
    parser.add_argument("--fv-programme", metavar="NAME|FILE",
                        help="F-v programme the --target ladders were measured with (preset name or TOML file; "
                             "default: the quick preset at the target's velocities and strokes, which commands "
                             "the velocities the target reached)")
    parser.add_argument("--force-noise", type=float, metavar="N",
                        help="1-sigma noise of the --target peak forces [N] (default: residuals scaled by the "
                             "target's tolerance)")
    parser.add_argument("--free", metavar="PATH[:LO:HI[:log]]", action="append", default=[],
                        help="free parameter with bounds, e.g. damper.topmount.damping:0.5:50 or "
                             "rig.actuator.leakage_area:1e-13:1e-9:log; a bare Table 3 path takes its Table 3 "
                             "bounds (repeatable; default: the four Table 3 parameters)")
    parser.add_argument("--method", choices=(*METHODS, "compare"), default="lm",
                        help="lm: Levenberg-Marquardt (MINPACK, sin-transformed bounds), trf: bounded trust-region "
                             "reflective, gd: first-order, nm: derivative-free, compare: all four")
    parser.add_argument("--start", metavar="PATH=VALUE", action="append", default=[],
                        help="start value of a free parameter (default: the parameter set's value)")
    parser.add_argument("--multistart", type=int, default=1, metavar="N",
                        help="number of starts (the first is the given start, the others a Latin hypercube)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the multi-start sample")
    parser.add_argument("--band", nargs="+", default=["0:500"], metavar="LOW:HIGH",
                        help="frequency band of the residual [Hz] (the old form '--band LOW HIGH' still works)")
    parser.add_argument("--discard", type=float, default=0.5, metavar="S",
                        help="initial time left out of the spectra [s]")
    parser.add_argument("--noise-floor", type=float, default=0.0, metavar="PSD",
                        help="white accelerometer noise PSD added to the model's [(m/s^2)^2/Hz]")
    parser.add_argument("--noise-rms", type=float, metavar="RMS",
                        help="the same given as the noise rms [m/s^2] at the measurement's rate (2 rms^2/fs)")
    parser.add_argument("--max-iterations", type=int, metavar="N", help="iteration limit of each method")
    parser.add_argument("--covariance", choices=COVARIANCES, default="auto",
                        help="intervals: noise bootstrap (needs --noise-rms/--noise-floor), sandwich with correlated "
                             "bins (robust), HC3 with independent bins, or sigma^2 (J'J)^-1 (classical); auto: "
                             "bootstrap if the noise floor is given, else robust")
    parser.add_argument("--workers", type=int, metavar="N", help="processes for the Jacobian (default min(2, cores))")
    parser.add_argument("--jacobian", choices=JACOBIANS, default="fd",
                        help="the optimiser's Jacobian: forward differences (fd, default) or exact by forward "
                             "sensitivities (sensitivity; where it does not apply, forward differences, said in "
                             "the result's jacobian_check)")
    parser.add_argument("--uncertainty-jacobian", choices=UNCERTAINTY_JACOBIANS, default="central",
                        help="the Jacobian at the estimate of the intervals and identifiability checks: central "
                             "differences (central, default; 2n runs, half-width 1 %% of each range) or exact "
                             "(sensitivity: one run; local, so it sees a kink's slope where the response has one; "
                             "where it does not apply, central, said in the result's jacobian_check)")
    add_output_options(parser, "calibration")
    add_parameter_options(parser)
    add_measurement_options(parser, drive=True)
    parser.set_defaults(func=run, option_defaults={name: parser.get_default(name) for name in PROBLEM_OPTIONS})


PROBLEM_OPTIONS = ("method", "covariance", "multistart", "seed", "max_iterations", "jacobian", "uncertainty_jacobian")
"""The options a ``--problem`` file's keys of the same names override (a command-line value it overrides is warned)."""


def run(args: argparse.Namespace) -> int:
    """Calibrate as selected by ``args``; write results and figures; return the exit code."""
    if args.problem or args.target or args.sine or len(args.measurement) > 1:
        from .calibrate_multi import run_multi

        return run_multi(args)
    if not args.measurement:
        raise InputError("calibrate needs --measurement FILE (or several, --target, or --problem FILE.toml)")
    if args.per_test or args.force_noise is not None:
        raise InputError("--per-test and --force-noise need a multi-test calibration (several --measurement, "
                         "--target or --problem)")
    free = [FreeParameter.parse(spec) for spec in args.free] or None
    start = parse_assignments(args.start, "--start")
    params = parameters_from_args(args)
    out = output_dir(args.out)
    bar = None
    if not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(desc="damperlab calibrate", unit="run", file=sys.stderr, leave=False)

    current = []

    def progress(method, evaluations, best_cost):
        if current != [method]:  # each method of --method compare counts its own model runs
            current[:] = [method]
            bar.reset()
            bar.set_description(f"damperlab calibrate ({method})", refresh=False)
        bar.set_postfix_str(f"best cost {best_cost:.4g}", refresh=False)
        bar.update(evaluations - bar.n)

    measurement = read_measurement_from_args(args, args.measurement[0])
    drive_channel = replayed_channel(args, measurement)
    noise_floor = args.noise_floor
    if args.noise_rms is not None:
        if args.noise_floor:
            raise InputError("give --noise-floor or --noise-rms, not both")
        noise_floor = white_noise_psd(args.noise_rms, measurement.sample_rate)
    try:
        result = calibrate(measurement, params, free, args.method, band_from_args(args.band), start=start,
                           multistart=args.multistart, seed=args.seed, discard=args.discard,
                           max_iterations=args.max_iterations, covariance=args.covariance, workers=args.workers,
                           noise_floor=noise_floor, drive_channel=drive_channel, jacobian=args.jacobian,
                           uncertainty_jacobian=args.uncertainty_jacobian,
                           progress=progress if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    result.parameters = with_run(result.parameters, out, FITTED_BY, params)  # the run folder, which the API does not know
    paths = list(result.save(out).values())
    if not args.no_figures:
        from ..plotting.calibration import calibration_figures

        paths += calibration_figures(result, out)
    print(result.summary())
    print("wrote " + ", ".join(str(p) for p in paths))
    if result.trustworthy is False:
        warn(result.lack_of_fit["message"], "damperlab calibrate: WARNING")
    jacobian_notes(result.fit)
    return 0


def jacobian_notes(fit: dict) -> None:
    """Print a NOTE for each exact Jacobian asked for that did not apply (one test or several)."""
    for key in ("exact_jacobian_refused", "uncertainty_jacobian_refused"):
        if key in fit["jacobian_check"]:
            warn(fit["jacobian_check"][key], "damperlab calibrate: NOTE")
