"""The seal's pressure swing in the friction loop fit (issue 21, session 10: the rest of the F_S/F_C bias)."""

import numpy as np
import pytest

import damperlab as dl
from damperlab.fv.friction_loop import LAW_NAMES, _design, fit_friction_loop, friction_test_drive, run_friction_test
from damperlab.fv.seal_swing import seal_pressure_swing
from damperlab.simulation import simulate

LUGRE = dl.replace(dl.default_parameters(), {"damper.friction.law": "lugre"})


@pytest.fixture(scope="module")
def record():
    return run_friction_test(LUGRE)


def test_the_swing_follows_the_full_models_rebound_pressure(record):
    """Against the full model's rebound-chamber pressure over the kept record: the mean alone misses it by 8.1 kPa
    rms, the mean plus the swing by 2.0 kPa (the swing spans 0-24 kPa); 64 against 256 tabulated speeds: 0.02 Pa."""
    run = simulate(LUGRE, friction_test_drive(), output_rate=500.0, settle_time=0.0, substeps=2,
                   accuracy_estimate=False)
    gauge = np.asarray(run["rebound_pressure"]) - LUGRE.damper.fluid.atmospheric_pressure
    velocity = -(lambda X: X[:, 2] + X[:, 3])(_design(record))
    swing = seal_pressure_swing(LUGRE, velocity)
    keep = record.time > 0.25 * record.time[-1]
    mean_only = np.sqrt(np.mean((gauge - record.seal_gauge_pressure)[keep] ** 2))
    with_swing = np.sqrt(np.mean((gauge - record.seal_gauge_pressure - swing + swing.mean())[keep] ** 2))
    assert with_swing < 0.35 * mean_only and np.min(swing) >= 0.0
    assert np.max(np.abs(seal_pressure_swing(LUGRE, velocity, 256) - swing)) < 1e-4 * np.ptp(swing)


def test_the_swing_takes_the_rest_of_the_breakaway_ratio_bias(record):
    """Noise-free full-model record: F_S/F_C −0.258 % with the mean seal pressure, −0.022 % with its swing."""
    truth = np.array([getattr(LUGRE.damper.friction, n) for n in LAW_NAMES])
    held, swing = (fit_friction_loop(record, LUGRE, seal_swing=s) for s in (False, True))
    before, after = (f.values[:4] / truth - 1.0 for f in (held, swing))
    assert abs(before[1]) > 2e-3 and abs(after[1]) < 6e-4, (before, after)
    assert np.all(np.abs(after) < 2.5e-3) and swing.residual_rms <= held.residual_rms
    assert swing.as_dict()["seal_swing"] and not held.seal_swing


def test_the_command_fits_with_the_swing_and_refuses_it_where_it_is_not_derived(tmp_path, capsys):
    import json
    from damperlab.cli import main
    assert main(["friction", "--set", "damper.friction.law=lugre", "--seal-swing", "--noise-rms", "0.5",
                 "--no-figures", "--out", str(tmp_path / "s")]) == 0
    assert json.loads((tmp_path / "s" / "friction.json").read_text())["fit"]["seal_swing"] is True
    assert main(["friction", "--params", "monotube", "--seal-swing", "--out", str(tmp_path / "m")]) == 2
    assert "--seal-swing: the seal's pressure swing is derived for a plain twin-tube" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def test_a_measured_records_seal_pressure_is_its_mean_not_the_charge(record):
    """A measured record's seal pressure was the gas charge; a virtual test's is the rebound chamber's mean over the
    record, 11.3 kPa above the charge on the default test (the valves' mean swing 12.5 kPa, the static equilibrium
    -1.2 kPa): 0.078 N of F_0. Now the static pressure plus the mean swing along the measured stroke: within 48 Pa."""
    from damperlab.fv.friction_loop import record_from_measurement
    from damperlab.measurement import Measurement
    rate = 1.0 / (record.time[1] - record.time[0])
    measured = record_from_measurement(Measurement({"stroke": record.stroke, "load_cell_force": record.force}, rate,
                                                   {"stroke": "m", "load_cell_force": "N"}, {"source": "slow.csv"}),
                                       LUGRE)
    charge = LUGRE.damper.geometry.gas_pressure - LUGRE.damper.fluid.atmospheric_pressure
    assert record.seal_gauge_pressure - charge > 1e4  # the finding: the charge misses the record's mean by 11 kPa
    assert abs(measured.seal_gauge_pressure - record.seal_gauge_pressure) < 200.0
    assert measured.force_channel == "load_cell_force" and record.force_channel == "load_cell_force"
    area = LUGRE.damper.friction.seal_pressure_area
    assert area * abs(measured.seal_gauge_pressure - record.seal_gauge_pressure) < 0.0014  # N of F_0
