"""Outputs you can trust: nothing written outside --out, atomic files, manifests, no silent
overwrite, and a clear line (not a traceback) when an optional dependency is missing."""

import hashlib
import json
import subprocess
import sys
import textwrap

import pytest

from damperlab._files import OutputFolder, replace_into, safe_name, write_text
from damperlab.cli import main
from damperlab.errors import InputError

EVIL_STUDY = textwrap.dedent("""\
    name = "evil"
    frequency_range = [0, 100]
    bands = [[0, 50], [50, 100]]
    [ranges]
    "x/../../../../ESCAPED" = [0.9, 1.1]
    [[factors]]
    name = "piston_rebound_valve"
    paths = ["damper.valves.piston_rebound.flow_scale"]
    """)


def run_python(code: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def test_safe_name_keeps_a_name_inside_its_folder():
    for hostile in ("x/../../../../ESCAPED", "../up", "/abs/path", "a\\b", "..", "", "con:name\n"):
        name = safe_name(hostile)
        assert name and "/" not in name and "\\" not in name and not name.startswith(".")
    assert safe_name("low") == "low" and safe_name("high_0.7-1.3") == "high_0.7-1.3"
    assert safe_name("x/../../../../ESCAPED") == "x_ESCAPED"


def test_writer_refuses_a_path_outside_the_open_output_folder(tmp_path):
    with OutputFolder(tmp_path / "out", command=["test"]):
        write_text(tmp_path / "out" / "sub" / "ok.txt", "ok")
        with pytest.raises(InputError, match="outside the output folder"):
            write_text(tmp_path / "out" / ".." / "escaped.txt", "no")
        with pytest.raises(InputError, match="outside the output folder"):
            replace_into(tmp_path / "elsewhere.txt", lambda tmp: tmp.write_text("no"))
    assert not (tmp_path / "escaped.txt").exists() and not (tmp_path / "elsewhere.txt").exists()
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert [f["path"] for f in manifest["files"]] == ["sub/ok.txt"]


def test_stale_temporaries_are_removed_and_a_refused_run_leaves_no_trace(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    stale = out / "result.nc.ab12cd34.tmp"  # what a killed atomic write leaves
    stale.write_text("half")
    keep = out / "notes.tmp"  # not one of ours
    keep.write_text("mine")
    with pytest.raises(InputError, match="not empty"):
        with OutputFolder(out):
            pass
    assert not stale.exists() and keep.exists() and not (out / "manifest.json").exists()
    new = tmp_path / "new"
    with pytest.raises(InputError):
        with OutputFolder(new):
            raise InputError("bad option")
    assert not new.exists()


def test_sensitivity_range_name_cannot_escape_out(tmp_path, monkeypatch):
    """Regression (issue 9, defect 1): a range 'x/../../../../ESCAPED' wrote CSV/PNG/SVG outside --out."""
    work = tmp_path / "a" / "b" / "c" / "d"
    work.mkdir(parents=True)
    (work / "study.toml").write_text(EVIL_STUDY)
    monkeypatch.chdir(work)
    code = main(["sensitivity", "--study", "study.toml", "--out", "D", "--scheduler", "serial", "--no-progress",
                 "--set", "test.duration=1.0"])
    assert code == 0
    written = {p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file()}
    outside = {p for p in written if not p.startswith("a/b/c/d/D/") and p != "a/b/c/d/study.toml"}
    assert outside == set()
    assert any("ESCAPED" in p and p.endswith(".csv") for p in written)  # the range's files, renamed inside
    assert any("ESCAPED" in p and p.endswith(".png") for p in written)
    manifest = json.loads((work / "D" / "manifest.json").read_text())
    for entry in manifest["files"]:
        data = (work / "D" / entry["path"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == entry["sha256"] and len(data) == entry["bytes"]
    assert manifest["command_line"][:2] == ["damperlab", "sensitivity"] and manifest["parameter_hash"]
    # a study resumes into its own folder: the same command again is accepted, nothing recomputed
    assert main(["sensitivity", "--study", "study.toml", "--out", "D", "--scheduler", "serial", "--no-progress",
                 "--set", "test.duration=1.0", "--no-figures"]) == 0
    again = json.loads((work / "D" / "manifest.json").read_text())
    assert {f["path"] for f in again["files"]} == {f["path"] for f in manifest["files"]}


def test_single_run_refuses_a_non_empty_out_without_force(tmp_path, capsys):
    out = tmp_path / "sim"
    args = ["simulate", "--set", "test.duration=0.5", "--no-progress", "--no-figures", "--out", str(out)]
    assert main(args) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert {f["path"] for f in manifest["files"]} == {"result.nc", "summary.json"}
    assert manifest["status"] == "complete" and manifest["damperlab_version"]
    assert manifest["parameter_hash"] == json.loads((out / "summary.json").read_text())["parameter_hash"]
    before = (out / "result.nc").stat().st_mtime_ns
    capsys.readouterr()
    assert main(args) == 2
    assert "not empty" in capsys.readouterr().err and (out / "result.nc").stat().st_mtime_ns == before
    assert main([*args, "--force"]) == 0


def test_single_files_refuse_to_overwrite_without_force(tmp_path, capsys):
    path = tmp_path / "p.toml"
    assert main(["params", "export", str(path)]) == 0
    assert main(["params", "export", str(path)]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["params", "export", "--out", str(path), "--force"]) == 0
    report = tmp_path / "r.html"
    report.write_text("keep me")
    assert main(["report", str(tmp_path), "--out", str(report)]) == 2
    assert report.read_text() == "keep me"
    measurement = tmp_path / "m.csv"
    measurement.write_text("keep me")
    assert main(["synthesize", "--out", str(measurement), "--set", "test.duration=0.5", "--no-progress"]) == 2
    assert measurement.read_text() == "keep me"


def test_without_matplotlib_simulate_runs_and_skips_figures(tmp_path):
    r = run_python("""
        import sys
        sys.modules["matplotlib"] = None  # as after 'pip install damperlab' without the plot extra
        from damperlab.cli import main
        sys.exit(main(["simulate", "--set", "test.duration=0.5", "--no-progress", "--out", "sim"]))
        """, tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "damperlab[plot]" in r.stderr and "figures skipped" in r.stderr
    assert (tmp_path / "sim" / "result.nc").exists() and not list((tmp_path / "sim").glob("*.png"))


def test_without_salib_morris_says_which_extra_to_install(tmp_path):
    r = run_python("""
        import sys
        sys.modules["SALib"] = None
        from damperlab.cli import main
        sys.exit(main(["sensitivity", "--method", "morris", "--no-progress", "--workers", "1", "--out", "s"]))
        """, tmp_path)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = [line for line in r.stderr.splitlines() if "error" in line]
    assert len(lines) == 1 and "damperlab[sensitivity]" in lines[0] and "SALib" in lines[0]
