"""Wall time of the paper's full one-at-a-time study with 1 and 2 worker processes.

The study is low + high range on the paper's parameter set: 1 + 18 + 14 = 33 runs of the
10 s random test, each in a fresh store (nothing reused). Prints both wall times, the
speedup and the parallel efficiency (speedup / 2). Target: <= 20 s with 2 workers and an
efficiency >= 80 %.

Run with::

    .venv/bin/python benchmarks/sensitivity.py
"""

from __future__ import annotations

import tempfile
import time

import damperlab as dl
from damperlab.executor import make_executor
from damperlab.sensitivity import StudyDefinition, run_oat_study


def study_time(workers: int) -> tuple[float, int, int]:
    """Wall time [s], number of runs and of failed runs of the paper's study on ``workers`` processes."""
    definition = StudyDefinition()
    with tempfile.TemporaryDirectory(prefix="damperlab-bench-") as store:
        start = time.perf_counter()
        with make_executor(workers=workers) as executor:
            result = run_oat_study(definition, dl.default_parameters(), executor, store, progress=False)
        elapsed = time.perf_counter() - start
    return elapsed, result.report.total, result.report.failed


def main() -> None:
    # compile (or load from cache) the model here, so forked workers start with it ready
    dl.simulate(dl.default_parameters(), dl.RandomDrive(duration=0.1))
    times = {}
    for workers in (1, 2):
        times[workers], runs, failed = study_time(workers)
        print(f"{workers} worker{'s' if workers > 1 else ''}: {times[workers]:6.1f} s for {runs} runs "
              f"of the {dl.default_parameters().test.duration:g} s test ({failed} failed)")
    speedup = times[1] / times[2]
    print(f"speedup {speedup:.2f}, parallel efficiency {speedup / 2:.0%}")


if __name__ == "__main__":
    main()
