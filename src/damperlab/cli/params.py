"""``damperlab params show|export PATH``: the parameter set as TOML with units and sources."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..parameters import save_parameters, to_toml
from ._common import add_parameter_options, parameters_from_args


def register(sub) -> None:
    parser = sub.add_parser("params", help="show or export the parameter set (TOML, units and sources as comments)")
    parser.add_argument("action", choices=["show", "export"])
    parser.add_argument("path", nargs="?", help="output file of 'export'")
    add_parameter_options(parser)
    parser.set_defaults(func=run)


def run(args) -> int:
    params = parameters_from_args(args)
    if args.action == "show":
        print(to_toml(params), end="")
        return 0
    if not args.path:
        raise InputError("params export: give the output file, e.g. 'damperlab params export my_damper.toml'")
    path = Path(args.path)
    if path.parent and not path.parent.exists():
        raise InputError(f"params export: folder {path.parent} does not exist")
    save_parameters(params, path)
    print(f"wrote {path}")
    return 0
