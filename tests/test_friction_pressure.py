"""The seal-pressure coefficient of the LuGre law identified from slow sines at several gas charges (issue 21)."""

import dataclasses

import numpy as np
import pytest

import damperlab as dl
from damperlab.fv.friction_loop import fit_friction_loop, model_force
from damperlab.fv.friction_pressure import DEFAULT_CHARGES, NAMES, fit_seal_pressure, run_friction_tests

LUGRE = dl.replace(dl.default_parameters(), {"damper.friction.law": "lugre"})
FR = LUGRE.damper.friction
TRUTH = np.array([getattr(FR, n) for n in NAMES])


@pytest.fixture(scope="module")
def records():
    return run_friction_tests(LUGRE, DEFAULT_CHARGES, noise=0.5, seed=0)


def test_charges_recover_the_seal_pressure_coefficient_from_the_full_model(records):
    """Full-model records at 2, 5 and 12 bar (0.5 N noise): one fit gives F_0 and A_p, which one charge cannot
    split. Measured: A_p +0.7 % (0.9 se), F_0 +0.2 %; coverage over 40 seeds: benchmarks/friction_fit.py --charges."""
    pressures = [r.seal_gauge_pressure for r in records]
    assert pressures[0] < 1.5e5 < 3e5 < pressures[1] < 5e5 < 1e6 < pressures[2]  # the rebound chamber holds the charge
    fit = fit_seal_pressure(records, LUGRE)
    assert fit.success and np.allclose(fit.residual_rms, 0.5, rtol=0.05)  # the noise: the law fits every record
    for name, value, se, truth in zip(NAMES, fit.values, fit.standard_errors, TRUTH):
        assert abs(value / truth - 1) < 0.03 and 0 < se < 0.02 * truth, name
        assert abs(value - truth) < 4 * se, name
    np.testing.assert_allclose(fit.coulomb_at_tests, fit.values[0] + fit.values[1] * fit.seal_gauge_pressures,
                               rtol=1e-12)
    # the start set's A_p is not used: a start holding none gives the same law ...
    blind = fit_seal_pressure(records, dl.replace(LUGRE, {"damper.friction.seal_pressure_area": 0.0}))
    np.testing.assert_allclose(blind.values, fit.values, rtol=1e-9)
    # ... where the one-charge fit, given that start, puts the whole pressure part into F_0 (the old gap)
    one = fit_friction_loop(records[2], dl.replace(LUGRE, {"damper.friction.seal_pressure_area": 0.0}))
    assert one.values[0] - FR.max_force == pytest.approx(FR.seal_pressure_area * pressures[2], rel=0.1)
    fitted = fit.parameters(dl.default_parameters())
    assert fitted.damper.friction.law == "lugre" and fitted.damper.friction.seal_pressure_area == fit.values[1]
    # the fit's own loop model of each record, from the fitted set, is the force the fit matched
    for i, r in enumerate(records):
        kept = r.time >= r.time[0] + 0.25 * (r.time[-1] - r.time[0])  # the fit's default discard
        rms = np.sqrt(np.mean((model_force(r, fit.loop_values(i), fitted) - r.force)[kept] ** 2))
        assert rms == pytest.approx(fit.residual_rms[i], rel=1e-6)


def test_seal_pressure_intervals_cover_on_records_of_the_fits_own_model(records):
    """A bounded coverage count (6 seeds, two charges). Measured over 40 seeds on these two charges: 35, 37, 40, 36,
    39 of 40 (F_0, A_p, F_S/F_C, v_S, σ0); on the programme's three, benchmarks/friction_fit.py --charges."""
    pair = [records[0], records[2]]
    exact = fit_seal_pressure([dataclasses.replace(r, force=r.force) for r in pair], LUGRE)
    clean = [model_force(r, np.concatenate([TRUTH[[0, 2, 3, 4]], exact.nuisance[i]]), LUGRE)
             for i, r in enumerate(pair)]
    inside = np.zeros(len(NAMES), dtype=int)
    for seed in range(6):
        noisy = [dataclasses.replace(r, force=c + np.random.default_rng([seed, i]).normal(0.0, 0.5, c.size))
                 for i, (r, c) in enumerate(zip(pair, clean))]
        low, high = fit_seal_pressure(noisy, LUGRE).intervals.T
        inside += (low <= TRUTH) & (TRUTH <= high)
    assert np.all(inside >= 4), dict(zip(NAMES, inside))  # P(<= 3 of 6 | 95 %) = 0.002


def test_seal_pressure_fit_refuses_what_cannot_identify_it(records):
    with pytest.raises(dl.InputError, match="at least two friction test records"):
        fit_seal_pressure(records[:1], LUGRE)
    same = dataclasses.replace(records[0], seal_gauge_pressure=records[1].seal_gauge_pressure)
    with pytest.raises(dl.InputError, match="do not differ; A_p needs tests at two or more gas charges"):
        fit_seal_pressure([same, records[1]], LUGRE)
    for charges in ((5e5,), (5e5, 5e5), (5e5, 2e9), ("x", 5e5)):
        with pytest.raises(dl.InputError, match="friction test charges"):
            run_friction_tests(LUGRE, charges)


def test_friction_command_with_charges(tmp_path, capsys):
    import json
    from damperlab.cli import main
    out = tmp_path / "fr"
    assert main(["friction", "--set", "damper.friction.law=lugre", "--charges", "2bar,1.2MPa", "--noise-rms", "0.5",
                 "--out", str(out)]) == 0
    data = json.loads((out / "friction.json").read_text())
    assert data["test"]["gas_charges_Pa"] == [2e5, 1.2e6] and data["seal_pressure_fit"]["success"]
    area = data["seal_pressure_fit"]["parameters"]["seal_pressure_area"]
    assert area["interval"][0] < FR.seal_pressure_area < area["interval"][1]
    assert dl.load_parameters(out / "friction_parameters.toml").damper.friction.seal_pressure_area == area["value"]
    assert (out / "friction_loop.png").stat().st_size > 0
    for bad in ("2bar", "2 furlong,5bar", "x,5bar"):
        assert main(["friction", "--set", "damper.friction.law=lugre", "--charges", bad, "--out",
                     str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "need at least two different gas pressures" in err and "--charges 'x,5bar': 'x' is not a pressure" in err


def test_friction_command_fits_measured_records_at_their_charges(records, tmp_path, capsys):
    import json
    from damperlab.cli import main
    from damperlab.measurement import Measurement
    from damperlab.synthesize import write_measurement
    files = []
    for i in (0, 2):
        r = records[i]
        m = Measurement({"stroke": r.stroke, "load_cell_force": r.force}, 500.0, {"stroke": "m", "load_cell_force": "N"},
                        {"source": f"slow_{i}.csv"}, synthetic=True)
        files += ["--measurement", str(write_measurement(m, tmp_path / f"slow_{i}.csv"))]
    out = tmp_path / "fr"
    assert main(["friction", "--set", "damper.friction.law=lugre", *files, "--charges", "2bar,12bar", "--no-figures",
                 "--out", str(out)]) == 0
    data = json.loads((out / "friction.json").read_text())
    # the static pressure less p0 plus the valves' mean swing along the stroke (session 11), the record's mean (35 and
    # 80 Pa off); before, the charge less p0 (1e5, 1.1e6 Pa: 12.5 and 4.6 kPa off)
    assert [r["seal_gauge_pressure_Pa"] for r in data["seal_pressure_fit"]["records"]] == pytest.approx(
        [records[0].seal_gauge_pressure, records[2].seal_gauge_pressure], abs=200.0)
    assert data["seal_pressure_fit"]["parameters"]["seal_pressure_area"]["value"] == pytest.approx(
        FR.seal_pressure_area, rel=0.05)
    assert main(["friction", *files, "--charges", "2bar,5bar,12bar", "--out", str(tmp_path / "bad")]) == 2
    assert main(["friction", *files, "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "--charges gives 3 gas charges for 2 --measurement files" in err and "several records need --charges" in err


def test_charges_below_atmospheric_are_named_as_such():
    """Review3: `friction --charges 0.2bar,0.5bar` was refused as 'seal gauge pressures [0.0, 0.0] Pa do not differ',
    the records' own pressures (below atmospheric, which the seal law takes as 0) left unsaid."""
    from damperlab.fv.friction_loop import FrictionRecord
    t = np.linspace(0.0, 8.0, 400)
    below = [FrictionRecord(t, 2e-3 * np.sin(t), np.ones_like(t), p) for p in (-8e4, -5e4)]
    with pytest.raises(dl.InputError, match=r"do not differ.*-80000.*-50000.* at or below atmospheric"):
        fit_seal_pressure(below, LUGRE)


def test_a_record_below_atmospheric_is_warned_in_the_fit_and_its_json(records):
    """Review3: `friction --charges 2bar,5psi` ran to exit 0 with the second charge's seal gauge pressure taken as 0,
    unsaid. The fit now says so in its warnings (and friction.json through as_dict; the CLI prints them)."""
    from dataclasses import replace as dc_replace
    below = dc_replace(records[0], seal_gauge_pressure=-6.5e4)
    fit = fit_seal_pressure([below, records[2]], LUGRE)
    assert len(fit.warnings) == 1 and "record 1's seal gauge pressure -65000 Pa is at or below atmospheric" in (
        fit.warnings[0])
    assert fit.as_dict()["warnings"] == list(fit.warnings)
    assert fit_seal_pressure([records[0], records[2]], LUGRE).warnings == ()
