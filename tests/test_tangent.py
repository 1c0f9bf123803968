"""Exact Jacobians (damperlab.tangent): the tangent model, the sensitivity solver, the log-PSD Jacobian."""

import warnings

import numpy as np
import pytest

import damperlab as dl
from damperlab.drives import RandomDrive
from damperlab.errors import AccuracyWarning, InputError
from damperlab.parameters import load_parameters
from damperlab.model import CONSTANTS, N_SIGNALS, compile_parameters, equilibrium_state, evaluate
from damperlab.spectra import welch_psd
from damperlab.tangent.jacobian import acceleration_sensitivities, log_psd_jacobian
from damperlab.tangent.model import tangent_rhs

WELCH = {"nperseg": 256, "window": "hamming", "overlap": 0.5, "detrend": "constant"}
_MODEL_CONSTANTS = CONSTANTS.index("reserve_gas_fraction") + 1


def _f(t, y, c, m, scales, grid):
    out = np.empty(len(y))
    evaluate(t, y, c, m.table_x, m.table_y, m.table_d, m.table_n, scales, *grid, out, np.empty(N_SIGNALS))
    return out


def test_tangent_matches_central_differences_of_the_model():
    """ḟ along random state, constant and flow-scale directions equals central differences of evaluate,
    at states from rest (valve pairs inside their blending band) to 30 bar away (valves open, reversed)."""
    p = dl.default_parameters()
    m = compile_parameters(p)
    y0 = equilibrium_state(p, m)
    grid = RandomDrive.from_test(p.test).samples(2000.0, 0.5)
    rng = np.random.default_rng(3)
    n, k = len(y0), 3
    worst, worst_primal = 0.0, 0.0
    for trial in range(60):
        amp = (0.003, 0.03, 0.3, 3.0, 30.0)[trial % 5]
        y = y0 + rng.normal(size=n) * m.state_scale * amp
        S = rng.normal(size=(k, n)) * m.state_scale
        dc = np.zeros((k, len(CONSTANTS)))
        dc[:, :_MODEL_CONSTANTS] = rng.normal(size=(k, _MODEL_CONSTANTS)) * m.constants[:_MODEL_CONSTANTS]
        dc[:, CONSTANTS.index("smoothing_pressure")] = 0.0  # a numerical device: not differentiated
        ds = rng.normal(size=(k, 5))
        dy, dS = np.empty(n), np.empty((k, n))
        t = 0.05 * trial
        tangent_rhs(t, y, S, m.constants, dc, m.table_x, m.table_y, m.table_d, m.table_n, m.scales, ds, *grid, dy,
                    dS)
        f0 = _f(t, y, m.constants, m, m.scales, grid)
        worst_primal = max(worst_primal, np.max(np.abs(dy - f0) / (np.abs(f0) + 1e-300)))
        for j in range(k):  # the best of three steps (the mass rates are differences of large terms)
            errors = []
            for h in (1e-6, 1e-7, 1e-8):
                hi = _f(t, y + h * S[j], m.constants + h * dc[j], m, m.scales + h * ds[j], grid)
                lo = _f(t, y - h * S[j], m.constants - h * dc[j], m, m.scales - h * ds[j], grid)
                fd = (hi - lo) / (2 * h)
                errors.append(np.max(np.abs(fd - dS[j]) / (np.abs(fd) + 1e-9 * np.abs(fd).max())))
            worst = max(worst, min(errors))
    assert worst_primal < 1e-13
    assert worst < 1e-4


def test_log_psd_jacobian_is_the_derivative_of_welch():
    """The polarisation identity gives the Welch PSD's derivative exactly (it is a quadratic form)."""
    rng = np.random.default_rng(0)
    x = rng.normal(size=2048)
    d = rng.normal(size=(2, 2048)) * np.array([[1e-3], [1e4]])  # any scale of the direction
    value, jac = log_psd_jacobian(x, d, 2000.0, **WELCH)
    assert np.allclose(value, np.log10(welch_psd(x, 2000.0, **WELCH)[1]), rtol=0, atol=1e-13)
    for j in range(2):
        h = 1e-4 / np.abs(d[j]).max()
        central = (np.log10(welch_psd(x + h * d[j], 2000.0, **WELCH)[1])
                   - np.log10(welch_psd(x - h * d[j], 2000.0, **WELCH)[1])) / (2 * h)
        assert np.max(np.abs(jac[:, j] - central)) < 1e-6 * np.max(np.abs(central))


@pytest.fixture(scope="module")
def short_run():
    p = dl.default_parameters()
    drive = RandomDrive(duration=0.25, seed=1, band=(p.test.band_low, p.test.band_high), rms=p.test.drive_rms)
    paths = ("damper.topmount.damping", "rig.servo_valve.discharge_coefficient", "damper.friction.max_force",
             "damper.valves.base_intake.flow_scale")
    return p, drive, paths, acceleration_sensitivities(p, paths, drive, newton_tol=1e-9, settle_time=0.1)


def test_sensitivities_match_central_differences_of_simulate(short_run):
    """The rod acceleration's sensitivity equals central differences of simulate() (Newton tolerance 1e-9)."""
    p, drive, paths, sens = short_run
    plain = dl.simulate(p, drive, newton_tol=1e-9, settle_time=0.1, accuracy_estimate=False)["rod_acceleration"]
    assert np.max(np.abs(sens.acceleration - plain)) < 1e-6 * np.max(np.abs(plain))  # the same run
    for j, path in enumerate(paths):
        value = _value(p, path)
        h = 1e-5 * value
        hi, lo = (dl.simulate(dl.replace(p, {path: value + s * h}), drive, newton_tol=1e-9, settle_time=0.1,
                              accuracy_estimate=False)["rod_acceleration"] for s in (1, -1))
        central = (hi - lo) / (2 * h)
        assert np.max(np.abs(sens.sensitivities[j] - central)) < 1e-3 * np.max(np.abs(central)), path


def test_the_sensitivity_tolerance_does_not_move_the_log_psd_jacobian(short_run):
    """At the calibration's Newton tolerance (1e-7) the sensitivities stop at their own tolerance
    (SENSITIVITY_TOL, 1e-6); the log-PSD Jacobian is that of sensitivities converged to 1e-10, to 1e-4."""
    p, drive, paths, _ = short_run
    runs = [acceleration_sensitivities(p, paths, drive, newton_tol=1e-7, settle_time=0.1, sensitivity_tol=s_tol)
            for s_tol in (None, 1e-10)]
    (_, loose), (_, tight) = (log_psd_jacobian(r.acceleration, r.sensitivities, 2000.0, **WELCH) for r in runs)
    size = np.max(np.abs(runs[1].acceleration))  # the same run (the model alone once the sensitivities converge)
    assert np.max(np.abs(runs[0].acceleration - runs[1].acceleration)) < 1e-9 * size
    assert np.all(np.max(np.abs(loose - tight), axis=0) < 1e-4 * np.max(np.abs(tight), axis=0))
    with pytest.raises(InputError, match="sensitivity_tol"):
        acceleration_sensitivities(p, paths, drive, sensitivity_tol=0.0)


def _value(p, path):
    obj = p
    for part in path.split("."):
        obj = getattr(obj, part)
    return float(obj)


def test_log_psd_jacobian_of_a_run(short_run):
    """The log-PSD Jacobian of the run against central differences of the log-PSD (one parameter)."""
    p, drive, paths, sens = short_run
    value = _value(p, paths[1])
    h = 1e-5 * value
    _, jac = log_psd_jacobian(sens.acceleration, sens.sensitivities, 2000.0, **WELCH)
    ends = [log_psd_jacobian(dl.simulate(dl.replace(p, {paths[1]: value + s * h}), drive, newton_tol=1e-9,
                                         settle_time=0.1, accuracy_estimate=False)["rod_acceleration"],
                             np.zeros((1, 500)), 2000.0, **WELCH)[0] for s in (1, -1)]
    central = (ends[0] - ends[1]) / (2 * h)
    assert np.max(np.abs(jac[:, 1] - central)) < 1e-3 * np.max(np.abs(central))


_PARAMETRIC = {"kind": "parametric", "bleed_area": 2e-7, "discharge_coefficient": 0.7, "crack_pressure": 1e6,
               "disc_area_gradient": 1e-12, "max_disc_area": 5e-6, "laminar_pressure": 2e4, "max_pressure": 2e7}


@pytest.mark.parametrize("updates, paths, words", [
    ({"damper.friction.law": "lugre"}, ["damper.topmount.damping"], "friction.law"),
    ({"damper.thermal.enabled": True}, ["damper.topmount.damping"], "thermal and gas"),
    ({"damper.valves.piston_rebound": _PARAMETRIC}, ["damper.valves.piston_rebound.crack_pressure"],
     "shape of the valve tables"),
    ({}, ["damper.valves.smoothing_pressure"], "smoothing_pressure"),
    ({}, ["test.drive_rms"], "drive"),
])
def test_unsupported_cases_are_refused(updates, paths, words):
    p = dl.replace(dl.default_parameters(), updates) if updates else dl.default_parameters()
    drive = RandomDrive(duration=0.2, seed=1)
    with pytest.raises(InputError, match=words.replace(".", r"\.").replace("[", r"\[")):
        acceleration_sensitivities(p, paths, drive, settle_time=0.0)


@pytest.mark.parametrize("name, words", [("monotube", "monotube"), ("cdc", "semi-active"),
                                         ("rebound_stop", "rebound stop")])
def test_other_topologies_and_elements_are_refused(name, words):
    p = load_parameters(name)
    with pytest.raises(InputError, match=words):
        acceleration_sensitivities(p, ["damper.topmount.damping"], RandomDrive(duration=0.2, seed=1),
                                   settle_time=0.0)


@pytest.fixture(scope="module")
def record():
    """A noiseless 1.5 s virtual-rig test at c_TM = 20 N s/m, ζ_v = 1.2."""
    from damperlab.synthesize import synthesize
    truth = dl.replace(dl.default_parameters(), {"damper.topmount.damping": 20.0, "rig.servo_valve.damping_ratio": 1.2})
    with warnings.catch_warnings():  # the record's own accuracy estimate (0.07 dB on 1.5 s) is not what is tested
        warnings.simplefilter("ignore", AccuracyWarning)
        return synthesize(truth, RandomDrive(duration=1.5, seed=1))


def test_calibration_exact_jacobian_matches_central_differences(record):
    """Evaluator(jacobian="sensitivity"): ∂ε/∂u in unit coordinates (a log10 transform included) against
    central differences of the residual."""
    from damperlab.calibration import CalibrationProblem, Evaluator, ModelPool
    free = ["damper.topmount.damping", "rig.actuator.leakage_area"]
    problem = CalibrationProblem(record, dl.default_parameters(), free)
    assert problem.free[1].transform == "log10"
    u = problem.to_unit(problem.start_values())
    with ModelPool(problem, 1) as pool:
        evaluator = Evaluator(problem, pool, jacobian="sensitivity")
        exact = evaluator.jacobian(u)
        assert evaluator.log[-1].purpose == "sensitivity"
        h = 1e-4
        central = np.column_stack([(evaluator.residual(u + h * e) - evaluator.residual(u - h * e)) / (2 * h)
                                   for e in np.eye(len(u))])
    error = np.max(np.abs(exact - central), axis=0) / np.max(np.abs(central), axis=0)
    assert np.all(error < 1e-3), error
    with pytest.raises(InputError, match="jacobian must be one of"):
        Evaluator(problem, None, jacobian="adjoint")


def test_calibration_with_the_exact_jacobian_recovers_the_truth(record):
    from damperlab.calibration import calibrate
    result = calibrate(record, dl.default_parameters(), free=["damper.topmount.damping",
                                                               "rig.servo_valve.damping_ratio"],
                       method="lm", jacobian="sensitivity")
    assert result.values["damper.topmount.damping"] == pytest.approx(20.0, rel=0.02)
    assert result.values["rig.servo_valve.damping_ratio"] == pytest.approx(1.2, rel=0.02)
    assert result.fit["jacobian_check"]["optimiser_jacobian"] == "sensitivity"
    assert any(e["purpose"] == "sensitivity" for e in result.evaluations["lm"])
    with pytest.raises(InputError, match="jacobian must be one of"):
        calibrate(record, dl.default_parameters(), free=["damper.topmount.damping"], jacobian="adjoint")


@pytest.mark.parametrize("jacobian", ["fd", "sensitivity"])
def test_a_jacobian_free_optimiser_still_gets_the_forward_jacobian(record, jacobian):
    """Nelder–Mead computes no Jacobian, so the solve makes one at the estimate with the chosen option
    (the option's name once shadowed the central Jacobian there: an InputError)."""
    from damperlab.calibration import calibrate
    result = calibrate(record, dl.default_parameters(), free=["rig.servo_valve.damping_ratio"], method="nm",
                       max_iterations=4, workers=1, jacobian=jacobian)
    assert np.isfinite(result.fit["jacobian_check"]["relative_difference"]["rig.servo_valve.damping_ratio"])


def test_refusal_names_the_cause_before_any_run():
    from damperlab.tangent import refusal
    paths = ["damper.topmount.damping"]
    assert refusal(dl.default_parameters(), paths) is None
    lugre = dl.replace(dl.default_parameters(), {"damper.friction.law": "lugre"})
    assert "friction.law" in refusal(lugre, paths)
    assert "rebound stop" in refusal(load_parameters("rebound_stop"), paths)
    # the reason only: each caller says what it fell back to (review: the uncertainty fallback's note advised
    # "use jacobian='fd'", the optimiser's option, to a user who had asked for the other one)
    assert "jacobian=" not in refusal(lugre, paths)


def test_calibration_falls_back_to_differences_where_the_exact_jacobian_does_not_apply(record):
    """jacobian="sensitivity" with a valve table's shape free: forward differences, and the result says why."""
    from damperlab.calibration import calibrate
    params = dl.replace(dl.default_parameters(), {"damper.valves.piston_rebound": _PARAMETRIC})
    result = calibrate(record, params, free=["damper.valves.piston_rebound.crack_pressure:5e5:2e6"], method="lm",
                       max_iterations=1, workers=1, jacobian="sensitivity")
    check = result.fit["jacobian_check"]
    assert check["optimiser_jacobian"] == "fd"
    assert "shape of the valve tables" in check["exact_jacobian_refused"]
    assert not any(e["purpose"] == "sensitivity" for e in result.evaluations["lm"])
    assert any(e["purpose"] == "jacobian" for e in result.evaluations["lm"])


def test_cli_jacobian_flag():
    """--jacobian and --uncertainty-jacobian are the API's options (the multi-test form: tests/test_tangent_multi.py)."""
    from damperlab.cli import build_parser
    args = build_parser().parse_args(["calibrate", "--measurement", "m.nc", "--jacobian", "sensitivity"])
    assert args.jacobian == "sensitivity"
    assert build_parser().parse_args(["calibrate", "--measurement", "m.nc"]).jacobian == "fd"
    assert build_parser().parse_args(["calibrate", "--measurement", "m.nc"]).uncertainty_jacobian == "central"
    assert build_parser().parse_args(["calibrate", "--measurement", "m.nc", "--uncertainty-jacobian",
                                      "sensitivity"]).uncertainty_jacobian == "sensitivity"


def test_identifiability_checks_with_the_exact_jacobian(record):
    """uncertainty_jacobian="sensitivity": the intervals and identifiability checks from the exact Jacobian at the
    estimate (one run) agree with those of the central differences (2n runs), at a smooth estimate."""
    from damperlab.calibration import calibrate
    free = ["damper.topmount.damping", "rig.servo_valve.damping_ratio"]
    central, exact = (calibrate(record, dl.default_parameters(), free=free, method="lm", workers=1,
                                start={"damper.topmount.damping": 20.0, "rig.servo_valve.damping_ratio": 1.2},
                                uncertainty_jacobian=how) for how in ("central", "sensitivity"))
    assert exact.fit["jacobian_check"]["uncertainty_jacobian"] == "sensitivity"
    assert "uncertainty_jacobian" not in central.fit["jacobian_check"]
    assert np.allclose(exact.uncertainty.effect, central.uncertainty.effect, rtol=0.05, atol=0)
    assert list(exact.uncertainty.identifiable) == list(central.uncertainty.identifiable)
    with pytest.raises(InputError, match="uncertainty_jacobian must be one of"):
        calibrate(record, dl.default_parameters(), free=free[:1], uncertainty_jacobian="fd")


def test_identifiability_checks_fall_back_to_central_differences(record):
    """Where the exact Jacobian does not apply, the intervals use central differences and the result says why."""
    from damperlab.calibration import calibrate
    params = dl.replace(dl.default_parameters(), {"damper.valves.piston_rebound": _PARAMETRIC})
    result = calibrate(record, params, free=["damper.valves.piston_rebound.crack_pressure:5e5:2e6"], method="lm",
                       max_iterations=1, workers=1, uncertainty_jacobian="sensitivity")
    check = result.fit["jacobian_check"]
    assert check["uncertainty_jacobian"] == "central"
    assert "shape of the valve tables" in check["uncertainty_jacobian_refused"]
    assert "exact_jacobian_refused" not in check  # the optimiser's was not asked for
