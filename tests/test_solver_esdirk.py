"""The ESDIRK method with embedded-error interval refinement (``method="esdirk3"``)."""

import numpy as np
import pytest

import damperlab as dl
from damperlab import solver
from damperlab.model import compile_parameters, equilibrium_state, SIGNAL_NAMES
from damperlab.solver_methods import EMBEDDED, METHODS
from damperlab.spectra import psd_difference_db

P = dl.default_parameters()
ACC = SIGNAL_NAMES.index("rod_acceleration")
RATE = 2000.0


def test_tableau_order_three_stage_order_two_l_stable_with_an_order_two_embedding():
    gamma, a, b, c, w, stiffly = METHODS["esdirk3"]
    b = np.array(b)
    one = np.ones(len(b))
    assert a[0, 0] == 0.0 and c[0] == 0.0 and stiffly and np.allclose(a[-1], b, atol=0)  # explicit first, SA
    np.testing.assert_allclose(a @ one, c, atol=1e-12)
    np.testing.assert_allclose([b @ one, b @ c, b @ c ** 2, b @ a @ c], [1, 1 / 2, 1 / 3, 1 / 6], atol=1e-11)
    np.testing.assert_allclose((a @ c)[1:], (c ** 2 / 2)[1:], atol=1e-11)  # stage order 2
    bhat = b - EMBEDDED["esdirk3"]
    np.testing.assert_allclose([bhat @ one, bhat @ c], [1, 1 / 2], atol=1e-11)
    assert abs(bhat @ c ** 2 - 1 / 3) > 1e-3  # a different solution of order 2
    assert np.allclose(np.diag(a)[1:], gamma)

    def r(z):  # stability function
        return 1 + z * b @ np.linalg.solve(np.eye(len(b)) - z * a, one)
    assert abs(r(-1e9)) < 1e-6  # L-stable: R(-inf) = 0
    assert max(abs(r(1j * y)) for y in np.logspace(-2, 3, 200)) <= 1 + 1e-12  # A-stable on the imaginary axis
    # the stage predictor: each stage's weights reproduce the linear function of time through its nodes
    for s in range(1, len(c)):
        nodes = np.where(np.arange(len(c)) < s, c, c - 1.0)
        assert w[s, -1] == 0.0  # the previous step's last stage is this step's first: used once
        np.testing.assert_allclose([w[s] @ one, w[s] @ nodes], [1.0, c[s]], atol=1e-12)


@pytest.fixture(scope="module")
def case():
    """The paper's 10 s test (a shorter record's log-PSD error is too erratic to compare settings) and its
    tight reference, the benchmark's (benchmarks/simulate.py)."""
    drive = dl.RandomDrive.from_test(P.test)
    settle = P.test.settle_time
    m = compile_parameters(P)
    y0 = equilibrium_state(P, m)
    grid = drive.samples(RATE, settle)
    n = int(round((settle + drive.duration) * RATE))
    tight = solver.integrate(m, y0.copy(), grid, -settle, n, RATE, substeps=32, newton_tol=1e-9, method="sdirk3")
    return m, y0, grid, settle, n, tight[2][:, ACC]


def _run(case, **options):
    m, y0, grid, settle, n, _ = case
    stats = np.zeros(6, dtype=np.int64)
    status, _, sig = solver.integrate(m, y0.copy(), grid, -settle, n, RATE, stats=stats, **options)
    assert status == 0
    return sig[:, ACC].copy(), stats


def test_esdirk_at_two_substeps_is_as_accurate_as_the_default_with_two_thirds_of_the_evaluations(case):
    """The default SDIRK3 needs 5 substeps (15 evaluations per 2 kHz sample) for this accuracy;
    the ESDIRK at 2, redoing the few intervals where its estimate is large, needs fewer than 10."""
    tight = case[-1]
    fast, fast_stats = _run(case, substeps=2, method="esdirk3")
    default, default_stats = _run(case, substeps=5, method="sdirk3")
    err_fast, err_default = psd_difference_db(fast, tight), psd_difference_db(default, tight)
    assert err_fast <= 0.02 and err_fast <= 1.2 * err_default
    assert 0 < fast_stats[3] < 0.05 * case[4]  # a few intervals redone finer
    assert fast_stats[0] / case[4] < 10.0 and fast_stats[0] < 0.65 * default_stats[0]
    coarse, coarse_stats = _run(case, substeps=2, method="esdirk3", refine_tol=0.0)  # the refinement is what works
    assert coarse_stats[3] == 0 and psd_difference_db(coarse, tight) > 1.5 * err_fast


def test_esdirk_answer_does_not_depend_on_the_refinement_devices(case):
    base, _ = _run(case, substeps=2, method="esdirk3")
    half, half_stats = _run(case, substeps=2, method="esdirk3", refine_tol=0.5 * solver.REFINE_TOL)
    finer, _ = _run(case, substeps=2, method="esdirk3", refine=2 * solver.REFINE)
    assert half_stats[3] > 0
    assert psd_difference_db(half, base) <= 0.02
    assert psd_difference_db(finer, base) <= 0.02


def test_simulate_takes_esdirk3():
    """simulate runs esdirk3; the tangent takes it too since 53ceae6 (checked against central differences in
    tests/test_tangent_esdirk.py), so this test no longer asserts a refusal."""
    drive = dl.RandomDrive(duration=0.2, seed=0)
    out = dl.simulate(P, drive, settle_time=0.05, substeps=2, method="esdirk3", accuracy_estimate=False)
    assert out.attrs["solver"].startswith("esdirk3") and np.all(np.isfinite(out["rod_acceleration"]))
