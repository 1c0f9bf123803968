"""Every benchmark command the code, the docs and the tests cite exists: its script, and each option given.

review6 found the app-latency benchmark's ``--mc-solver`` cited for a figure (an option that never existed), review7
its ``--mc-ladder`` (app.montecarlo.MC_SETTLE_TIME, FVProgramme.newton_tol, montecarlo.toml).
A figure's command must be one that runs and prints it.
"""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITATION = re.compile(r"benchmarks/([a-z_0-9]+)\.py((?:\s+--[a-z][a-z0-9-]*(?:[ =][^\s`)\],;]+)?)*)")


def _cited():
    files = [*ROOT.glob("src/damperlab/**/*.py"), *ROOT.glob("src/damperlab/**/*.toml"), *ROOT.glob("docs/*.md"),
             ROOT / "README.md", *ROOT.glob("tests/*.py"), *ROOT.glob("benchmarks/*.py")]
    for path in files:
        for match in CITATION.finditer(path.read_text(encoding="utf-8")):
            yield path.relative_to(ROOT), match.group(1), re.findall(r"--[a-z][a-z0-9-]*", match.group(2))


def test_every_cited_benchmark_script_and_option_exists():
    missing = []
    for where, script, options in _cited():
        source = ROOT / "benchmarks" / f"{script}.py"
        if not source.is_file():
            missing.append(f"{where}: benchmarks/{script}.py")
            continue
        text = source.read_text(encoding="utf-8")
        missing += [f"{where}: benchmarks/{script}.py {o}" for o in options if f'"{o}"' not in text and f"'{o}'" not in text]
    assert not missing, "\n".join(sorted(set(missing)))
