"""``damperlab simulate``: one test on the tester → netCDF result, summary.json and figures."""

from __future__ import annotations

from pathlib import Path

from ..drives import RandomDrive, SineDrive
from ..simulation import simulate
from ._common import add_parameter_options, output_dir, parameters_from_args, progress_bar, write_json


def register(sub) -> None:
    parser = sub.add_parser("simulate", help="simulate one test of the damper on the tester")
    add_parameter_options(parser)
    parser.add_argument("--drive", choices=["random", "sine"], default="random",
                        help="random: the test section's band-limited drive; sine: --amplitude/--frequency/--cycles")
    parser.add_argument("--amplitude", type=float, default=0.01, help="sine amplitude [m] (default 0.01)")
    parser.add_argument("--frequency", type=float, default=1.0, help="sine frequency [Hz] (default 1)")
    parser.add_argument("--cycles", type=int, default=3, help="sine cycles (default 3)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.set_defaults(func=run)


def drive_from_args(args, params):
    """The drive chosen on the command line."""
    if args.drive == "sine":
        return SineDrive(amplitude=args.amplitude, frequency=args.frequency, cycles=args.cycles)
    return RandomDrive.from_test(params.test)


def run_simulation(params, drive, out: Path, *, quiet: bool = False) -> dict:
    """Simulate and write result.nc, summary.json, psd.png and time.png into ``out``."""
    from ..plotting.simulation import plot_psd, plot_time_window

    update, close = progress_bar("simulate") if not quiet else (None, lambda: None)
    try:
        result = simulate(params, drive, progress=update)
    finally:
        close()
    result.save(out / "result.nc")
    summary = result.summary()
    write_json(out / "summary.json", summary)
    plot_psd(result, out / "psd.png")
    plot_time_window(result, out / "time.png")
    return {"result": result, "summary": summary}


def run(args) -> int:
    params = parameters_from_args(args)
    out = output_dir(args.out)
    drive = drive_from_args(args, params)
    summary = run_simulation(params, drive, out)["summary"]
    print(f"rod acceleration rms {summary['rod_acceleration_rms_m_s2']:.3g} m/s^2, peak force "
          f"{summary['peak_force_N']:.4g} N, run time {summary['run_time_s']:.2f} s -> {out}")
    return 0
