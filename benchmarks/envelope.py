"""Accuracy envelope: random consistent parameter sets, the built-in error estimate against a finer run.

For each of N seeded sets (13 parameters scaled by log-uniform factors in 0.5–2; geometry is
kept consistent because only non-geometric quantities and the gas charge are scaled) the
paper's random test is simulated with the default solver (which estimates its own PSD error
and warns above 0.05 dB) and its actual error is measured with ``damperlab.solver_error``
(4× the substeps, a 1000× tighter Newton tolerance). Printed: failures, runs over 0.05 dB,
warnings, and runs over 0.05 dB *without* a warning (the goal: none).

    python benchmarks/envelope.py [--sets 200] [--seed 1] [--duration 10]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from envelope_sets import envelope_sets  # noqa: E402  (shared with the suite's short sweep)

import damperlab as dl  # noqa: E402
from damperlab.simulation import ACCURACY_LIMIT_DB  # noqa: E402


def run(sets: int, seed: int, duration: float) -> dict:
    rows = []
    for i, (params, factors) in enumerate(envelope_sets(sets, seed, duration)):
        drive = dl.RandomDrive.from_test(params.test)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", dl.AccuracyWarning)
                result = dl.simulate(params, drive)
            actual = dl.solver_error(params, drive, result)["rod_acceleration_psd_error_dB"]
        except dl.DamperlabError as exc:
            rows.append({"set": i, "failed": str(exc)})
            continue
        rows.append({"set": i, "estimate": result.attrs["psd_error_estimate_dB"], "actual": actual,
                     "warned": "accuracy_warning" in result.attrs, "factors": factors})
    return {"rows": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--json", help="also write the rows to this JSON file")
    args = ap.parse_args(argv)
    start = time.perf_counter()
    rows = run(args.sets, args.seed, args.duration)["rows"]
    if args.json:
        import json
        Path(args.json).write_text(json.dumps(rows, indent=1))
    ok = [r for r in rows if "failed" not in r]
    over = [r for r in ok if r["actual"] > ACCURACY_LIMIT_DB]
    silent = [r for r in over if not r["warned"]]
    warned = [r for r in ok if r["warned"]]
    ratio = np.array([r["estimate"] / r["actual"] for r in ok if r["actual"] > 0])
    print(f"sets {len(rows)}, simulated {len(ok)}, failed {len(rows) - len(ok)}")
    print(f"actual error > {ACCURACY_LIMIT_DB} dB: {len(over)}; warned: {len(warned)}; "
          f"over the limit without a warning: {len(silent)}")
    print(f"actual error max {max(r['actual'] for r in ok):.4f} dB, median {np.median([r['actual'] for r in ok]):.4f} dB")
    print(f"estimate / actual: min {ratio.min():.2f}, median {np.median(ratio):.2f}, max {ratio.max():.2f}")
    for r in silent:
        print("  silent:", r)
    print(f"time {time.perf_counter() - start:.1f} s")
    return 0 if not silent else 1


if __name__ == "__main__":
    raise SystemExit(main())
