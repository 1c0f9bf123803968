"""``damperlab fv``: force–velocity characterisation (model or dyno file) and fit to a target F–v.

Without ``--measurement`` the model runs the F–v programme (``--programme``, default preset
``default``) on the virtual tester; with it, each file gives one measured point. ``--target``
(a specification CSV/TOML or a saved ``fv.json``) or ``--fit`` (the measured F–v as target)
calibrates the valve flow scales (``--free``) to it. Writes ``fv.json``, ``fv.nc``,
``fv_points.csv``, ``fv_loops.csv``, figures, and with a fit ``fit.json``, ``fit_points.csv``,
``fv_fitted.*`` and ``fitted_parameters.toml`` to ``--out``.
"""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..fv import (CONVENTIONS, PRESETS, REBOUND_POSITIVE, FVTarget, fit_fv, fv_from_measurement, fv_from_model,
                  load_programme, load_target)
from ..fv.fit import ALIASES, DEFAULT_FREE
from ..parameters import save_parameters
from ._common import (add_measurement_options, add_parameter_options, output_dir, parameters_from_args,
                      progress_bar, read_measurement_from_args)


def register(subparsers) -> None:
    """Add the ``fv`` command."""
    parser = subparsers.add_parser(
        "fv", help="force-velocity curve, work diagrams and gas force (model or dyno file); fit to a target F-v",
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--measurement", metavar="FILE", action="append", default=[],
                        help="measured record (dyno CSV or any measurement format), one F-v point each (repeatable)")
    parser.add_argument("--programme", metavar="FILE|PRESET",
                        help=f"F-v programme TOML or preset ({', '.join(PRESETS)}); default 'default' "
                             "('quick' at the target's velocities when fitting)")
    parser.add_argument("--target", metavar="FILE", help="target F-v: specification .csv/.toml or saved fv .json/.nc")
    parser.add_argument("--fit", action="store_true", help="fit the model to the measured F-v (needs --measurement)")
    parser.add_argument("--free", default=",".join(DEFAULT_FREE), metavar="NAMES",
                        help=f"comma-separated parameters to fit: {', '.join(ALIASES)}")
    parser.add_argument("--tolerance", "--relative-tolerance", dest="tolerance", type=float, default=0.1,
                        metavar="FRACTION",
                        help="relative F-v tolerance where the target gives none, as a fraction of the force "
                             "(--relative-tolerance: deprecated spelling)")
    parser.add_argument("--convention", choices=CONVENTIONS, default=REBOUND_POSITIVE,
                        help="sign convention of every output")
    parser.add_argument("--discard-cycles", type=int, default=1, metavar="N",
                        help="measured cycles at the start left out of the averages")
    parser.add_argument("--window", type=int, metavar="SAMPLES",
                        help="Savitzky-Golay window of the measured velocity (default: a tenth of the period)")
    parser.add_argument("--out", metavar="DIR", default="fv", help="output folder")
    parser.add_argument("--force", action="store_true", help="write into a non-empty output folder")
    parser.add_argument("--svg", action="store_true", help="write SVG figures as well as PNG")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_parameter_options(parser)
    add_measurement_options(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Characterise, optionally fit, write results and figures; return the exit code."""
    if args.fit and not args.measurement and not args.target:
        raise InputError("--fit needs --measurement (the measured F-v is the target) or --target")
    params = parameters_from_args(args)
    out = output_dir(args.out)
    programme = load_programme(args.programme) if args.programme else None
    if args.measurement:
        measurements = [read_measurement_from_args(args, path) for path in args.measurement]
        result = fv_from_measurement(measurements, convention=args.convention,
                                     discard_cycles=args.discard_cycles, window=args.window)
    else:
        result = fv_from_model(params, programme or "default", convention=args.convention)
    paths = list(result.save_all(out, "fv").values())
    print(result.summary())
    target = None
    if args.target:
        target = load_target(args.target, relative_tolerance=args.tolerance)
    elif args.fit:
        target = FVTarget.from_result(result, relative_tolerance=args.tolerance)
    fit = None
    if target is not None:
        free = [name.strip() for name in args.free.split(",") if name.strip()]
        update, close = (None, lambda: None) if args.no_progress else progress_bar("fit_fv", unit="eval")
        try:
            fit = fit_fv(target, params, free, programme=programme, convention=args.convention, progress=update)
        finally:
            close()
        paths += [fit.save(out / "fit.json"), fit.save(out / "fit_points.csv"),
                  save_parameters(fit.parameters, out / "fitted_parameters.toml")]
        paths += list(fit.fitted_fv.save_all(out, "fv_fitted").values())
        print(fit.summary())
    if not args.no_figures:
        from ..plotting.fv import fv_figures

        formats = ("png", "svg") if args.svg else ("png",)
        paths += fv_figures(result, out, target=target, fit=fit, formats=formats)
    print(f"wrote {len(paths)} files to {out}")
    return 0
