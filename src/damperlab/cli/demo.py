"""``damperlab demo``: the main job on the embedded defaults, into ``demo-output/``.

Simulates the paper's random vibration test on the paper's parameter set (result, figures,
the tester's tracking), then runs the paper's one-at-a-time sensitivity study (±10 % and
±30 %, Table 4) on both cores with its Pareto charts and contributor map.
"""

from __future__ import annotations

import sys
import time

from ..drives import RandomDrive
from ..parameters import default_parameters, save_parameters
from ..tracking import tracking_response
from ._common import output_dir, write_json
from .simulate import run_simulation


def register(sub) -> None:
    parser = sub.add_parser("demo", help="run the main job on the embedded defaults into demo-output/")
    parser.add_argument("--out", default="demo-output", metavar="DIR", help="output folder (default demo-output)")
    parser.set_defaults(func=run)


def _step(title: str) -> float:
    print(f"== {title}", file=sys.stderr)
    return time.perf_counter()


def run(args) -> int:
    from ..plotting.simulation import plot_tracking

    out = output_dir(args.out)
    params = default_parameters()
    save_parameters(params, out / "parameters.toml")

    start = _step("simulation of the paper's 0-30 Hz random test (10 s at 2 kHz)")
    sim_dir = output_dir(out / "simulate")
    sim = run_simulation(params, RandomDrive.from_test(params.test), sim_dir)
    response = tracking_response(sim["result"])
    plot_tracking(response, sim_dir / "tracking.png")
    write_json(sim_dir / "tracking.json", {k: v.tolist() for k, v in response.items()})
    s = sim["summary"]
    print(f"   rod acceleration rms {s['rod_acceleration_rms_m_s2']:.3g} m/s^2, peak damper force "
          f"{s['peak_force_N']:.4g} N, solver {s['run_time_s']:.2f} s ({time.perf_counter() - start:.1f} s with "
          f"figures) -> {sim_dir}")
    start = _step("sensitivity: the paper's one-at-a-time study, low (±10 %) and high (±30 %) ranges")
    from ..executor import make_executor
    from ..plotting.sensitivity import oat_figures
    from ..sensitivity import StudyDefinition, run_oat_study

    sens_dir = output_dir(out / "sensitivity")
    with make_executor() as executor:
        oat = run_oat_study(StudyDefinition(), params, executor, sens_dir / "runs")
    oat.save(sens_dir)
    oat_figures(oat, sens_dir)
    print(oat.summary())
    print(f"   {time.perf_counter() - start:.1f} s -> {sens_dir}")

    print(f"demo finished: outputs in {out}/")
    return 0
