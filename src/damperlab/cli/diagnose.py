"""``damperlab diagnose``: which physical parameters of a production part moved from the golden part's.

Calibrates the golden part's tests (random tests ``--golden``, F–v ladders ``--golden-fv``;
all in one calibration, from ``--params``/``--set`` with the candidates and ``--golden-free``
free), then the production part's (``--part``, ``--part-fv``) from the golden result with the
candidates (``--candidate``) free, and prints the verdict and every
candidate's change with its simultaneous interval. When the part's fit leaves a model
discrepancy (or with ``--screen``) it screens every parameter a production part can change
and confirms the ``--screen-top`` best by a refit (``screen/``). Writes into ``--out``: ``diagnosis.json``,
``golden_parameters.toml``, ``part_parameters.toml``, the two calibrations (``golden/``,
``part/``) and the figures ``diagnosis_*.png``. A noise rms applies to every random test.
"""

from __future__ import annotations

import argparse

from ..calibration.evaluation import JACOBIANS
from ..diagnosis import DEFAULT_CANDIDATES, MAX_CORRELATION, OTHER_ALIASES, VALVES, diagnose
from ..errors import InputError
from ..spectra import white_noise_psd
from ._common import (add_measurement_options, add_output_options, add_parameter_options, output_dir,
                      parameters_from_args, read_measurement_from_args, replayed_channel, warn)
from .calibrate import band_from_args


def register(subparsers) -> None:
    """Add the ``diagnose`` command."""
    parser = subparsers.add_parser(
        "diagnose", help="which physical parameters of a production part moved from the golden part's",
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--golden", metavar="FILE", action="append", default=[],
                        help="random-test measurement file of the golden part (repeatable)")
    parser.add_argument("--part", metavar="FILE", action="append", default=[],
                        help="random-test measurement file of the production part (repeatable)")
    parser.add_argument("--golden-fv", metavar="FILE", action="append", default=[],
                        help="F-v ladder of the golden part: a target file as for 'fv --target' (specification "
                             ".csv/.toml or the fv.json of 'damperlab fv --measurement' on dyno records; repeatable)")
    parser.add_argument("--part-fv", metavar="FILE", action="append", default=[],
                        help="F-v ladder of the production part (as --golden-fv)")
    parser.add_argument("--force-noise", type=float, metavar="N",
                        help="1-sigma noise of a measured peak force [N] (default: F-v residuals scaled by the "
                             "target's tolerance)")
    parser.add_argument("--tolerance", type=float, default=0.1, metavar="FRACTION",
                        help="F-v tolerance where a target file gives none, as a fraction of the force")
    parser.add_argument("--candidate", metavar="NAME|PATH[:LO:HI[:log]]", action="append", default=[],
                        help="parameter that may have moved (repeatable): a valve name ("
                             + ", ".join(VALVES) + ": its bleed area, or flow scale for a table), "
                             + ", ".join(OTHER_ALIASES) + ", or a dotted path (bounds x0.5-x2 of its value, log) "
                             f"or PATH:LO:HI[:log]; default {', '.join(DEFAULT_CANDIDATES)}")
    parser.add_argument("--golden-free", metavar="NAME|PATH[:LO:HI[:log]]", action="append", default=[],
                        help="free parameter of the golden calibration besides the candidates (repeatable), "
                             "e.g. table3 (the rig's four of the paper's Table 3, their bounds); they stay at the "
                             "golden values for the part (same rig)")
    parser.add_argument("--part-free", metavar="NAME|PATH[:LO:HI[:log]]", action="append", default=[],
                        help="free parameter of the part's calibration besides the candidates (repeatable), re-estimated "
                             "for the part (e.g. table3 when the rig may have drifted); not reported as a change")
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
    parser.add_argument("--no-fv", action="store_true", help="skip the model F-v overlay (and the screen's F-v "
                                                             "separation of parameters the tests cannot tell apart)")
    screen = parser.add_mutually_exclusive_group()
    screen.add_argument("--screen", action="store_true", default=None,
                        help="screen every parameter a production part can change and confirm the best by a refit "
                             "(default: when the part's fit leaves a model discrepancy)")
    screen.add_argument("--no-screen", dest="screen", action="store_false", help="never screen")
    parser.add_argument("--screen-top", type=int, default=3, metavar="N",
                        help="best-ranked parameters of the screen's confirming refit (besides the moved candidates)")
    parser.add_argument("--screen-rig", action="store_true", help="screen the rig's parameters too")
    parser.add_argument("--scatter", metavar="FRACTION|PATH=FRACTION", action="append", default=[],
                        help="production scatter of good parts as the reference (relative 1 sigma): one fraction for "
                             "every screened parameter and candidate, or PATH=FRACTION (repeatable); a good part then "
                             "passes as good, a part outside the scatter is still found")
    parser.add_argument("--workers", type=int, metavar="N", help="processes for the Jacobians (default min(2, cores))")
    parser.add_argument("--jacobian", choices=JACOBIANS, default="fd",
                        help="the optimiser's Jacobian in every fit (golden, part, the screen's refits): forward "
                             "differences (fd, default) or exact by forward sensitivities (sensitivity; where it does "
                             "not apply, forward differences, said in the summary and diagnosis.json)")
    add_output_options(parser, "diagnosis")
    add_parameter_options(parser)
    add_measurement_options(parser, drive=True)
    parser.set_defaults(func=run)


def scatter_from_args(items: list[str]):
    """``--scatter`` values: None, a fraction for every parameter, or {path: fraction}."""
    if not items:
        return None

    def number(text: str, item: str) -> float:
        try:
            return float(text)
        except ValueError:
            raise InputError(f"--scatter {item!r}: expected FRACTION or PATH=FRACTION (e.g. 0.01)") from None

    if len(items) == 1 and "=" not in items[0]:
        return number(items[0], items[0])
    out = {}
    for item in items:
        path, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"--scatter {item!r}: give one FRACTION for all, or PATH=FRACTION for each")
        if not path.strip():
            raise InputError(f"--scatter {item!r}: expected PATH=FRACTION, the path is empty")
        if path.strip() in out:
            raise InputError(f"--scatter {item!r}: {path.strip()} is given twice (once is its 1-sigma scatter)")
        out[path.strip()] = number(value, item)
    return out


def run(args: argparse.Namespace) -> int:
    """Diagnose as selected by ``args``; write results and figures; return the exit code."""
    from ..fv import load_target

    for label in ("golden", "part"):
        if not getattr(args, label) and not getattr(args, f"{label}_fv"):
            raise InputError(f"no test of the {label} part: give --{label} FILE (random test) and/or "
                             f"--{label}-fv FILE (F-v ladder)")
    for option, value in (("--level", args.level), ("--min-change", args.min_change)):
        if not 0 <= value < 1 or (option == "--level" and value == 0):
            raise InputError(f"{option} {value!r}: expected a fraction in {'(0, 1)' if option == '--level' else '[0, 1)'}")
    params = parameters_from_args(args)
    golden = [read_measurement_from_args(args, path) for path in args.golden]
    part = [read_measurement_from_args(args, path) for path in args.part]
    random = golden + part
    drive_channel = replayed_channel(args, random[0]) if random else None
    noise_floor = args.noise_floor
    if args.noise_rms is not None:
        if args.noise_floor:
            raise InputError("give --noise-floor or --noise-rms, not both")
        rates = {float(m.sample_rate) for m in random}
        if len(rates) > 1:  # one white-noise rms is a different PSD level at each rate
            listed = ", ".join(f"{path}: {m.sample_rate:g} Hz" for path, m in zip(args.golden + args.part, random))
            raise InputError(f"--noise-rms {args.noise_rms:g}: the random tests have different sample rates "
                             f"({listed}); give --noise-floor [(m/s^2)^2/Hz] or tests at one rate")
        noise_floor = white_noise_psd(args.noise_rms, random[0].sample_rate) if random else 0.0
    golden += [load_target(path, relative_tolerance=args.tolerance) for path in args.golden_fv]
    part += [load_target(path, relative_tolerance=args.tolerance) for path in args.part_fv]
    out = output_dir(args.out)
    result = diagnose(golden, part, params, args.candidate or None, golden_free=args.golden_free or None,
                      part_free=args.part_free or None,
                      level=args.level, min_change=args.min_change, max_correlation=args.max_correlation,
                      fv_programme=None if args.no_fv else "quick", band=band_from_args(args.band),
                      method=args.method, noise_floor=noise_floor, discard=args.discard, workers=args.workers,
                      drive_channel=drive_channel, force_noise=args.force_noise, progress=not args.no_progress,
                      screen=args.screen, screen_top=args.screen_top, screen_rig=args.screen_rig,
                      scatter=scatter_from_args(args.scatter), jacobian=args.jacobian)
    paths = list(result.save(out).values())
    if not args.no_figures:
        from ..plotting.diagnosis import diagnosis_figures

        paths += diagnosis_figures(result, out)
    print(result.summary())
    print("wrote " + ", ".join(str(p) for p in paths))
    for note in result.jacobian_notes():  # an exact Jacobian asked for that did not apply: said, and kept in the folder
        warn(f"{note['reason']} ({', '.join(note['fits'])})", "damperlab diagnose: NOTE")
    return 0
