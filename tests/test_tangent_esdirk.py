"""The exact Jacobian with esdirk3 (issue 23): the tangent on a given step pattern, against central differences on it."""

import warnings

import numpy as np
import pytest

import damperlab as dl
from damperlab.drives import RandomDrive
from damperlab.errors import AccuracyWarning, InputError
from damperlab.simulation import step_pattern
from damperlab.tangent import refusal
from damperlab.tangent.jacobian import acceleration_sensitivities

PATHS = ("damper.topmount.damping", "rig.servo_valve.discharge_coefficient", "rig.servo_valve.damping_ratio")
RUN = {"newton_tol": 1e-9, "settle_time": 0.1, "substeps": 2, "method": "esdirk3"}


def _value(p, path):
    obj = p
    for part in path.split("."):
        obj = getattr(obj, part)
    return float(obj)


def test_esdirk3_sensitivities_match_central_differences_on_the_centre_pattern():
    """The tangent mirrors esdirk3 (explicit first stage, the pattern's substeps per interval): the run is the plain
    one on the pattern and the sensitivities equal central differences of simulate() on that pattern (≤ 1e-3)."""
    p = dl.default_parameters()
    drive = RandomDrive(duration=0.25, seed=1, band=(p.test.band_low, p.test.band_high), rms=p.test.drive_rms)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)
        centre = dl.simulate(p, drive, accuracy_estimate=False, **RUN)
    pattern = step_pattern(centre)
    assert np.any(pattern != 2)  # the redo refined somewhere: the pattern is not uniform
    sens = acceleration_sensitivities(p, PATHS, drive, pattern=pattern, **RUN)
    plain = centre["rod_acceleration"]
    assert np.max(np.abs(sens.acceleration - plain)) < 1e-6 * np.max(np.abs(plain))
    for j, path in enumerate(PATHS):
        value = _value(p, path)
        h = 1e-5 * value
        hi, lo = (dl.simulate(dl.replace(p, {path: value + s * h}), drive, pattern=pattern, accuracy_estimate=False,
                              **RUN)["rod_acceleration"] for s in (1, -1))
        central = (hi - lo) / (2 * h)
        assert np.max(np.abs(sens.sensitivities[j] - central)) < 1e-3 * np.max(np.abs(central)), path
    again = acceleration_sensitivities(p, PATHS[:1], drive, **RUN)  # no pattern: the adaptive run's, found first
    # (one direction alone stops at its own tolerance, 1e-6 relative: not the bits of three together)
    assert np.max(np.abs(again.sensitivities[0] - sens.sensitivities[0])) < 1e-4 * np.max(np.abs(sens.sensitivities[0]))


def test_every_method_is_accepted_and_an_unknown_one_refused():
    from damperlab.solver import METHODS
    p, paths = dl.default_parameters(), ["damper.topmount.damping"]
    for method in METHODS:
        assert refusal(p, paths, method=method) is None
    assert "unknown solver method" in refusal(p, paths, method="rk4")
    with pytest.raises(InputError, match="pattern"):
        acceleration_sensitivities(p, paths, RandomDrive(duration=0.1, seed=1), settle_time=0.0, method="esdirk3",
                                   pattern=np.full(3, 2))
