"""One command-line grammar (issue 13, item 5): the same option names and forms on every command."""

import argparse
import subprocess
import sys

import pytest

from damperlab.cli import COMMANDS, OUTPUT_KIND, build_parser, main
from damperlab.cli._common import parse_band
from damperlab.errors import InputError


def subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {s: a for a in parser._actions for s in a.option_strings}


WRITERS = sorted(name for name, kind in OUTPUT_KIND.items() if name != "params")
FIGURES = ("simulate", "calibrate", "sensitivity", "fv", "optimize", "demo")
PROGRESS = ("simulate", "synthesize", "calibrate", "sensitivity", "fv", "optimize", "demo")


@pytest.mark.parametrize("name", WRITERS)
def test_every_writing_command_has_out_with_a_default(name):
    out = options(subparsers()[name])["--out"]
    assert out.default and not out.required


@pytest.mark.parametrize("name", [n for n in WRITERS if n != "sensitivity"])
def test_every_single_run_has_force(name):
    assert "--force" in options(subparsers()[name])


def test_figure_and_progress_switches_are_everywhere_they_mean_something():
    parsers = subparsers()
    assert set(COMMANDS) >= set(OUTPUT_KIND)
    for name in FIGURES:
        assert "--no-figures" in options(parsers[name]), name
    for name in PROGRESS:
        assert "--no-progress" in options(parsers[name]), name


def test_one_name_for_noise_and_tolerance_old_spellings_kept():
    parsers = subparsers()
    for name in ("synthesize", "calibrate"):
        assert options(parsers[name])["--noise-rms"].dest == "noise_rms"
    assert parsers["synthesize"].parse_args(["--noise", "0.2"]).noise_rms == 0.2  # deprecated alias
    for name in ("fv", "optimize"):
        assert options(parsers[name])["--tolerance"].dest == "tolerance"
    assert parsers["fv"].parse_args(["--relative-tolerance", "0.2"]).tolerance == 0.2
    for parser in parsers.values():  # the old names exist only as aliases of the new ones
        opts = options(parser)
        assert "--relative-tolerance" not in opts or opts["--relative-tolerance"] is opts["--tolerance"]
        assert "--noise" not in opts or opts["--noise"] is opts["--noise-rms"]


def test_bands_are_low_colon_high_everywhere():
    from damperlab.cli.calibrate import band_from_args

    assert parse_band("50:500") == (50.0, 500.0, 1.0) and parse_band("0:70:2") == (0.0, 70.0, 2.0)
    parsers = subparsers()
    assert band_from_args(parsers["calibrate"].parse_args(["--measurement", "m.csv", "--band", "5:300"]).band) == (
        5.0, 300.0)
    assert band_from_args(parsers["calibrate"].parse_args(["--measurement", "m.csv", "--band", "5", "300"]).band) == (
        5.0, 300.0)  # the old form still works
    assert parsers["optimize"].parse_args(["--band", "50:500:2"]).band == ["50:500:2"]
    for bad in ("500:50", "a:b", "50", "0:70:-1", "nan:5"):
        with pytest.raises(InputError, match="--band"):
            parse_band(bad)
    with pytest.raises(InputError, match="LOW:HIGH"):
        band_from_args(["0:70:2"])  # a weight means nothing for the calibration residual


def test_version_is_fast_and_imports_no_numerics():
    code = ("import sys; from damperlab.cli import main; main(['--version']); "
            "print(sorted(m for m in ('numpy', 'numba', 'scipy', 'xarray') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.splitlines()[-1] == "[]", r.stdout + r.stderr
    assert r.stdout.splitlines()[0].count(".") >= 1  # a version number


def test_lazy_namespace_keeps_the_public_api():
    import damperlab
    import damperlab.synthesize  # the submodule of the same name as the function

    assert callable(damperlab.synthesize) and callable(damperlab.simulate)
    assert set(damperlab.__all__) <= set(dir(damperlab))
    with pytest.raises(AttributeError):
        damperlab.no_such_name


def test_bad_band_is_exit_2(capsys, tmp_path):
    assert main(["optimize", "--band", "500:50", "--out", str(tmp_path / "never-written")]) == 2
    assert "--band" in capsys.readouterr().err and not (tmp_path / "never-written").exists()


def test_top_level_help_needs_no_command_module():
    from damperlab.cli import SUMMARIES

    full = subparsers()
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {a.dest: a.help for a in action._choices_actions}
    assert {name: helps[name] for name in SUMMARIES if name in full} == {n: s for n, s in SUMMARIES.items() if n in full}
    code = ("import sys; from damperlab.cli import main; main(['--help'])")
    r = subprocess.run([sys.executable, "-c", code + "; print('numpy' in sys.modules)"], capture_output=True,
                       text=True, timeout=60)
    assert "simulate" in r.stdout and r.stdout.splitlines()[-1] == "False", r.stdout + r.stderr


def test_one_progress_convention_in_the_api():
    import damperlab as dl
    from damperlab.executor import make_executor

    params = dl.replace(dl.default_parameters(), {"test.duration": 0.5})
    seen = []
    dl.simulate(params, progress=lambda done, total: seen.append((done, total)))
    assert seen[0] == (0.0, seen[-1][1]) and seen[-1][0] == seen[-1][1]  # starts at 0 after compiling
    dl.simulate(params, progress=False)
    with pytest.raises(InputError, match="progress"):
        dl.simulate(params, progress="yes")
    runs = []
    with make_executor("serial") as executor:
        executor.map(abs, [-1, -2, -3], progress=lambda done, total: runs.append((done, total)))
    assert runs == [(1.0, 3.0), (2.0, 3.0), (3.0, 3.0)]


def test_sensitivity_samples_option(tmp_path, capsys):
    """issue 13: Sobol's base samples (and Morris trajectories) from the CLI; merged factors are named."""
    from damperlab.cli import main
    assert main(["sensitivity", "--method", "oat", "--samples", "4", "--out", str(tmp_path / "o")]) == 2
    assert "--samples applies to --method morris or sobol only" in capsys.readouterr().err
    out = tmp_path / "s"
    assert main(["sensitivity", "--method", "sobol", "--samples", "4", "--set", "test.duration=0.5",
                 "--scheduler", "serial", "--no-figures", "--no-progress", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "factor cross_section moves damper.geometry.rod_diameter" in text
    import json
    data = json.loads((out / "sensitivity.json").read_text())
    assert data["runs"] == 4 * (8 + 2)  # N (k + 2) for the 8 global factors


@pytest.mark.parametrize("value", ["-1", "4294967296", "1.5"])
def test_every_seed_option_refuses_what_the_generators_cannot_take_naming_it(value, capsys):
    """review7: ``friction --seed -1 --noise-rms 0.5`` (and synthesize, optimize) ended in numpy's ValueError
    traceback; every command's --seed now takes 0 to 2**32 - 1 and argparse refuses the rest (exit 2)."""
    seeded = {name: p for name, p in subparsers().items() if "--seed" in options(p)}
    assert {"friction", "synthesize", "optimize", "calibrate"} <= set(seeded)
    for name, parser in seeded.items():
        assert parser.parse_args(["--seed", "7"]).seed == 7
        with pytest.raises(SystemExit) as exit_:
            parser.parse_args(["--seed", value])
        assert exit_.value.code == 2
        assert f"argument --seed: {value!r}" in capsys.readouterr().err, name
