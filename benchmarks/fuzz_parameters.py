"""Fuzz the parameter loader: mutated valid TOML files, each loaded in a forked child with a time limit.

Prints how many cases gave a clean InputError (one line naming the file), a valid set whose
``params export`` reads back equal, a valid set that does not round-trip (wrong), an error
message that spans lines or does not name the file, a raw traceback, a hang or a crash::

    .venv/bin/python benchmarks/fuzz_parameters.py --cases 2000

The mutations are those of ``tests/parameter_mutations.py`` (case ``i`` uses seed + i).
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from parameter_mutations import RandomChooser, mutate  # noqa: E402

import damperlab as dl  # noqa: E402
from damperlab.parameters import load_parameters, parameter_hash, to_toml  # noqa: E402

OUTCOMES = ("clean", "valid", "wrong", "bad_message", "traceback", "hang", "crash")


def classify(path: Path) -> tuple[str, str]:
    """Outcome of loading ``path`` (in this process)."""
    try:
        params = load_parameters(path)
    except dl.InputError as exc:
        message = str(exc)
        ok = message and "\n" not in message and path.name in message
        return ("clean" if ok else "bad_message"), message[:200]
    except Exception as exc:  # noqa: BLE001 - what the fuzzer looks for
        return "traceback", "".join(traceback.format_exception_only(exc)).strip()[:200]
    back_path = path.with_suffix(".export.toml")
    back_path.write_text(to_toml(params), encoding="utf-8")
    try:
        back = load_parameters(back_path)
    except Exception as exc:  # noqa: BLE001
        return "wrong", f"export does not load: {exc}"[:200]
    same = back == params and back.name == params.name and parameter_hash(back) == parameter_hash(params)
    return ("valid" if same else "wrong"), params.name


def run_case(path: Path, time_limit: float) -> tuple[str, str]:
    """Load ``path`` in a forked child; hang past ``time_limit`` [s], crash if killed by a signal."""
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        os.close(read_end)
        try:
            result = classify(path)
        except BaseException as exc:  # noqa: BLE001
            result = ("traceback", repr(exc)[:200])
        os.write(write_end, json.dumps(result).encode())
        os._exit(0)
    os.close(write_end)
    deadline = time.monotonic() + time_limit
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            os.close(read_end)
            return "hang", f"> {time_limit} s"
        time.sleep(0.002)
    data = b""
    while chunk := os.read(read_end, 65536):
        data += chunk
    os.close(read_end)
    if os.WIFSIGNALED(status):
        return "crash", f"signal {os.WTERMSIG(status)}"
    return tuple(json.loads(data)) if data else ("crash", f"exit {os.WEXITSTATUS(status)} without a result")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=10.0, help="per case [s]")
    parser.add_argument("--show", type=int, default=3, help="examples shown per bad outcome")
    args = parser.parse_args(argv)
    dl.default_parameters()  # loaded once, before the children fork
    counts: collections.Counter = collections.Counter()
    kinds: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    examples: dict[str, list[str]] = collections.defaultdict(list)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.cases):
            how, data = mutate(RandomChooser(args.seed + i))
            path = Path(tmp) / f"case{i}.toml"
            path.write_bytes(data)
            outcome, detail = run_case(path, args.time_limit)
            counts[outcome] += 1
            kinds[how][outcome] += 1
            if outcome not in ("clean", "valid") and len(examples[outcome]) < args.show:
                examples[outcome].append(f"case {i} ({how}): {detail}")
            for item in Path(tmp).glob(f"case{i}*"):
                item.unlink()
    elapsed = time.perf_counter() - start
    print(f"parameter loader: {args.cases} mutated files (seed {args.seed}) in {elapsed:.1f} s")
    print("| mutation | cases | " + " | ".join(OUTCOMES) + " |")
    print("|---" * (len(OUTCOMES) + 2) + "|")
    for how in sorted(kinds):
        row = kinds[how]
        print(f"| {how} | {sum(row.values())} | " + " | ".join(str(row[o]) for o in OUTCOMES) + " |")
    print(f"| all | {args.cases} | " + " | ".join(str(counts[o]) for o in OUTCOMES) + " |")
    for outcome, lines in examples.items():
        print(f"{outcome}:")
        for line in lines:
            print("  " + line)
    bad = sum(counts[o] for o in OUTCOMES if o not in ("clean", "valid"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
