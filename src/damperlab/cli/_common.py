"""Options shared by several commands: parameter file, ``--set key=value``, output folder."""

from __future__ import annotations

import argparse
import ast
import json
import math
import sys
from pathlib import Path

from .._files import current_folder, write_text
from ..errors import InputError
from ..parameters import Parameters, default_parameters, load_parameters
from ..parameters.provenance import set_from_command_line
from ..parameters.quantities import quantity_from_text


def add_parameter_options(parser: argparse.ArgumentParser) -> None:
    """``--params FILE`` and repeatable ``--set path=value``."""
    parser.add_argument("--params", metavar="FILE", help="TOML parameter file laid over the paper's set")
    parser.add_argument("--set", metavar="PATH=VALUE", action="append", default=[],
                        help="change one parameter, e.g. --set damper.topmount.stiffness=2e5 or "
                             "--set 'damper.geometry.gas_pressure=8 bar'; --set damper.bypass=none removes an optional "
                             "section (repeatable)")
    parser.add_argument("--current", metavar="FILE", help="semi-active valve: the command current from a "
                        "measurement file's semiactive_command channel (e.g. a CSV 'time [s],semiactive_command [A]', "
                        "read as the points of a piecewise-linear command, regular or not, with its time counted from "
                        "its first sample: a file starting at t0 != 0 is moved by -t0, with a warning); "
                        "a constant: --set damper.semiactive.current=1.2, a step: --set "
                        "damper.semiactive.current_times=[0.5] --set damper.semiactive.current_values=[1.8]")


def set_value(path: str, text: str):
    """The value of ``--set PATH=TEXT``: a number with a unit (``8 bar`` → ``{"value": 8.0, "unit": "bar"}``),
    ``true``/``false`` (TOML's spelling), ``none`` (None: removes an optional section such as
    ``damper.bypass``), a Python literal (number, list, quoted string), or else the text itself
    (always for ``name``)."""
    if path == "name":
        return text[1:-1] if len(text) > 1 and text[0] == text[-1] and text[0] in "'\"" else text
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    if text.lower() == "none":
        return None
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        pass
    quantity = quantity_from_text(text)
    return quantity if quantity is not None else text


def set_updates(items, option: str = "--set") -> dict:
    """``{path: value}`` of repeated ``PATH=VALUE`` option values (see :func:`set_value`)."""
    updates = {}
    for item in items:
        if "=" not in item:
            raise InputError(f"{option} {item!r}: expected PATH=VALUE, e.g. damper.topmount.stiffness=2e5")
        path, text = item.split("=", 1)
        updates[path.strip()] = set_value(path.strip(), text.strip())
    return updates


def parameters_from_args(args: argparse.Namespace) -> Parameters:
    """The parameter set selected by ``--params`` and ``--set``."""
    params = load_parameters(args.params) if args.params else default_parameters()
    updates = set_updates(args.set)
    if updates:
        params = set_from_command_line(params, updates, "--set", getattr(args, "command", None))
    if getattr(args, "current", None):
        from ..semiactive import current_from_file

        params = current_from_file(params, args.current)
    folder = current_folder()
    if folder is not None:
        from ..parameters import parameter_hash

        folder.note(parameter_set=params.name, parameter_hash=parameter_hash(params))
    return params


def add_output_options(parser: argparse.ArgumentParser, default: str | None, *, what: str = "folder",
                       figures: bool = True, progress: bool = True, force: bool = True) -> None:
    """The options every writing command shares: ``--out``, ``--force``, ``--no-figures``, ``--no-progress``."""
    kind = "FILE" if what == "file" else "DIR"
    parser.add_argument("--out", metavar=kind, default=default, required=default is None,
                        help=f"output {what}" + (f" (default {default})" if default else ""))
    if force:
        parser.add_argument("--force", action="store_true",
                            help=f"write into a non-empty output {what}" if what == "folder" else
                            "overwrite an existing output file")
    if figures:
        parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    if progress:
        parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def figures_available() -> bool:
    """Whether matplotlib can be imported (the ``plot`` extra)."""
    import importlib.util

    try:
        return importlib.util.find_spec("matplotlib") is not None
    except ValueError:  # sys.modules["matplotlib"] is None (or has no spec)
        return False


def seed(text: str) -> int:
    """A ``--seed`` option's value: a whole number from 0 to 2**32 - 1 (numpy's generators take no negative seed,
    scipy's search none from 2**32); argparse refuses anything else, naming the option (exit 2)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value < 2 ** 32:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number from 0 to {2 ** 32 - 1}")
    return value


def parse_band(text: str, option: str = "--band", weight: bool = True) -> tuple[float, float, float]:
    """``LOW:HIGH[:WEIGHT]`` [Hz] as (low, high, weight); weight 1 when not given."""
    parts = text.split(":")
    form = "LOW:HIGH[:WEIGHT]" if weight else "LOW:HIGH"
    if len(parts) not in ((2, 3) if weight else (2,)):
        raise InputError(f"{option} {text!r}: expected {form} in Hz, e.g. 50:500")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{option} {text!r}: expected {form} in Hz, e.g. 50:500") from None
    low, high = values[0], values[1]
    if not all(math.isfinite(v) for v in values) or not 0 <= low < high:
        raise InputError(f"{option} {text!r}: expected 0 <= LOW < HIGH [Hz]")
    w = values[2] if len(values) == 3 else 1.0
    if not w > 0:
        raise InputError(f"{option} {text!r}: the weight must be positive")
    return low, high, w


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


def warn(text: str, prefix: str = "WARNING") -> None:
    """Print a warning on stderr (``PREFIX: text``) and record it in the open output folder, whose
    manifest and result JSON then list it (``"warnings"``), so the report shows it too."""
    print(f"{prefix}: {text}", file=sys.stderr)
    folder = current_folder()
    if folder is not None:
        folder.warn(text)


def progress_bar(description: str, unit: str = "s"):
    """A tqdm bar on stderr as a ``progress(done, total)`` callable, and a closer."""
    from .._progress import progress_callback

    return progress_callback(True, description, unit)


def add_measurement_options(parser: argparse.ArgumentParser, *, drive: bool = False) -> None:
    """``--channel CANONICAL=COLUMN[:UNIT]`` (repeatable), ``--csv-delimiter``, ``--csv-decimal``
    and, with ``drive``, ``--drive-channel``: how a measurement file is read."""
    group = parser.add_argument_group("reading measurement files")  # no "(default: ...)" added to these helps
    group.add_argument("--channel", metavar="CANONICAL=COLUMN[:UNIT]", action="append", default=argparse.SUPPRESS,
                       help="map a column of the file to a channel, with its unit if the file has none (a unit that "
                            "contradicts the file's is refused), e.g. "
                            "--channel rod_acceleration='acceleration:g' (repeatable; then only mapped channels "
                            "are read; canonical: command_displacement, tube_displacement, rod_acceleration, "
                            "load_cell_force, damper_force, stroke, temperature)")
    group.add_argument("--csv-delimiter", choices=("comma", "semicolon", "tab"), default=argparse.SUPPRESS,
                       help="CSV column delimiter (default: detected)")
    group.add_argument("--csv-decimal", choices=("point", "comma"), default=argparse.SUPPRESS,
                       help="CSV decimal separator (default: detected)")
    if drive:
        group.add_argument("--drive-channel", choices=("command_displacement", "tube_displacement"),
                           default=argparse.SUPPRESS,
                           help="channel replayed as the displacement command (default: command_displacement, "
                                "else tube_displacement with a warning)")


def read_measurement_from_args(args: argparse.Namespace, path):
    """Read ``path`` as ``--channel``/``--csv-*`` say and print which column became which channel."""
    from ..measurement import read_measurement
    from ..measurement.mapping import describe, parse_channel_specs

    channels, units = parse_channel_specs(getattr(args, "channel", []))
    delimiter = {"comma": ",", "semicolon": ";", "tab": "\t"}.get(getattr(args, "csv_delimiter", None))
    decimal = {"point": ".", "comma": ","}.get(getattr(args, "csv_decimal", None))
    measurement = read_measurement(path, channels=channels, units=units, csv_delimiter=delimiter,
                                   csv_decimal=decimal)
    print(describe(measurement))
    return measurement


def replayed_channel(args: argparse.Namespace, measurement) -> str:
    """The channel replayed as the drive (``--drive-channel`` or the default), printed; warns on stderr
    when the measured tube displacement stands in for the servo command."""
    from ..measurement.mapping import drive_channel

    name, warning = drive_channel(measurement, getattr(args, "drive_channel", None))
    print(f"drive: {name} replayed as the displacement command")
    if warning:
        warn(warning, "warning")
    return name
