"""``damperlab synthesize``: a virtual-rig measurement file from the model at chosen "true" values.

The file (CSV or netCDF, by the extension of ``--out``) says it is synthetic and holds the true
values; ``damperlab calibrate --measurement FILE`` reads it like lab data.
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

from ..drives import RandomDrive
from ..errors import InputError
from ..parameters.provenance import set_from_command_line
from ..synthesize import DISCREPANCIES, synthesize, write_measurement
from ._common import add_output_options, add_parameter_options, output_dir, parameters_from_args, progress_bar, seed


def register(subparsers) -> None:
    """Add the ``synthesize`` command."""
    parser = subparsers.add_parser(
        "synthesize", help="write a synthetic (virtual-rig) measurement at chosen true parameter values",
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    add_output_options(parser, "measurement.nc", what="file", figures=False)
    parser.add_argument("--truth", metavar="PATH=VALUE", action="append", default=[],
                        help="true value of a parameter, recorded in the file, e.g. "
                             "--truth damper.topmount.damping=20 (repeatable)")
    parser.add_argument("--noise-rms", "--noise", dest="noise_rms", type=float, default=0.01, metavar="RMS",
                        help="rms of white Gaussian sensor noise added to the rod acceleration [m/s^2] "
                             "(--noise: deprecated spelling)")
    parser.add_argument("--discrepancy", choices=sorted(DISCREPANCIES),
                        help="model discrepancy of the virtual rig (see damperlab.synthesize)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the sensor noise")
    add_parameter_options(parser)
    parser.set_defaults(func=run)


def parse_assignments(items: list[str], option: str) -> dict:
    """``["path=value", ...]`` as {path: value} (values read as Python literals)."""
    updates = {}
    for item in items:
        if "=" not in item:
            raise InputError(f"{option} {item!r}: expected PATH=VALUE, e.g. damper.topmount.damping=20")
        path, text = item.split("=", 1)
        try:
            updates[path.strip()] = ast.literal_eval(text.strip())
        except (ValueError, SyntaxError):
            raise InputError(f"{option} {item!r}: {text.strip()!r} is not a number") from None
    return updates


def run(args: argparse.Namespace) -> int:
    """Synthesize the measurement selected by ``args`` and write it; return the exit code."""
    truth = parse_assignments(args.truth, "--truth")
    params = parameters_from_args(args)
    if truth:
        params = set_from_command_line(params, truth, "--truth", "synthesize")
    if args.no_progress:
        update, close = None, None
    else:
        update, close = progress_bar("damperlab synthesize")
    try:
        measurement = synthesize(params, RandomDrive.from_test(params.test), noise=args.noise_rms,
                                 discrepancy=args.discrepancy, seed=args.seed, truth_paths=list(truth),
                                 progress=update)
    finally:
        if close is not None:
            close()
    output_dir(Path(args.out).parent)
    path = write_measurement(measurement, args.out)
    values = ", ".join(f"{k} = {v:g}" for k, v in measurement.metadata["truth"].items())
    extra = f", discrepancy {args.discrepancy}" if args.discrepancy else ""
    print(f"wrote {path}: synthetic test of {measurement.duration:g} s at {measurement.sample_rate:g} Hz, "
          f"noise {args.noise_rms:g} m/s^2 rms{extra}; truth: {values}")
    return 0
