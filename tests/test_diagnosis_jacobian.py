"""``damperlab diagnose --jacobian`` (issue 26): the optimiser's Jacobian of every fit of a diagnosis, as
calibrate's option, and the reason an exact Jacobian did not apply in the summary, diagnosis.json and on stderr."""

import json
import warnings

import pytest

import damperlab as dl
from damperlab.cli import main
from damperlab.parameters import leaves
from damperlab.valves import physical_valves

NOISE = 0.01  # accelerometer noise rms [m/s^2]
BLEED = "damper.valves.base_compression.bleed_area"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The disc-valve damper (whose bleed areas the sensitivity solver refuses: they reshape the valve
    tables), a 1.5 s golden test and a part with the base compression valve's bleed area −20 %."""
    folder = tmp_path_factory.mktemp("diagnose_jacobian")
    p, _ = physical_valves(dl.replace(dl.default_parameters(), {"test.duration": 1.5}))
    part = dl.replace(p, {BLEED: 0.8 * float(leaves(p)[BLEED])})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dl.AccuracyWarning)
        dl.write_measurement(dl.synthesize(p, noise=NOISE, seed=31), folder / "golden.csv")
        dl.write_measurement(dl.synthesize(part, noise=NOISE, seed=32), folder / "part.csv")
    dl.save_parameters(p, folder / "disc.toml")
    return folder


def _run(files, out, *extra):
    return main(["diagnose", "--golden", str(files / "golden.csv"), "--part", str(files / "part.csv"),
                 "--params", str(files / "disc.toml"), "--noise-rms", str(NOISE),
                 "--candidate", "base_compression", "--no-screen", "--no-fv", "--no-figures", "--no-progress",
                 "--out", str(out), *extra])


def test_the_exact_jacobian_falls_back_and_says_why(files, capsys):
    """Asked for on a set it does not apply to (a disc valve's bleed area), every fit uses forward
    differences (said in its jacobian_check) and the reason is in the summary, diagnosis.json (each fit's
    jacobian_check and the notes) and on stderr."""
    out = files / "sensitivity"
    assert _run(files, out, "--jacobian", "sensitivity") == 0
    printed = capsys.readouterr()
    data = json.loads((out / "diagnosis.json").read_text())
    reason = "changes the shape of the valve tables"
    assert [n["fits"] for n in data["jacobian_notes"]] == [["golden", "part"]], data["jacobian_notes"]
    assert reason in data["jacobian_notes"][0]["reason"]
    assert all(reason in data[f]["jacobian_check"]["exact_jacobian_refused"] for f in ("golden", "part"))
    assert "NOTE (golden, part): the exact Jacobian was asked for but does not apply" in printed.out
    assert "damperlab diagnose: NOTE" in printed.err and reason in printed.err
    assert all(data[f]["jacobian_check"]["optimiser_jacobian"] == "fd" for f in ("golden", "part"))
    assert data["moved"] == [BLEED]


def test_a_bad_jacobian_exits_2(files, capsys, tmp_path):
    assert _run(files, tmp_path / "o", "--jacobian", "exact") == 2
    err = capsys.readouterr().err
    assert "--jacobian" in err and "'exact'" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
