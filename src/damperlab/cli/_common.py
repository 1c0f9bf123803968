"""Options shared by several commands: parameter file, ``--set key=value``, output folder."""

from __future__ import annotations

import argparse
import ast
import json
import re
import sys
from pathlib import Path

from .._files import write_text
from ..errors import InputError
from ..parameters import Parameters, default_parameters, load_parameters, replace


def add_parameter_options(parser: argparse.ArgumentParser) -> None:
    """``--params FILE`` and repeatable ``--set path=value``."""
    parser.add_argument("--params", metavar="FILE", help="TOML parameter file laid over the paper's set")
    parser.add_argument("--set", metavar="PATH=VALUE", action="append", default=[],
                        help="change one parameter, e.g. --set damper.topmount.stiffness=2e5 or "
                             "--set 'damper.geometry.gas_pressure=8 bar' (repeatable)")


_QUANTITY = re.compile(r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s.+-].*)")


def set_value(path: str, text: str):
    """The value of ``--set PATH=TEXT``: a number with a unit (``8 bar`` → ``{"value": 8.0, "unit": "bar"}``),
    a Python literal (number, list, quoted string), or else the text itself (always for ``name``)."""
    if path == "name":
        return text[1:-1] if len(text) > 1 and text[0] == text[-1] and text[0] in "'\"" else text
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        pass
    match = _QUANTITY.fullmatch(text)
    return {"value": float(match[1]), "unit": match[2].strip()} if match else text


def parameters_from_args(args: argparse.Namespace) -> Parameters:
    """The parameter set selected by ``--params`` and ``--set``."""
    params = load_parameters(args.params) if args.params else default_parameters()
    updates = {}
    for item in args.set:
        if "=" not in item:
            raise InputError(f"--set {item!r}: expected PATH=VALUE, e.g. damper.topmount.stiffness=2e5")
        path, text = item.split("=", 1)
        updates[path.strip()] = set_value(path.strip(), text.strip())
    return replace(params, updates, source="command line --set") if updates else params


def output_dir(path: str | Path) -> Path:
    """Create (if needed) and return the output folder."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot create folder ({exc.strerror})") from None
    return out


def write_json(path: Path, data: dict) -> Path:
    """Write JSON atomically (temporary file renamed), so a result is never half-written."""
    return write_text(path, json.dumps(data, indent=2, sort_keys=False, default=float) + "\n")


def progress_bar(description: str, unit: str = "s"):
    """A tqdm bar on stderr as a ``progress(done, total)`` callable, and a closer."""
    from tqdm import tqdm

    bar = tqdm(total=1.0, desc=description, unit=unit, file=sys.stderr, leave=False,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} " + unit + " [{elapsed}<{remaining}]")

    def update(done: float, total: float) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()
    return update, bar.close
