"""The ``damperlab`` command line: a thin layer that parses, calls the public API, writes files.

Each command lives in its own module with ``register(subparsers)`` adding its parser and a
``run(args) -> int`` entry. Exit codes: 0 success, 2 bad input (message, no traceback),
1 internal failure (solver failure or a bug).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import InputError, SimulationError

COMMANDS = ("params", "simulate", "synthesize", "calibrate", "sensitivity", "fv", "optimize", "report", "demo")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="damperlab", description="damperlab: model-based design of twin-tube "
                                     "hydraulic dampers on a servo-hydraulic tester (exit codes: 0 ok, 2 bad input, 1 failure)")
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name.replace('-', '_')}").register(sub)
    return parser



def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``damperlab`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    if args.version:
        from ..simulation import package_version
        print(package_version())
        return 0
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"damperlab {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"damperlab {args.command}: simulation failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"damperlab {args.command}: interrupted", file=sys.stderr)
        return 130


