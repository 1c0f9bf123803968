"""The workflow example runs end to end (simulate → calibrate → sensitivity → F–v → optimise → report)."""

import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "workflow.py"


def test_workflow_example_runs_and_writes_the_report(tmp_path):
    run = subprocess.run([sys.executable, str(EXAMPLE), "--quick", "--out", str(tmp_path)], capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    report = (tmp_path / "report.html").read_text(encoding="utf-8")
    for section in ("Simulation", "Calibration", "Sensitivity", "Force", "optimisation"):
        assert section in report
    assert (tmp_path / "calibration" / "calibrated.toml").exists()
    assert "optimise:" in run.stdout
