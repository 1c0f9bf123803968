"""The wheel carries the package data, the worked example, the notebook and the real dyno files."""

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_holds_examples_and_dyno_data(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q", "-w", str(tmp_path)],
                   check=True, capture_output=True, timeout=300)
    names = zipfile.ZipFile(next(tmp_path.glob("damperlab-*.whl"))).namelist()
    shared = [n.split("/data/share/damperlab/", 1)[1] for n in names if "/data/share/damperlab/" in n]
    for expected in ("examples/workflow.py", "examples/tutorial.ipynb", "data/dyno/README.md"):
        assert expected in shared
    assert sum(n.endswith(".csv") for n in shared) == len(list((ROOT / "tests" / "data" / "dyno").glob("*.csv")))
    assert "damperlab/parameters/data/czop_wszolek.toml" in names
    assert any(n.startswith("damperlab/report/templates/") for n in names)
