"""``damperlab diagnose``: which physical parameters of a production part moved from the golden part's.

Calibrates the golden part's test (``--golden``, from ``--params``/``--set`` with the
candidates and ``--golden-free`` free), then the production part's (``--part``) from
the golden result with the candidates (``--candidate``) free, and prints the verdict and every
candidate's change with its simultaneous interval. Writes into ``--out``: ``diagnosis.json``,
``golden_parameters.toml``, ``part_parameters.toml``, the two calibrations (``golden/``,
``part/``) and the figures ``diagnosis_*.png``.
"""

from __future__ import annotations

import argparse

from ..diagnosis import DEFAULT_CANDIDATES, MAX_CORRELATION, OTHER_ALIASES, VALVES, diagnose
from ..errors import InputError
from ..spectra import white_noise_psd
from ._common import (add_measurement_options, add_output_options, add_parameter_options, output_dir,
                      parameters_from_args, read_measurement_from_args, replayed_channel)
from .calibrate import band_from_args


def register(subparsers) -> None:
    """Add the ``diagnose`` command."""
    parser = subparsers.add_parser(
        "diagnose", help="which physical parameters of a production part moved from the golden part's",
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--golden", metavar="FILE", action="append", required=True,
                        help="measurement file of the golden part (random test on the rig)")
    parser.add_argument("--part", metavar="FILE", action="append", required=True,
                        help="measurement file of the production part (the same test)")
    parser.add_argument("--candidate", metavar="NAME|PATH[:LO:HI[:log]]", action="append", default=[],
                        help="parameter that may have moved (repeatable): a valve name ("
                             + ", ".join(VALVES) + ": its bleed area, or flow scale for a table), "
                             + ", ".join(OTHER_ALIASES) + ", or a dotted path (bounds x0.5-x2 of its value, log) "
                             f"or PATH:LO:HI[:log]; default {', '.join(DEFAULT_CANDIDATES)}")
    parser.add_argument("--golden-free", metavar="NAME|PATH[:LO:HI[:log]]", action="append", default=[],
                        help="free parameter of the golden calibration besides the candidates (repeatable), "
                             "e.g. table3 (the rig's four of the paper's Table 3, their bounds); they stay at the "
                             "golden values for the part (same rig)")
    parser.add_argument("--level", type=float, default=0.95,
                        help="simultaneous confidence level of the change intervals (Bonferroni over the candidates)")
    parser.add_argument("--min-change", type=float, default=0.0, metavar="FRACTION",
                        help="smallest relative change called moved, e.g. 0.05 for 5 %%")
    parser.add_argument("--max-correlation", type=float, default=MAX_CORRELATION, metavar="R",
                        help="|correlation| from which two candidates are reported as not told apart")
    parser.add_argument("--band", nargs="+", default=["0:500"], metavar="LOW:HIGH",
                        help="frequency band of the residual [Hz]")
    parser.add_argument("--method", choices=("trf", "lm", "gd", "nm"), default="trf", help="optimiser of both fits")
    parser.add_argument("--noise-rms", type=float, metavar="RMS",
                        help="accelerometer noise rms [m/s^2] of both tests (the noise floor of the fits; "
                             "intervals by the noise bootstrap)")
    parser.add_argument("--noise-floor", type=float, default=0.0, metavar="PSD",
                        help="the same as a white PSD [(m/s^2)^2/Hz]")
    parser.add_argument("--discard", type=float, default=0.5, metavar="S", help="initial time left out of the spectra [s]")
    parser.add_argument("--no-fv", action="store_true", help="skip the model F-v overlay")
    parser.add_argument("--workers", type=int, metavar="N", help="processes for the Jacobians (default min(2, cores))")
    add_output_options(parser, "diagnosis")
    add_parameter_options(parser)
    add_measurement_options(parser, drive=True)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Diagnose as selected by ``args``; write results and figures; return the exit code."""
    if len(args.golden) != 1 or len(args.part) != 1:
        raise InputError(f"--golden given {len(args.golden)} times, --part {len(args.part)} times: "
                         "one random test per part for now")
    for option, value in (("--level", args.level), ("--min-change", args.min_change)):
        if not 0 <= value < 1 or (option == "--level" and value == 0):
            raise InputError(f"{option} {value!r}: expected a fraction in {'(0, 1)' if option == '--level' else '[0, 1)'}")
    params = parameters_from_args(args)
    golden = [read_measurement_from_args(args, path) for path in args.golden]
    part = [read_measurement_from_args(args, path) for path in args.part]
    drive_channel = replayed_channel(args, golden[0])
    noise_floor = args.noise_floor
    if args.noise_rms is not None:
        if args.noise_floor:
            raise InputError("give --noise-floor or --noise-rms, not both")
        noise_floor = white_noise_psd(args.noise_rms, golden[0].sample_rate)
    out = output_dir(args.out)
    result = diagnose(golden, part, params, args.candidate or None, golden_free=args.golden_free or None,
                      level=args.level, min_change=args.min_change, max_correlation=args.max_correlation,
                      fv_programme=None if args.no_fv else "quick", band=band_from_args(args.band),
                      method=args.method, noise_floor=noise_floor, discard=args.discard, workers=args.workers,
                      drive_channel=drive_channel, progress=not args.no_progress)
    paths = list(result.save(out).values())
    if not args.no_figures:
        from ..plotting.diagnosis import diagnosis_figures

        paths += diagnosis_figures(result, out)
    print(result.summary())
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
