"""``damperlab optimize``: less rod vibration inside the F–v band, on local processes or Dask."""

from __future__ import annotations

import argparse
import sys

from .._files import save_figure
from ..design import CHOSEN_BY, DEFAULT_FACTORS, make_problem, optimize_design
from ..errors import InputError
from ..executor import make_executor
from ..fv import fv_from_model, load_target
from ..parameters import save_parameters
from ..parameters.provenance import with_run
from ..simulation import simulate
from .._files import save_figure
from ._common import (add_output_options, add_parameter_options, output_dir, parameters_from_args, parse_band,
                      seed, write_json)


def register(sub) -> None:
    parser = sub.add_parser("optimize", help="minimise rod-acceleration band rms subject to an F-v tolerance band")
    add_parameter_options(parser)
    parser.add_argument("--factor", action="append", default=[], metavar="PATH:LOW:HIGH",
                        help="design factor with absolute bounds (repeatable; default: topmount stiffness x0.7-1.3 and "
                             "the piston-compression, base-compression and base-intake flow scales in 0.85-1.15)")
    parser.add_argument("--band", action="append", default=[], metavar="LOW:HIGH[:WEIGHT]",
                        help="objective band [Hz] with optional weight (repeatable; default 50:500)")
    parser.add_argument("--target", metavar="FILE", help="F-v specification (CSV/TOML) or fv.json; default: "
                        "the nominal design's own F-v with --tolerance")
    parser.add_argument("--tolerance", type=float, default=0.10, help="relative F-v tolerance (default 0.10)")
    parser.add_argument("--population", type=int, default=4, help="population per factor (default 4)")
    parser.add_argument("--iterations", type=int, default=6, help="generations (default 6)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the search (default 0)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler tcp://host:port or local:N")
    parser.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: all cores)")
    add_output_options(parser, "optimize")
    parser.set_defaults(func=run)


def _split(text: str, option: str, n: tuple[int, ...]) -> list[str]:
    parts = text.rsplit(":", max(n) - 1) if option == "--factor" else text.split(":")
    if len(parts) not in n:
        raise InputError(f"{option} {text!r}: expected {'PATH:LOW:HIGH' if option == '--factor' else 'LOW:HIGH[:WEIGHT]'}")
    return parts


def _number(text: str, option: str, whole: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{option} {whole!r}: {text!r} is not a number") from None


def run(args: argparse.Namespace) -> int:
    params = parameters_from_args(args)
    factors = {}
    for item in args.factor:
        path, lo, hi = _split(item, "--factor", (3,))
        factors[path] = (_number(lo, "--factor", item), _number(hi, "--factor", item))
    bands, weights = [], []
    for item in args.band:
        low, high, weight = parse_band(item)
        bands.append((low, high))
        weights.append(weight)
    target = load_target(args.target, relative_tolerance=args.tolerance) if args.target else None
    executor = make_executor(args.scheduler, args.workers)
    out = output_dir(args.out)
    print("damperlab optimize: evaluating the nominal design", file=sys.stderr)
    problem = make_problem(params, factors or DEFAULT_FACTORS, bands=bands or ((50.0, 500.0),),
                           weights=weights or None, target=target, relative_tolerance=args.tolerance)
    with executor:
        result = optimize_design(problem, executor, seed=args.seed, population=args.population,
                                 iterations=args.iterations, progress=not args.no_progress)
    summary = result.to_dict()
    write_json(out / "optimize.json", summary)
    best = with_run(result.best_parameters(), out, CHOSEN_BY, params)  # the run folder, which the API does not know
    save_parameters(best, out / "optimised.toml")
    if not args.no_figures:
        from ..plotting.design import convergence, pareto, psd_before_after
        from ..plotting.fv import fv_curve

        psd_before_after(simulate(params, problem.drive), simulate(best, problem.drive), problem.bands,
                         out / "psd.png")
        pareto(summary, out / "pareto.png")
        convergence(summary, out / "convergence.png")
        save_figure(fv_curve(fv_from_model(best, problem.programme), problem.target), out / "fv_optimised.png", dpi=110)
    change = ", ".join(f"{b[0]:.0f}-{b[1]:.0f} Hz {c:+.2f} dB" for b, c in zip(problem.bands, summary["change_dB"]))
    print(f"optimised design {best.name!r}: band rms change {change} (negative = less vibration); F-v margin "
          f"{summary['fv_margin_optimised']:.2f} ({'inside' if summary['inside_band'] else 'OUTSIDE'} the band); "
          f"{summary['evaluations']} designs in {summary['wall_time_s']:.0f} s -> {out}")
    for name, f in summary["factors"].items():
        print(f"  {name}: {f['nominal']:.4g} -> {f['optimised']:.4g} [{f['unit']}]")
    for note in summary["notes"]:
        print(f"  note: {note}")
    return 0
