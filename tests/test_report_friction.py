"""``damperlab report`` knows ``damperlab friction`` folders: before, it refused them ("no damperlab output found"),
so a friction run's warnings reached its manifest but neither friction.json nor any report (item 7 of fixes4)."""

import json

from damperlab.cli import main
from damperlab.report import build_report


def test_a_friction_folder_is_reported_with_its_warning(tmp_path):
    out = tmp_path / "fr"  # 5 psi is below atmospheric: the seal-pressure fit warns that its charge tells nothing
    assert main(["friction", "--set", "damper.friction.law=lugre", "--charges", "2bar,5psi", "--cycles", "1",
                 "--no-figures", "--out", str(out)]) == 0
    data = json.loads((out / "friction.json").read_text())
    [warning] = [w for w in data["warnings"] if "at or below atmospheric" in w]
    verdicts = []
    page = build_report([out], tmp_path / "r.html", verdicts=verdicts).read_text()
    assert sum(warning in v.text for v in verdicts if v.status == "warn") == 1
    assert 'id="sec-friction"' in page and "seal_pressure_area" in page and "Records of the seal pressure fit" in page
    fitted = data["seal_pressure_fit"]["parameters"]["seal_pressure_area"]
    assert f"{fitted['value']:.4g}" in page  # the value, as the table shows it


def test_a_bristle_damping_folder_shows_its_fitted_values(tmp_path):
    """friction --programme bristle-damping writes its fit under bristle_damping_fit: the report showed no table of
    it (only seal_pressure_fit and fit were read). The JSON here is a BristleDampingFit's own as_dict (the command's
    15 s programme is run in tests/test_friction_damping.py)."""
    import numpy as np

    from damperlab.fv.friction_damping import NAMES, BristleDampingFit

    values = np.array([40.0, 1.2, 0.004, 2.0e5, 2345.6])
    fit = BristleDampingFit(NAMES, values, 0.01 * values, np.column_stack([0.98 * values, 1.02 * values]), 0.95,
                            np.array([3.1e5, 3.1e5]), np.array([45.0, 45.0]), np.zeros((2, 6)),
                            np.array([0.5, 0.51]), 4000, True, "converged")
    out = tmp_path / "bd"
    out.mkdir()
    (out / "friction.json").write_text(json.dumps({"test": {"programme": "bristle-damping"},
                                                   "bristle_damping_fit": fit.as_dict(), "warnings": []}))
    page = build_report([out], tmp_path / "r.html").read_text()
    assert "bristle_damping" in page and "2346" in page and "Records of the bristle damping fit" in page
    assert "small sine" in page and "seal pressure fit over" not in page



def test_a_fit_with_the_seal_swing_says_so(tmp_path):
    """review7: a ``--seal-swing`` fit (another loop model, other values: F_S/F_C −0.258 → −0.022 % on the noise-free
    record) was reported under the same title as one without; its table and run line now say the swing was modelled."""
    import dataclasses

    import numpy as np

    from damperlab.fv.friction_damping import NAMES, BristleDampingFit

    values = np.array([40.0, 1.2, 0.004, 2.0e5, 2345.6])
    fit = BristleDampingFit(NAMES, values, 0.01 * values, np.column_stack([0.98 * values, 1.02 * values]), 0.95,
                            np.array([3.1e5, 3.1e5]), np.array([45.0, 45.0]), np.zeros((2, 6)),
                            np.array([0.5, 0.51]), 4000, True, "converged")
    pages = {}
    for swing in (False, True):
        out = tmp_path / f"bd{swing}"
        out.mkdir()
        data = dataclasses.replace(fit, seal_swing=swing).as_dict()
        assert data["seal_swing"] is swing
        (out / "friction.json").write_text(json.dumps({"test": {"programme": "bristle-damping"},
                                                       "bristle_damping_fit": data, "warnings": []}))
        pages[swing] = build_report([out], tmp_path / f"r{swing}.html").read_text()
    assert "pressure swing modelled" in pages[True] and "pressure swing modelled" not in pages[False]
