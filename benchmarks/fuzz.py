"""Fuzz the measurement readers: mutated valid files, each read in a child with a time limit.

Prints, per format, how many cases gave a clean InputError (one line naming the file), a
correct result (the written values back, for cases whose answer is known), another valid
result, a wrong result (a file that must be refused was read, or values differ), an error
message that does not name the file or spans lines, a raw traceback, a hang (> the time
limit) or a crash (killed by a signal, e.g. a segfault)::

    .venv/bin/python benchmarks/fuzz.py --cases 2000
    .venv/bin/python benchmarks/fuzz.py --cases 200 --formats rpc3 hdf5 --show 5

The cases are those of ``tests/fuzzing.py`` (reproducible from ``--seed``).
"""

from __future__ import annotations

import argparse
import collections
import multiprocessing
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import fuzzing  # noqa: E402

COLUMNS = ("clean", "correct", "result", "wrong", "bad_message", "traceback", "hang", "crash")
HEADINGS = ("clean InputError", "correct result", "other result", "wrong result", "bad message",
            "raw traceback", "hang", "crash")


def _one(task):
    fmt, index, directory, seed, time_limit = task
    case_dir = Path(directory) / str(index)
    case_dir.mkdir()
    case = fuzzing.make_case(fmt, index, case_dir, seed)
    outcome, detail = fuzzing.run_case(case, fmt, time_limit)
    for item in case_dir.iterdir():
        item.unlink()
    case_dir.rmdir()
    return index, case.mutation, outcome, detail


def fuzz_format(fmt: str, cases: int, seed: int, jobs: int, time_limit: float):
    """Outcome counts and examples of the bad outcomes for one format."""
    counts, examples = collections.Counter(), collections.defaultdict(list)
    with tempfile.TemporaryDirectory(prefix=f"fuzz_{fmt}_") as directory:
        tasks = [(fmt, index, directory, seed, time_limit) for index in range(cases)]
        # single-threaded worker processes, so that forking a case's child is safe
        with multiprocessing.get_context("fork").Pool(jobs, maxtasksperchild=200) as pool:
            for index, mutation, outcome, detail in pool.imap(_one, tasks, chunksize=4):
                counts[outcome] += 1
                if outcome not in ("clean", "correct", "result"):
                    examples[outcome].append((index, mutation, detail))
    return counts, examples


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=2000, help="cases per format (default 2000)")
    parser.add_argument("--formats", nargs="*", default=None, help=f"default: all ({', '.join(fuzzing.FORMATS)})")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2, help="cases run at once (default 2)")
    parser.add_argument("--time-limit", type=float, default=fuzzing.TIME_LIMIT, help="per case [s] (default 10)")
    parser.add_argument("--show", type=int, default=3, help="examples shown per bad outcome (default 3)")
    args = parser.parse_args(argv)
    formats = args.formats or list(fuzzing.FORMATS)
    unknown = set(formats) - set(fuzzing.FORMATS)
    if unknown:
        parser.error(f"unknown format(s) {', '.join(sorted(unknown))}; known: {', '.join(fuzzing.FORMATS)}")
    print("| format | cases | " + " | ".join(HEADINGS) + " | time [s] |")
    print("|---" * (len(HEADINGS) + 3) + "|")
    total, reports = collections.Counter(), []
    for fmt in formats:
        start = time.perf_counter()
        counts, examples = fuzz_format(fmt, args.cases, args.seed, args.jobs, args.time_limit)
        total.update(counts)
        cells = " | ".join(str(counts[c]) for c in COLUMNS)
        print(f"| {fmt} | {sum(counts.values())} | {cells} | {time.perf_counter() - start:.0f} |", flush=True)
        reports.append((fmt, examples))
    print(f"| all | {sum(total.values())} | " + " | ".join(str(total[c]) for c in COLUMNS) + " | |")
    for fmt, examples in reports:
        for outcome, items in examples.items():
            print(f"\n{fmt}: {len(items)} {outcome}")
            for index, mutation, detail in items[:args.show]:
                print(f"  case {index} ({mutation}): {detail}")
    bad = sum(total[c] for c in ("wrong", "bad_message", "traceback", "hang", "crash"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
