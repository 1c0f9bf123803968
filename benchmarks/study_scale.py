"""Scale of a Sobol study: throughput, parallel efficiency and the parent's peak memory.

Runs the default Sobol study (8 factors: base_samples x 10 runs) of the real model, each run
simulating ``--duration`` seconds (plus the parameter set's settle time), on the local
process pool and on a Dask ``LocalCluster``:

* at 1 worker on ``--baseline-samples`` (the reference of parallel efficiency),
* at ``--workers`` workers on ``--small-samples`` and ``--samples`` base samples (the two
  run counts whose parent peak memory is compared: it must not grow with the runs).

Each measurement runs in a fresh process (so its peak RSS is its own), with warm workers
(one nominal simulation each before the clock starts) and a fresh store. Prints one row
per measurement and the efficiencies::

    python benchmarks/study_scale.py                      # 10,240 runs per backend
    python benchmarks/study_scale.py --samples 256 --small-samples 64 --baseline-samples 32

Efficiency = throughput at N workers / (N x throughput at 1 worker), same backend.
Memory: ``ru_maxrss`` of the parent (includes the LocalCluster's scheduler, which runs in
the parent). ``--tracemalloc`` adds the peak of Python allocations during the study; it
slows the parent several times, so its throughputs are not comparable.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc


def _warm(duration: float) -> float:
    """One nominal simulation on a worker (loads the compiled solver there)."""
    import damperlab as dl
    from damperlab.parameters import replace

    dl.simulate(replace(dl.default_parameters(), {"test.duration": duration}))
    return os.getpid()


def child(backend: str, workers: int, samples: int, duration: float, store: str, trace: bool) -> dict:
    """One measurement, in this process; returns its figures."""
    import dataclasses

    import damperlab as dl
    from damperlab.executor import make_executor
    from damperlab.parameters import replace
    from damperlab.sensitivity import StudyDefinition, run_global_study

    params = replace(dl.default_parameters(), {"test.duration": duration})
    definition = StudyDefinition()
    definition = dataclasses.replace(definition, sobol=dataclasses.replace(definition.sobol, base_samples=samples))
    scheduler = None if backend == "pool" else f"local:{workers}"
    with make_executor(scheduler, workers if backend == "pool" else None) as ex:
        ex.map(_warm, [duration] * (3 * workers), progress=False)
        if trace:
            tracemalloc.start()
        load0 = os.getloadavg()[0]
        start = time.perf_counter()
        result = run_global_study(definition, params, ex, store, method="sobol", progress=False)
        elapsed = time.perf_counter() - start
        _, peak = tracemalloc.get_traced_memory() if trace else (0, float("nan"))
        tracemalloc.stop()
    report = result.report
    return {"backend": backend, "workers": workers, "runs": report.total, "computed": report.computed,
            "failed": report.failed, "restarts": report.restarts, "seconds": elapsed,
            "runs_per_s": report.computed / elapsed, "tracemalloc_peak_MB": peak / 2 ** 20,
            "maxrss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "load_start": load0, "load_end": os.getloadavg()[0]}


def measure(backend: str, workers: int, samples: int, duration: float, trace: bool) -> dict:
    """Run :func:`child` in a fresh Python process with a fresh store."""
    with tempfile.TemporaryDirectory(prefix="damperlab-scale-") as store:
        out = subprocess.run([sys.executable, __file__, "--child", backend, str(workers), str(samples),
                              str(duration), store, str(int(trace))], capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"{backend} x{workers}, {samples} samples failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--samples", type=int, default=1024, help="Sobol base samples of the large study (x10 runs)")
    parser.add_argument("--small-samples", type=int, default=256, help="base samples of the small study")
    parser.add_argument("--baseline-samples", type=int, default=64, help="base samples of the 1-worker reference")
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel runs")
    parser.add_argument("--duration", type=float, default=0.5, help="simulated test duration per run [s]")
    parser.add_argument("--backends", default="pool,dask", help="comma-separated: pool, dask")
    parser.add_argument("--stages", default="baseline,small,large",
                        help="comma-separated subset of baseline (1 worker), small, large (default: all three)")
    parser.add_argument("--tracemalloc", action="store_true", help="also trace Python allocations (slow)")
    parser.add_argument("--child", nargs=6, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        backend, workers, samples, duration, store, trace = args.child
        print(json.dumps(child(backend, int(workers), int(samples), float(duration), store, trace == "1")))
        return 0
    print(f"Sobol study of the default 8 factors, {args.duration:g} s simulated per run (+ settle time), "
          f"{os.cpu_count()} CPUs, load average at start {os.getloadavg()[0]:.2f}")
    header = (f"{'backend':>7} {'workers':>7} {'runs':>6} {'failed':>6} {'time [s]':>9} {'runs/s':>7} "
              f"{'peak RSS [MB]':>13} {'tracemalloc [MB]':>16} {'load':>9}")
    print(header)
    rows = {}
    for backend in args.backends.split(","):
        plan = {"baseline": (1, args.baseline_samples), "small": (args.workers, args.small_samples),
                "large": (args.workers, args.samples)}
        for stage in args.stages.split(","):
            workers, samples = plan[stage]
            r = measure(backend, workers, samples, args.duration, args.tracemalloc)
            rows[backend, workers, samples] = r
            print(f"{backend:>7} {workers:>7} {r['runs']:>6} {r['failed']:>6} {r['seconds']:>9.1f} "
                  f"{r['runs_per_s']:>7.1f} {r['maxrss_MB']:>13.0f} {r['tracemalloc_peak_MB']:>16.1f} "
                  f"{r['load_start']:>4.1f}-{r['load_end']:<4.1f}", flush=True)
        keys = [(backend, *plan[stage]) for stage in ("baseline", "small", "large")]
        if not all(key in rows for key in keys):
            continue  # the summary needs all three stages
        one = rows[backend, 1, args.baseline_samples]
        small, large = rows[backend, args.workers, args.small_samples], rows[backend, args.workers, args.samples]
        efficiency = large["runs_per_s"] / (args.workers * one["runs_per_s"])
        print(f"{backend}: parallel efficiency at {args.workers} workers {100 * efficiency:.0f} %; parent peak RSS "
              f"{small['maxrss_MB']:.0f} MB at {small['runs']} runs, {large['maxrss_MB']:.0f} MB at {large['runs']} "
              f"runs; tracemalloc peak {small['tracemalloc_peak_MB']:.1f} -> {large['tracemalloc_peak_MB']:.1f} MB "
              f"({1024 * (large['tracemalloc_peak_MB'] - small['tracemalloc_peak_MB']) / (large['runs'] - small['runs']):.2f}"
              f" kB per extra run)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
