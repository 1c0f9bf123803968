"""Meta-tests: every command parses and documents itself, every public name has a docstring."""

import inspect

import pytest

import damperlab
from damperlab.cli import COMMANDS, build_parser, main


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(command, capsys):
    assert main([command, "--help"]) == 0
    assert "usage: damperlab " + command in capsys.readouterr().out


def test_parser_lists_every_command():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) == set(COMMANDS)


@pytest.mark.parametrize("name", damperlab.__all__)
def test_public_api_is_documented(name):
    obj = getattr(damperlab, name)
    assert inspect.getdoc(obj), f"damperlab.{name} has no docstring"
