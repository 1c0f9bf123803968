"""The rest state over the whole leak range, and the tester's loop modes measured from the code."""

import numpy as np
import pytest

import damperlab as dl
from damperlab.model import N_STATES, compile_parameters, equilibrium_state, evaluate
from damperlab.modes import least_stable_oscillation, rest_modes

P = dl.default_parameters()


def _rates_at_rest(params):
    model = compile_parameters(params)
    y = equilibrium_state(params, model)
    dy = np.empty(N_STATES)
    xs = np.zeros(4)
    evaluate(1.5, y, model.constants, model.table_x, model.table_y, model.table_d, model.table_n, model.scales,
             0.0, 1.0, xs, xs, dy, np.empty(0))
    return dy / model.state_scale, y


@pytest.mark.parametrize("leak", [1e-14, 3e-13, 1e-12, 3e-12, 1e-11, 3e-11, 1e-10, 1e-9])
@pytest.mark.parametrize("null_width", [1e-9, 1e-3, 0.05])
def test_rest_state_exists_over_the_whole_leak_range(leak, null_width):
    """Regression: with null_width = 1e-9 the old solve said "no rest state" at 3e-13 … 3e-11."""
    params = dl.replace(P, {"rig.actuator.laminar_leakage": leak, "rig.servo_valve.null_width": null_width})
    rates, y = _rates_at_rest(params)
    assert np.max(np.abs(rates[:11])) < 1e-6  # every rate below 1e-6 of its state's scale per second
    assert -1.0 < y[8] < 0.0  # the spool sits slightly open to feed the leak (the gas force loads side B)


def test_stability_comes_from_the_laminar_leak_alone():
    """docs/model.md: only the laminar cross-port leak stabilises the oil-column mode; the valve null does not."""
    default = least_stable_oscillation(P)
    assert default.growth_rate < -100.0
    assert all(m.growth_rate < 0 for m in rest_modes(P))
    null_only = least_stable_oscillation(dl.replace(P, {"rig.actuator.laminar_leakage": 0.0}))
    neither = least_stable_oscillation(dl.replace(P, {"rig.actuator.laminar_leakage": 0.0,
                                                      "rig.servo_valve.null_width": 1e-9}))
    leak_only = least_stable_oscillation(dl.replace(P, {"rig.servo_valve.null_width": 1e-9}))
    for unstable in (null_only, neither):
        assert unstable.growth_rate > 10.0
        assert 85.0 < unstable.frequency < 95.0
    assert leak_only.growth_rate == pytest.approx(default.growth_rate, rel=0.01)
    oil_column = [m for m in rest_modes(P) if 75.0 < m.frequency < 90.0]
    assert len(oil_column) == 1 and oil_column[0].damping_ratio == pytest.approx(0.33, abs=0.03)


def test_critical_leak_is_about_a_tenth_of_the_default():
    def growth(leak):
        return least_stable_oscillation(dl.replace(P, {"rig.actuator.laminar_leakage": leak})).growth_rate
    assert growth(7e-13) > 0.0 > growth(1.2e-12)
    assert P.rig.actuator.laminar_leakage / 1.2e-12 > 8.0
