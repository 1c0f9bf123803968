"""The whole damperlab workflow through the Python API, on the shipped data.

simulate → synthesize + calibrate → sensitivity → F–v (model and a real dyno file) →
optimise → report. Run it as ``python examples/workflow.py --out workflow-output``; with
``--quick`` every study is cut down (short drives, few runs) so that the test suite can run
it in well under a minute.
"""

from __future__ import annotations

import argparse
import json
import dataclasses
from pathlib import Path

import damperlab as dl
from damperlab.calibration import FreeParameter
from damperlab.design import make_problem, optimize_design
from damperlab.executor import make_executor
from damperlab.fv import fv_from_measurement, fv_from_model
from damperlab.plotting.calibration import calibration_figures
from damperlab.plotting.fv import fv_figures
from damperlab.plotting.sensitivity import oat_figures
from damperlab.plotting.simulation import plot_psd, plot_time_window
from damperlab.report import build_report
from damperlab.sensitivity import StudyDefinition, run_oat_study

DYNO = Path(__file__).resolve().parents[1] / "tests" / "data" / "dyno" / "t1_1_1_18_18_s5_n10_50psi.csv"


def main(out: Path, quick: bool) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    duration = 2.0 if quick else 10.0
    params = dl.replace(dl.default_parameters(), {"test.duration": duration})
    drive = dl.RandomDrive.from_test(params.test)

    # 1. the paper's random vibration test
    sim_dir = out / "simulate"
    sim_dir.mkdir(exist_ok=True)
    result = dl.simulate(params, drive)
    result.save(sim_dir / "result.nc")
    (sim_dir / "summary.json").write_text(json.dumps(result.summary(), indent=2))
    plot_psd(result, sim_dir / "psd.png")
    plot_time_window(result, sim_dir / "time.png")
    print(f"simulate: rod acceleration rms {result.summary()['rod_acceleration_rms_m_s2']:.3g} m/s^2")

    # 2. a synthetic measurement at a hidden truth, and its calibration (two Table 3 parameters)
    truth = dl.replace(params, {"damper.topmount.damping": 25.0, "rig.servo_valve.damping_ratio": 1.3})
    measurement = dl.synthesize(truth, drive, noise=0.01, seed=3,
                                truth_paths=("damper.topmount.damping", "rig.servo_valve.damping_ratio"))
    free = [FreeParameter.parse("damper.topmount.damping"), FreeParameter.parse("rig.servo_valve.damping_ratio")]
    fit = dl.calibrate(measurement, params, free=free, method="lm", max_iterations=6 if quick else None)
    fit.save(out / "calibration")
    calibration_figures(fit, out / "calibration")
    print(fit.summary())

    # 3. the paper's one-at-a-time sensitivity study (quick: two factors, low range)
    definition = StudyDefinition()
    if quick:
        keep = [f for f in definition.factors if f.name in ("topmount_stiffness", "piston_compression_valve")]
        definition = dataclasses.replace(definition, factors=tuple(keep)).with_ranges(["low"])
    with make_executor(workers=2) as executor:
        oat = run_oat_study(definition, fit.parameters, executor, out / "sensitivity" / "runs", progress=False)
        oat.save(out / "sensitivity")
        oat_figures(oat, out / "sensitivity", formats=("png",))
        print(oat.summary())

        # 4. F–v of the model and of a real dyno recording
        fv_model = fv_from_model(fit.parameters, "quick")
        fv_figures(fv_model, out / "fv")
        fv_model.save_all(out / "fv")
        fv_dyno = fv_from_measurement(DYNO)
        fv_figures(fv_dyno, out / "fv_dyno", stem="fv")
        fv_dyno.save_all(out / "fv_dyno")
        print(fv_dyno.summary())

        # 5. less vibration inside ±10 % of the F–v
        factors = {"damper.topmount.stiffness": (1.33e5, 2.47e5)} if quick else None
        problem = make_problem(fit.parameters, factors, drive=drive)
        design = optimize_design(problem, executor, seed=1, population=3, iterations=1 if quick else 3,
                                 progress=False)
    (out / "optimize").mkdir(exist_ok=True)
    (out / "optimize" / "optimize.json").write_text(json.dumps(design.to_dict(), indent=2, default=float))
    print(f"optimise: {design.to_dict()['change_dB'][0]:+.2f} dB in 50-500 Hz (negative = less vibration), "
          f"F-v margin {design.best['fv_margin']:.2f}")

    # 6. one offline HTML report of everything
    return build_report([out], out / "report.html", title="damperlab workflow example")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("workflow-output"))
    parser.add_argument("--quick", action="store_true", help="cut every study down (for the test suite)")
    args = parser.parse_args()
    print(f"report: {main(args.out, args.quick)}")
