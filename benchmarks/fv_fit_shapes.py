"""Shape recovery of the F–v fit, in figures: the suite's digressive, linear and progressive targets.

For each target of ``tests/test_fv_fit_shapes.py`` (damping force of the paper's damper with
disc valves on piston rebound and base compression, ``quick`` ladder, ±5 % band), prints the
shape (log-log slope n of F ∝ v^n per direction), the verdict, the largest error before and
after, the F–v evaluations, and each known parameter against its fitted value and 95 % interval.

    python benchmarks/fv_fit_shapes.py
"""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import damperlab as dl  # noqa: E402
import test_fv_fit_shapes as shapes  # noqa: E402
from damperlab.fv import fit_fv  # noqa: E402


def main() -> None:
    base = dl.replace(dl.default_parameters(), {"damper.valves.piston_rebound": shapes.REBOUND,
                                               "damper.valves.base_compression": shapes.BASE})
    for shape, (values, _) in shapes.SHAPES.items():
        truth = dict(zip(shapes.NAMES, values))
        target = shapes._damping_target(dl.replace(base, truth), shape)
        n = [shapes._slope(getattr(target, f"{d}_velocity"), getattr(target, f"{d}_force"))
             for d in ("rebound", "compression")]
        start = {k: v * (1.5 if "bleed" in k else 0.6) for k, v in truth.items()}
        clock = time.perf_counter()
        fit = fit_fv(target, base, shapes.NAMES, initial=start, programme="quick", force_kind="damping")
        seconds = time.perf_counter() - clock
        before = max(abs(r["error_percent"]) for r in fit.initial_rows)
        after = max(abs(r["error_percent"]) for r in fit.rows)
        print(f"{shape}: n rebound {n[0]:.2f}, compression {n[1]:.2f}; {fit.verdict}; max error {before:.1f} % -> "
              f"{after:.2g} %; {fit.evaluations} F-v evaluations, {seconds:.1f} s")
        for name, value, (low, high) in zip(fit.names, fit.values, fit.intervals):
            print(f"    {name.split('valves.')[1]:<36} truth {truth[name]:.3g}  fitted {value:.4g}  "
                  f"95 % [{low:.3g}, {high:.3g}] (±{50 * (high - low) / truth[name]:.0f} %)")


if __name__ == "__main__":
    main()
