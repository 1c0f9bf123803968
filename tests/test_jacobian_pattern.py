"""Finite-difference Jacobians repeat their centre run's steps (issue 23): with ``method="esdirk3"`` the solver
redoes intervals where its embedded estimate is large, so runs at nearby parameters would take other steps."""

import warnings

import numpy as np
import pytest

import damperlab as dl
from damperlab.calibration import CalibrationProblem, CalibrationTest, Evaluator, ModelPool, MultiProblem
from damperlab.calibration.evaluation import central_jacobian
from damperlab.errors import AccuracyWarning
from damperlab.fv.target import FVTarget
from damperlab.spectra import white_noise_psd
from damperlab.synthesize import synthesize

CTM, ZETA = "damper.topmount.damping", "rig.servo_valve.damping_ratio"


@pytest.fixture(scope="module")
def records():
    truth = dl.replace(dl.default_parameters(), {CTM: 20.0})
    with warnings.catch_warnings():  # the short records' own accuracy estimate is not what is tested
        warnings.simplefilter("ignore", AccuracyWarning)
        return (synthesize(truth, dl.RandomDrive(duration=1.0, seed=1), noise=0.01, seed=1),
                synthesize(truth, dl.SineDrive(amplitude=0.003, frequency=8.0, cycles=6), noise=0.05, seed=3))


def _problem(record, free, method, **options):
    return CalibrationProblem(record, dl.default_parameters(), free, welch={"nperseg": 256}, discard=0.25,
                              solver_method=method, **options)


def test_an_esdirk3_column_is_smooth_in_the_step_with_the_centre_pattern(records):
    """The ζ_v column of the log-PSD residual at steps h and 2h: on the centre's pattern the two agree to the
    forward difference's truncation (measured 0.69 % of the column's largest entry), with each run's own
    adaptive steps they differ by 33 % (the redo decisions move between the runs)."""
    problem = _problem(records[0], [ZETA], "esdirk3", substeps=2)
    u = problem.to_unit(problem.start_values())
    with ModelPool(problem, 1) as pool:
        columns = [Evaluator(problem, pool, fd_step=h).jacobian(u)[:, 0] for h in (1e-4, 2e-4)]
    scale = np.abs(columns[1]).max()
    assert np.abs(columns[0] - columns[1]).max() < 0.02 * scale
    r0 = problem.residual(u)  # each run its own steps, as before the pattern
    adaptive = [(problem.residual(u + h) - r0) / h for h in (1e-4, 2e-4)]
    assert np.abs(adaptive[0] - adaptive[1]).max() > 0.1 * scale


def test_a_fixed_step_method_gives_the_same_jacobians_bit_for_bit(records):
    """sdirk3 (no redo) has no pattern: the forward and central Jacobians are the plain runs' differences."""
    problem = _problem(records[0], [CTM, ZETA], "sdirk3")
    assert not problem.model.adaptive
    u = problem.to_unit(problem.start_values())
    with ModelPool(problem, 1) as pool:
        evaluator = Evaluator(problem, pool)
        forward = evaluator.jacobian(u)
        assert set(evaluator._patterns.values()) == {None}
        central = central_jacobian(problem, pool, u, 1e-2)
    r0 = problem.residual(u)
    plain = np.column_stack([(problem.residual(u + 1e-4 * e) - r0) / 1e-4 for e in np.eye(2)])
    assert np.array_equal(forward, plain)
    ends = [(u - 1e-2 * e, u + 1e-2 * e) for e in np.eye(2)]
    plain = np.column_stack([(problem.residual(hi) - problem.residual(lo)) / (hi[j] - lo[j])
                             for j, (lo, hi) in enumerate(ends)])
    assert np.array_equal(central, plain)


def test_every_test_kind_repeats_its_centre_steps(records):
    """A random, a sine and an F–v test with esdirk3: the centre gives each test's pattern, a run on it repeats the
    centre bit for bit, and the central Jacobian's runs and the screen's (ModelPool.map_about) take it."""
    target = FVTarget((0.1, 0.3), (300.0, 700.0), (50.0, 50.0), (0.1, 0.3), (-200.0, -400.0), (50.0, 50.0),
                      name="t")
    tests = [CalibrationTest("a", "random", measurement=records[0], noise_floor=white_noise_psd(0.01, 2000.0),
                             welch={"nperseg": 256}, discard=0.25),
             CalibrationTest("s", "sine", measurement=records[1], noise_floor=white_noise_psd(0.05, 2000.0),
                             harmonics=3, discard=0.25),
             CalibrationTest("f", "fv", target=target, force_noise=10.0)]
    problem = MultiProblem(tests, dl.default_parameters(), [ZETA], solver_method="esdirk3", substeps=2)
    model = problem.model
    assert model.adaptive
    output, patterns = model.centre({})
    assert len(patterns) == 3 and all(p is not None for p in patterns[:2]) and len(patterns[2]) == 2
    assert any(np.any(p != 2) for p in patterns[:2])  # the redo refined somewhere
    assert np.array_equal(model({}, pattern=patterns), output)
    u = problem.to_unit(problem.start_values())
    with ModelPool(problem, 1) as pool:
        central = central_jacobian(problem, pool, u, 1e-2)
        about = pool.map_about([{}, {ZETA: 1.1}])  # the screen's: the first task is the centre
    assert np.array_equal(about[0][0], output)
    assert np.array_equal(about[1][0], model({ZETA: 1.1}, pattern=patterns))
    _, patterns = model.centre(problem.updates(u))
    on_pattern = (problem.residual_of(model(problem.updates(u + 1e-2), pattern=patterns))
                  - problem.residual_of(model(problem.updates(u - 1e-2), pattern=patterns))) / ((u + 1e-2) - (u - 1e-2))[0]
    assert np.array_equal(central[:, 0], on_pattern)


def test_the_exact_jacobian_of_esdirk3_is_on_the_centre_pattern(records):
    """jacobian="sensitivity" with esdirk3: the tangent runs on the steps of the run at u, and equals the central
    differences on them (≤ 1e-3 of each column). ζ_v's residual is strongly curved: its central difference is off by
    0.84 % at ±1e-4 of the range for sdirk3 too (1.7 % for esdirk3) and 7.8e-5 at ±1e-5 with Newton tolerance 1e-9."""
    problem = _problem(records[0], [CTM, ZETA], "esdirk3", substeps=2, newton_tol=1e-9)
    assert problem.model.exact_jacobian_refusal(problem.paths) is None
    u = problem.to_unit(problem.start_values())
    with ModelPool(problem, 1) as pool:
        evaluator = Evaluator(problem, pool, jacobian="sensitivity")
        exact = evaluator.jacobian(u)
        assert [e.purpose for e in evaluator.log] == ["point", "sensitivity"]
        central = central_jacobian(problem, pool, u, 1e-5)
    error = np.max(np.abs(exact - central), axis=0) / np.max(np.abs(central), axis=0)
    assert np.all(error < 1e-3), error
